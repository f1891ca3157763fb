"""Adami, Hu & Adams (2010) surface tension as used by Dong (paper Eqs. 9-14), over half pair lists.

Sign conventions (method notes section 3, checked by tests): gradC_i points from i's phase into the other
phase (liquid normals point out of the liquid, gas normals into it); Eq. (13) is kappa = +div(n) for that
normal, so a liquid disk has kappa > 0 on the liquid and kappa < 0 on the gas; f^S = -sigma kappa |gradC| n
then points towards the centre of curvature on both sides.

Which particles carry normals: those with at least one neighbour of the other colour (Dong's wording for
Eq. 9), dummies included by their colour type; no absolute |gradC| threshold (at 1000:1 a threshold
removes every gas particle and biases the liquid curvature).  The curvature sums run over neighbours with
normals only.  Colour phases: 0 gas, 1 liquid, -1 none (a dummy that takes no part).
"""
from __future__ import annotations

import numpy as np
from scipy.special import erfcinv


def colour_pairs(i, j, W, cphase):
    """Mask of pairs that cross the interface: both coloured, different colours, within the support."""
    pi, pj = cphase[i], cphase[j]
    return (pi != pj) & (pi >= 0) & (pj >= 0) & (W > 0)


def colour_gradient(i, j, F, rx, ry, crho, V, n):
    """Eqs. (10) and (12) on cross-phase pairs only (same-phase pairs have C_i^i + C_i^j = 0):

        C_i^j = 2 rho_i/(rho_i + rho_j) (other phase), 0 (same phase);  C_i^i = 0
        gradC_i = (1/V_i) sum_j (V_i^2 + V_j^2) (C_i^i + C_i^j)/2 grad_i W_ij
                = (1/V_i) sum_{j other} (V_i^2 + V_j^2) rho_i/(rho_i + rho_j) F_ij r_ij

    crho: colour density (fluid: summation density; dummy: rho_l or rho_g by type).  Returns (n, 2).
    """
    ri, rj = crho[i], crho[j]
    a = (V[i] ** 2 + V[j] ** 2) * F / (ri + rj)
    ai, aj = a * ri, a * rj          # weights seen from i and (with r_ji = -r_ij) from j
    g = np.empty((n, 2))
    g[:, 0] = (np.bincount(i, ai * rx, n) - np.bincount(j, aj * rx, n)) / V
    g[:, 1] = (np.bincount(i, ai * ry, n) - np.bincount(j, aj * ry, n)) / V
    return g


def interface_particles(i, j, cross, n):
    """Particles with at least one other-colour neighbour: the carriers of normals (Eq. 9 wording)."""
    return np.bincount(i[cross], minlength=n) + np.bincount(j[cross], minlength=n) > 0


def unit_normals(gradC, has_normal):
    """Eq. (11): n_i = gradC_i/|gradC_i| on particles with normals, 0 elsewhere."""
    mag = np.sqrt(np.einsum("ij,ij->i", gradC, gradC))
    ok = has_normal & (mag > 0)
    nrm = np.zeros_like(gradC)
    nrm[ok] = gradC[ok] / mag[ok, None]
    return nrm, mag


def curvature(i, j, F, rx, ry, r2, normals, has_normal, cphase, V, n, dim=2):
    """Eqs. (13)-(14), the reproducing divergence of n, summed over neighbours that carry normals:

        kappa_i = -dim sum_j (n_i - phi_ij n_j) . grad_i W_ij V_j / sum_j |r_ij| |grad_i W_ij| V_j
        phi_ij = -1 across phases, +1 within a phase

    i and j are the pairs to use (both members with normals, within the support).  |r||gradW| = -F r^2.
    Returns kappa (0 on particles without normals).
    """
    phi = np.where(cphase[i] == cphase[j], 1.0, -1.0)
    nix, niy = normals[i, 0], normals[i, 1]
    njx, njy = normals[j, 0], normals[j, 1]
    # i side: (n_i - phi n_j) . r_ij F V_j ; j side: (n_j - phi n_i) . r_ji F V_i
    dot_i = (nix - phi * njx) * rx + (niy - phi * njy) * ry
    dot_j = -((njx - phi * nix) * rx + (njy - phi * niy) * ry)
    num = np.bincount(i, dot_i * F * V[j], n) + np.bincount(j, dot_j * F * V[i], n)
    d = -F * r2
    den = np.bincount(i, d * V[j], n) + np.bincount(j, d * V[i], n)
    kappa = np.zeros(n)
    ok = has_normal & (den > 0)
    kappa[ok] = -dim * num[ok] / den[ok]
    return kappa


def other_phase_fraction(i, j, W, cross, V, n):
    """c_i = sum_{j other colour} W_ij V_j: the other phase's share of i's kernel (0.5 on a flat interface)."""
    Wc = W[cross]
    return np.bincount(i[cross], Wc * V[j[cross]], n) + np.bincount(j[cross], Wc * V[i[cross]], n)


def interface_distance(frac, h):
    """Distance from a particle to the C = 1/2 level estimated from its other-phase fraction `frac`.

    For a flat interface and the Gaussian kernel exp(-q^2), frac(d) = erfc(d/h)/2, so d = h erfcinv(2 frac).
    """
    return h * erfcinv(np.clip(2.0 * frac, 1e-12, 1.0))


def curvature_at_interface(kappa, dist):
    """Deviation D7: refer the particle curvature (Eq. 13) to the interface it represents.

    Eq. (13) returns div n at the particle, i.e. 1/r for a particle at radius r of a disk: liquid particles
    a distance d inside an interface of radius R see 1/(R - d), gas particles -1/(R + d).  At 1000:1 only
    the liquid side carries the force (|gradC| scales with rho_i/(rho_i + rho_j)), so the pressure jump is
    biased by about +d/R.  kappa/(1 + kappa d) maps both sides back to +-1/R.  Off: the paper's Eq. (13).
    """
    den = 1.0 + kappa * dist
    return np.where(den > 0.2, kappa / np.maximum(den, 0.2), kappa)


def surface_tension_force(kappa, gradC, sigma, has_normal):
    """Eq. (9): f^S_i = -sigma kappa_i |gradC_i| n_i = -sigma kappa_i gradC_i (force per volume, N/m^3)."""
    f = -sigma * kappa[:, None] * gradC
    f[~has_normal] = 0.0
    return f
