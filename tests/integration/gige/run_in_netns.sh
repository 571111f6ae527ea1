#!/usr/bin/env bash
# Runs a command in a private network namespace whose loopback carries the two camera
# addresses the GigE tests use. Exits 77 (CTest SKIP_RETURN_CODE) when namespaces are not
# permitted here, saying why.
set -u
if ! unshare -n true 2>/dev/null; then
  echo "SKIP: cannot create a network namespace (unshare -n needs root or user namespaces)" >&2
  exit 77
fi
exec unshare -n -- bash -c '
  set -e
  ip link set lo up
  ip addr add 127.0.1.1/8 dev lo
  ip addr add 127.0.1.2/8 dev lo
  exec "$@"' netns "$@"
