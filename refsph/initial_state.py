"""A Simulation from a scene and given initial fluid arrays (re-simulation of a recorded run, `refsph check`).

The scene builds the walls, the per-particle constants and the particle order; the given arrays replace the
built positions and velocities.  Phase and mass must equal the scene's (they fix the reference densities,
sound speeds and viscosities of Eq. 5-8 per particle), so a mismatch is an error, not a silent rebuild.
"""
from __future__ import annotations

import numpy as np

from .simulation import Simulation


def initial_arrays(sim: Simulation) -> dict:
    """Fluid state of a Simulation that has not stepped yet, by particle id: positions (Nf, 2), velocities
    (Nf, 2), phase (Nf,) int8, mass (Nf,)."""
    if sim.step_count != 0:
        raise ValueError(f"initial_arrays: the simulation has taken {sim.step_count} steps (need 0)")
    fp = sim.fluid_props
    o = np.argsort(fp["ids"])
    return dict(positions=sim.x[o].copy(), velocities=sim.u[o].copy(), phase=fp["phase"][o].copy(),
                mass=fp["mass"][o].copy())


def simulation_from_initial(scene, positions, velocities, phase, mass) -> Simulation:
    """Simulation(scene) started from the given fluid arrays (ordered by particle id, as `initial_arrays`).

    Raises ValueError naming the array if a shape differs or phase/mass differ from the scene's."""
    sim = Simulation(scene)
    nf = sim.nf
    x = np.array(positions, dtype=np.float64).reshape(-1, 2) if np.size(positions) else np.zeros((0, 2))
    u = np.array(velocities, dtype=np.float64).reshape(-1, 2) if np.size(velocities) else np.zeros((0, 2))
    for name, a in (("positions", x), ("velocities", u)):
        if a.shape != (nf, 2):
            raise ValueError(f"initial {name}: shape {a.shape}, the scene has {nf} fluid particles (need ({nf}, 2))")
    if not (np.isfinite(x).all() and np.isfinite(u).all()):
        raise ValueError("initial positions/velocities: must be finite")
    ph = np.asarray(phase)
    if ph.shape != (nf,) or not np.array_equal(ph.astype(np.int8), sim.fluid_props["phase"]):
        raise ValueError("initial phase: differs from the scene's liquid lump (phase fixes each particle's "
                         "reference density, sound speed and viscosity)")
    m = np.asarray(mass, dtype=np.float64)
    if m.shape != (nf,) or not np.array_equal(m, sim.fluid_props["mass"]):
        raise ValueError("initial mass: differs from the scene's particle masses (rho dx^2 per phase)")
    sim.x = x
    sim.u = u
    return sim
