#!/usr/bin/python3
"""Pictures of the robot moving, from a simhost log (tools/simlog): a 3-D stick figure
(torso, thighs, shanks, point feet, ground grid, contact forces, push arrow).

  render.py run.bin --gif out.gif [--fps 25] [--start 0 --end 4]   animation
  render.py run.bin --strip out.png [--frames 8]                     a film strip PNG
Uses Debian's matplotlib (run with /usr/bin/python3).
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "simlog"))
import simlog  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PTS = ["torso_top", "hipL", "kneeL", "footL", "hipR", "kneeR", "footR"]


def points(T, i):
    return {p: np.array([T[f"pt_{p}_x_m"][i], T[f"pt_{p}_y_m"][i], T[f"pt_{p}_z_m"][i]]) for p in PTS}


def draw(ax, T, i, centre_x, title=True):
    P = points(T, i)
    hipc = 0.5 * (P["hipL"] + P["hipR"])
    ax.cla()
    # ground grid around the robot
    gx = np.arange(np.floor(centre_x - 1.0), centre_x + 1.01, 0.25)
    for x in gx:
        ax.plot([x, x], [-0.8, 0.8], [0, 0], color="0.85", lw=0.6)
    for y in np.arange(-0.75, 0.76, 0.25):
        ax.plot([gx[0], gx[-1]], [y, y], [0, 0], color="0.85", lw=0.6)
    # torso as a thick line from the hip centre to the top, the hip bar
    ax.plot(*zip(hipc, P["torso_top"]), color="tab:blue", lw=7, solid_capstyle="round")
    ax.plot(*zip(P["hipL"], P["hipR"]), color="tab:blue", lw=4)
    for side, col in (("L", "tab:green"), ("R", "tab:red")):
        ax.plot(*zip(P["hip" + side], P["knee" + side], P["foot" + side]), color=col, lw=4, marker="o", ms=4)
        fz = T[f"foot{side}_f_z_N"][i]
        if fz > 5:
            f = P["foot" + side]
            s = 1.0 / 800.0  # m per N
            ax.plot([f[0], f[0] + s * T[f"foot{side}_f_x_N"][i]], [f[1], f[1] + s * T[f"foot{side}_f_y_N"][i]],
                    [f[2], f[2] + s * fz], color="orange", lw=2)
    push = np.array([T["push_x_N"][i], T["push_y_N"][i], T["push_z_N"][i]])
    if np.linalg.norm(push) > 1e-6:
        c = np.array([T["torso_com_x_m"][i], T["torso_com_y_m"][i], T["torso_com_z_m"][i]])
        tail = c - push / np.linalg.norm(push) * 0.5
        ax.quiver(*tail, *(c - tail), color="magenta", lw=3, arrow_length_ratio=0.3)
    ax.set_xlim(centre_x - 0.8, centre_x + 0.8)
    ax.set_ylim(-0.8, 0.8)
    ax.set_zlim(0, 1.6)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=12, azim=-60)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(f"t = {T['t_s'][i]:.2f} s   tilt {np.degrees(T['tilt_rad'][i]):.1f} deg", fontsize=9)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--gif")
    ap.add_argument("--strip")
    ap.add_argument("--fps", type=float, default=20.0)
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--start", type=float, default=None)
    ap.add_argument("--end", type=float, default=None)
    a = ap.parse_args(argv)
    log = simlog.read(a.log)
    T = log.truth
    t = T["t_s"]
    live = T["held"] < 0.5
    t0 = a.start if a.start is not None else (t[live][0] if live.any() else t[0])
    t1 = a.end if a.end is not None else t[-1]
    sel = np.where((t >= t0 - 1e-9) & (t <= t1 + 1e-9) & live)[0]
    if len(sel) == 0:
        print("render: no records in the window", file=sys.stderr)
        return 1
    if a.strip:
        idx = sel[np.linspace(0, len(sel) - 1, a.frames).astype(int)]
        fig = plt.figure(figsize=(2.6 * len(idx), 3.4))
        for k, i in enumerate(idx):
            ax = fig.add_subplot(1, len(idx), k + 1, projection="3d")
            draw(ax, T, i, T["com_x_m"][i])
        fig.suptitle(f"{log.meta.get('scenario')}: stick figure (green left leg, red right, magenta push)",
                     fontsize=10)
        fig.tight_layout()
        fig.savefig(a.strip, dpi=80)
        print(f"render: wrote {a.strip} ({len(idx)} frames)")
    if a.gif:
        from matplotlib.animation import FuncAnimation, PillowWriter
        dt = np.median(np.diff(t)) if len(t) > 1 else 0.0025
        stride = max(1, int(round(1.0 / (a.fps * dt))))
        idx = sel[::stride]
        fig = plt.figure(figsize=(5, 5))
        ax = fig.add_subplot(111, projection="3d")
        anim = FuncAnimation(fig, lambda k: draw(ax, T, idx[k], T["com_x_m"][idx[k]]), frames=len(idx))
        anim.save(a.gif, writer=PillowWriter(fps=a.fps), dpi=70)
        print(f"render: wrote {a.gif} ({len(idx)} frames at {a.fps:g} fps)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
