#!/bin/bash
# End to end: the real `pickvision simulate`, then `pickvision eval --json` and `detect` on
# its scenes; detect's errors for a missing scene and for a bad config.
set -euo pipefail
PV="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$PV" simulate --out "$tmp/ds" --scenes 6 --seed 11 > /dev/null

# eval --json: the figures users rely on. Bounds: every figure present, the matched objects
# within the handling tolerance, the mean errors within the targets. The found, false and
# success bounds guard the recognition's present level on these six dense scenes (56 of 56
# found, none false, 6 of 6 scenes right) with one box to spare; the targets are in
# docs/recognition.md.
"$PV" eval --config "$tmp/ds/cell.yaml" "$tmp/ds" --json > "$tmp/eval.json"
python3 - "$tmp/eval.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for k in ("scenes", "success_rate", "position_error_mm", "angle_error_deg", "z_error_mm", "time_ms",
          "false_objects", "missed_objects", "peak_rss_mb"):
    assert k in j, k
assert j["scenes"] == 6 and j["errors"] == 0, j
found = j["truth_objects"] - j["missed_objects"]
assert found >= j["truth_objects"] - 1, ("found", found, "of", j["truth_objects"])
assert j["success_rate"] >= 80, j["success_rate"]
assert j["position_error_mm"]["max"] <= 5 and j["position_error_mm"]["mean"] <= 1.0, j["position_error_mm"]
assert j["angle_error_deg"]["max"] <= 1 and j["angle_error_deg"]["mean"] <= 0.2, j["angle_error_deg"]
assert j["z_error_mm"]["max"] <= 5, j["z_error_mm"]
assert j["false_objects"] <= 1, j["false_objects"]
PY

# detect: one JSON line per scene, objects with the contract's fields.
"$PV" detect --config "$tmp/ds/cell.yaml" "$tmp/ds/scene_0000" "$tmp/ds/scene_0001" > "$tmp/detect.txt"
python3 - "$tmp/detect.txt" <<'PY'
import json, sys
lines = open(sys.argv[1]).read().splitlines()
assert len(lines) == 2, lines
for l in lines:
    j = json.loads(l)
    assert j["ok"] is True and "total" in j["timing_ms"], j
    for o in j["objects"]:
        for k in ("model", "x", "y", "z", "rz", "score"):
            assert k in o, (k, o)
        assert -90 < o["rz"] <= 90, o
PY

# A missing scene: ok false with an error naming it, the others still processed, exit 1.
set +e
"$PV" detect --config "$tmp/ds/cell.yaml" "$tmp/ds/scene_0000" "$tmp/nope" > "$tmp/out.txt" 2> "$tmp/err.txt"
rc=$?
set -e
[ "$rc" = 1 ] || fail "missing scene: exit $rc, expected 1"
grep -q '"ok":true' "$tmp/out.txt" || fail "the good scene was not reported"
grep -q '"ok":false' "$tmp/out.txt" || fail "the missing scene was not reported"
grep -q "nope" "$tmp/out.txt" || fail "the error does not name the scene"

# A bad config: an unknown key named with its line; exit 2, nothing on stdout.
sed 's/^range:/bogus_key: 1\nrange:/' "$tmp/ds/cell.yaml" > "$tmp/ds/bad.yaml"
set +e
"$PV" detect --config "$tmp/ds/bad.yaml" "$tmp/ds/scene_0000" > "$tmp/out.txt" 2> "$tmp/err.txt"
rc=$?
set -e
[ "$rc" = 2 ] || fail "bad config: exit $rc, expected 2"
grep -q "bogus_key" "$tmp/err.txt" || fail "the error does not name the key: $(cat "$tmp/err.txt")"
grep -q "line" "$tmp/err.txt" || fail "the error does not give the line"
[ ! -s "$tmp/out.txt" ] || fail "stdout not empty for a bad config"

# A missing calibration file is named.
sed 's/^calibration: .*/calibration: missing.yaml/' "$tmp/ds/cell.yaml" > "$tmp/ds/nocal.yaml"
set +e
"$PV" detect --config "$tmp/ds/nocal.yaml" "$tmp/ds/scene_0000" > /dev/null 2> "$tmp/err.txt"
rc=$?
set -e
[ "$rc" = 2 ] || fail "missing calibration: exit $rc"
grep -q "missing.yaml" "$tmp/err.txt" || fail "the error does not name the calibration file"

# Images of the wrong size for the calibration.
mkdir "$tmp/small"
"$PV" simulate --out "$tmp/small" --scenes 1 --seed 2 --width 320 > /dev/null
set +e
"$PV" detect --config "$tmp/ds/cell.yaml" "$tmp/small/scene_0000" > "$tmp/out.txt" 2> /dev/null
rc=$?
set -e
[ "$rc" = 1 ] || fail "wrong image size: exit $rc"
grep -q 'CALIBRATION' "$tmp/out.txt" || fail "wrong image size not reported as a calibration error: $(cat "$tmp/out.txt")"
echo "ok"
