"""The foot of a drop at rest without gravity: how far its interface near the wall departs from its own bulk circle.

    python -m verification.contact_balance.foot RUN_DIR ...        # finished runs (summary.json, checkpoint.npz)

Without gravity a drop at rest is one circle (a uniform Laplace pressure).  From a run's final state: the interface
points (midpoints of liquid-gas pairs under 1.5 dx, `contact.measure.state_interface_points`), the circle of those
higher than `--bulk` dx (default 9, beyond the measured-angle force's reach of 3h = 4.5 dx and its sensor's band of
1.5-6 dx; `kasa_circle`) and its angle, and per height band above the wall the mean signed distance of the points from
that circle in dx (> 0 outside).  A foot that bends towards theta_eq inside the force's reach while the bulk circle
stays off is the line held where it is and its angle corrected only locally.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

BANDS = ((1.5, 3.0), (3.0, 4.5), (4.5, 6.0), (6.0, 9.0))


def foot(points, dx: float, y_wall: float = 0.0, bulk: float = 9.0, bands=BANDS) -> dict:
    """The bulk circle (points higher than `bulk` dx above y_wall) and the mean signed deviation (dx, > 0 outside it)
    of the points in each (lo, hi) height band (dx).  Returns dict(angle_deg (the circle's, inside the liquid),
    radius_dx, deviation_dx (one per band, nan where a band has no point))."""
    from refsph.contact.measure import kasa_circle
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    y = (p[:, 1] - y_wall) / dx
    xc, yc, R = kasa_circle(p[y > bulk])
    dev = (np.hypot(p[:, 0] - xc, p[:, 1] - yc) - R) / dx
    out = []
    for lo, hi in bands:
        m = (y >= lo) & (y < hi)
        out.append(float(dev[m].mean()) if m.any() else math.nan)
    angle = math.degrees(math.acos(max(-1.0, min(1.0, -(yc - y_wall) / R))))
    return dict(angle_deg=angle, radius_dx=R / dx, deviation_dx=out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", help="run folders with summary.json and checkpoint.npz")
    p.add_argument("--bulk", type=float, default=9.0, help="the bulk circle from points above this height (dx)")
    a = p.parse_args(argv)
    from refsph.checkpoint import load_checkpoint
    from refsph.contact.measure import state_interface_points
    print("| run | theta_eq | Young angle | bulk circle angle | " + " | ".join(f"{lo:g}-{hi:g} dx" for lo, hi in BANDS)
          + " |")
    print("|---|---|---|---|" + "---|" * len(BANDS))
    for f in a.folders:
        f = Path(f)
        if not ((f / "checkpoint.npz").exists() and (f / "summary.json").exists()):
            print(f"| {f.name} | not finished: skipped |")
            continue
        summary = json.loads((f / "summary.json").read_text())
        sim, _ = load_checkpoint(f / "checkpoint.npz")
        y0 = float(sim.walls.fluid_region[2]) if sim.walls is not None else 0.0
        r = foot(state_interface_points(sim.x, sim.fluid_props["phase"], sim.dx), sim.dx, y0, a.bulk)
        young = summary.get("contact_angle_deg")
        print(f"| {f.parent.name}/{f.name[:40]} | {sim.scene.theta_eq_deg:g} | "
              f"{'-' if young is None else f'{young:.2f}'} | {r['angle_deg']:.2f} | "
              + " | ".join("-" if math.isnan(v) else f"{v:+.2f}" for v in r["deviation_dx"]) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
