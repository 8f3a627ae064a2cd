#!/usr/bin/env bash
# Real-time factor of the firmware + simulator pair over the inter-process virtual bus
# (issue 6): stride-firmware --lockstep and stride-sim (logical bus timing, lockstep,
# the product's deterministic gate), standing for S seconds of firmware cycles, N runs.
# Prints per run and the medians: rtf_wall (firmware seconds / wall time of the pair),
# rtf_cpu_sim (simulated / simulator CPU), rtf_cpu_pair (simulated / CPU of both
# processes). Not a ctest (timing figures); noisy on a shared machine: quote `uptime`.
# PLANTS (e.g. "ideal realistic"): each run measures every plant in turn (stride-sim
# --plant NAME), so the plants are compared side by side under the same load; medians
# per plant. Without PLANTS: the scenario's own plant.
# Usage: pair_rtf.sh BUILD_DIR [SECONDS=5] [RUNS=3] [PLANTS]
set -uo pipefail
B=${1:?build dir}; S=${2:-5}; N=${3:-3}; PLANTS=${4:-}
src=$(cd "$(dirname "$0")/../../.." && pwd)
SIM=$B/bin/stride-sim FW=$B/bin/stride-firmware CFG=$src/firmware/config/stride-firmware.json
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
cat > "$W/scn.json" <<SCN
{"name": "pair_rtf", "duration_s": $((S + 10)), "initial": {"knee_rad": 0.3, "hold_until_torque": true}}
SCN
uptime
for i in $(seq "$N"); do
for plant in ${PLANTS:-scenario}; do
  plant_args=(); [ "$plant" != scenario ] && plant_args=(--plant "$plant")
  p="b$(( ($$ * 32768 + RANDOM) % 1000000 ))"
  sed -e "s/\"kind\": \"socketcan\"/\"kind\": \"virtual\"/" \
      -e "s/\"name\": \"can/\"name\": \"${p}can/" -e "s/\"bus\": \"can/\"bus\": \"${p}can/" \
      -e "s|/var/log/stride/firmware.log||" -e "s|/run/stride/ctl.sock|@stride-rtf-$p|" "$CFG" > "$W/fw.json"
  rm -f "$W/ready"
  /usr/bin/time -f "%e %U %S" -o "$W/sim.time" "$SIM" "$W/scn.json" --bus virtual --vbus-logical --prefix "$p" \
    --timing lockstep --ready-file "$W/ready" --summary "$W/sum.json" "${plant_args[@]}" > "$W/sim.txt" 2>&1 &
  sim=$!
  while [ ! -f "$W/ready" ]; do sleep 0.02; done
  t0=$(date +%s.%N)
  /usr/bin/time -f "%e %U %S" -o "$W/fw.time" "$FW" -c "$W/fw.json" --lockstep --no-rt --duration "$S" > "$W/fw.txt" 2>&1
  t1=$(date +%s.%N)
  wait $sim
  /usr/bin/python3 - "$W" "$S" "$t0" "$t1" "$plant" <<'PY'
import json, sys
w, s, t0, t1, plant = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
sm = json.load(open(w + "/sum.json"))
fe, fu, fs = map(float, open(w + "/fw.time").read().split()[-3:])
se, su, ss = map(float, open(w + "/sim.time").read().split()[-3:])
sim_s = sm["duration_s"] + sm["hoist_s"]
print("run (plant %s): firmware %.2f s in %.2f s wall: rtf_wall %.2f; simulated %.3f s (+ hoist %.3f s); sim CPU %.2f s, "
      "firmware CPU %.2f s: rtf_cpu_sim %.1f, rtf_cpu_pair %.1f; fell %s"
      % (plant, s, t1 - t0, s / (t1 - t0), sm["duration_s"], sm["hoist_s"], su + ss, fu + fs,
         sim_s / (su + ss), sim_s / (su + ss + fu + fs), sm["fell"]))
with open(w + "/rows." + plant, "a") as f:
    f.write("%f %f %f\n" % (s / (t1 - t0), sim_s / (su + ss), sim_s / (su + ss + fu + fs)))
PY
done
done
for plant in ${PLANTS:-scenario}; do
/usr/bin/python3 - "$W/rows.$plant" "$plant" <<'PY'
import sys, statistics as st
rows = [list(map(float, l.split())) for l in open(sys.argv[1])]
cols = list(zip(*rows))
print("plant %s: median of %d: rtf_wall %.2f, rtf_cpu_sim %.1f, rtf_cpu_pair %.1f"
      % (sys.argv[2], len(rows), *(st.median(c) for c in cols)))
PY
done
uptime
