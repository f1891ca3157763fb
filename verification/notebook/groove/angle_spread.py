"""How well is a groove drop's local angle measured? The fit's spread, and an estimate relative to the analytic
profile (issue 4).

The local angle of `groove.py` (and of the measured-angle force, D20) is a quadratic fitted to the interface
points 1.5-6 dx from the wall, followed down to its crossing with the wall. The quadratic is extrapolated
1.5 dx beyond its points, and the interface points are the midpoints of the liquid-gas pairs closer than
1.5 dx. This script measures each final state (or the kept states of --times) in three ways:

  fit, pairs < r    the same local fit with the pair radius r = 1.5 (groove.py's), 1.7 and 2.0 dx: how far
                    the reading moves with a choice the interface itself does not fix
  rotation, offset  the interface points 1.5-6 dx from the wall and within 10 dx (along the analytic profile)
                    of the analytic contact point, as the analytic profile displaced along its normal by
                    a + s tan(d) (s: arc length from the contact point; a > 0 outwards, into the gas): the
                    interface's rotation d (deg, > 0: a larger angle) and its offset a at the line (dx), by
                    linear least squares, so nothing is extrapolated by a quadratic; given for pairs < 1.5 and
                    < 2.0 dx
  theta model       theta_eq + d - kappa_w a / sin(theta_eq): the local angle of that displaced profile at its
                    own crossing with the wall (the wall's convex curvature kappa_w at the analytic contact
                    point turns its tangent by kappa_w per unit of arc; the crossing moves by a / sin theta)
  sens              kappa_w in deg per dx of contact-point motion: on the crest of the paper's tightest groove
                    (radius 3.3 dx) about 17, so that 3 deg there is 0.17 dx of contact point
  arc (D22)         the fit with its curvature fixed to that of Pratt's circle through the side's points
                    1.5-12 dx from the wall (pairs < 1.5 dx; young_sensor = 'arc'): needs no analytic profile

    python -m verification.notebook.groove.angle_spread logs/verification/groove/RUN [more run folders] [--times T ...]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import LIQUID, WALL  # noqa: E402
from refsph.contact.measure import (LEFT, RIGHT, contact_angle_local_fit_curved, interface_points,  # noqa: E402
                                    measure_contact_angles_curved)
from refsph.neighbours import find_pairs  # noqa: E402
from verification.method_fields import method_fields  # noqa: E402
from refsph.scenes import groove_walls  # noqa: E402
from refsph.walls import project_on_curve  # noqa: E402
from verification.groove.groove import compare, convex_curvature, near_line_theta, profile_relative  # noqa: E402
from verification.groove.report import load_scene  # noqa: E402

RADII = (1.5, 1.7, 2.0)


def fits_by_radius(positions, phase, curve, dx, radii=RADII, pairs=None):
    """The local fit (band 1.5-6 dx) left / right for each pair radius (dx); sides split as
    measure_contact_angles_curved does. Returns {r: (left, right)}."""
    x = np.asarray(positions, dtype=np.float64)
    pl = find_pairs(x, max(radii) * dx) if pairs is None else pairs     # pairs: a list out to max(radii) dx
    pr = project_on_curve(x, curve)
    near = (phase == LIQUID) & (pr["distance"] < 1.5 * dx)
    s_mid = 0.5 * (pr["s"][near].min() + pr["s"][near].max())
    out = {}
    for r in radii:
        pts = interface_points(x, phase, pl.i, pl.j, dx, radius=r)
        out[r] = tuple(contact_angle_local_fit_curved(pts, side, curve, s_mid, dx)[0] for side in (LEFT, RIGHT))
    return out


def analyse_state(scene, positions, phase):
    fl = phase != WALL
    x, ph = positions[fl], phase[fl]
    dx = scene.dx
    curve = groove_walls(scene).curve
    r, prof, _ = compare(scene, x, ph)
    pl = find_pairs(x, max(RADII) * dx)                # one pair list for the fits and the near-line model
    fits = fits_by_radius(x, ph, curve, dx, pairs=pl)
    rel = {rad: profile_relative(interface_points(x, ph, pl.i, pl.j, dx, radius=rad), prof, dx, curve)
           for rad in (1.5, 2.0)}
    kap = convex_curvature(scene, 0.5 * scene.box_x + r["x0_mm"] * 1e-3)
    model = near_line_theta(scene.theta_eq_deg, rel[1.5], (kap, kap), dx)
    arc = measure_contact_angles_curved(x, ph, curve, scene.h, dx, curvature_band=method_fields(scene)["young_curvature_band"])
    return dict(fits=fits, rel=rel, model=model, sens=float(np.degrees(kap * dx)), theta_eq=scene.theta_eq_deg,
                arc=(arc["left_deg"], arc["right_deg"]))


def row(name, t, a):
    f = a["fits"]
    rel = a["rel"]
    fit = " | ".join(f"{f[r][0]:.1f} / {f[r][1]:.1f}" for r in RADII)
    rr = " | ".join(f"{rel[k][0][0]:+.1f} / {rel[k][1][0]:+.1f}" for k in (1.5, 2.0))
    return (f"| {name} | {t:.4f} | {fit} | {rr} | {rel[1.5][0][1]:+.2f} / {rel[1.5][1][1]:+.2f} | "
            f"{a['model'][0]:.1f} / {a['model'][1]:.1f} | {a['sens']:.1f} | {a['arc'][0]:.1f} / {a['arc'][1]:.1f} |")


HEADER = ("| run | t (s) | fit, pairs < 1.5 dx: L / R (deg) | < 1.7 dx | < 2.0 dx | rotation d, pairs < 1.5 dx "
          "(deg) | < 2.0 dx | offset a at the line (dx) | theta model L / R (deg) | sens (deg/dx) | "
          "arc (D22) L / R (deg) |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--times", type=float, nargs="*", default=None,
                    help="kept states (s) to measure instead of the final state (groove.py --keep-states)")
    a = ap.parse_args(argv)
    print(HEADER)
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    for f in map(Path, a.folders):
        if not (f / "state.npz").exists():
            ap.error(f"{f}: no state.npz (a groove.py --out folder)")
        scene = load_scene(f)
        if a.times:
            from verification.notebook.groove.creep import kept_state
            states = [kept_state(f, t) for t in a.times]
        else:
            st = np.load(f / "state.npz")
            states = [(st, float(st["time"]))]
        for st, t in states:
            print(row(f.name, t, analyse_state(scene, st["positions"], st["phase"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
