"""Slow creep of a groove drop at rest: the fluid's displacement between two kept states of one run.

A run of `groove.py --keep-states` keeps every sample's state under <out>/states/. This script takes two of them
(by time, the nearest kept state), matches the particles (by id where the states carry ids, else each particle
to the nearest one of the same phase in the later state, which is safe while displacements stay well below
dx/2), and prints per contact-line window and for the whole liquid: the mean displacement (dx), the apex (top
liquid particle) height change (dx) and, from <out>/adjust.csv, how far p' (the contact point the dummy typing
starts from) moved against the measured-angle fit's crossing (<out>/history.csv). With --png it draws the
displacement field (arrows x --scale) around the right contact line, dummies by colour type.

    python -m verification.notebook.groove.creep logs/verification/groove/RUN --from 0.012 --to 0.036 --png creep.png
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import GAS, LIQUID, WALL  # noqa: E402
from verification.groove.report import load_scene  # noqa: E402


def kept_state(folder: Path, t: float):
    files = sorted((folder / "states").glob("state_*ms.npz"))
    if not files:
        raise SystemExit(f"creep.py: error: {folder}/states holds no kept states (run groove.py with "
                         f"--keep-states)")
    times = np.array([float(f.name[6:-6]) * 1e-3 for f in files])
    k = int(np.argmin(np.abs(times - t)))
    return np.load(files[k]), float(times[k])


def match(a, b):
    """Index into b's fluid rows for each of a's fluid rows (ids where both have them, else nearest of the
    same phase); returns (fluid positions of a, displacements, phase)."""
    from scipy.spatial import cKDTree
    fa, fb = a["phase"] != WALL, b["phase"] != WALL
    pa, pb, ph = a["positions"][fa], b["positions"][fb], a["phase"][fa]
    if "ids" in a.files and "ids" in b.files:
        where = np.empty(len(b["ids"]), np.int64)
        where[np.asarray(b["ids"])] = np.arange(len(b["ids"]))
        j = where[np.asarray(a["ids"])]
        return pa, pb[j] - pa, ph
    disp = np.zeros_like(pa)
    for phase in (LIQUID, GAS):
        ma, mb = ph == phase, b["phase"][fb] == phase
        _, j = cKDTree(pb[mb]).query(pa[ma])
        disp[ma] = pb[mb][j] - pa[ma]
    return pa, disp, ph


def contact_drift(folder: Path, t0: float, t1: float):
    """Per side: (p' x change, fit crossing x change) in m between t0 and t1, from adjust.csv / history.csv."""
    out = {}
    try:
        ad = np.loadtxt(folder / "adjust.csv", delimiter=",", skiprows=1, ndmin=2)
        hi = np.loadtxt(folder / "history.csv", delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError):
        return out
    for side, col in ((-1, 4), (1, 5)):
        rr = ad[ad[:, 1] == side]
        if not len(rr):
            continue
        at = lambda arr, t, c: arr[int(np.argmin(np.abs(arr[:, 0] - t))), c]
        out[side] = (at(rr, t1, 2) - at(rr, t0, 2), at(hi, t1, col) - at(hi, t0, col))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", help="a groove.py output folder with kept states (--keep-states)")
    ap.add_argument("--from", dest="t0", type=float, required=True, help="earlier time (s)")
    ap.add_argument("--to", dest="t1", type=float, required=True, help="later time (s)")
    ap.add_argument("--png", help="draw the displacement field around the right contact line to this file")
    ap.add_argument("--scale", type=float, default=10.0, help="arrow magnification (default 10)")
    a = ap.parse_args(argv)
    folder = Path(a.folder)
    if not folder.is_dir():
        ap.error(f"folder {a.folder!r} does not exist")
    if not a.t1 > a.t0:
        ap.error(f"--to {a.t1!r} must be later than --from {a.t0!r}")
    sa, ta = kept_state(folder, a.t0)
    sb, tb = kept_state(folder, a.t1)
    pos, disp, ph = match(sa, sb)
    try:
        scene = load_scene(folder)
    except FileNotFoundError as e:
        ap.error(str(e))
    dx, xc = scene.dx, 0.5 * scene.box_x
    liq = ph == LIQUID
    print(f"{folder.name}: {ta * 1e3:.2f} -> {tb * 1e3:.2f} ms")
    for name, m in (("left half", liq & (pos[:, 0] < xc)), ("right half", liq & (pos[:, 0] > xc))):
        d = disp[m].mean(axis=0) / dx
        print(f"  liquid {name}: mean displacement ({d[0]:+.3f}, {d[1]:+.3f}) dx")
    apex_a = pos[liq, 1].max()
    apex_b = (pos + disp)[liq, 1].max()
    print(f"  apex (top liquid particle): {apex_a * 1e3:.4f} -> {apex_b * 1e3:.4f} mm "
          f"({(apex_b - apex_a) / dx:+.3f} dx)")
    for side, (dp, dfit) in contact_drift(folder, ta, tb).items():
        print(f"  {'right' if side > 0 else 'left'} contact: p' moved {dp / dx:+.3f} dx, the fit's crossing "
              f"{dfit / dx:+.3f} dx (along x)")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        k = np.flatnonzero(liq)[int(np.argmax(pos[liq, 0]))]     # the rightmost liquid particle: near the line
        xr, yr = float(pos[k, 0]), float(pos[k, 1])
        win = 10 * dx
        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        near = (np.abs(pos[:, 0] - xr) < win) & (np.abs(pos[:, 1] - yr - 3 * dx) < win)
        for sel, c in ((ph == GAS, "0.6"), (liq, "tab:blue")):
            q = sel & near
            ax.quiver(pos[q, 0] * 1e3, pos[q, 1] * 1e3, disp[q, 0] * 1e3, disp[q, 1] * 1e3, angles="xy",
                      scale_units="xy", scale=1.0 / a.scale, color=c, width=0.003)
            ax.scatter(pos[q, 0] * 1e3, pos[q, 1] * 1e3, s=8, c=c, lw=0)
        w = sa["phase"] == WALL
        wp, wc = sa["positions"][w], sa["colour"][w]
        q = (np.abs(wp[:, 0] - xr) < win) & (np.abs(wp[:, 1] - yr - 3 * dx) < win)
        ax.scatter(wp[q, 0] * 1e3, wp[q, 1] * 1e3, s=8, c=np.where(wc[q] == LIQUID, "tab:cyan", "tab:red"), lw=0)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"{folder.name}: displacement x{a.scale:g}, {ta * 1e3:.1f} -> {tb * 1e3:.1f} ms "
                     "(liquid blue, gas grey; dummies: liquid cyan, gas red)", fontsize=8)
        fig.tight_layout()
        fig.savefig(a.png, dpi=110)
        plt.close(fig)
        print(f"wrote {a.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
