"""Laplace pressure of a 2D drop (paper section 2 core): a square lump relaxes to a circle at g = 0 in a
periodic box; the measured pressure jump is compared with sigma/R, R = sqrt(area/pi).

    python -m verification.laplace.laplace --ratio 1000 --r-dx 10 [--t-end 0.06] [--mu-l 0.1] [--no-correction]
                                           [--set numerics.h_factor=1.5]

Pressure jump: mean pressure of the liquid particles closer than R - 3h to the drop centre minus that of the
gas particles farther than R + 3h (minimum image), averaged over the last quarter of the run.  "At rest":
the run reports the liquid kinetic energy at the end relative to its peak.  The liquid viscosity defaults to
0.1 Pa s: the jump at rest does not depend on viscosity and a more viscous drop comes to rest within the
time budget (water, mu = 1e-3, still oscillates after 0.05 s).  The smoothing length defaults to h = dx, the
method the reference rows were measured with (h = 1.5 dx: --set numerics.h_factor=1.5).  Writes one JSON line
per run to --out.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from refsph import LIQUID
from refsph.scene import Scene, apply_overrides
from refsph.simulation import Simulation


def laplace_scene(ratio: float, r_dx: float, dx=1e-4, mu_l=0.1, correction=True, integrator="kdk",
                  scheme="renormalised", h_factor=1.0, **kw) -> Scene:
    """The square lump in its periodic box; the method: h = h_factor dx, no contact model, the curvature
    `scheme` ('renormalised' or 'printed', numerics.curvature) referred to the interface when `correction`
    (numerics.interface_curvature); kw: case fields."""
    side = int(round(r_dx * math.sqrt(math.pi)))          # lump side in particles: area = (side dx)^2
    box = 2 * side
    sc = Scene(kind="square-drop", name=f"laplace-{ratio:g}-{r_dx:g}", boundary="periodic",
               box_x=box * dx, box_y=box * dx, nx=box, lump_x=side * dx, lump_y=side * dx, gravity=0.0,
               rho_l=1000.0, rho_g=1000.0 / ratio, mu_l=mu_l, mu_g=1e-4, **kw)
    return apply_overrides(sc, ["contact=none", f"numerics.h_factor={h_factor!r}", f"numerics.integrator={integrator}",
                                f"numerics.curvature={scheme}", f"numerics.interface_curvature={correction}"])


def pressure_jump(sim: Simulation, R: float) -> float:
    ev = sim.last_eval
    nf = sim.nf
    x = sim.x
    liq = sim.fluid_props["phase"] == LIQUID
    c = x[liq].mean(axis=0)
    d = x - c
    L = np.array([sim.scene.box_x, sim.scene.box_y])
    d -= L * np.round(d / L)
    r = np.hypot(d[:, 0], d[:, 1])
    P = ev.pressure[:nf]
    h = sim.h
    inner = liq & (r < R - 3 * h)
    outer = ~liq & (r > R + 3 * h)
    return float(P[inner].mean() - P[outer].mean())


def run_case(scene: Scene, t_end: float, samples: int = 400, checkpoint=None, checkpoint_every=0):
    """Run to t_end; with `checkpoint` the final state is saved there, and with checkpoint_every > 0 also the
    current state every that many steps (a stopped long run leaves a state for `balance.py`), with a progress
    line (t, dP/(sigma/R), liquid KE) at each save."""
    sim = Simulation(scene)
    area = scene.lump_x * scene.lump_y
    R = math.sqrt(area / math.pi)
    expected = scene.sigma / R
    t0 = time.perf_counter()
    hist = []
    ke_peak = 0.0
    next_t = 0.0
    while sim.time < t_end:
        sim.step()
        ke = sim.kinetic_energy()["liquid"]
        ke_peak = max(ke_peak, ke)
        if sim.time >= next_t:
            hist.append((sim.time, pressure_jump(sim, R), ke))
            next_t += t_end / samples
        if checkpoint and checkpoint_every and sim.step_count % checkpoint_every == 0:
            from refsph.checkpoint import save_checkpoint
            save_checkpoint(checkpoint, sim)
            print(f"  t = {sim.time:.4f} s  step {sim.step_count}  dP/(sigma/R) {hist[-1][1] / expected:.4f}  "
                  f"KE_l {ke:.3e} J/m  wall {time.perf_counter() - t0:.0f} s", flush=True)
    hist = np.array(hist)
    if checkpoint:                       # the final state, for `balance.py` (force balance of the half box)
        from refsph.checkpoint import save_checkpoint
        save_checkpoint(checkpoint, sim)
    last = hist[hist[:, 0] >= 0.75 * t_end]
    dp = float(last[:, 1].mean())
    # roundness: radial spread of the liquid interface particles
    ev = sim.last_eval
    liq = sim.fluid_props["phase"] == LIQUID
    c = sim.x[liq].mean(axis=0)
    rad = np.hypot(*(sim.x[liq & ev.has_normal[:sim.nf]] - c).T)
    return dict(ratio=scene.rho_l / scene.rho_g, R_over_dx=R / scene.dx, R=R, sigma_over_R=expected,
                dP=dp, dP_std=float(last[:, 1].std()), rel_error=dp / expected - 1.0,
                ke_end_over_peak=float(hist[-1, 2] / ke_peak) if ke_peak > 0 else 0.0,
                interface_radius_spread_dx=float((rad.max() - rad.min()) / scene.dx),
                correction=scene.numerics.interface_curvature, scheme=scene.numerics.curvature, mu_l=scene.mu_l,
                integrator=scene.numerics.integrator,
                t_end=t_end, steps=sim.step_count, wall_time=time.perf_counter() - t0,
                history=hist[:: max(1, len(hist) // 100)].tolist())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ratio", type=float, default=1000.0)
    p.add_argument("--r-dx", type=float, default=10.0)
    p.add_argument("--t-end", type=float, default=0.06)
    p.add_argument("--mu-l", type=float, default=0.1)
    p.add_argument("--integrator", default="kdk", choices=("kdk", "pc"))
    p.add_argument("--no-correction", action="store_true",
                   help="curvature at the particle (paper), not referred to the interface (D8; "
                        "numerics.interface_curvature = false)")
    p.add_argument("--scheme", default="renormalised", choices=("printed", "renormalised"),
                   help="Eq. 13 form (D9; numerics.curvature)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a scene field (as refsph run --set), e.g. numerics.c_l=5, numerics.h_factor=1.5")
    p.add_argument("--out", default="logs/verification/laplace.jsonl")
    p.add_argument("--checkpoint", help="write the final state here (input of verification/laplace/balance.py)")
    p.add_argument("--checkpoint-every", type=int, default=0, metavar="N",
                   help="with --checkpoint: also save the state there every N steps, with a progress line")
    a = p.parse_args(argv)
    sc = apply_overrides(laplace_scene(a.ratio, a.r_dx, mu_l=a.mu_l, correction=not a.no_correction,
                                       integrator=a.integrator, scheme=a.scheme), a.set)
    res = run_case(sc, a.t_end, checkpoint=a.checkpoint, checkpoint_every=a.checkpoint_every)
    res.update(c_l=sc.numerics.c_l, background_pressure=sc.numerics.background_pressure,
               h_factor=sc.numerics.h_factor, overrides=a.set,
               checkpoint=a.checkpoint)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a") as f:
        f.write(json.dumps(res) + "\n")
    print(f"ratio {res['ratio']:g}  R/dx {res['R_over_dx']:.1f}  scheme {res['scheme']}  correction {res['correction']}  "
          f"dP {res['dP']:.2f} Pa  sigma/R {res['sigma_over_R']:.2f} Pa  error {100 * res['rel_error']:+.1f}%  "
          f"KE_end/peak {res['ke_end_over_peak']:.1e}  steps {res['steps']}  wall {res['wall_time']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
