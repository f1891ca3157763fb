"""Short dynamic checks: does the balance's static angle predict where a drop goes?

Runs one model (a name of models.MODELS) from a cap at theta_start (lattice-sampled, or relaxed with --states) with gravity off (the balance's
setting) and mu_l = 0.1 Pa s (the fig9 scene's damping, D22), for --steps steps, and writes the drop's angle
every --every steps: the circle fit of the interface points 3 dx and more above the wall (g = 0: the drop is a
circular arc; `refsph.contact.measure.contact_angle_circle_fit`) and the cap angle from the liquid's area and
the interface apex height.  A CSV per run under --out, and a last line with the mean angle of the final 20%.

    nice python -m verification.contact_balance.dynamic --model wall_normal --theta-eq 90 --start 100 --steps 4000
"""
from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import LIQUID  # noqa: E402
from refsph.contact.measure import contact_angle_circle_fit, interface_apex_height, state_interface_points  # noqa: E402
from verification.contact_balance.balance import get_cap  # noqa: E402
from verification.contact_balance.models import MODELS, build_model  # noqa: E402
from verification.contact_balance.states import cap_scene  # noqa: E402
from verification.sessile.sessile import cap_angle_deg  # noqa: E402


def drop_angles(sim):
    """(circle-fit angle, cap angle from area and apex height) in degrees, flat floor y = 0."""
    ph = sim.fluid_props["phase"]
    pts = state_interface_points(sim.x, ph, sim.dx)
    c = contact_angle_circle_fit(pts, 0.0, sim.dx, ymin=3.0 * sim.dx)
    liq = ph == LIQUID
    xc = float(sim.x[liq, 0].mean())
    H = interface_apex_height(pts, xc, 0.0, sim.dx)
    cap = cap_angle_deg(liq.sum() * sim.dx ** 2, H) if np.isfinite(H) else float("nan")
    return c["right_deg"], cap


def run(model, theta_eq, theta_start, nx=50, hf=1.5, steps=4000, every=100, shift=0.25, mu_l=0.1, out=None,
        log=print, states="lattice", extra=()):
    sc = cap_scene(nx, hf, theta_eq_deg=theta_eq, mu_l=mu_l, t_end=1.0)
    cap = get_cap(sc, "flat", theta_start, shift, states)
    sim = build_model(model, sc, (cap.positions, cap.phase, cap.walls), MODELS, extra)
    rows = []
    t0 = time.time()
    for k in range(steps + 1):
        if k % every == 0:
            th, cap_th = drop_angles(sim)
            ke = sim.kinetic_energy()
            rows.append(dict(step=k, time=sim.time, circle_deg=th, cap_deg=cap_th, ke=ke["liquid"] + ke["gas"]))
            log(f"{model} theta_eq {theta_eq:g} start {theta_start:g}: step {k} t {sim.time * 1e3:.3f} ms "
                f"circle {th:.2f} cap {cap_th:.2f} deg KE {rows[-1]['ke']:.2e} ({time.time() - t0:.0f} s)")
        if k < steps:
            sim.step()
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        with open(out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    tail = rows[int(0.8 * len(rows)):]
    return float(np.nanmean([r["circle_deg"] for r in tail])), float(np.nanmean([r["cap_deg"] for r in tail])), rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--model", required=True, choices=sorted(MODELS))
    p.add_argument("--theta-eq", type=float, required=True)
    p.add_argument("--start", type=float, required=True, help="theta of the initial relaxed cap (deg)")
    p.add_argument("--nx", type=int, default=50)
    p.add_argument("--h", type=float, default=1.5)
    p.add_argument("--steps", type=int, default=4000)
    p.add_argument("--every", type=int, default=100)
    p.add_argument("--mu-l", type=float, default=0.1)
    p.add_argument("--set", action="append", default=[], help="extra scene override FIELD=VALUE (repeatable)")
    p.add_argument("--states", choices=("lattice", "relaxed"), default="lattice",
                   help="initial cap: lattice-sampled (seconds) or relaxed (minutes, cached)")
    p.add_argument("--out", default=None, help="CSV (default logs/contact_balance/dynamic_<model>_<eq>_<start>.csv)")
    a = p.parse_args(argv)
    out = a.out or str(ROOT / "logs" / "contact_balance" /
                       f"dynamic_{a.model}_{a.nx}_{a.theta_eq:g}_{a.start:g}.csv")
    c, k, _ = run(a.model, a.theta_eq, a.start, a.nx, a.h, a.steps, a.every, mu_l=a.mu_l, out=out,
                   states=a.states, extra=a.set)
    print(f"FINAL {a.model} nx {a.nx} theta_eq {a.theta_eq:g} start {a.start:g}: last 20% circle {c:.2f} "
          f"cap {k:.2f} deg ({out})")


if __name__ == "__main__":
    main()
