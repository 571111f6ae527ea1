#!/bin/bash
# Recognition benchmark: simulate N scenes into a temporary directory, run `pickvision eval
# --json` over all of them (success rate, errors, time per stage, peak memory), then the plain
# OpenCV NCC peer on the first K scenes, in the same run.
#   bench/recognition/run_bench.sh BUILD_DIR [N=1000] [K=5] [SEED=2026]
set -euo pipefail
BUILD="${1:?build directory}"
N="${2:-1000}"
K="${3:-5}"
SEED="${4:-2026}"
PV="$BUILD/tools/pickvision/pickvision"
NCC="$BUILD/bench/recognition/bench_ncc_baseline"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "== simulate $N scenes (seed $SEED)"
"$PV" simulate --out "$tmp/ds" --scenes "$N" --seed "$SEED"
echo "== pickvision eval (tolerance 5 mm, 1 deg, z 5 mm)"
"$PV" eval --config "$tmp/ds/cell.yaml" "$tmp/ds" | tee "$tmp/eval.txt"
echo "== single-scene detect: wall time and peak memory (getrusage ru_maxrss via /usr/bin/time if present)"
if command -v /usr/bin/time > /dev/null; then
  /usr/bin/time -f "detect: %e s wall, max RSS %M kB" "$PV" detect --config "$tmp/ds/cell.yaml" "$tmp/ds/scene_0000" > /dev/null
fi
echo "== NCC baseline vs detect on the first $K scenes"
scenes=()
for i in $(seq 0 $((K - 1))); do scenes+=("$tmp/ds/$(printf 'scene_%04d' "$i")"); done
"$NCC" "$tmp/ds/cell.yaml" "${scenes[@]}"
