#!/bin/sh
# The installed unit passes `systemd-analyze verify` and keeps the settings operators rely
# on (Type=notify, watchdog, restart, camera-friendly hardening). Skips (77) without
# systemd-analyze. Usage: test_systemd_unit.sh BUILD/systemd/pickvisiond.service
set -eu
unit=$1
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze is not installed"
  exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# verify checks that ExecStart exists: point it at the built daemon.
sed "s|^ExecStart=[^ ]*|ExecStart=$PV_DAEMON|" "$unit" > "$dir/pickvisiond.service"
if ! out=$(systemd-analyze verify "$dir/pickvisiond.service" 2>&1); then
  echo "FAIL: systemd-analyze verify: $out"
  exit 1
fi
if echo "$out" | grep -q "pickvisiond.service"; then
  echo "FAIL: systemd-analyze verify warns about the unit: $out"
  exit 1
fi
for want in "Type=notify" "WatchdogSec=" "Restart=on-failure" "StateDirectory=pickvision" \
            "DeviceAllow=char-video4linux" "DeviceAllow=char-usb_device" \
            "CapabilityBoundingSet=CAP_NET_RAW CAP_SYS_NICE CAP_NET_BIND_SERVICE" \
            "RestrictAddressFamilies=AF_INET AF_INET6 AF_UNIX AF_PACKET AF_NETLINK" "ProtectSystem=strict"; do
  grep -q "^$want" "$unit" || { echo "FAIL: the unit lacks $want"; exit 1; }
done
if grep -q "^PrivateDevices=yes" "$unit"; then
  echo "FAIL: PrivateDevices=yes would hide the cameras"
  exit 1
fi
echo "ok"
