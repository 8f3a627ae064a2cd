#!/bin/sh
# stride-firmware and stride-sim as two processes over the user-space virtual
# bus, in lockstep: preflight passes, the robot stands on the firmware's core
# chain, the scenario silences the left knee drive, and the firmware's log
# must show the trip "node stale" (reason 3) for that node (slot 3).
# Usage: two_process_test.sh STRIDE_SIM STRIDE_FIRMWARE DEFAULT_CONFIG
set -eu
SIM=$1 FW=$2 CFG=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
p="t$$"
sed -e "s/\"kind\": \"socketcan\"/\"kind\": \"virtual\"/" \
    -e "s/\"name\": \"can/\"name\": \"${p}can/" -e "s/\"bus\": \"can/\"bus\": \"${p}can/" \
    -e "s|/var/log/stride/firmware.log|$tmp/fw.log|" \
    -e "s|/run/stride/ctl.sock|@stride-2p-$p|" \
    -e "s/\"heartbeat_timeout_ms\": 250/\"heartbeat_timeout_ms\": 10000/" "$CFG" > "$tmp/fw.json"
cat > "$tmp/scn.json" <<'SCN'
{"name": "two-process", "duration_s": 3.0,
 "faults": [{"t_s": 2.0, "duration_s": 0.5, "type": "silent", "node": "L_KNEE"}]}
SCN
"$SIM" "$tmp/scn.json" --bus virtual --timing lockstep --vbus-logical --prefix "$p" --idle-timeout 5 \
  --summary "$tmp/summary.json" > "$tmp/sim.txt" 2>&1 &
sim=$!
sleep 1
"$FW" -c "$tmp/fw.json" --lockstep --duration 3 > "$tmp/fw.txt" 2>&1 || { cat "$tmp/fw.txt"; exit 1; }
wait $sim || true
cat "$tmp/fw.txt"
grep "^E" "$tmp/fw.log" | head -20
grep -q "^E [0-9]* [0-9.]* mode 2 " "$tmp/fw.log" || { echo "FAIL: never reached stand"; exit 1; }
grep -q "^E [0-9]* [0-9.]* trip 3 3 " "$tmp/fw.log" || { echo "FAIL: no stale-node trip for L_KNEE"; exit 1; }
echo "PASS"
