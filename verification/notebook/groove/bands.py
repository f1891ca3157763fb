"""How much the groove drop's local angle depends on the fitting band (issue 4; a check on D20 and D21).

The measured-angle force (D20) and its integral (D21) drive the local fit of `contact.measure` with the band
1.5-6 dx above the wall, the same band as `groove.py`'s comparison.  So that the comparison does not only
read back what the force controls, this script measures each final state with several bands, and the
analytic Young-Laplace drop of the same area with the same bands (its profile sampled at dx/2: the fit's own
error on the exact shape).

    python -m verification.notebook.groove.bands logs/verification/groove/x0_1p5_pi [more run folders]

Each folder is a `groove.py --out` folder (scene.json and state.npz).  Prints a markdown table: per band, the
SPH angles L / R and the analytic drop's angle, in deg.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import LIQUID, WALL  # noqa: E402
from refsph.contact.measure import LEFT, RIGHT, contact_angle_local_fit_curved, measure_contact_angles_curved  # noqa: E402
from refsph.scene import Scene  # noqa: E402
from refsph.scenes import groove_walls  # noqa: E402
from refsph.walls import project_on_curve  # noqa: E402
from verification.analytic.young_laplace import groove_drop  # noqa: E402

BANDS = ((1.0, 4.0), (1.5, 6.0), (2.0, 7.0), (3.0, 9.0))


def resample(poly, step):
    """Points every `step` along the polyline `poly` (M, 2)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.arange(0.0, s[-1], step)
    return np.stack([np.interp(u, s, poly[:, 0]), np.interp(u, s, poly[:, 1])], 1)


def band_angles(folder, bands=BANDS):
    folder = Path(folder)
    scene = Scene(**json.loads((folder / "scene.json").read_text()))
    st = np.load(folder / "state.npz")
    fl = st["phase"] != WALL
    pos, ph = st["positions"][fl], st["phase"][fl]
    dx = scene.dx
    curve = groove_walls(scene).curve
    area = float((ph == LIQUID).sum()) * dx * dx
    ana = groove_drop(area, scene.theta_eq_deg, scene.sigma, scene.rho_l - scene.rho_g, scene.gravity,
                      scene.groove_amplitude, scene.groove_wavelength)
    xc = 0.5 * scene.box_x
    prof = resample(np.stack([ana["x"] + xc, ana["y"]], 1), 0.5 * dx)
    s_mid = float(project_on_curve(np.array([[xc, 0.0]]), curve)["s"][0])
    rows = []
    for lo, hi in bands:
        m = measure_contact_angles_curved(pos, ph, curve, scene.h, dx, lo * dx, hi * dx)
        al = contact_angle_local_fit_curved(prof, LEFT, curve, s_mid, dx, lo * dx, hi * dx)[0]
        ar = contact_angle_local_fit_curved(prof, RIGHT, curve, s_mid, dx, lo * dx, hi * dx)[0]
        rows.append(dict(band=(lo, hi), left=m["left_deg"], right=m["right_deg"], analytic=(al, ar)))
    return dict(folder=str(folder), time=float(st["time"]), theta_eq=scene.theta_eq_deg, rows=rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+")
    a = p.parse_args(argv)
    print("| run | t (s) | " + " | ".join(f"band {lo:g}-{hi:g} dx: SPH L / R (analytic)" for lo, hi in BANDS) + " |")
    print("|---|---|" + "---|" * len(BANDS))
    for f in a.folders:
        r = band_angles(f)
        cells = [f"{x['left']:.1f} / {x['right']:.1f} ({0.5 * (x['analytic'][0] + x['analytic'][1]):.1f})"
                 for x in r["rows"]]
        print(f"| {Path(f).name} | {r['time']:.4f} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
