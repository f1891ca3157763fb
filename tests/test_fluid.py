import numpy as np
from hypothesis import given, settings, strategies as hs

from refsph import fluid
from refsph.kernel import kernel_pair_values
from refsph.neighbours import PairIndex, find_pairs


def random_state(seed, n=120, h=1.0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 8 * h, (n, 2))
    pl = find_pairs(x, 3 * h)
    pi = PairIndex(pl.i, pl.j, n)
    rx, ry = x[pl.i, 0] - x[pl.j, 0], x[pl.i, 1] - x[pl.j, 1]
    r2 = rx * rx + ry * ry
    W, F = kernel_pair_values(r2, h)
    nd = fluid.number_density(pi, W, 1 / np.pi)
    V = 1 / nd
    P = rng.uniform(-50, 500, n)
    u = rng.normal(size=(n, 2))
    mu = rng.choice([1e-3, 1e-4], n)
    return pi, rx, ry, r2, W, F, V, P, u, fluid.harmonic_mean_viscosity(mu[pl.i], mu[pl.j]), rng


@settings(max_examples=25, deadline=None)
@given(hs.integers(0, 10_000))
def test_pressure_and_viscous_forces_conserve_momentum(seed):
    pi, rx, ry, r2, W, F, V, P, u, muij, _ = random_state(seed)
    gx, gy = fluid.pressure_pair_forces(pi, F, rx, ry, P * V * V)
    f = fluid.scatter_pair_forces(pi, gx, gy)
    scale = np.abs(f).sum()
    assert scale > 0
    assert np.all(np.abs(f.sum(axis=0)) < 1e-12 * scale)
    dux, duy = fluid.pair_velocity_difference(pi, u)
    vx, vy = fluid.viscous_pair_forces(pi, F, r2, muij, V * V, dux, duy, 0.01)
    fv = fluid.scatter_pair_forces(pi, vx, vy)
    sv = np.abs(fv).sum()
    assert sv > 0 and np.all(np.abs(fv.sum(axis=0)) < 1e-12 * sv)
    # angular momentum: the pressure pair force is central (r_ij x g_ij = 0 per pair)
    tz = rx * gy - ry * gx
    assert np.max(np.abs(tz)) <= 1e-12 * np.max(np.hypot(rx, ry) * np.hypot(gx, gy))


@settings(max_examples=25, deadline=None)
@given(hs.integers(0, 10_000))
def test_viscous_term_never_raises_kinetic_energy(seed):
    pi, rx, ry, r2, W, F, V, P, u, muij, _ = random_state(seed)
    dux, duy = fluid.pair_velocity_difference(pi, u)
    vx, vy = fluid.viscous_pair_forces(pi, F, r2, muij, V * V, dux, duy, 0.01)
    fv = fluid.scatter_pair_forces(pi, vx, vy)
    power = np.sum(fv * u)        # dKE/dt from the viscous force
    assert power < 0


def test_viscous_force_opposes_relative_velocity():
    pi = PairIndex(np.array([0]), np.array([1]), 2)
    W, F = kernel_pair_values(np.array([1.0]), 1.0)
    vx, vy = fluid.viscous_pair_forces(pi, F, np.array([1.0]), np.array([1e-3]), np.ones(2), np.array([2.0]),
                                       np.array([0.0]), 0.01)
    assert vx[0] < 0 and vy[0] == 0


def test_eos_round_trip_and_reference():
    rho0, c, gamma, pb = 1000.18, 10.0, 7.0, 1428.0
    rho = np.linspace(990, 1010, 21)
    P = fluid.equation_of_state(rho, rho0, c, gamma, pb)
    assert np.allclose(fluid.density_from_pressure(P, rho0, c, gamma, pb), rho, rtol=1e-13)
    assert fluid.equation_of_state(rho0, rho0, c, gamma, pb) == pb
    # hand value: B ((1.01)^7 - 1) + P_b
    B = c * c * rho0 / gamma
    assert np.isclose(fluid.equation_of_state(1.01 * rho0, rho0, c, gamma, pb), B * (1.01 ** 7 - 1) + pb)


def test_summation_density_on_lattice_equals_reference():
    from refsph.kernel import lattice_kernel_sum, kernel
    dx = 1e-4
    g = (np.arange(30) + 0.5) * dx
    X, Y = np.meshgrid(g, g)
    x = np.stack([X.ravel(), Y.ravel()], 1)
    pl = find_pairs(x, 3 * dx, boxsize=(30 * dx, 30 * dx))
    pi = PairIndex(pl.i, pl.j, len(x))
    d = x[pl.i] - x[pl.j] + 0
    d -= 30 * dx * np.round(d / (30 * dx))
    W, F = kernel_pair_values((d ** 2).sum(1), dx)
    nd = fluid.number_density(pi, W, float(kernel(0.0, dx)))
    rho = fluid.summation_density(1000 * dx * dx, nd)
    rho0 = fluid.reference_density(1000.0, dx, lattice_kernel_sum(dx, dx))
    assert np.allclose(rho, rho0, rtol=1e-12)


def test_pair_index_fast_matches_bincount(rng):
    n = 50
    i = np.sort(rng.integers(0, n - 1, 400))
    j = i + 1 + rng.integers(0, 3, 400)
    j = np.minimum(j, n - 1)
    keep = i < j
    i, j = i[keep], j[keep]
    w = rng.normal(size=len(i))
    a, b = PairIndex(i, j, n, fast=True), PairIndex(i, j, n)
    assert np.allclose(a.sum_sym(w), np.bincount(i, w, n) + np.bincount(j, w, n))
    assert np.allclose(a.sum_antisym(w), b.sum_antisym(w))
    v = rng.normal(size=n)
    assert np.array_equal(a.gather_i(v), v[i]) and np.array_equal(a.gather_j(v), v[j])
