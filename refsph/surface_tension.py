"""Adami, Hu & Adams (2010) surface tension as used by Dong (paper Eqs. 9-14), over half pair lists.

Sign conventions (method notes section 3, checked by tests): gradC_i points from i's phase into the other
phase (liquid normals point out of the liquid, gas normals into it); Eq. (13) is kappa = +div(n) for that
normal, so a liquid disk has kappa > 0 on the liquid and kappa < 0 on the gas; f^S = -sigma kappa |gradC| n
then points towards the centre of curvature on both sides.

Which particles carry normals: those with at least one neighbour of the other colour (Dong's wording for
Eq. 9), dummies included by their colour type; no absolute |gradC| threshold (at 1000:1 a threshold
removes every gas particle and biases the liquid curvature).  The curvature sums run over neighbours with
normals only.  Colour phases: 0 gas, 1 liquid, -1 none (a dummy that takes no part).
`pairs` is a `refsph.neighbours.PairIndex`; (rx, ry) = r_i - r_j; grad_i W_ij = F r_ij.
"""
from __future__ import annotations

import numpy as np
from scipy.special import erfcinv


def colour_pairs(pairs, W, cphase):
    """Mask of pairs that cross the interface: both coloured, different colours, within the support."""
    pi, pj = pairs.gather_i(cphase), pairs.gather_j(cphase)
    return (pi != pj) & (pi >= 0) & (pj >= 0) & (W > 0)


def colour_gradient(pairs, F, rx, ry, crho, V):
    """Eqs. (10) and (12), on cross-phase pairs (same-phase pairs have C_i^i + C_i^j = 0):

        C_i^j = 2 rho_i/(rho_i + rho_j) (other phase), 0 (same phase);  C_i^i = 0
        gradC_i = (1/V_i) sum_j (V_i^2 + V_j^2) (C_i^i + C_i^j)/2 grad_i W_ij
                = (1/V_i) sum_{j other} (V_i^2 + V_j^2) rho_i/(rho_i + rho_j) F_ij r_ij

    crho: colour density (fluid: summation density; dummy: rho_l or rho_g by type).  Returns (n, 2).
    """
    ri, rj = pairs.gather_i(crho), pairs.gather_j(crho)
    Vi, Vj = pairs.gather_i(V), pairs.gather_j(V)
    a = (Vi * Vi + Vj * Vj) * F / (ri + rj)
    ai, aj = a * ri, a * rj          # weights seen from i and (with r_ji = -r_ij) from j
    g = np.empty((pairs.n, 2))
    g[:, 0] = (pairs.sum_i(ai * rx) - pairs.sum_j(aj * rx)) / V
    g[:, 1] = (pairs.sum_i(ai * ry) - pairs.sum_j(aj * ry)) / V
    return g


def interface_particles(pairs, cross):
    """Particles with at least one other-colour neighbour: the carriers of normals (Eq. 9 wording)."""
    n = pairs.n
    return (np.bincount(pairs.i[cross], minlength=n) + np.bincount(pairs.j[cross], minlength=n)) > 0


def gradient_correction_matrix(pairs, F, rx, ry, V):
    """M_i = sum_j V_j r_ji (x) grad_i W_ij = -sum_j V_j F_ij r_ij (x) r_ij (the identity in the continuum; its
    normal part falls where the neighbours thin out).  Returns (n, 2, 2).  Used by `curvature_renormalised`
    (D9) over the neighbours with normals."""
    Vi, Vj = pairs.gather_i(V), pairs.gather_j(V)
    L = np.empty((pairs.n, 2, 2))
    for (a, b), w in (((0, 0), F * rx * rx), ((0, 1), F * rx * ry), ((1, 1), F * ry * ry)):
        L[:, a, b] = -(pairs.sum_i(Vj * w) + pairs.sum_j(Vi * w))
    L[:, 1, 0] = L[:, 0, 1]
    return L


def unit_normals(gradC, has_normal):
    """Eq. (11): n_i = gradC_i/|gradC_i| on particles with normals, 0 elsewhere.  Returns (n, |gradC|)."""
    mag = np.sqrt(gradC[:, 0] * gradC[:, 0] + gradC[:, 1] * gradC[:, 1])
    ok = has_normal & (mag > 0)
    nrm = np.zeros_like(gradC)
    nrm[ok] = gradC[ok] / mag[ok, None]
    return nrm, mag


def curvature(pairs, F, rx, ry, r2, normals, has_normal, cphase, V, dim=2):
    """Eqs. (13)-(14), the reproducing divergence of n, summed over neighbours that carry normals:

        kappa_i = -dim sum_j (n_i - phi_ij n_j) . grad_i W_ij V_j / sum_j |r_ij| |grad_i W_ij| V_j
        phi_ij = -1 across phases, +1 within a phase

    `pairs` are the pairs to use (both members with normals, within the support).  |r||gradW| = -F r^2.
    Returns kappa (0 on particles without normals).
    """
    n = pairs.n
    phi = np.where(pairs.gather_i(cphase) == pairs.gather_j(cphase), 1.0, -1.0)
    nx, ny = np.ascontiguousarray(normals[:, 0]), np.ascontiguousarray(normals[:, 1])
    nix, niy = pairs.gather_i(nx), pairs.gather_i(ny)
    njx, njy = pairs.gather_j(nx), pairs.gather_j(ny)
    Vi, Vj = pairs.gather_i(V), pairs.gather_j(V)
    # i side: (n_i - phi n_j) . r_ij F V_j ; j side: (n_j - phi n_i) . r_ji F V_i
    dot_i = (nix - phi * njx) * rx + (niy - phi * njy) * ry
    dot_j = -((njx - phi * nix) * rx + (njy - phi * niy) * ry)
    num = pairs.sum_i(dot_i * F * Vj) + pairs.sum_j(dot_j * F * Vi)
    d = -F * r2
    den = pairs.sum_i(d * Vj) + pairs.sum_j(d * Vi)
    kappa = np.zeros(n)
    ok = has_normal & (den > 0)
    kappa[ok] = -dim * num[ok] / den[ok]
    return kappa


def curvature_renormalised(pairs, F, rx, ry, normals, has_normal, cphase, V):
    """Eq. (13) with the full-tensor normalisation of the reproducing divergence (deviation D9):

        kappa_i = sum_j V_j (phi_ij n_j - n_i) . (M_i^-1 grad_i W_ij),   M_i = sum_j V_j r_ji (x) grad_i W_ij

    over the same neighbours (those with normals).  For an isotropic neighbour set M_i = (1/dim) sum_j
    |r_ij||grad W| V_j I and this is exactly Eq. (13).  Near the edge of the normal band the set is one-sided
    (about 2 rings each side carry normals), M_i is anisotropic and the scalar denominator of Eq. (13)
    over-weights the tangential derivative: measured on a ring disk the second ring's curvature is 25-37% too
    large at R = 10-40 dx, whatever R.  The tensor form reproduces the divergence of any linear field.
    """
    n = pairs.n
    phi = np.where(pairs.gather_i(cphase) == pairs.gather_j(cphase), 1.0, -1.0)
    Vi, Vj = pairs.gather_i(V), pairs.gather_j(V)
    M = gradient_correction_matrix(pairs, F, rx, ry, V)          # over the neighbours with normals
    Mxx, Mxy, Myy = M[:, 0, 0], M[:, 0, 1], M[:, 1, 1]
    det = Mxx * Myy - Mxy * Mxy
    ok = has_normal & (det > 1e-12 * (Mxx + Myy) ** 2)
    inv = np.divide(1.0, det, out=np.zeros(n), where=ok)
    Lxx, Lxy, Lyy = Myy * inv, -Mxy * inv, Mxx * inv
    nx, ny = np.ascontiguousarray(normals[:, 0]), np.ascontiguousarray(normals[:, 1])
    nix, niy, njx, njy = pairs.gather_i(nx), pairs.gather_i(ny), pairs.gather_j(nx), pairs.gather_j(ny)
    # i side: grad_i W_ij = F r_ij;  j side: grad_j W_ji = -F r_ij
    lx = pairs.gather_i(Lxx) * rx + pairs.gather_i(Lxy) * ry
    ly = pairs.gather_i(Lxy) * rx + pairs.gather_i(Lyy) * ry
    di = ((phi * njx - nix) * lx + (phi * njy - niy) * ly) * F * Vj
    lx = pairs.gather_j(Lxx) * rx + pairs.gather_j(Lxy) * ry
    ly = pairs.gather_j(Lxy) * rx + pairs.gather_j(Lyy) * ry
    dj = -((phi * nix - njx) * lx + (phi * niy - njy) * ly) * F * Vi
    kappa = pairs.sum_i(di) + pairs.sum_j(dj)
    kappa[~ok] = 0.0
    return kappa


def other_phase_fraction(pairs, W, cross, V):
    """c_i = sum_{j other colour} W_ij V_j: the other phase's share of i's kernel (1/2 on a flat interface)."""
    Wc = np.where(cross, W, 0.0)
    return pairs.sum_i(Wc * pairs.gather_j(V)) + pairs.sum_j(Wc * pairs.gather_i(V))


def interface_distance(frac, h):
    """Distance from a particle to the C = 1/2 level estimated from its other-phase fraction `frac`.

    For a flat interface and the Gaussian kernel exp(-q^2), frac(d) = erfc(d/h)/2, so d = h erfcinv(2 frac).
    """
    return h * erfcinv(np.clip(2.0 * frac, 1e-12, 1.0))


def curvature_at_interface(kappa, dist):
    """Deviation D8: refer the particle curvature (Eq. 13) to the interface it represents.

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
