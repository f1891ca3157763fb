"""Time to equilibrium of a run's history, shared by the sessile and groove reports.

t_eq is the first sampled time t_k from which the kinetic energy stays below `ke_frac` of its peak to the end
of the run, and over [t_k, t_k + window] every tracked quantity (the cap angle of a sessile drop, the contact
points of a groove drop) varies by less than its tolerance.  None when no t_k qualifies, or when the run ends
before t_k + window.
"""
from __future__ import annotations

import numpy as np


def equilibrium_time(t, ke, tracks, tolerances, ke_frac=1e-3, window=5e-3, allow_nan=True):
    """t_eq (module docstring).  t, ke: (n,) history columns; tracks: sequence of (n,) columns with a
    tolerance each (their range max - min over the window must stay below it).  allow_nan: ignore NaN
    samples of a track (a failed fit in one frame); otherwise a NaN in the window disqualifies it."""
    t, ke = np.asarray(t, dtype=np.float64), np.asarray(ke, dtype=np.float64)
    tracks = [np.asarray(x, dtype=np.float64) for x in tracks]
    peak = np.nanmax(ke)
    # below[k]: ke < ke_frac peak at every sample from k on
    below = np.flip(np.logical_and.accumulate(np.flip(ke < ke_frac * peak)))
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
