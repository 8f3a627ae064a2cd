"""Shared helpers of the experiment runners (tools/experiments/*).

Binaries come from $STRIDE_BUILD/bin (default <repo>/build/bin); outputs go to
$STRIDE_EXPERIMENTS_OUT/<name> (default <repo>/build/experiments/<name>).
Plots use matplotlib (Agg): run these with /usr/bin/python3.
"""
import csv
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import matplotlib

matplotlib.use("Agg")

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("STRIDE_BUILD", os.path.join(REPO, "build"))
BIN = os.path.join(BUILD, "bin")
OUT_ROOT = os.environ.get("STRIDE_EXPERIMENTS_OUT", os.path.join(BUILD, "experiments"))
SCENARIOS = os.path.join(REPO, "tools", "experiments", "scenarios")
# A firmware configuration for every stride-experiment run (its "walk" section
# applies); unset: the firmware's default configuration. For trying a variant:
#   STRIDE_FIRMWARE_CONFIG=/tmp/variant.json tools/experiments/push_sweep
FIRMWARE_CONFIG = os.environ.get("STRIDE_FIRMWARE_CONFIG", "")
# Walk mode's step planner for every stride-experiment run (stride-experiment --planner):
# "ics" or "dcm"; unset: the firmware configuration's walk.planner. A planner's outputs go
# to <name>_<planner> (the ICS's, or unset, to <name>), so both planners' runs sit side by side:
#   STRIDE_PLANNER=dcm tools/experiments/walking all
PLANNER = os.environ.get("STRIDE_PLANNER", "")
if PLANNER not in ("", "ics", "dcm"):
    sys.exit(f"STRIDE_PLANNER={PLANNER!r}: expected ics or dcm")
PLANNERS = ("ics", "dcm")
PLANNER_NAMES = {"ics": "ICS coordinator", "dcm": "DCM step location and timing planner"}

# Model constants (tables/include/stride/tables/constants.h; DESIGN.md section 3).
MASS_KG = 78.0
G = 9.81
LIPM_H_M = 0.95
OMEGA = math.sqrt(G / LIPM_H_M)
FOOT_HALF_LENGTH_M = 0.10

STANDIN_LABEL = "POINT-MASS STAND-IN (LIPM + ideal swing foot + real coordinator), NOT the robot"


def planner_dir(name, planner=None):
    """The output folder name of an experiment for a planner (default: STRIDE_PLANNER's)."""
    planner = PLANNER if planner is None else planner
    return name if planner in ("", "ics") else f"{name}_{planner}"


def out_dir(name):
    d = os.path.join(OUT_ROOT, planner_dir(name))
    os.makedirs(d, exist_ok=True)
    return d


def binary(name):
    p = os.path.join(BIN, name)
    if not os.access(p, os.X_OK):
        sys.exit(f"{name} not found in {BIN}: build first (cmake --build --preset default), or set STRIDE_BUILD")
    return p


def run_json(cmd, timeout=1800):
    """Runs a command that prints one JSON document on stdout; returns it."""
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    return json.loads(r.stdout)


def experiment(args, out=None, stand="policy"):
    """One stride-experiment run (firmware <-> CAN <-> simulated robot); returns its summary."""
    cmd = [binary("stride-experiment"), "--stand", stand] + list(args)
    if FIRMWARE_CONFIG:
        cmd += ["-c", FIRMWARE_CONFIG]
    if PLANNER:
        cmd += ["--planner", PLANNER]
    if out:
        cmd += ["-o", out]
    else:
        cmd += ["--trace-every", "0"]
    return run_json(cmd)


def pointmass(args, out=None):
    """One stride-pointmass run (the development stand-in); returns its summary."""
    cmd = [binary("stride-pointmass")] + list(args)
    if out:
        cmd += ["-o", out]
    else:
        cmd += ["--trace-every", "0"]
    return run_json(cmd)


def pmap(fn, items, jobs=None):
    """Maps fn over items on `jobs` worker threads (each runs a subprocess, so the cores are used)."""
    jobs = jobs or int(os.environ.get("STRIDE_JOBS", os.cpu_count() or 1))
    with ThreadPoolExecutor(max_workers=jobs) as ex:
        return list(ex.map(fn, items))


def read_csv(path):
    """CSV with a header -> dict of column name -> list of floats."""
    with open(path) as f:
        rows = list(csv.reader(f))
    cols = {h: [] for h in rows[0]}
    for r in rows[1:]:
        for h, v in zip(rows[0], r):
            cols[h].append(float(v))
    return cols


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def bisect(survives, lo, hi, tol):
    """Largest x in [lo, hi] with survives(x), assuming monotone; survives(lo) is assumed True.
    Returns (lo, hi, evaluations): lo survived, hi failed (or hi = the upper bound if it survived)."""
    n = 0
    if survives(hi):
        return hi, hi, 1
    n += 1
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        n += 1
        if survives(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi, n


class Timer:
    def __enter__(self):
        self.t0 = time.time()
        return self

    def __exit__(self, *a):
        self.s = time.time() - self.t0


# ---- the robot's walking runs (stride-experiment summaries and traces) ----

ROBOT_LABEL = ("ROBOT: firmware walk mode (estimator -> "
               + ("DCM planner" if PLANNER == "dcm" else "ICS coordinator")
               + " -> low level) <-> CAN <-> Simbody, lockstep")


def touchdowns(s):
    """The walk controller's touchdowns of a stride-experiment summary: list of dicts
    (t_s, foot 'l'/'r', com_m, foot_m)."""
    return [e for e in s.get("walk_events", []) if e["event"] == "touchdown"]


def stride_speeds(s):
    """Mean forward CoM speed over each stride (two steps: touchdown i-2 -> i), at the end
    time of the stride: [(t_s, v_mps)]. Two steps cancel the left/right asymmetry of a step."""
    td = touchdowns(s)
    return [(td[i]["t_s"], (td[i]["com_m"][0] - td[i - 2]["com_m"][0]) / (td[i]["t_s"] - td[i - 2]["t_s"]))
            for i in range(2, len(td)) if td[i]["t_s"] > td[i - 2]["t_s"]]


def step_speeds_robot(s):
    """Mean forward CoM speed over each step (touchdown i-1 -> i): [(t_s, v_mps)]."""
    td = touchdowns(s)
    return [(td[i]["t_s"], (td[i]["com_m"][0] - td[i - 1]["com_m"][0]) / (td[i]["t_s"] - td[i - 1]["t_s"]))
            for i in range(1, len(td)) if td[i]["t_s"] > td[i - 1]["t_s"]]


def window_speed(c, t0, t1):
    """CoM x displacement over [t0, t1] / (t1 - t0) from a trace (dict of columns); nan if not covered."""
    t = c["t_s"]
    if not t or t[-1] < t1 - 0.05 or t[0] > t0 + 0.05:
        return float("nan")
    i0 = min(range(len(t)), key=lambda k: abs(t[k] - t0))
    i1 = min(range(len(t)), key=lambda k: abs(t[k] - t1))
    return (c["com_x_m"][i1] - c["com_x_m"][i0]) / (t[i1] - t[i0])


def walk_ok(s):
    """Survived the run: no fall, no supervisor trip, still in walk mode at the end."""
    return (not s["fell"]) and (not s["tripped"]) and s["final_mode"] == "walk"
