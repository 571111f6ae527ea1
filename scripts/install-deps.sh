#!/usr/bin/env bash
# Installs every Debian 12 package that pickvision needs to build, test, benchmark and run.
# Idempotent: packages already present are skipped by apt. Run as root.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git python3
  # libraries
  libopencv-dev libopencv-contrib-dev libeigen3-dev
  libaravis-dev aravis-tools libusb-1.0-0-dev libglib2.0-dev libxml2-dev zlib1g-dev
  libmodbus-dev libspdlog-dev libfmt-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libreaderwriterqueue-dev libcpp-httplib-dev libsystemd-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # real peers and data used by the tests
  python3-pymodbus python3-serial-asyncio mbpoll opencv-doc iproute2 systemd
  util-linux time
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}; run this script as root" >&2
  exit 1
fi

export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: installed ${#missing[@]} packages"
