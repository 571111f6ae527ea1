#!/usr/bin/env bash
# Installs what is missing, builds, and runs the default test suite (unit + integration,
# no benchmarks, no slow tests). Run as root on Debian 12.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ "$(id -u)" -eq 0 ]; then "$root/scripts/install-deps.sh"; fi
"$root/scripts/build.sh"
cd "${PV_BUILD_DIR:-$root/build}"
ctest --output-on-failure --label-exclude slow -j "$(nproc)" --timeout 600
