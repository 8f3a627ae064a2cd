#!/usr/bin/env bash
# End to end: stride-sim (in-process lockstep) -> log -> tools/simlog reader (CSV) ->
# tools/render (stick-figure strip). Fails if any stage fails or its output is missing.
set -euo pipefail
SIM=$1; SRC=$2; OUT=${3:-$(mktemp -d)}
mkdir -p "$OUT"
"$SIM" "$SRC/simhost/scenarios/stand_push.json" --bus inprocess --log "$OUT/run.bin" --summary "$OUT/summary.json"
grep -q '"fell": false' "$OUT/summary.json"
/usr/bin/python3 "$SRC/tools/simlog/simlog.py" "$OUT/run.bin" --csv "$OUT/truth.csv" --frames "$OUT/frames.csv"
test "$(wc -l < "$OUT/truth.csv")" -gt 1000
grep -q ',tx,' "$OUT/frames.csv"
/usr/bin/python3 "$SRC/tools/render/render.py" "$OUT/run.bin" --strip "$OUT/strip.png" --frames 4 --start 1.9 --end 3.0
test -s "$OUT/strip.png"
# A malformed scenario: exit code 2 and a message naming the line, the column and the field.
printf '{\n  "duration_s": 1,\n  "pushes": [{"t_s": 1, "force_N": [1, 2]}]\n}\n' > "$OUT/bad.json"
set +e
msg=$("$SIM" "$OUT/bad.json" --bus inprocess 2>&1); rc=$?
set -e
test "$rc" -eq 2
echo "$msg" | grep -q "bad.json:3:36: /pushes/0/force_N: expected an array of 3 numbers"
echo "render_smoke: ok ($OUT)"
