"""Time integrators over the fluid particles (dummies are fixed).  `evaluate(x, u) -> a` is one force
evaluation (all stages of `refsph.simulation.Simulation.evaluate`).

Paper section 2.4 names a "modified prediction-correction scheme" (Zhang, Sun & Ming 2015) whose stages are
not given; `predictor_corrector_step` is our reading of it (method notes section 5), with the density
recomputed by summation at both stages.  `kick_drift_kick_step` (velocity Verlet, Adami et al. 2010/2013)
needs one force evaluation a step; it is the default because it measured as stable and as accurate at half
the cost (verification/RESULTS.md, integrator comparison).
"""
from __future__ import annotations


def predictor_corrector_step(x, u, dt, evaluate):
    """Midpoint predictor-corrector with summation density at both stages (two evaluations):

        a^n = a(r^n, u^n);   u* = u^n + dt/2 a^n;   r* = r^n + dt/2 u^n
        a*  = a(r*, u*);     u^{n+1} = u^n + dt a*;  r^{n+1} = r^n + dt (u^n + u^{n+1})/2
    """
    a0 = evaluate(x, u)
    us = u + 0.5 * dt * a0
    xs = x + 0.5 * dt * u
    a1 = evaluate(xs, us)
    un = u + dt * a1
    xn = x + 0.5 * dt * (u + un)
    return xn, un


def kick_drift_kick_step(x, u, a, dt, evaluate):
    """Velocity Verlet (kick-drift-kick), one evaluation per step; `a` is the acceleration at (x, u) from the
    previous step's evaluation:

        u^{n+1/2} = u^n + dt/2 a^n;   r^{n+1} = r^n + dt u^{n+1/2}
        a^{n+1} = a(r^{n+1}, u^{n+1/2});   u^{n+1} = u^{n+1/2} + dt/2 a^{n+1}

    The viscous term sees the half-step velocity.  Returns (x^{n+1}, u^{n+1}, a^{n+1}).
    """
    uh = u + 0.5 * dt * a
    xn = x + dt * uh
    an = evaluate(xn, uh)
    return xn, uh + 0.5 * dt * an, an
