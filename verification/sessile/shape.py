"""Sessile-drop shape against the Young-Laplace reference (paper Figs. 10 and 13-15; issue: shape validation).

For each run record of verification/sessile/sessile.py that saved its final state (`--tag`), compares the
drop with `verification.analytic.young_laplace.sessile_drop` for the SPH liquid area (buoyant density
rho_l - rho_g, the scene's sigma and g; the circular cap at g = 0) at the same theta_eq, placed at the drop's
x centre of mass on the floor y = 0:

  interface points   liquid-gas pair midpoints closer than 1.5 dx (refsph.contact.measure.interface_points)
  RMS / max / mean   their distance to the reference profile (refsph.contact.measure.profile_distance),
                     points within 1.5 dx of the floor left out; signed mean > 0: SPH drop bigger/taller
  height, width      apex height and contact width (first-layer contact points) against the reference
  angles             local fit left / right and the circle fit of the interface points

    python -m verification.sessile.shape logs/verification/shape/shape.jsonl [--png FILE] [--json FILE]

Prints a markdown table row per run (target of the issue: RMS <= 0.5 dx at 100x50).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import GAS, LIQUID  # noqa: E402
from refsph.contact.measure import (contact_guesses, interface_points, measure_contact_angles,  # noqa: E402
                                    profile_distance)
from refsph.neighbours import find_pairs  # noqa: E402
from refsph.scene import apply_overrides  # noqa: E402
from verification.analytic.young_laplace import circular_cap, sessile_drop  # noqa: E402
from verification.methods import new_assignments  # noqa: E402
from verification.reference import write_rows  # noqa: E402
from verification.sessile.sessile import cap_angle_deg, sessile_scene  # noqa: E402


def compare_state(scene, positions, phase):
    """Shape comparison of one final state with its Young-Laplace reference (module docstring)."""
    dx = scene.dx
    fl = (phase == LIQUID) | (phase == GAS)
    x, ph = positions[fl], phase[fl]
    liq = ph == LIQUID
    area = float(liq.sum()) * dx * dx
    xc = float(x[liq, 0].mean())
    rho = scene.rho_l - scene.rho_g
    ref = sessile_drop(area, scene.theta_eq_deg, scene.sigma, rho, scene.gravity) if scene.gravity > 0 \
        else circular_cap(area, scene.theta_eq_deg)
    pl = find_pairs(x, 1.5 * dx)
    pts = interface_points(x, ph, pl.i, pl.j, dx)
    d = profile_distance(pts, ref["x"] + xc, ref["y"], dx)
    xl, xr = contact_guesses(x, ph, 0.0, dx)
    loc = measure_contact_angles(x, ph, 0.0, dx, dx)
    cir = measure_contact_angles(x, ph, 0.0, dx, dx, method="circle")
    height = float(pts[:, 1].max())
    return dict(area_mm2=area * 1e6, rms_dx=d["rms_dx"], max_dx=d["max_dx"], mean_signed_dx=d["mean_signed_dx"],
                rms_rel_half_width=d["rms_rel_half_width"], n_points=d["n"],
                height_mm=height * 1e3, ref_height_mm=ref["height"] * 1e3,
                height_err_dx=(height - ref["height"]) / dx,
                width_mm=(xr - xl) * 1e3, ref_width_mm=2e3 * ref["half_width"],
                width_err_dx=((xr - xl) - 2 * ref["half_width"]) / dx,
                theta_left=loc["left_deg"], theta_right=loc["right_deg"],
                theta_circle=0.5 * (cir["left_deg"] + cir["right_deg"]),
                xc=xc), ref, pts


def run_key(c):
    """Name of a compared run in the reference file: resolution, angles, gravity, end time, overrides (and the
    preset the run started from, if any)."""
    extra = sorted(c["overrides"]) + ([f"preset {c['preset']}"] if c.get("preset") else [])
    return (f"nx {c['nx']} theta {c['theta_eq']:g} delta {c['delta']:g} g {c['gravity']:g} t {c['t']:.3f} "
            f"{' '.join(extra)}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("records", nargs="+", help="JSON-lines files of sessile.py runs")
    p.add_argument("--png", default=None, help="overlay plot of every compared drop")
    p.add_argument("--json", default=None, help="write the compared rows here (input of verification.sessile.compare)")
    p.add_argument("--reference", default=str(ROOT / "verification" / "sessile" / "reference.json"),
                   help="committed results: each row's drift from the same run is printed")
    a = p.parse_args(argv)
    rows = []
    for f in a.records:
        for line in open(f):
            r = json.loads(line)
            if "state" not in r or not Path(r["state"]).exists():
                continue
            ov = new_assignments(r["overrides"])            # records of older runs carry the old field names
            sc = apply_overrides(sessile_scene(r["theta_eq"], r["delta"], r["nx"], r["gravity"],
                                               preset=r.get("preset")), ov)
            st = np.load(r["state"])
            cmp_, ref, pts = compare_state(sc, st["positions"], st["phase"])
            cmp_.update(theta_eq=r["theta_eq"], delta=r["delta"], nx=r["nx"], gravity=r["gravity"],
                        t=float(st["time"]), status=r["status"][:30], overrides=ov, preset=r.get("preset"), dx=sc.dx,
                        t_eq=r.get("t_equilibrium"), cap=r.get("theta_cap_mean", float("nan")),
                        ref_cap=cap_angle_deg(cmp_["area_mm2"] * 1e-6, ref["height"]))
            rows.append((cmp_, ref, pts, st))
    print("| nx | theta_eq | delta | g | t (s) | area mm^2 | RMS (dx) | max (dx) | signed mean (dx) | RMS / half-width | "
          "height err (dx) | width err (dx) | local L / R | circle | cap, last 20% / Young-Laplace cap | t_eq (s) | "
          "status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for c, *_ in rows:
        print(f"| {c['nx']} | {c['theta_eq']:g} | {c['delta']:g} | {c['gravity']:g} | {c['t']:.3f} | {c['area_mm2']:.3f} | "
              f"{c['rms_dx']:.2f} | {c['max_dx']:.2f} | {c['mean_signed_dx']:+.2f} | {c['rms_rel_half_width']:.3f} | "
              f"{c['height_err_dx']:+.2f} | {c['width_err_dx']:+.2f} | {c['theta_left']:.1f} / {c['theta_right']:.1f} | "
              f"{c['theta_circle']:.1f} | {c['cap']:.1f} / {c['ref_cap']:.1f} | "
              f"{'-' if c['t_eq'] is None else format(c['t_eq'], '.3f')} | {c['status']} |")
    ref_path = Path(a.reference)
    ref = json.loads(ref_path.read_text())["rows"] if ref_path.exists() else {}
    keys = ("rms_dx", "max_dx", "height_err_dx", "width_err_dx", "theta_left", "theta_right")
    for c, *_ in rows:
        k = run_key(c)
        if k in ref:
            print(f"drift from the committed result, {k}: " +
                  ", ".join(f"{q} {c[q] - ref[k][q]:+.3f}" for q in keys))
        else:
            print(f"drift: no committed result for {k}")
    if a.json:
        write_rows(Path(a.json), {run_key(c): {q: round(float(c[q]), 4) for q in keys + ("t", "area_mm2")}
                                  for c, *_ in rows}, case="sessile")
        print(f"wrote {a.json}")
    if a.png and rows:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axs = plt.subplots(len(rows), 1, figsize=(9, 2.6 * len(rows)), squeeze=False)
        for ax, (c, ref, pts, st) in zip(axs[:, 0], rows):
            x, ph = st["positions"], st["phase"]
            ax.scatter(x[ph == LIQUID, 0] * 1e3, x[ph == LIQUID, 1] * 1e3, s=1, c="tab:blue")
            ax.plot(pts[:, 0] * 1e3, pts[:, 1] * 1e3, ".", ms=2, c="tab:orange", label="interface points")
            ax.plot((ref["x"] + c["xc"]) * 1e3, ref["y"] * 1e3, "k-", lw=1, label="Young-Laplace")
            ax.set_xlim((c["xc"] - 1.3 * ref["max_half_width"]) * 1e3, (c["xc"] + 1.3 * ref["max_half_width"]) * 1e3)
            ax.set_ylim(-0.1, 1.25 * ref["height"] * 1e3)
            ax.set_aspect("equal")
            ax.set_title(f"nx {c['nx']}, theta_eq {c['theta_eq']:g}, delta {c['delta']:g}, g {c['gravity']:g}, "
                         f"t {c['t']:.3f} s: RMS {c['rms_dx']:.2f} dx", fontsize=8)
        axs[0, 0].legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(a.png, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
