#!/usr/bin/python3
"""Plots of a stride-campaign output folder: DIR/episodes.csv + DIR/summary.json ->
DIR/rates.png (success rate with its 95 % Wilson interval per bin of every factor: speed,
switch phase in the gait cycle, push phase and support, plant perturbations, faults, ...)
and, when the campaign pushes, DIR/push_polar.png (each episode at its push direction and
impulse, survived or not). Usage: plot_campaign.py DIR   (Debian's python3-matplotlib)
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
    ax.set_ylabel("survived [%]", fontsize=7)
    ax.set_title(name, fontsize=8)
    ax.tick_params(labelsize=6)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = sys.argv[1]
    s = json.load(open(os.path.join(d, "summary.json")))
    rows = list(csv.DictReader(open(os.path.join(d, "episodes.csv"))))
    head = (f"{s['campaign']} ({s['plant']} plant): survived {s['survived']}/{s['episodes']} = "
            f"{100 * s['success_rate']:.1f} % (95 % Wilson {100 * s['wilson95'][0]:.1f}-{100 * s['wilson95'][1]:.1f}), "
            f"seed {s['seed']} ({s['seed_kind']})")
    panels = [(k, v) for k, v in s["by_factor"].items() if len(v) >= 2]
    # The factors the campaign is about first: speed, switch phase, push, plant.
    order = ["v_des_final_mps", "speed.v_des_mps"]
    panels.sort(key=lambda kv: (order.index(kv[0]) if kv[0] in order else len(order), kv[0]))
    if panels:
        n = len(panels)
        cols = min(3, n)
        r = math.ceil(n / cols)
        fig, axs = plt.subplots(r, cols, figsize=(4.2 * cols, 3.0 * r), squeeze=False)
        for ax, (k, v) in zip(axs.flat, panels):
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
        for ok, m, c, lab in ((True, "o", "tab:green", "survived"), (False, "x", "tab:red", "failed")):
            pts = [(math.radians(float(x[p["direction"]])), float(x[p["impulse"]])) for x in rows
                   if x.get(p["impulse"]) and (x["outcome"] == "survived") == ok]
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
