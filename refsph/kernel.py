"""Renormalised Gaussian kernel, paper section 2.2 (Colagrossi & Landrini 2003), 2D, cutoff 3h, truncated so
that W and its gradient both vanish at the cutoff (deviation D3):

    q = d/h,  A = 1/(pi h^2 (1 - 50.5 e^-9))
    W(d)  = A (exp(-q^2) - e^-9 (10 - q^2))        for q < 3, else 0
    grad_i W_ij = F(d) r_ij,  F(d) = -(2/h^2) A (exp(-q^2) - e^-9)   (r_ij = r_i - r_j; F < 0)

The paper's kernel (shift by e^-9 only, A = 1/(pi h^2 (1 - 10 e^-9))) leaves a jump of grad W at 3h.  A pair
crossing the cutoff then gets a force jump of 2 P_b V^2 |F(3h)| 3h; at 1000:1 that accelerates a gas particle
by about 7000 m/s^2, and a uniform gas lattice at rest was measured unstable (perturbations grew as e^(7e4 t)
whatever the time step; the lattice's (3, 0) neighbours sit on the cutoff).  The extra quadratic term removes
the jump; it changes W by at most 1.2e-4 A.  A renormalises so that the integral over the disk is 1.
"""
from __future__ import annotations

import numpy as np

E9 = float(np.exp(-9.0))
SUPPORT = 3.0  # cutoff radius in units of h
# Pairs at exactly 3h (every lattice has them) are excluded consistently: W vanishes there but grad W jumps
# (by about 7e-4 of its peak), and a test at q <= 3 would include or drop them by round-off, breaking the
# lattice symmetry (a uniform periodic lattice then feels forces).  Cut at q^2 < 9 (1 - 1e-9).
CUTOFF_Q2 = SUPPORT ** 2 * (1.0 - 1e-9)


def kernel_normalisation(h: float) -> float:
    """A = 1/(pi h^2 (1 - 50.5 e^-9)): the integral of W over its 2D support is exactly 1."""
    return 1.0 / (np.pi * h * h * (1.0 - 50.5 * E9))


def kernel(d, h: float):
    """W(d) of the truncated renormalised Gaussian (section 2.2, D3) for distances d (any shape)."""
    d = np.asarray(d, dtype=np.float64)
    q2 = (d / h) ** 2
    return kernel_normalisation(h) * np.where(q2 < CUTOFF_Q2, np.exp(-q2) - E9 * (10.0 - q2), 0.0)


def kernel_gradient_factor(d, h: float):
    """F(d) with grad_i W_ij = F(d) (r_i - r_j); F = (dW/dr)/d = -(2/h^2) A (exp(-q^2) - e^-9), 0 beyond 3h."""
    d = np.asarray(d, dtype=np.float64)
    q2 = (d / h) ** 2
    return -2.0 / (h * h) * kernel_normalisation(h) * np.where(q2 < CUTOFF_Q2, np.exp(-q2) - E9, 0.0)


def kernel_pair_values(r2, h: float):
    """W_ij and F_ij for squared pair distances r2 in one pass (the solver's shared kernel evaluation).

    Pairs beyond the cutoff (present in a Verlet list with a skin) get W = F = 0.
    """
    A = kernel_normalisation(h)
    q2 = r2 * (1.0 / (h * h))
    outside = q2 >= CUTOFF_Q2        # zero from 3h on (see CUTOFF_Q2)
    e = np.negative(q2)
    np.exp(e, out=e)
    e -= E9                          # exp(-q^2) - e^-9 >= 0 inside 3h
    np.putmask(e, outside, 0.0)
    F = (-2.0 * A / (h * h)) * e
    q2 -= 9.0                        # W = A (e^-q2 - e^-9 - e^-9 (9 - q^2)) = A (e + e^-9 (q^2 - 9))
    q2 *= E9
    q2 += e
    np.putmask(q2, outside, 0.0)
    q2 *= A
    return q2, F


def lattice_kernel_sum(h: float, dx: float) -> float:
    """sum_j W(|r_j|) over an infinite square lattice of spacing dx, self term included (number density).

    Multiplied by dx^2 this is 1.00027 at h = dx; used to set each phase's reference density so that the
    initial lattice is exactly at rest (see `refsph.fluid.reference_density`).
    """
    n = int(np.ceil(SUPPORT * h / dx)) + 1
    k = np.arange(-n, n + 1) * dx
    X, Y = np.meshgrid(k, k)
    return float(kernel(np.hypot(X, Y), h).sum())
