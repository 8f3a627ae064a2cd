#!/usr/bin/python3
"""Plots of a stride-campaign output folder: DIR/episodes.csv + DIR/summary.json ->
DIR/rates.png (success rate under the campaign's rule, with its 95 % Wilson interval per bin of every factor: speed,
switch phase in the gait cycle, push phase and support, plant perturbations, faults, ...)
and, when the campaign pushes, DIR/push_polar.png (each episode at its push direction and
impulse, a success or not). Usage: plot_campaign.py DIR   (Debian's python3-matplotlib)

plot_campaign.py --compare OUT.png DIR [DIR ...]: the same push campaign run by several
planners (or plants) side by side in one figure: one polar scatter per folder (labelled by
its summary's planner and plant), and their survival rates by push direction (eight 45 deg
sectors centred on 0, 45, ... deg) with 95 % Wilson intervals on one polar axis.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rate_panel(ax, name, bins):
    labels = [b["bin"] for b in bins]
    rate = [100.0 * b["rate"] for b in bins]
    lo = [max(0.0, 100.0 * (b["rate"] - b["wilson95"][0])) for b in bins]
    hi = [max(0.0, 100.0 * (b["wilson95"][1] - b["rate"])) for b in bins]
    x = range(len(bins))
    ax.bar(x, rate, color="tab:green", alpha=0.6)
    ax.errorbar(x, rate, yerr=[lo, hi], fmt="none", ecolor="k", capsize=3, lw=1)
    for i, b in enumerate(bins):
        ax.text(i, 2, str(b["episodes"]), ha="center", va="bottom", fontsize=6, color="0.2")
    ax.set_xticks(list(x))
    ax.set_xticklabels(labels, rotation=45 if len(labels) > 4 else 0, ha="right" if len(labels) > 4 else "center",
                       fontsize=6)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success [%]", fontsize=7)
    ax.set_title(name, fontsize=8)
    ax.tick_params(labelsize=6)


def class_panel(ax, s):
    """Episodes per outcome class (the classes with none left out), the rule's successes in green."""
    rule = rule_of(s)
    good = {"walking"} | ({"standing"} if rule == "no_fall" else set())
    items = [(k, v) for k, v in s["outcome_classes"].items() if v > 0]
    x = range(len(items))
    ax.bar(x, [v for _, v in items], color=["tab:green" if k in good else "tab:red" for k, _ in items], alpha=0.7)
    ax.set_xticks(list(x))
    ax.set_xticklabels([k for k, _ in items], rotation=30, ha="right", fontsize=6)
    ax.set_ylabel("episodes", fontsize=7)
    ax.set_title(f"outcome classes (success: {rule}; a minimum speed, if any, not shown)", fontsize=8)
    ax.tick_params(labelsize=6)


def wilson(k, n, z=1.96):
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def ok_row(x):
    """An episode's success: the `success` column under the campaign's rule; older files
    (without it) counted an episode still walking at the end."""
    return x["success"] == "1" if "success" in x else x["outcome"] == "survived"


def rule_of(s):
    """The success rule's name ("walking" for summaries written before the rule existed)."""
    return s.get("success_rule", {}).get("rule", "walking")


def push_points(s, rows):
    p = s.get("plots", {})
    if "impulse" not in p or "direction" not in p:
        return None
    return [(float(x[p["direction"]]) % 360.0, float(x[p["impulse"]]), ok_row(x)) for x in rows
            if x.get(p["impulse"])]


def compare(out_png, dirs):
    runs = []
    for d in dirs:
        s = json.load(open(os.path.join(d, "summary.json")))
        pts = push_points(s, list(csv.DictReader(open(os.path.join(d, "episodes.csv")))))
        if pts is None:
            sys.exit(f"plot_campaign.py: {d}: not a push campaign")
        runs.append((s, pts))
    n = len(runs)
    fig = plt.figure(figsize=(4.6 * (n + 1), 5.2))
    top = max([b for _, pts in runs for _, b, _ in pts] or [1.0])
    colours = ["tab:blue", "tab:orange", "tab:purple", "tab:brown"]
    sectors = 8
    rax = fig.add_subplot(1, n + 1, n + 1, projection="polar")
    for i, (s, pts) in enumerate(runs):
        ax = fig.add_subplot(1, n + 1, i + 1, projection="polar")
        for ok, m, c, lab in ((True, "o", "tab:green", "success"), (False, "x", "tab:red", "failed")):
            sel = [(math.radians(a), b) for a, b, o in pts if o == ok]
            if sel:
                ax.scatter([a for a, _ in sel], [b for _, b in sel], marker=m, c=c, s=12, label=f"{lab} ({len(sel)})")
        ax.set_ylim(0.0, 1.05 * top)
        lo, hi = s["wilson95"]
        ax.set_title(f"{s.get('planner', '?')} ({s['plant']}, {rule_of(s)}): {s['survived']}/{s['episodes']} = "
                     f"{100 * s['success_rate']:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]\n"
                     f"seed {s['seed']} ({s['seed_kind']}); radius: impulse [N s]", fontsize=8)
        ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.15, -0.15))
        ax.tick_params(labelsize=6)
        # Rate by direction sector, closed around the circle.
        centres, rate, los, his = [], [], [], []
        for k in range(sectors):
            c0 = 360.0 * k / sectors
            inside = [o for a, _, o in pts if abs((a - c0 + 180.0) % 360.0 - 180.0) < 180.0 / sectors]
            w = wilson(sum(inside), len(inside))
            centres.append(math.radians(c0))
            rate.append(sum(inside) / len(inside) if inside else float("nan"))
            los.append(w[0])
            his.append(w[1])
        col = colours[i % len(colours)]
        close = lambda v: v + v[:1]  # noqa: E731
        rax.plot(close(centres), close(rate), "-o", color=col, ms=3, lw=1.2,
                 label=f"{s.get('planner', '?')} ({s['plant']})")
        rax.fill_between(close(centres), close(los), close(his), color=col, alpha=0.15, lw=0)
    rax.set_ylim(0.0, 1.0)
    rax.set_title(f"success rate by push direction ({sectors} sectors),\nshaded: 95 % Wilson interval", fontsize=8)
    rax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.15, -0.15))
    rax.tick_params(labelsize=6)
    seeds = sorted({(s["seed"], s["episodes"]) for s, _ in runs})
    same = (f"the same {seeds[0][1]} episodes (seed {seeds[0][0]})" if len(seeds) == 1
            else "NOT the same episodes: " + ", ".join(f"seed {a} x {b}" for a, b in seeds))
    fig.suptitle(f"{runs[0][0]['campaign']}: push direction (0 = forward, 90 = left); {same}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) >= 4 and sys.argv[1] == "--compare":
        compare(sys.argv[2], sys.argv[3:])
        return
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = sys.argv[1]
    s = json.load(open(os.path.join(d, "summary.json")))
    rows = list(csv.DictReader(open(os.path.join(d, "episodes.csv"))))
    head = (f"{s['campaign']} ({s['plant']} plant): success ({rule_of(s)}) {s['survived']}/{s['episodes']} = "
            f"{100 * s['success_rate']:.1f} % (95 % Wilson {100 * s['wilson95'][0]:.1f}-{100 * s['wilson95'][1]:.1f}), "
            f"seed {s['seed']} ({s['seed_kind']})")
    panels = [(k, v) for k, v in s["by_factor"].items() if len(v) >= 2]
    # The factors the campaign is about first: speed, switch phase, push, plant.
    order = ["v_des_final_mps", "speed.v_des_mps"]
    panels.sort(key=lambda kv: (order.index(kv[0]) if kv[0] in order else len(order), kv[0]))
    if "outcome_classes" in s:
        panels.insert(0, ("outcome classes", None))
    if panels:
        n = len(panels)
        cols = min(3, n)
        r = math.ceil(n / cols)
        fig, axs = plt.subplots(r, cols, figsize=(4.2 * cols, 3.0 * r), squeeze=False)
        for ax, (k, v) in zip(axs.flat, panels):
            if v is None:
                class_panel(ax, s)
            else:
                rate_panel(ax, k, v)
        for ax in list(axs.flat)[n:]:
            ax.axis("off")
        fig.suptitle(head + "\nbars: rate per bin, whiskers: 95 % Wilson interval, numbers: episodes", fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(d, "rates.png"), dpi=110)
        plt.close(fig)
    p = s.get("plots", {})
    if "impulse" in p and "direction" in p:
        fig = plt.figure(figsize=(6.5, 6.5))
        ax = fig.add_subplot(111, projection="polar")
        for ok, m, c, lab in ((True, "o", "tab:green", "success"), (False, "x", "tab:red", "failed")):
            pts = [(math.radians(float(x[p["direction"]])), float(x[p["impulse"]])) for x in rows
                   if x.get(p["impulse"]) and ok_row(x) == ok]
            if pts:
                ax.scatter([a for a, _ in pts], [b for _, b in pts], marker=m, c=c, s=14, label=f"{lab} ({len(pts)})")
        top = max([float(x[p["impulse"]]) for x in rows if x.get(p["impulse"])] or [1.0])
        ax.set_ylim(0.0, 1.05 * top)
        ax.set_title("push impulse [N s] by direction (0 = forward, 90 = left)\n" + head, fontsize=7)
        ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.1, -0.12))
        fig.tight_layout()
        fig.savefig(os.path.join(d, "push_polar.png"), dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    main()
