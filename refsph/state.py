"""Particle state and the documented `state.npz` format.

state.npz (float64 unless noted), rows ordered by particle id (fluid particles first, then wall dummies):
  positions (N,2) m; velocities (N,2) m/s; phase (N,) int8: 0 gas, 1 liquid, 2 wall dummy;
  density (N,) kg/m^3 (dummies: their colour density, or 0 if colourless); pressure (N,) Pa (dummies: the
  extrapolated wall pressure); mass (N,) kg/m (per unit depth; dummies 0); colour (N,) int8 colour type used
  by Eqs. 10-14 (fluid: its phase; dummies: 0 gas, 1 liquid, -1 none); time () s; step () int64.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class State:
    x: np.ndarray       # (N, 2) positions of all particles (fluid first, dummies last)
    u: np.ndarray       # (N, 2) velocities (dummies: 0)
    phase: np.ndarray   # (N,) int8
    mass: np.ndarray    # (N,)
    ids: np.ndarray     # (N,) original particle id (arrays are re-sorted spatially on neighbour rebuilds)
    n_fluid: int
    time: float = 0.0
    step: int = 0

    @property
    def n(self) -> int:
        return len(self.x)


def save_state(path, state: State, density, pressure, colour, extra: dict | None = None):
    order = np.argsort(state.ids)
    arrays = dict(positions=state.x[order], velocities=state.u[order], phase=state.phase[order],
                  density=np.asarray(density)[order], pressure=np.asarray(pressure)[order],
                  mass=state.mass[order], colour=np.asarray(colour, dtype=np.int8)[order],
                  time=np.float64(state.time), step=np.int64(state.step))
    for k, v in (extra or {}).items():
        arrays[k] = v
    tmp = str(path) + ".tmp.npz"
    np.savez(tmp, **arrays)
    import os
    os.replace(tmp, path)
