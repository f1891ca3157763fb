"""Predictor-corrector against kick-drift-kick (one force evaluation a step), measured on the same cases:

  * Laplace drop: square lump relaxing at g = 0, density ratio 1000, R/dx = 10 (verification/laplace);
  * walled floor lump: the sessile scene (gravity, no-slip walls, contact angle off) at 50x25.

Both with h = dx and (floor lump) 3 dummy layers, the method the reference was measured with (`OLD_DEFAULT` of
verification/methods.py), not the `refsph` preset's h = 1.5 dx.

For each: stable?, Laplace error, kinetic energy history (decay), wall time, force evaluations, us per
particle-step.  Writes logs/verification/integrators.json and prints a table.

    python -m verification.integrators.integrators [--t-laplace 0.03] [--t-floor 0.02]

Compared with the committed reference by `python -m verification.integrators.compare`.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from verification.laplace.laplace import laplace_scene, run_case

from refsph.scene import apply_overrides  # noqa: E402
from refsph.scenes import builtin_scene  # noqa: E402
from refsph.simulation import InstabilityError, Simulation  # noqa: E402
from verification.methods import old_default  # noqa: E402


def floor_case(integrator, t_end):
    sc = old_default(apply_overrides(builtin_scene("sessile"), ["contact=none", f"numerics.integrator={integrator}"]))
    sim = Simulation(sc)
    t0 = time.perf_counter()
    hist = []
    status = "stable"
    try:
        while sim.time < t_end:
            sim.step()
            if sim.step_count % 50 == 0:
                ke = sim.kinetic_energy()
                hist.append((sim.time, ke["liquid"] + ke["gas"]))
    except InstabilityError as e:
        status = f"unstable: {e}"
    wall = time.perf_counter() - t0
    h = np.array(hist)
    peak = h[:, 1].max()
    return dict(case=f"floor lump {sc.nx}x{sc.ny}", integrator=integrator, status=status, steps=sim.step_count,
                evaluations=sim.evaluations, wall_time=wall, us_per_particle_step=wall / sim.step_count / sim.n * 1e6,
                ke_peak=float(peak), ke_end_over_peak=float(h[-1, 1] / peak),
                ke_last_quarter_mean_over_peak=float(h[h[:, 0] > 0.75 * t_end, 1].mean() / peak),
                x_final=sim.state_arrays()["positions"].tolist())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--t-laplace", type=float, default=0.03)
    p.add_argument("--t-floor", type=float, default=0.02)
    p.add_argument("--out", default="logs/verification/integrators.json")
    a = p.parse_args(argv)
    rows = []
    for integ in ("kdk", "pc"):
        r = run_case(laplace_scene(1000.0, 10, integrator=integ), a.t_laplace)
        r["case"], r["status"] = "Laplace 1000:1 R/dx 10", "stable"
        r["us_per_particle_step"] = r["wall_time"] / r["steps"] / (laplace_scene(1000.0, 10).nx ** 2) * 1e6
        rows.append(r)
        rows.append(floor_case(integ, a.t_floor))
    # difference of the final floor-lump states between the two integrators
    xf = {r["integrator"]: np.array(r.pop("x_final")) for r in rows if "x_final" in r}
    dx = builtin_scene("sessile").dx
    diff = float(np.max(np.linalg.norm(xf["kdk"] - xf["pc"], axis=1)) / dx)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(dict(rows=rows, floor_final_position_difference_dx=diff), default=float))
    print("| case | integrator | status | steps | force evaluations | wall s | us/particle-step | Laplace error | "
          "KE end/peak |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        err = f"{100 * r['rel_error']:+.1f}%" if "rel_error" in r else "-"
        print(f"| {r['case']} | {r['integrator']} | {r['status'][:40]} | {r['steps']} | "
              f"{r.get('evaluations', r['steps'] * (1 if r['integrator'] == 'kdk' else 2))} | {r['wall_time']:.0f} | "
              f"{r['us_per_particle_step']:.2f} | {err} | {r['ke_end_over_peak']:.2e} |")
    print(f"floor lump: largest final position difference kdk vs pc = {diff:.3f} dx")


if __name__ == "__main__":
    main()
