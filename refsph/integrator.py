"""Time integrators over the fluid particles (dummies are fixed), as the pipeline's integrator stages call them.

Paper section 2.4 names a "modified prediction-correction scheme" (Zhang, Sun & Ming 2015) whose stages are
not given; `predictor_half_step` / `corrector_step` are our reading of it (method notes section 5), with the
density recomputed by summation at both stages (two force evaluations a step).  Kick-drift-kick (velocity
Verlet, Adami et al. 2010/2013; `drift`, `kick`) needs one force evaluation a step; it is the default because it
measured as stable and as accurate at half the cost (verification/integrators).
"""
from __future__ import annotations


def drift(x, u, a, dt):
    """KDK first half: u^{n+1/2} = u^n + dt/2 a^n;  r^{n+1} = r^n + dt u^{n+1/2}.  Returns (u^{n+1/2}, r^{n+1});
    the force evaluation then runs at (r^{n+1}, u^{n+1/2}) (the viscous term sees the half-step velocity)."""
    uh = u + 0.5 * dt * a
    return uh, x + dt * uh


def kick(u_half, a_new, dt):
    """KDK second half: u^{n+1} = u^{n+1/2} + dt/2 a^{n+1}."""
    return u_half + 0.5 * dt * a_new


def predictor_half_step(x, u, a0, dt):
    """Predictor: u* = u^n + dt/2 a^n;  r* = r^n + dt/2 u^n (a^n from the evaluation at (r^n, u^n)).
    Returns (r*, u*)."""
    return x + 0.5 * dt * u, u + 0.5 * dt * a0


def corrector_step(x, u, a1, dt):
    """Corrector: u^{n+1} = u^n + dt a*;  r^{n+1} = r^n + dt (u^n + u^{n+1})/2 (a* at (r*, u*)).
    Returns (r^{n+1}, u^{n+1})."""
    un = u + dt * a1
    return x + 0.5 * dt * (u + un), un
