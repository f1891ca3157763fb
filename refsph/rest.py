"""When is a run at rest?  The time-to-equilibrium rule of the verification reports, and the same rule checked
while a run goes (scene field `stop_at_rest`).

At rest from t_k: the kinetic energy stays below `ke_fraction` of its peak from t_k on, and over
[t_k, t_k + window] every tracked quantity (the contact points p' of the contact-angle stage and, on a flat
floor, the Young angle of the drop; in the reports the cap angle of a sessile drop) varies by less than its
tolerance.  The contact points alone let a pinned line that creeps or slips later pass (measured: the Fig. 9
drop at 100x50 stopped at 60.75 deg, held on it slipped to 58.9 deg and settled there): the Young angle is the
answer itself, so its drift is what must have stopped.
"""
from __future__ import annotations

import numpy as np


def equilibrium_time(t, ke, tracks, tolerances, ke_frac=1e-3, window=5e-3, allow_nan=True):
    """t_eq of a whole history (module docstring): the first sample t_k that qualifies, or None (also when the
    run ends before t_k + window).  t, ke: (n,) columns; tracks: (n,) columns, each with a tolerance on its
    range max - min over the window.  allow_nan: ignore NaN samples of a track (a failed fit in one frame);
    otherwise a NaN in the window disqualifies it."""
    t, ke = np.asarray(t, dtype=np.float64), np.asarray(ke, dtype=np.float64)
    tracks = [np.asarray(x, dtype=np.float64) for x in tracks]
    peak = np.nanmax(ke)
    below = np.flip(np.logical_and.accumulate(np.flip(ke <= ke_frac * peak)))   # below from k to the end
    for k in np.nonzero(below)[0]:
        if t[-1] < t[k] + window:
            return None
        win = (t >= t[k]) & (t <= t[k] + window)
        ok = True
        for x, tol in zip(tracks, tolerances):
            w = x[win]
            if not allow_nan and not np.all(np.isfinite(w)):
                ok = False
                break
            w = w[np.isfinite(w)]
            if len(w) == 0 or np.ptp(w) >= tol:
                ok = False
                break
        if ok:
            return float(t[k])
    return None


class RestMonitor:
    """The rule of the module docstring checked during a run: `update(sim)` after each step samples the kinetic
    energy and the contact points p' (every window/50 of physical time) and returns the start of the window
    once the last `window` of the run is at rest (kinetic energy at most `ke_fraction` of the peak so far at
    every sample, each p' moved less than `contact_tolerance`, the set of contact points unchanged), else None.

    With `angle` (a function of the simulation giving the Young angle in degrees, or None where there is none)
    and `angle_tolerance` (deg), the Young angle is tracked too: it is sampled every window/5 while the
    cheaper conditions hold over the last window (a fit costs hundreds of steps' worth), the samples are dropped
    whenever they fail, and the run is at rest from the first angle sample of a window of samples spanning at
    least `window` whose range is below `angle_tolerance` (a None sample disqualifies its window).
    """

    def __init__(self, window: float, ke_fraction: float, contact_tolerance: float, angle=None,
                 angle_tolerance: float = float("inf")):
        self.window, self.ke_fraction, self.tol = window, ke_fraction, contact_tolerance
        self.angle, self.angle_tol = angle, angle_tolerance
        self.samples = []            # (t, ke, {(drop, side): p'})
        self.angles = []             # (t, Young angle or None), sampled while the other conditions hold
        self.peak = 0.0
        self.next_t = 0.0
        self.next_angle_t = 0.0

    def update(self, sim) -> float | None:
        if sim.time < self.next_t:
            return None
        self.next_t = sim.time + self.window / 50.0
        t_still = self._still(sim)
        if t_still is None:
            self.angles = []
            return None
        if self.angle is None:
            return t_still
        if sim.time >= self.next_angle_t or not self.angles:
            self.next_angle_t = sim.time + self.window / 5.0
            self.angles.append((sim.time, self.angle(sim)))
        t0 = sim.time - self.window
        while len(self.angles) > 1 and self.angles[1][0] <= t0:
            self.angles.pop(0)
        if self.angles[0][0] > t0 + 1e-12 * self.window:
            return None                  # the angle samples span less than one window so far
        th = [a for _, a in self.angles]
        if any(a is None for a in th) or max(th) - min(th) >= self.angle_tol:
            return None
        return float(self.angles[0][0])

    def _still(self, sim) -> float | None:
        """The kinetic-energy and contact-point conditions over the last window: its start, or None."""
        ke = sim.kinetic_energy()
        e = ke["liquid"] + ke["gas"]
        self.peak = max(self.peak, e)
        pts = {(c.drop, c.side): np.asarray(c.p_wall, dtype=np.float64) for c in sim.contacts}
        self.samples.append((sim.time, e, pts))
        t0 = sim.time - self.window
        while len(self.samples) > 1 and self.samples[1][0] <= t0:
            self.samples.pop(0)          # keep one sample at or before the window's start
        if self.samples[0][0] > t0:
            return None                  # less than one window run so far
        win = self.samples
        if any(s[1] > self.ke_fraction * self.peak for s in win):
            return None
        keys = set(win[0][2])
        if any(set(s[2]) != keys for s in win):
            return None
        for k in keys:
            p = np.array([s[2][k] for s in win])
            if np.any(np.linalg.norm(p - p[0], axis=1) >= self.tol) or np.any(np.ptp(p, axis=0) >= self.tol):
                return None
        return float(win[0][0])


def releasable_energy(sim, margin: float = 2.0) -> float:
    """An upper bound (J/m) of the kinetic energy a run can reach from its initial state, times `margin`: the
    whole initial surface energy sigma L (L from the liquid-gas lattice neighbours one dx apart), the whole
    gravitational energy of the fluid above the floor, and the initial kinetic energy.  A run whose kinetic
    energy grows past it creates energy: it is unstable, whatever its invariants say."""
    from scipy.spatial import cKDTree
    from . import LIQUID
    s, x = sim.scene, sim.x
    ph = sim.fluid_props["phase"]
    liq = ph == LIQUID
    L = 0.0
    if s.sigma > 0 and liq.any() and not liq.all():
        d = cKDTree(x[~liq]).query(x[liq], distance_upper_bound=1.01 * sim.dx, k=4)[0]
        L = float(np.isfinite(d).sum()) * sim.dx
    y0 = sim.walls.fluid_region[2] if sim.walls is not None else float(x[:, 1].min())
    grav = float((sim.fluid_props["mass"] * s.gravity * np.maximum(x[:, 1] - y0, 0.0)).sum())
    ke = sim.kinetic_energy()
    return margin * (s.sigma * L + grav + ke["liquid"] + ke["gas"]) + 1e-30


def check_energy(sim, budget: float):
    """InstabilityError when the kinetic energy exceeds `budget` (`releasable_energy` of the initial state)."""
    from .simulation import InstabilityError
    ke = sim.kinetic_energy()
    e = ke["liquid"] + ke["gas"]
    if not e <= budget:
        p, fast = sim.fastest_particles()
        raise InstabilityError(f"step {sim.step_count}: kinetic energy {e:.3e} J/m exceeds what the initial state "
                               f"can release ({budget:.3e} J/m, twice its surface, gravitational and kinetic "
                               f"energy): energy is being created; {fast}", sim.step_count, "energy", p)
