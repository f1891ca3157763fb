"""Energy probe: kinetic energy, the rest of the energy and an interface measure over time, for one scene.

    python -m verification.notebook.sessile.energy_probe --t-end 0.02 --set nx=50 --set h_factor=1.5 --set wall_layers=5
        [--kind sessile|square-drop] [--every 2.5e-4] [--state-out logs/probe/state.npz]

Every `--every` seconds of physical time it prints: time, step, kinetic energy (all fluid, and liquid only),
the energy of `Simulation.energy()` without its kinetic part (internal + wall + gravity; surface energy not
included), the interface measure S = sum_i V_i |grad C_i| over fluid particles relative to its first value
(it grows when the interface lengthens or the phases mix), and the fastest particle (speed, position in mm,
phase). Used for the h = 1.5 dx energy-gain study in verification/RESULTS.md.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import InstabilityError, Simulation


def interface_measure(sim):
    """S = sum_i V_i |grad C_i| over the fluid particles of the last force evaluation (0 without colour)."""
    ev = sim.last_eval
    if ev is None or ev.grad_c is None:
        return 0.0
    nf = sim.nf
    return float((ev.volume[:nf] * np.linalg.norm(ev.grad_c[:nf], axis=1)).sum())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--kind", default="sessile")
    p.add_argument("--t-end", type=float, default=0.02)
    p.add_argument("--every", type=float, default=2.5e-4)
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    p.add_argument("--state-out", default=None, help="write the final positions and phases (.npz)")
    a = p.parse_args(argv)
    sim = Simulation(apply_overrides(builtin_scene(a.kind), a.set))
    t0, next_t, s0 = time.perf_counter(), 0.0, None
    status = "completed"
    try:
        while sim.time < a.t_end:
            sim.step()
            if sim.time >= next_t:
                e = sim.energy()
                s = interface_measure(sim)
                s0 = s0 or s
                speed = np.linalg.norm(sim.u, axis=1)
                k = int(speed.argmax())
                print(f"{sim.time * 1e3:8.3f} ms step {sim.step_count} KE {e['kinetic']:.3e} "
                      f"KEl {sim.kinetic_energy()['liquid']:.3e} Enos {e['total'] - e['kinetic']:.7e} "
                      f"S/S0 {s / (s0 or 1.0):.3f} umax {speed[k]:.3e} at {np.round(sim.x[k] * 1e3, 3).tolist()} "
                      f"phase {int(sim.fluid_props['phase'][k])} wall {time.perf_counter() - t0:.0f} s", flush=True)
                next_t += a.every
    except InstabilityError as ex:
        status = f"unstable: {ex}"
    print(status)
    if a.state_out:
        Path(a.state_out).parent.mkdir(parents=True, exist_ok=True)
        np.savez(a.state_out, x=sim.x, phase=sim.fluid_props["phase"], u=sim.u, wall_x=sim.wall_x)
    return 0 if status == "completed" else 1


if __name__ == "__main__":
    sys.exit(main())
