#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the built-in simulated cell:
# a few simulated pallets are rendered, recognised, and the poses are printed next to the
# truth. Run as root on Debian 12.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ "$(id -u)" -eq 0 ]; then "$root/scripts/install-deps.sh"; fi
"$root/scripts/build.sh" -DPV_BUILD_BENCH=OFF
bin=${PV_BUILD_DIR:-$root/build}/tools/pickvision/pickvision
cell=$(mktemp -d /tmp/pickvision-demo.XXXXXX)
"$bin" simulate --out "$cell" --scenes "${PV_DEMO_SCENES:-5}" --seed "${PV_DEMO_SEED:-1}"
"$bin" eval --config "$cell/cell.yaml" --show "$cell"
