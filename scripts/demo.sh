#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the built-in simulated cell:
# a few simulated pallets are rendered, recognised, and the poses are printed next to the
# truth. Run as root on Debian 12.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ "$(id -u)" -eq 0 ]; then "$root/scripts/install-deps.sh"; fi
"$root/scripts/build.sh" -DPV_BUILD_BENCH=OFF
build=${PV_BUILD_DIR:-$root/build}
bin=$build/tools/pickvision/pickvision
daemon=$build/daemon/pickvisiond
cell=$(mktemp -d /tmp/pickvision-demo.XXXXXX)
pids=()
cleanup() {
  # Stop what this script started, newest first, by process id.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill -TERM "${pids[i]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT

# Waits (bounded) for the first line a background process writes to FILE.
first_line() {
  local file=$1 what=$2
  for _ in $(seq 1 600); do
    if [ -s "$file" ] && head -1 "$file" | grep -q '}'; then head -1 "$file"; return 0; fi
    sleep 0.1
  done
  echo "demo: $what did not start; its log:" >&2
  cat "$cell/$what.log" >&2 || true
  exit 1
}
json_field() { python3 -c 'import json,sys; print(json.loads(sys.argv[1])[sys.argv[2]])' "$1" "$2"; }

echo "== simulating the cell in $cell"
"$bin" simulate --out "$cell" --scenes "${PV_DEMO_SCENES:-5}" --seed "${PV_DEMO_SEED:-1}"

echo "== starting the projector I/O module simulator (pickvision iosim)"
"$bin" iosim --port 0 >"$cell/iosim.out" 2>"$cell/iosim.log" &
pids+=($!)
io_port=$(json_field "$(first_line "$cell/iosim.out" iosim)" port)

# The simulated cell's config plus the projector on the simulated I/O module.
{
  cat "$cell/cell.yaml"
  printf '\nprojector:\n  modbus: "127.0.0.1:%s"\n  unit: 1\n  coil: 0\n' "$io_port"
  printf 'daemon:\n  snapshot_dir: %s/snapshots\n' "$cell"
} >"$cell/demo.yaml"

echo "== starting pickvisiond --replay on the simulated scenes"
"$daemon" --config "$cell/demo.yaml" --replay "$cell" --tcp-port 0 --modbus-port 0 --http-port 0 \
  >"$cell/pickvisiond.out" 2>"$cell/pickvisiond.log" &
pids+=($!)
ports=$(first_line "$cell/pickvisiond.out" pickvisiond)
echo "   ports: $ports (I/O module on $io_port)"

echo "== a robot client triggers every scene and reads the poses"
python3 - "$(json_field "$ports" tcp)" "$cell" <<'PY'
import json, math, os, socket, sys

port, cell = int(sys.argv[1]), sys.argv[2]
scenes = sorted(d for d in os.listdir(cell) if os.path.isfile(os.path.join(cell, d, "left.png")))
sock = socket.create_connection(("127.0.0.1", port), timeout=120)
buf = b""

def ask(cmd):
    global buf
    sock.sendall(cmd.encode() + b"\n")
    while b"\r\n" not in buf:
        chunk = sock.recv(65536)
        if not chunk:
            sys.exit("demo: the daemon closed the connection")
        buf += chunk
    line, buf = buf.split(b"\r\n", 1)
    return line.decode()

found = total = 0
for name in scenes:
    t = ask("TRIGGER")
    reply = ask("GET_ALL,120000")
    truth = json.load(open(os.path.join(cell, name, "truth.json")))["objects"]
    print(f"\n{name}: TRIGGER -> {t}")
    f = reply.split(",")
    if f[0] != "OK":
        print("  " + reply)
        continue
    objs = [f[3 + 6 * i: 9 + 6 * i] for i in range(int(f[2]))]
    print("  %-8s %8s %8s %7s %6s %5s   | nearest truth: %-8s %8s %8s %7s %6s  err mm" %
          ("model", "x", "y", "z", "rz", "score", "model", "x", "y", "z", "rz"))
    for m, x, y, z, rz, score in objs:
        x, y, z, rz, score = map(float, (x, y, z, rz, score))
        best = min(truth, key=lambda o: math.dist((x, y, z), (o["x"], o["y"], o["z"]))) if truth else None
        err = math.dist((x, y, z), (best["x"], best["y"], best["z"])) if best else float("nan")
        found += 1 if best and err < 25 and best["model"] == m else 0
        print("  %-8s %8.1f %8.1f %7.1f %6.1f %5.3f   | %-8s %8.1f %8.1f %7.1f %6.1f  %6.1f" %
              (m, x, y, z, rz, score, best["model"], best["x"], best["y"], best["z"], best["rz"], err))
    total += len(truth)
    print(f"  {len(objs)} detected, {len(truth)} pickable in truth.json")
print(f"\n{found} of {total} true objects found within 25 mm with the right model; STATUS -> {ask('STATUS')}")
PY
echo "== stopping"
