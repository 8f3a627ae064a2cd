#!/usr/bin/python3
"""Reader for simhost logs (format: simhost/README.md, simhost/include/stride/simhost/session.h).

As a module:  log = simlog.read("run.bin"); log.truth["com_x_m"] (numpy arrays), log.frames (list)
As a tool:    simlog.py run.bin                    summary of the log
              simlog.py run.bin --csv truth.csv    ground truth as CSV (one row per record)
              simlog.py run.bin --frames frames.csv  bus traffic as CSV (t_s,bus,dir,id,len,flags,data)
              simlog.py run.bin --plot out.png     CoM, tilt, foot forces over time
Needs numpy (Debian python3-numpy); plots need matplotlib. Use /usr/bin/python3.
"""
import json
import struct
import sys

import numpy as np

MAGIC = b"SSIMLOG1"


class Log:
    def __init__(self, meta, truth, frames):
        self.meta = meta
        self.fields = meta["fields"]
        self.truth = truth          # dict name -> np.ndarray
        self.frames = frames        # list of (t_s, bus, dir, id, flags, bytes)

    def array(self):
        return np.column_stack([self.truth[f] for f in self.fields])


def read(path):
    with open(path, "rb") as f:
        buf = f.read()
    if buf[:8] != MAGIC:
        raise ValueError(f"{path}: not a simhost log (magic {buf[:8]!r})")
    version, nfields, jlen = struct.unpack_from("<III", buf, 8)
    if version != 1:
        raise ValueError(f"{path}: unsupported log version {version}")
    off = 20
    meta = json.loads(buf[off:off + jlen].decode())
    off += jlen
    rows, frames = [], []
    rec = struct.Struct("<%dd" % nfields)
    fr = struct.Struct("<dBBIBB")
    n = len(buf)
    while off < n:
        typ = buf[off]
        off += 1
        if typ == 1:
            if off + rec.size > n:
                break  # truncated last record (run killed)
            rows.append(rec.unpack_from(buf, off))
            off += rec.size
        elif typ == 2:
            if off + fr.size > n:
                break
            t, bus, d, cid, ln, flags = fr.unpack_from(buf, off)
            off += fr.size
            frames.append((t, bus, d, cid, flags, buf[off:off + ln]))
            off += ln
        else:
            raise ValueError(f"{path}: bad record type {typ} at byte {off - 1}")
    arr = np.array(rows) if rows else np.zeros((0, nfields))
    truth = {name: arr[:, i] for i, name in enumerate(meta["fields"])}
    return Log(meta, truth, frames)


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--csv")
    ap.add_argument("--frames")
    ap.add_argument("--plot")
    a = ap.parse_args(argv)
    log = read(a.log)
    t = log.truth["t_s"]
    print(f"{a.log}: scenario {log.meta.get('scenario')}, {len(t)} truth records "
          f"({t[0] if len(t) else 0:.3f} .. {t[-1] if len(t) else 0:.3f} s), {len(log.frames)} frames, "
          f"{len(log.fields)} fields")
    if a.csv:
        np.savetxt(a.csv, log.array(), delimiter=",", header=",".join(log.fields), comments="", fmt="%.9g")
    if a.frames:
        with open(a.frames, "w") as f:
            f.write("t_s,bus,dir,id,len,flags,data\n")
            for (tt, bus, d, cid, flags, data) in log.frames:
                f.write(f"{tt:.6f},{bus},{'tx' if d else 'rx'},{cid:03X},{len(data)},{flags},{data.hex()}\n")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        T = log.truth
        fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
        ax[0].plot(t, T["com_x_m"], label="CoM x")
        ax[0].plot(t, T["com_y_m"], label="CoM y")
        ax[0].plot(t, T["torso_com_z_m"], label="torso CoM z")
        ax[0].set_ylabel("m"); ax[0].legend()
        ax[1].plot(t, np.degrees(T["tilt_rad"])); ax[1].set_ylabel("tilt deg")
        ax[2].plot(t, T["footL_f_z_N"], label="left fz"); ax[2].plot(t, T["footR_f_z_N"], label="right fz")
        ax[2].set_ylabel("N"); ax[2].legend()
        ax[3].plot(t, T["push_x_N"], label="push x"); ax[3].plot(t, T["push_y_N"], label="push y")
        ax[3].set_ylabel("N"); ax[3].set_xlabel("t [s]"); ax[3].legend()
        fig.tight_layout()
        fig.savefig(a.plot, dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
