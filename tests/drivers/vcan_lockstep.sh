#!/usr/bin/env bash
# ctest "vcan": the real stride-firmware (--lockstep) and stride-sim as two processes
# over real SocketCAN sockets on vcan0..3 inside user-mode Linux, in lockstep, and the
# same scenario over the user-space virtual bus on the host: the simulator's logs
# (ground truth + every frame) must be bitwise identical, and so must the firmware's
# logs without their two wall-clock columns. The same UML boot then runs the
# SocketCanBus unit tests. Exit 77 (ctest SKIP_RETURN_CODE) only when UML cannot
# start, with the reason printed; under CI=true that is a failure instead (CI must
# run this test, so a CI machine without UML is a broken CI machine).
#   vcan_lockstep.sh firmware UML_RUN RUN_PAIR STRIDE_SIM STRIDE_FIRMWARE FW_CONFIG SCENARIO SOCKETCAN_TEST WORKDIR
# Without the firmware or the simulator (a partial build) a test master stands in
# (stride-can-lockstep: the firmware's CanRobotIo under a scripted torque + the emulated nodes):
#   vcan_lockstep.sh testmaster UML_RUN STRIDE_CAN_LOCKSTEP SOCKETCAN_TEST WORKDIR
set -uo pipefail
mode=$1; shift

# stride-uml-run exited 77: user-mode Linux cannot start here (it printed why).
uml_cannot_start() {
  if [ "${CI:-}" = true ]; then
    echo "FAIL: CI=true and user-mode Linux cannot start here (reason above): the vcan test must run in CI"
    exit 1
  fi
  exit 77
}
fw_duration=1.25   # s of firmware cycles (500); inside UML one cycle costs ~50 ms

if [ "$mode" = firmware ]; then
  uml=$1 pair=$2 sim=$3 fw=$4 cfg=$5 scn=$6 sctest=$7 work=$8
  mkdir -p "$work"
  rm -rf "$work/vbus" "$work/vcan" "$work"/rc-*
  echo "== virtual bus (host): stride-firmware --lockstep + stride-sim, $fw_duration s"
  "$pair" "$sim" "$fw" "$cfg" "$scn" "$work/vbus" virtual $fw_duration || {
    echo "FAIL: the pair failed over the virtual bus"; exit 1; }
  echo "== SocketCAN on vcan0..3 (inside user-mode Linux): the same pair, then the SocketCanBus unit tests"
  inner="\"$pair\" \"$sim\" \"$fw\" \"$cfg\" \"$scn\" \"$work/vcan\" socketcan $fw_duration; echo \$? > \"$work/rc-pair\";"
  inner+=" \"$sctest\" --gtest_color=no; echo \$? > \"$work/rc-sctest\""
  "$uml" --buses 4 --timeout 240 -- bash -c "$inner"
  rc=$?
  [ $rc -eq 77 ] && uml_cannot_start
  [ -f "$work/rc-pair" ] || { echo "FAIL: user-mode Linux ended (exit $rc) before the pair finished"; exit 1; }
  [ "$(cat "$work/rc-pair")" = 0 ] || { echo "FAIL: the pair failed over vcan (exit $(cat "$work/rc-pair"))"; exit 1; }
  cat "$work/vcan/fw.txt" "$work/vcan/sim.txt"
  for f in sim.bin fw.det; do
    [ -s "$work/vbus/$f" ] || { echo "FAIL: $f is empty"; exit 1; }
    if ! cmp "$work/vbus/$f" "$work/vcan/$f"; then
      echo "FAIL: the vcan $f differs from the virtual-bus one"
      [ $f = fw.det ] && diff "$work/vbus/$f" "$work/vcan/$f" | head -10
      exit 1
    fi
  done
  grep -q '^E [0-9]* [0-9.]* mode 2 ' "$work/vcan/fw.log" || { echo "FAIL: the firmware never reached stand"; exit 1; }
  echo "logs bitwise identical over vcan and the virtual bus: sim.bin $(wc -c < "$work/vcan/sim.bin") bytes, fw.det $(wc -l < "$work/vcan/fw.det") lines"
  [ -f "$work/rc-sctest" ] || { echo "FAIL: the SocketCanBus unit tests did not finish"; exit 1; }
  exit "$(cat "$work/rc-sctest")"
fi

# testmaster: the driver-level lockstep scenario (stand-in when the firmware is not built).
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
[ $rc -eq 77 ] && uml_cannot_start
[ $rc -eq 0 ] || { echo "FAIL: the scenario failed over vcan (exit $rc)"; exit 1; }
if ! cmp "$work/lockstep-vbus.log" "$work/lockstep-vcan.log"; then
  echo "FAIL: the vcan log differs from the virtual-bus log:"
  diff "$work/lockstep-vbus.log" "$work/lockstep-vcan.log" | head -20
  exit 1
fi
echo "logs bitwise identical: $(wc -l < "$work/lockstep-vcan.log") lines, $(wc -c < "$work/lockstep-vcan.log") bytes"
echo "== SocketCanBus unit tests (inside user-mode Linux)"
"$uml" --buses 1 --timeout 240 -- "$sctest" --gtest_color=no
rc=$?
[ $rc -eq 77 ] && uml_cannot_start
exit $rc
