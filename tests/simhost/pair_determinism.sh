#!/usr/bin/env bash
# Determinism of the firmware + simulator pair: stride-firmware --lockstep and stride-sim
# as two processes over the user-space virtual bus, the same scenario run twice (the
# second time with the machine busier: a third, unrelated pair runs alongside); the
# simulator's logs (ground truth + every frame) must be bitwise identical, and so must
# the firmware's logs without their two wall-clock columns. Also checks that the run
# did something: preflight passed, stand reached, the operator command took effect,
# the push was applied, frames were lost to the scenario's bus fault, no overrun.
# Usage: pair_determinism.sh STRIDE_SIM STRIDE_FIRMWARE FW_CONFIG SCENARIO WORKDIR
set -uo pipefail
SIM=$1 FW=$2 CFG=$3 SCN=$4 W=$5
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$W"
fail() { echo "FAIL: $*"; exit 1; }
"$here/run_pair.sh" "$SIM" "$FW" "$CFG" "$SCN" "$W/a" virtual 1.25 || fail "run a"
# Run b with a disturbing pair alongside (different timing, same inputs for b).
"$here/run_pair.sh" "$SIM" "$FW" "$CFG" "$SCN" "$W/noise" virtual 1.25 >/dev/null 2>&1 &
noise=$!
"$here/run_pair.sh" "$SIM" "$FW" "$CFG" "$SCN" "$W/b" virtual 1.25 || fail "run b"
wait $noise
cat "$W/a/fw.txt" "$W/a/sim.txt"
for f in sim.bin fw.det; do
  [ -s "$W/a/$f" ] || fail "$f is empty"
  cmp "$W/a/$f" "$W/b/$f" || fail "$f differs between two runs of the same scenario"
done
echo "sim.bin bitwise identical ($(wc -c < "$W/a/sim.bin") bytes); fw.det bitwise identical ($(wc -l < "$W/a/fw.det") lines)"
grep -q '^E [0-9]* [0-9.]* preflight 0 ' "$W/a/fw.log" || fail "preflight did not pass"
grep -q '^E [0-9]* [0-9.]* mode 2 ' "$W/a/fw.log" || fail "never reached stand"
grep -q '^E [0-9]* [0-9.]* command ' "$W/a/fw.log" || fail "the operator command never reached the firmware"
grep -q ' 0 overruns' "$W/a/fw.txt" || fail "overruns in lockstep"
grep -q '"impulse_Ns"' "$W/a/summary.json" || fail "no push applied"
grep -q '"frames_lost": [1-9]' "$W/a/summary.json" || fail "the bus fault lost no frame"
grep -q '"fell": false' "$W/a/summary.json" || fail "the robot fell"
echo PASS
