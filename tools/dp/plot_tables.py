#!/usr/bin/python3
"""Plots of Stride's policy tables (run by `stride-dp plot`; needs Debian's numpy + matplotlib).

Reads the .stbl blobs directly (format: tables/README.md) and writes PNGs:
  fig3_coronal_fit.png   the paper's Fig. 3 analogue: coronal stance value over (t_td, y_td)
                         at c_y = 0.08 m, cdot_y = 0, its parabolic fit and y_td*(t_td)
  sagittal_v0.56.png     sagittal value and policy slices
  swing.png              swing x / y / z value and policy at t_td = 0.2 s
  stand.png              standing x / y value and policy
  summary.json           the numbers behind fig. 3 (y_td*, vertex values, curvatures)
"""
import argparse
import json
import os
import struct
import sys
import zlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HEADER = 288


def load(path):
    b = open(path, "rb").read()
    if len(b) < HEADER or b[:8] != b"STRDTBL\0":
        raise ValueError(f"{path}: not a Stride table blob")
    version, hbytes, subsystem, rank, nfields, v_des, flags, spec_hash, payload_bytes = struct.unpack_from(
        "<HHHBBfIQQ", b, 8)
    name = b[40:80].split(b"\0")[0].decode()
    axes = []
    for k in range(rank):
        mn, mx, n, _ = struct.unpack_from("<ffII", b, 80 + 16 * k)
        axes.append(np.linspace(mn, mx, n))
    payload_crc, = struct.unpack_from("<I", b, 272)
    if zlib.crc32(b[HEADER:]) != payload_crc:
        raise ValueError(f"{path}: payload CRC mismatch")
    shape = tuple(len(a) for a in axes)
    fields = []
    for f in range(nfields):
        quant, scale, offset, vmin, vmax, off, nbytes, _ = struct.unpack_from("<B3xffffIII", b, 144 + 32 * f)
        raw = b[HEADER + off:HEADER + off + nbytes]
        if quant == 1:
            a = offset + scale * np.frombuffer(raw, dtype="<i2").astype(np.float64)
        else:
            a = np.frombuffer(raw, dtype="<f4").astype(np.float64)
        fields.append(a.reshape(shape))
    return {"name": name, "subsystem": subsystem, "v_des": v_des, "axes": axes, "fields": fields}


def interp_leading(t, values):
    """Interpolate every field of table t linearly in its leading axes at `values`."""
    out = [f for f in t["fields"]]
    axes = list(t["axes"])
    for x in values:
        ax = axes.pop(0)
        u = np.clip((x - ax[0]) / (ax[1] - ax[0]), 0, len(ax) - 1)
        i = min(int(np.floor(u)), len(ax) - 2)
        w = u - i
        out = [(1 - w) * f[i] + w * f[i + 1] for f in out]
    return out, axes


def fig3(blob_dir, out_dir, summary):
    single = load(os.path.join(blob_dir, "coronal_single.stbl"))
    fit = load(os.path.join(blob_dir, "coronal_fit.stbl"))
    c_y, cd_y = 0.08, 0.0
    (V, _), (t_ax, y_ax) = interp_leading(single, [c_y, cd_y])
    (v0, u0, a), (t_fit,) = interp_leading(fit, [c_y, cd_y])
    T, Y = np.meshgrid(t_ax, y_ax, indexing="ij")
    P = v0[:, None] + a[:, None] * (Y - u0[:, None]) ** 2
    vmax = min(V.max(), np.percentile(V, 90))
    vmin = V.min()
    fig = plt.figure(figsize=(13, 9.5))
    for k, (Z, title) in enumerate([(V, "DP table"), (P, "parabolic approximation")]):
        ax = fig.add_subplot(2, 2, 1 + 2 * k, projection="3d")
        ax.plot_surface(T, Y, np.minimum(Z, vmax), cmap="viridis", vmin=vmin, vmax=vmax, linewidth=0, alpha=0.85)
        ax.plot(t_fit, u0, np.minimum(v0, vmax) + 0.01, "r-", lw=2.5, label="y_td*(t_td)")
        if k == 1:
            h = y_ax[1] - y_ax[0]
            for ti, (uu, vv, aa) in enumerate(zip(u0, v0, a)):
                pts = np.array([uu - h, uu, uu + h])
                ax.scatter([t_fit[ti]] * 3, pts, np.minimum(vv + aa * (pts - uu) ** 2, vmax), c="k", s=6)
                ax.plot([t_fit[ti]] * len(y_ax), y_ax, np.minimum(vv + aa * (y_ax - uu) ** 2, vmax), "k-", lw=0.4)
        ax.set_xlabel("t_td [s]")
        ax.set_ylabel("y_td [m] (mirrored)")
        ax.set_zlabel("V_r")
        ax.set_zlim(vmin, vmax)
        ax.set_title(f"coronal stance V(t_td, y_td | c_y={c_y}, cdot_y={cd_y}): {title}")
        ax.view_init(elev=35, azim=-60)
        ax.legend(loc="upper left")
        ax2 = fig.add_subplot(2, 2, 2 + 2 * k)
        m = ax2.pcolormesh(t_ax, y_ax, np.minimum(Z, vmax).T, shading="auto", cmap="viridis", vmin=vmin, vmax=vmax)
        ax2.plot(t_fit, u0, "r-", lw=2, label="y_td*(t_td)")
        ax2.set_xlabel("t_td [s]")
        ax2.set_ylabel("y_td [m]")
        ax2.set_title(f"{title} (top view, clipped at {vmax:.2f})")
        fig.colorbar(m, ax=ax2)
        ax2.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "fig3_coronal_fit.png"), dpi=110)
    plt.close(fig)
    err = np.abs(P - V)
    near = np.abs(Y - u0[:, None]) <= 2 * (y_ax[1] - y_ax[0])
    summary["fig3"] = {"c_y_m": c_y, "cdot_y_mps": cd_y, "t_td_s": t_fit.tolist(), "y_td_star_m": u0.tolist(),
                       "vertex_value": v0.tolist(), "curvature_per_m2": a.tolist(),
                       "max_fit_error_within_2_steps_of_vertex": float(err[near].max())}


def slices(blob_dir, out_dir):
    s = load(os.path.join(blob_dir, "sagittal_single_v0.56.stbl"))
    d = load(os.path.join(blob_dir, "sagittal_double_v0.56.stbl"))
    c, cd, t, x = s["axes"]
    it = np.argmin(np.abs(t - 0.3))
    ix = np.argmin(np.abs(x - 0.3))
    fig, axs = plt.subplots(2, 2, figsize=(11, 8.5))
    for col, (f, lab) in enumerate([(0, "V_s"), (1, "tau_y [N m]")]):
        Z = s["fields"][f][:, :, it, ix]
        m = axs[0, col].pcolormesh(cd, c, Z, shading="auto", cmap="viridis" if f == 0 else "coolwarm")
        axs[0, col].set_title(f"sagittal single v_des 0.56: {lab}\nat t_td={t[it]:.2f} s, x_td={x[ix]:.2f} m")
        fig.colorbar(m, ax=axs[0, col])
        Z = d["fields"][f][:, :, np.argmin(np.abs(d["axes"][2] - 0.1))]
        m = axs[1, col].pcolormesh(d["axes"][1], d["axes"][0], Z, shading="auto",
                                   cmap="viridis" if f == 0 else "coolwarm")
        axs[1, col].set_title(f"sagittal double support: {lab} at t_t=0.10 s")
        fig.colorbar(m, ax=axs[1, col])
    for a in axs.flat:
        a.set_xlabel("cdot_x [m/s]")
        a.set_ylabel("c_x [m]")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "sagittal_v0.56.png"), dpi=100)
    plt.close(fig)

    fig, axs = plt.subplots(2, 3, figsize=(15, 8.5))
    for j, nm in enumerate(["swing_x", "swing_y", "swing_z"]):
        w = load(os.path.join(blob_dir, nm + ".stbl"))
        e, ed, tt = w["axes"]
        it = np.argmin(np.abs(tt - 0.2))
        for i, (f, lab) in enumerate([(0, "V"), (1, "foot acc [m/s^2]")]):
            m = axs[i, j].pcolormesh(ed, e, w["fields"][f][:, :, it], shading="auto",
                                     cmap="viridis" if f == 0 else "coolwarm")
            axs[i, j].set_title(f"{nm}: {lab} at t_td={tt[it]:.2f} s")
            axs[i, j].set_xlabel("velocity [m/s]")
            axs[i, j].set_ylabel("p_w - target [m]" if nm != "swing_z" else "p_wz [m]")
            fig.colorbar(m, ax=axs[i, j])
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "swing.png"), dpi=100)
    plt.close(fig)

    fig, axs = plt.subplots(2, 2, figsize=(11, 8.5))
    for j, nm in enumerate(["stand_x", "stand_y"]):
        w = load(os.path.join(blob_dir, nm + ".stbl"))
        c, cd = w["axes"]
        for i, (f, lab) in enumerate([(0, "V"), (1, "torque [N m]")]):
            Z = w["fields"][f]
            if f == 0:
                Z = np.minimum(Z, np.percentile(Z, 80))
            m = axs[i, j].pcolormesh(cd, c, Z, shading="auto", cmap="viridis" if f == 0 else "coolwarm")
            axs[i, j].set_title(f"{nm}: {lab}")
            axs[i, j].set_xlabel("cdot [m/s]")
            axs[i, j].set_ylabel("c [m] (origin midway between the feet)")
            fig.colorbar(m, ax=axs[i, j])
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "stand.png"), dpi=100)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--blob-dir", required=True)
    p.add_argument("--out-dir", required=True)
    a = p.parse_args()
    os.makedirs(a.out_dir, exist_ok=True)
    summary = {}
    fig3(a.blob_dir, a.out_dir, summary)
    slices(a.blob_dir, a.out_dir)
    with open(os.path.join(a.out_dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(f"plots written to {a.out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
