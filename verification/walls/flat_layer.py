"""A liquid layer at rest on the floor of the closed box (the test that separated the wall models, D12).

    python -m verification.walls.flat_layer --wall adami --nx 50 --t-end 0.01
    python -m verification.walls.flat_layer --wall summation --nx 50 --t-end 0.01
    python -m verification.walls.flat_layer --wall adami --layout floating --gravity 0 --perturbation 0.02

Layouts: 'floor' (layer filling the width of the 10 x 5 mm sessile box, 1.3 mm deep, resting on the floor),
'floating' (a 4 x 2 mm slab across a closed 4 x 4 mm box, not touching floor or ceiling), 'periodic' (the same
slab in a periodic box). sigma = 0, no contact-angle method, h = dx with 3 dummy layers (the method the
reference was measured with; `--set numerics.h_factor=1.5 --set wall.layers=5` for the refsph preset's).
Prints max |u| per phase every --every seconds with where the fastest liquid particle is, and a final line; a
layer at rest must stay at rest.  Each run appends one JSON line to --out (the input of
`python -m verification.walls.compare`).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import InstabilityError, Simulation
from verification.methods import old_default


def layer_scene(layout, wall, nx, gravity, perturbation, ratio, overrides=()):
    """The layer with the method the reference was measured with (h = dx, 3 dummy layers: `OLD_DEFAULT`), no
    contact model, `wall` the wall model; `overrides` as refsph run --set (numerics.h_factor=1.5, wall.layers=5)."""
    if layout == "floor":
        s = apply_overrides(builtin_scene("sessile"), ["contact=none"]).replace(sigma=0.0, lump_x=10e-3, nx=nx)
    else:
        s = builtin_scene("square-drop").replace(boundary="box" if layout == "floating" else "periodic",
                                                 lump_x=4e-3, lump_y=2e-3, sigma=0.0, nx=nx)
    s = old_default(s)
    s = apply_overrides(s.replace(gravity=gravity, perturbation=perturbation, rho_g=1000.0 / ratio), [f"wall={wall}"])
    return apply_overrides(s, list(overrides))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--layout", choices=("floor", "floating", "periodic"), default="floor")
    p.add_argument("--wall", choices=("summation", "adami"), default="summation")
    p.add_argument("--nx", type=int, default=50)
    p.add_argument("--gravity", type=float, default=9.81)
    p.add_argument("--perturbation", type=float, default=0.0, help="random lattice perturbation (dx)")
    p.add_argument("--ratio", type=float, default=1000.0, help="density ratio rho_l/rho_g")
    p.add_argument("--t-end", type=float, default=0.01)
    p.add_argument("--every", type=float, default=1e-3)
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    p.add_argument("--out", default="logs/verification/walls.jsonl", help="JSON line per run (default: %(default)s)")
    a = p.parse_args(argv)
    sc = layer_scene(a.layout, a.wall, a.nx, a.gravity, a.perturbation, a.ratio, a.set)
    sim = Simulation(sc)
    t0, nxt, status = time.perf_counter(), a.every, "completed"
    top = sc.lump_y if a.layout == "floor" else 0.5 * (sc.box_y + sc.lump_y)
    umax = {0: 0.0, 1: 0.0}
    try:
        while sim.time < a.t_end * (1 - 1e-12):
            sim.step()
            if sim.time >= nxt:
                nxt += a.every
                u = np.sqrt((sim.u ** 2).sum(1))
                ph = sim.fluid_props["phase"]
                k = int(np.argmax(np.where(ph == 1, u, -1.0)))
                for q in (0, 1):
                    umax[q] = float(u[ph == q].max())
                print(f"t = {sim.time * 1e3:6.2f} ms  max|u| liquid {umax[1]:.4f} m/s (x = {sim.x[k, 0] / sc.dx:.1f} dx, "
                      f"{(sim.x[k, 1] - top) / sc.dx:+.1f} dx from the surface)  gas {umax[0]:.4f} m/s", flush=True)
    except InstabilityError as e:
        status = f"unstable: {e}"
    print(f"{a.layout} layer, {a.wall} wall, ratio {a.ratio:g}, nx {a.nx}, h {sc.numerics.h_factor:g} dx, "
          f"g {a.gravity:g}, "
          f"perturbation {a.perturbation:g} dx: {status[:100]}; t = {sim.time * 1e3:.2f} ms, max|u| liquid "
          f"{umax[1]:.4f} gas {umax[0]:.4f} m/s, {sim.step_count} steps, {time.perf_counter() - t0:.0f} s")
    rec = dict(layout=a.layout, wall=a.wall, ratio=a.ratio, nx=a.nx, h_factor=sc.numerics.h_factor, gravity=a.gravity,
               perturbation=a.perturbation, overrides=a.set, status=status.split(":")[0], t=sim.time,
               t_end=a.t_end, u_max_liquid=umax[1], u_max_gas=umax[0], steps=sim.step_count)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    with open(a.out, "a") as f:
        f.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
