#!/usr/bin/env bash
# ctest "vcan": the lockstep scenario (test master + emulated node processes,
# one per bus) over real SocketCAN sockets on vcan inside user-mode Linux, and
# the same scenario over the user-space virtual bus on the host; the two logs
# must be bitwise identical. Also runs the SocketCAN unit tests inside UML.
# Exit 77 (ctest SKIP_RETURN_CODE) only when UML cannot start, with the reason.
# Usage: vcan_lockstep.sh <uml-run> <stride-can-lockstep> <drivers_socketcan_test> <workdir>
set -uo pipefail
uml=$1; lockstep=$2; sctest=$3; work=$4
mkdir -p "$work"
rm -f "$work"/lockstep-*.log
cycles=160

echo "== virtual bus (host): $lockstep run --kind vbus"
"$lockstep" run --kind vbus --cycles $cycles --prefix vcan-ctest-$$ --log "$work/lockstep-vbus.log" || {
  echo "FAIL: the scenario failed over the virtual bus"; exit 1; }

echo "== SocketCAN on vcan (inside user-mode Linux)"
"$uml" --buses 4 --timeout 240 -- "$lockstep" run --kind socketcan --cycles $cycles --log "$work/lockstep-vcan.log"
rc=$?
[ $rc -eq 77 ] && exit 77
[ $rc -eq 0 ] || { echo "FAIL: the scenario failed over vcan (exit $rc)"; exit 1; }

if ! cmp "$work/lockstep-vbus.log" "$work/lockstep-vcan.log"; then
  echo "FAIL: the vcan log differs from the virtual-bus log:"
  diff "$work/lockstep-vbus.log" "$work/lockstep-vcan.log" | head -20
  exit 1
fi
echo "logs bitwise identical: $(wc -l < "$work/lockstep-vcan.log") lines, $(wc -c < "$work/lockstep-vcan.log") bytes"
tail -n1 "$work/lockstep-vcan.log"

echo "== SocketCanBus unit tests (inside user-mode Linux)"
"$uml" --buses 1 --timeout 240 -- "$sctest" --gtest_color=no
rc=$?
[ $rc -eq 77 ] && exit 77
exit $rc
