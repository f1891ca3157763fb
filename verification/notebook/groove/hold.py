"""Does a groove drop hold its angle? Block means of a `groove.py` run's history (issue 4).

report.py judges a run by the mean of its last 20%, which passes a drop whose angle is still falling. This
script cuts the history from --from (default: half the run) into blocks of --block seconds and prints per block
the mean local angles L / R (deg), the contact points' shift from the first block (dx, positive outwards) and
the largest kinetic energy; then per run: the range and the last - first change of the block means, the
largest block-mean error against theta_eq, and "held" when every block mean is within the 3 deg target.

    python -m verification.notebook.groove.hold logs/verification/groove/RUN [more run folders] [--block 0.01] [--from T]
        [--angles fit|force]

--angles force takes the angles the adjusting force read in the run (adjust.csv, `theta_measured_deg`: the free
fit with young_sensor = 'fit', the fixed-curvature reading of D22 with 'arc') instead of the history's free fit.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from verification.groove.groove import TARGET_ANGLE_DEG  # noqa: E402
from verification.groove.report import load_scene  # noqa: E402


def block_means(h, t_from, block, dx):
    """Rows (t0, t1, theta L, theta R, left shift dx, right shift dx, max KE) of consecutive blocks of `block`
    seconds of history columns (t, KE, theta L, theta R, x L, x R) from t_from on; the shifts are outwards
    (left: -dx_L, right: +dx_R) from the first block's mean contact points.  Blocks without a sample are
    skipped, a last block shorter than block / 4 joins the one before; a block's angle is the mean of its
    finite samples."""
    h = h[h[:, 0] >= t_from]
    if len(h) == 0:
        return np.zeros((0, 7))
    n = max(1, int(np.ceil((h[-1, 0] - t_from) / block - 0.25)))    # a last block under block / 4 joins the one before
    k = np.minimum(np.floor((h[:, 0] - t_from) / block + 1e-9).astype(int), n - 1)
    rows = []
    for b in np.unique(k):
        s = h[k == b]
        with np.errstate(all="ignore"):
            rows.append([t_from + b * block, t_from + (b + 1) * block, np.nanmean(s[:, 2]), np.nanmean(s[:, 3]),
                         np.nanmean(s[:, 4]), np.nanmean(s[:, 5]), np.nanmax(s[:, 1])])
    rows = np.array(rows)
    rows[:, 4] = -(rows[:, 4] - rows[0, 4]) / dx
    rows[:, 5] = (rows[:, 5] - rows[0, 5]) / dx
    return rows


def force_angles(h, adjust):
    """The history h (t, KE, theta L, theta R, ...) with its angle columns replaced by the adjusting force's
    readings: adjust rows (t, side, x, y, theta, ...) of the sample at the same time (nearest within 1e-9 s),
    left side -1, right +1; nan where a sample has no reading of that side."""
    out = np.array(h, dtype=np.float64, copy=True)
    out[:, 2:4] = np.nan
    if len(adjust) == 0:
        return out
    ts = np.unique(adjust[:, 0])
    for col, side in ((2, -1), (3, 1)):
        a = adjust[adjust[:, 1] == side]
        if len(a) == 0:
            continue
        k = np.clip(np.searchsorted(a[:, 0], out[:, 0]), 0, len(a) - 1)
        k = np.where((k > 0) & (np.abs(a[k - 1, 0] - out[:, 0]) < np.abs(a[k, 0] - out[:, 0])), k - 1, k)
        ok = np.abs(a[k, 0] - out[:, 0]) < 1e-9 * max(1.0, float(ts[-1]))
        out[ok, col] = a[k[ok], 4]
    return out


def verdict(rows, theta_eq, target=TARGET_ANGLE_DEG):
    """dict(range L / R, change L / R (last - first block mean), worst |block mean - theta_eq|, held)."""
    th = rows[:, 2:4]
    worst = float(np.nanmax(np.abs(th - theta_eq)))
    return dict(range=tuple(float(v) for v in np.nanmax(th, 0) - np.nanmin(th, 0)),
                change=tuple(float(v) for v in th[-1] - th[0]), worst=worst,
                held=bool(np.all(np.isfinite(th)) and worst <= target))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--block", type=float, default=0.01, help="block length (s), > 0; default 0.01")
    ap.add_argument("--from", dest="t_from", type=float, default=None,
                    help="first block's start (s), >= 0; default half the run")
    ap.add_argument("--angles", choices=("fit", "force"), default="fit",
                    help="the history's free fit (default) or the adjusting force's own reading (adjust.csv)")
    a = ap.parse_args(argv)
    if not a.block > 0:
        ap.error(f"--block must be > 0 s (got {a.block:g})")
    if a.t_from is not None and not a.t_from >= 0:
        ap.error(f"--from must be >= 0 s (got {a.t_from:g})")
    for f in map(Path, a.folders):
        if not (f / "history.csv").exists():
            ap.error(f"{f}: no history.csv (a groove.py --out folder)")
        scene = load_scene(f)
        h = np.loadtxt(f / "history.csv", delimiter=",", skiprows=1, ndmin=2)
        if a.angles == "force":
            if not (f / "adjust.csv").exists():
                ap.error(f"{f}: no adjust.csv (a run without an adjusting force has no force angles)")
            h = force_angles(h, np.loadtxt(f / "adjust.csv", delimiter=",", skiprows=1, ndmin=2))
        t0 = 0.5 * h[-1, 0] if a.t_from is None else a.t_from
        rows = block_means(h, t0, a.block, scene.dx)
        if len(rows) == 0:
            ap.error(f"{f}: no sample after --from {t0:g} s (the run ends at {h[-1, 0]:g} s)")
        print(f"\n{f.name} ({scene.name}, theta_eq {scene.theta_eq_deg:g} deg), blocks of {a.block * 1e3:g} ms, "
              f"angles: {'the force reading' if a.angles == 'force' else 'the free fit'}:\n")
        print("| block (s) | theta L / R (deg) | line shift L / R (dx, outwards) | max KE (J/m) |")
        print("|---|---|---|---|")
        for r in rows:
            print(f"| {r[0]:.3f}-{r[1]:.3f} | {r[2]:.2f} / {r[3]:.2f} | {r[4]:+.3f} / {r[5]:+.3f} | {r[6]:.1e} |")
        v = verdict(rows, scene.theta_eq_deg)
        print(f"\nblock means from {t0:.3f} s: range {v['range'][0]:.2f} / {v['range'][1]:.2f} deg, change "
              f"{v['change'][0]:+.2f} / {v['change'][1]:+.2f} deg, worst error {v['worst']:.2f} deg: "
              + ("held within" if v["held"] else "not held within") + f" {TARGET_ANGLE_DEG:g} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
