"""Renormalised (shifted) Gaussian kernel, paper section 2.2 (Colagrossi & Landrini 2003), 2D, cutoff 3h.

    q = d/h,  A = 1/(pi h^2 (1 - 10 e^-9))
    W(d)  = A (exp(-q^2) - e^-9)          for q < 3, else 0
    grad_i W_ij = F(d) r_ij,  F(d) = -(2/h^2) A exp(-q^2)   (r_ij = r_i - r_j; F < 0)

The shift by e^-9 makes W vanish at the cutoff; A renormalises so that the integral over the disk is 1.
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
    """A = 1/(pi h^2 (1 - 10 e^-9)): the integral of W over its 2D support is exactly 1."""
    return 1.0 / (np.pi * h * h * (1.0 - 10.0 * E9))


def kernel(d, h: float):
    """W(d) of the shifted renormalised Gaussian (section 2.2) for distances d (any shape)."""
    d = np.asarray(d, dtype=np.float64)
    e = np.exp(-(d / h) ** 2)
    return kernel_normalisation(h) * np.where(d * d < CUTOFF_Q2 * h * h, e - E9, 0.0)


def kernel_gradient_factor(d, h: float):
    """F(d) with grad_i W_ij = F(d) (r_i - r_j); F = (dW/dr)/d = -(2/h^2) A exp(-q^2), 0 beyond 3h."""
    d = np.asarray(d, dtype=np.float64)
    e = np.exp(-(d / h) ** 2)
    return -2.0 / (h * h) * kernel_normalisation(h) * np.where(d * d < CUTOFF_Q2 * h * h, e, 0.0)


def kernel_pair_values(r2, h: float):
    """W_ij and F_ij for squared pair distances r2 in one pass (the solver's shared kernel evaluation).

    Pairs beyond the cutoff (present in a Verlet list with a skin) get W = F = 0.
    """
    A = kernel_normalisation(h)
    e = np.exp(r2 * (-1.0 / (h * h)))
    e *= r2 < CUTOFF_Q2 * h * h      # zero from 3h on (see CUTOFF_Q2)
    W = A * (e - E9)
    np.maximum(W, 0.0, out=W)
    F = (-2.0 * A / (h * h)) * e
    return W, F


def lattice_kernel_sum(h: float, dx: float) -> float:
    """sum_j W(|r_j|) over an infinite square lattice of spacing dx, self term included (number density).

    Multiplied by dx^2 this is 1.00018 at h = dx; used to set each phase's reference density so that the
    initial lattice is exactly at rest (see `refsph.fluid.reference_density`).
    """
    n = int(np.ceil(SUPPORT * h / dx)) + 1
    k = np.arange(-n, n + 1) * dx
    X, Y = np.meshgrid(k, k)
    return float(kernel(np.hypot(X, Y), h).sum())
