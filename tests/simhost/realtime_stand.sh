#!/usr/bin/env bash
# simhost real-time mode: stride-sim --timing realtime (physics paced to the wall clock)
# and stride-firmware in its real-time loop (the time master: its clock_nanosleep
# cycle sends the SYNCs), two processes over the user-space virtual bus with real-time
# bit timing. Passes when preflight passes on the hoist, the firmware reaches stand
# and stays there without a supervisor trip for its 3 s, the simulator ends on the
# firmware's NMT stop, and the robot did not fall (the simulator's ground truth).
# Nothing here compares a wall-clock figure. The firmware's node deadline and overrun
# limit are relaxed (50 ms, 40 in a row) so that a loaded CI machine's scheduling does
# not trip it: the test is about the real-time mode working, not about latency
# (tools/jitter measures that).
# Usage: realtime_stand.sh STRIDE_SIM STRIDE_FIRMWARE FW_CONFIG WORKDIR
set -uo pipefail
SIM=$1 FW=$2 CFG=$3 W=$4
mkdir -p "$W"; rm -f "$W"/*
fail() { echo "FAIL: $*"; cat "$W/fw.txt" "$W/sim.txt" 2>/dev/null; exit 1; }
p="r$(( ($$ * 32768 + RANDOM) % 1000000 ))"
sed -e "s/\"kind\": \"socketcan\"/\"kind\": \"virtual\"/" \
    -e "s/\"name\": \"can/\"name\": \"${p}can/" -e "s/\"bus\": \"can/\"bus\": \"${p}can/" \
    -e "s|/var/log/stride/firmware.log|$W/fw.log|" -e "s|/run/stride/ctl.sock|@stride-rt-$p|" \
    -e "s/\"node_deadline_ms\": [0-9.]*/\"node_deadline_ms\": 50/" \
    -e "s/\"max_consecutive_overruns\": [0-9]*/\"max_consecutive_overruns\": 40/" "$CFG" > "$W/fw.json"
cat > "$W/scn.json" <<'SCN'
{"name": "realtime_stand", "duration_s": 20.0, "initial": {"knee_rad": 0.3, "hold_until_torque": true, "hold_max_s": 5}}
SCN
"$SIM" "$W/scn.json" --bus virtual --prefix "$p" --timing realtime --ready-file "$W/ready" \
  --log "$W/sim.bin" --summary "$W/summary.json" > "$W/sim.txt" 2>&1 &
sim=$!
for _ in $(seq 600); do [ -f "$W/ready" ] && break; kill -0 $sim 2>/dev/null || break; sleep 0.05; done
[ -f "$W/ready" ] || { kill $sim 2>/dev/null; fail "the simulator did not come up"; }
"$FW" -c "$W/fw.json" --no-rt --duration 3 > "$W/fw.txt" 2>&1
fw_rc=$?
[ $fw_rc -eq 0 ] || { kill $sim 2>/dev/null; fail "firmware exit $fw_rc"; }
wait $sim || fail "simulator exit $?"
cat "$W/fw.txt" "$W/sim.txt"
grep "^E" "$W/fw.log" | grep -v " overrun " | head -20
grep -c " overrun " "$W/fw.log" | sed 's/^/overrun events: /'
grep -q "realtime timing" "$W/sim.txt" || fail "the simulator was not in real-time mode"
grep -q '^E [0-9]* [0-9.]* preflight 0 ' "$W/fw.log" || fail "preflight did not pass"
grep -q '^E [0-9]* [0-9.]* mode 2 ' "$W/fw.log" || fail "never reached stand"
! grep -q '^E [0-9]* [0-9.]* trip ' "$W/fw.log" || fail "supervisor trip"
grep -q "the master stopped the nodes" "$W/sim.txt" || fail "the simulator did not end on the firmware's NMT stop"
grep -q '"fell": false' "$W/summary.json" || fail "the robot fell"
/usr/bin/python3 - "$W/summary.json" <<'PY' || fail "too little simulated standing"
import json, sys
s = json.load(open(sys.argv[1]))
print("simulated after the hoist: %.3f s, hoist %.3f s" % (s["duration_s"], s["hoist_s"]))
sys.exit(0 if s["duration_s"] >= 1.0 and s["hoist_s"] < 5.0 else 1)
PY
echo PASS
