#!/usr/bin/env bash
# Runs stride-firmware --lockstep and stride-sim as two processes, in lockstep, over
# the user-space virtual bus (kind virtual) or SocketCAN (kind socketcan: vcan0..3,
# e.g. inside user-mode Linux), and leaves in OUTDIR:
#   sim.bin       the simulator's log (ground truth + every bus frame; simulated time only)
#   fw.log        the firmware's log
#   fw.det        fw.log without its two wall-clock columns (wake_us, compute_us of C lines)
#   summary.json, sim.txt, fw.txt
# The simulator starts first and writes a ready file; the firmware starts after it,
# runs FW_DURATION s of cycles and stops the nodes (NMT stop), which ends the simulator.
# Usage: run_pair.sh STRIDE_SIM STRIDE_FIRMWARE FW_CONFIG SCENARIO OUTDIR KIND FW_DURATION
set -uo pipefail
SIM=$1 FW=$2 CFG=$3 SCN=$4 OUT=$5 KIND=$6 DUR=$7
mkdir -p "$OUT"
rm -f "$OUT"/sim.bin "$OUT"/fw.log "$OUT"/fw.det "$OUT"/ready "$OUT"/summary.json
p="p$(( ($$ * 32768 + RANDOM) % 1000000 ))"  # interface names are <= 15 characters
if [ "$KIND" = virtual ]; then
  # Bus names per run, so that parallel runs never share a segment.
  sed -e "s/\"kind\": \"socketcan\"/\"kind\": \"virtual\"/" \
      -e "s/\"name\": \"can/\"name\": \"${p}can/" -e "s/\"bus\": \"can/\"bus\": \"${p}can/" \
      -e "s|/var/log/stride/firmware.log|$OUT/fw.log|" -e "s|/run/stride/ctl.sock|@stride-pair-$p|" \
      "$CFG" > "$OUT/fw.json"
  simbus=(--bus virtual --vbus-logical --prefix "$p")
else
  sed -e "s/\"name\": \"can/\"name\": \"vcan/" -e "s/\"bus\": \"can/\"bus\": \"vcan/" \
      -e "s|/var/log/stride/firmware.log|$OUT/fw.log|" -e "s|/run/stride/ctl.sock|@stride-pair-$p|" \
      "$CFG" > "$OUT/fw.json"
  simbus=(--bus socketcan --prefix v)
fi
"$SIM" "$SCN" "${simbus[@]}" --timing lockstep --idle-timeout 20 --control-socket "@stride-pair-$p" \
  --ready-file "$OUT/ready" --log "$OUT/sim.bin" --summary "$OUT/summary.json" > "$OUT/sim.txt" 2>&1 &
sim=$!
for _ in $(seq 600); do [ -f "$OUT/ready" ] && break; kill -0 $sim 2>/dev/null || break; sleep 0.05; done
if [ ! -f "$OUT/ready" ]; then
  echo "run_pair: the simulator did not come up:"; cat "$OUT/sim.txt"; kill $sim 2>/dev/null; exit 1
fi
"$FW" -c "$OUT/fw.json" --lockstep --no-rt --duration "$DUR" > "$OUT/fw.txt" 2>&1
fw_rc=$?
[ $fw_rc -eq 0 ] || kill $sim 2>/dev/null
wait $sim
sim_rc=$?
awk '$1 == "C" { $5 = "-"; $6 = "-" } { print }' "$OUT/fw.log" > "$OUT/fw.det" 2>/dev/null
if [ $fw_rc -ne 0 ] || [ $sim_rc -ne 0 ]; then
  echo "run_pair: firmware exit $fw_rc, simulator exit $sim_rc"; cat "$OUT/fw.txt" "$OUT/sim.txt"; exit 1
fi
exit 0
