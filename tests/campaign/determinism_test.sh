#!/bin/bash
# stride-campaign on a small real campaign (tests/campaign/mini.json: 6 episodes of 3 s):
#   local: 1 job and 2 jobs give byte-identical episodes.csv; summary.json is consistent
#          with it; a failure's reproduce command re-runs that episode alone to the same row.
#   mpi:   1 job and `mpirun -np 2 --oversubscribe` give byte-identical episodes.csv.
# Usage: determinism_test.sh local|mpi STRIDE_CAMPAIGN CAMPAIGN_JSON OUT_DIR [MPIRUN]
set -euo pipefail
mode=$1 bin=$2 campaign=$3 out=$4 mpirun=${5:-mpirun}
rm -rf "$out"
mkdir -p "$out"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$bin" "$campaign" -j 1 -o "$out/j1" --no-plots -q > "$out/j1.txt"
[ -s "$out/j1/episodes.csv" ] || fail "no episodes.csv"
rows=$(($(wc -l < "$out/j1/episodes.csv") - 1))
[ "$rows" -eq 6 ] || fail "episodes.csv has $rows rows, expected 6"

if [ "$mode" = local ]; then
  "$bin" "$campaign" -j 2 -o "$out/j2" --no-plots -q > "$out/j2.txt"
  cmp "$out/j1/episodes.csv" "$out/j2/episodes.csv" || fail "1 job and 2 jobs differ"
  # summary.json agrees with episodes.csv; every failure has a command; the first one reproduces its row.
  /usr/bin/python3 - "$out" <<'PY'
import csv, json, os, subprocess, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(out, "j1", "episodes.csv"))))
s = json.load(open(os.path.join(out, "j1", "summary.json")))
ok = sum(r["success"] == "1" for r in rows)
assert s["episodes"] == len(rows) and s["successes"] == ok == s["survived"], (s["successes"], ok)
# The default rule (walking): a success is an episode still walking at the end.
assert s["success_rule"]["rule"] == "walking", s["success_rule"]
assert ok == sum(r["class"] == "walking" for r in rows) == sum(r["outcome"] == "survived" for r in rows)
for k, v in s["outcome_classes"].items():
    assert v == sum(r["class"] == k for r in rows), (k, v)
lo, hi = s["wilson95"]
assert 0.0 <= lo <= ok / len(rows) <= hi <= 1.0, s["wilson95"]
fails = [r for r in rows if r["success"] != "1"]
assert len(s["failures"]) == len(fails)
assert sum(g["count"] for g in s["failures_by_cause"]) == len(fails)
for r in rows:
    assert r["outcome"] in ("survived", "fell", "tripped", "stopped"), r["outcome"]
    assert r["class"] in ("walking", "standing", "safe_stop_up", "safe_stop", "safe_stop_fell", "fell"), r["class"]
if not fails:
    sys.exit("the mini campaign had no failure to reproduce: change its seed")
f = s["failures"][0]
cmd = f["reproduce"].split()
assert "--episode" in cmd and "--seed" in cmd, cmd
p = subprocess.run(cmd, cwd=s["run"]["cwd"], stdout=subprocess.PIPE, text=True, check=True)
d = cmd[cmd.index("-o") + 1]
o = json.load(open(os.path.join(d, "outcome.json")))
want = open(os.path.join(out, "j1", "episodes.csv")).read().splitlines()
got = o["row"].splitlines()
assert got[0] == want[0], "header differs"
assert got[1] == want[1 + f["episode"]], (got[1], want[1 + f["episode"]])
assert o["full_trace_run_agrees"], "the full-trace re-run gave another outcome"
for name in ("scenario.json", "trace.csv", "summary.json"):
    assert os.path.getsize(os.path.join(d, name)) > 0, name
print("reproduced episode", f["episode"], "->", o["o"])
PY
else
  "$mpirun" -np 2 --oversubscribe "$bin" "$campaign" -o "$out/mpi2" --no-plots -q > "$out/mpi2.txt"
  grep -q "x 2 ranks" "$out/mpi2.txt" || fail "the run did not see 2 ranks: $(cat "$out/mpi2.txt")"
  cmp "$out/j1/episodes.csv" "$out/mpi2/episodes.csv" || fail "1 job and mpirun -np 2 differ"
fi
echo "PASS ($mode): $(head -1 "$out/j1.txt")"
