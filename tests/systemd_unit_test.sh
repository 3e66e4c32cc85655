#!/bin/sh
# systemd-analyze verify accepts the unit, pointed at the corvidd just built.
# Without systemd-analyze the test is skipped (exit 77, ctest's SKIP_RETURN_CODE),
# which the ctest summary shows: it never passes unverified.
set -eu
corvidd=$1 src=$2 work=$3
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "systemd unit test: SKIPPED: systemd-analyze is not installed"
  exit 77
fi
mkdir -p "$work"
sed "s|ExecStart=/usr/bin/corvidd|ExecStart=$corvidd|" "$src/systemd/corvid.service" >"$work/corvid.service"
systemd-analyze verify "$work/corvid.service"
