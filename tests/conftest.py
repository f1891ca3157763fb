import numpy as np
import pytest

from refsph import GAS, LIQUID
from refsph.kernel import kernel, kernel_pair_values, SUPPORT
from refsph.neighbours import PairIndex, find_pairs
from refsph import fluid, surface_tension as st


def ring_disk(R_dx: float, dx: float = 1e-4, outer_dx: float = 12.0):
    """Particles on concentric rings of spacing dx (about 2 pi r/dx per ring); liquid inside radius R.
    The interface lies halfway between two rings, so the drop is a relaxed-like disk, not a staircase."""
    pts, ph = [], []
    R = R_dx * dx
    k = 0
    radii = (np.arange(0, int(R_dx + outer_dx)) + 0.5) * dx
    for r in radii:
        m = max(1, int(round(2 * np.pi * r / dx)))
        a = (np.arange(m) + 0.5 * (k % 2)) * 2 * np.pi / m
        pts.append(np.stack([r * np.cos(a), r * np.sin(a)], 1))
        ph.append(np.full(m, LIQUID if r < R else GAS, np.int8))
        k += 1
    return np.concatenate(pts), np.concatenate(ph), R


def surface_fields(x, phase, h, rho_l=1000.0, rho_g=1.0, correction=False, scheme="paper"):
    """Stages of Eqs. 6 and 9-14 on a given particle state (no walls), composed from the public functions."""
    n = len(x)
    pl = find_pairs(x, SUPPORT * h)
    pi = PairIndex(pl.i, pl.j, n)
    rx = x[pl.i, 0] - x[pl.j, 0]
    ry = x[pl.i, 1] - x[pl.j, 1]
    r2 = rx * rx + ry * ry
    W, F = kernel_pair_values(r2, h)
    nd = fluid.number_density(pi, W, float(kernel(0.0, h)))
    dx = h
    mass = np.where(phase == LIQUID, rho_l, rho_g) * dx * dx
    rho = fluid.summation_density(mass, nd)
    V = 1.0 / nd
    cross = st.colour_pairs(pi, W, phase)
    cp = pi.subset(cross)
    gradC = st.colour_gradient(cp, F[cross], rx[cross], ry[cross], rho, V)
    has = st.interface_particles(pi, cross)
    normals, mag = st.unit_normals(gradC, has)
    use = pi.gather_i(has) & pi.gather_j(has) & (W > 0)
    if scheme == "paper":
        kappa = st.curvature(pi.subset(use), F[use], rx[use], ry[use], r2[use], normals, has, phase, V)
    else:
        kappa = st.curvature_renormalised(pi.subset(use), F[use], rx[use], ry[use], normals, has, phase, V)
    if correction:
        frac = st.other_phase_fraction(pi, W, cross, V)
        kappa = st.curvature_at_interface(kappa, st.interface_distance(frac, h))
    fS = st.surface_tension_force(kappa, gradC, 0.072, has)
    return dict(gradC=gradC, has=has, normals=normals, kappa=kappa, fS=fS, rho=rho, V=V, nd=nd, mag=mag)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
