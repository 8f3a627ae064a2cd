#!/usr/bin/env bash
# The ideal plant is the simulator without a plant, bit for bit, while walking: the
# firmware + simulator pair (two processes, lockstep, virtual bus) runs a walking
# scenario with a push at a gait phase as shipped, and again with "plant": "ideal"
# added; the simulator's logs (ground truth + every frame) and the firmware's logs must
# be bitwise identical and the summaries equal but for wall-clock figures.
# Usage: plant_ideal_pair.sh STRIDE_SIM STRIDE_FIRMWARE FW_CONFIG SCENARIO WORKDIR FW_DURATION
set -uo pipefail
SIM=$1 FW=$2 CFG=$3 SCN=$4 W=$5 DUR=$6
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$W"
fail() { echo "FAIL: $*"; exit 1; }
/usr/bin/python3 - "$SCN" "$W/ideal.json" <<'PY' || fail "cannot write the ideal scenario"
import json, sys
d = json.load(open(sys.argv[1]))
assert "plant" not in d, "the scenario must have no plant section"
d["plant"] = "ideal"
json.dump(d, open(sys.argv[2], "w"), indent=1)
PY
"$here/run_pair.sh" "$SIM" "$FW" "$CFG" "$SCN" "$W/none" virtual "$DUR" || fail "run without a plant"
"$here/run_pair.sh" "$SIM" "$FW" "$CFG" "$W/ideal.json" "$W/ideal" virtual "$DUR" || fail "run with the ideal plant"
for f in sim.bin fw.det; do
  [ -s "$W/none/$f" ] || fail "$f is empty"
  cmp "$W/none/$f" "$W/ideal/$f" || fail "$f differs between no plant and the ideal plant"
done
/usr/bin/python3 - "$W/none/summary.json" "$W/ideal/summary.json" <<'PY' || fail "summaries differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in ("wall_s", "real_time_factor", "cpu_s", "real_time_factor_cpu"):
        d.pop(k, None)
assert a == b, "summaries differ"
assert b["plant"]["name"] == "ideal", b["plant"]
assert b["step_count"] >= 4, "the robot did not walk"
assert b["pushes_applied"], "no push applied"
print(f"summaries equal: {b['step_count']} steps, push {b['pushes_applied'][0]['trigger']}, fell {b['fell']}")
PY
echo "sim.bin bitwise identical ($(wc -c < "$W/none/sim.bin") bytes); fw.det bitwise identical ($(wc -l < "$W/none/fw.det") lines)"
echo PASS
