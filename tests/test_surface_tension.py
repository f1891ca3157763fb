import numpy as np
import pytest

from refsph import GAS, LIQUID
from conftest import ring_disk, surface_fields


def lattice(n, dx=1e-4):
    g = (np.arange(n) + 0.5) * dx
    X, Y = np.meshgrid(g, g)
    return np.stack([X.ravel(), Y.ravel()], 1)


def test_colour_gradient_zero_in_single_phase_bulk():
    x = lattice(20)
    phase = np.full(len(x), LIQUID, np.int8)
    f = surface_fields(x, phase, 1e-4)
    assert not f["has"].any()
    assert np.all(f["gradC"] == 0) and np.all(f["fS"] == 0)


@pytest.mark.parametrize("ratio", [1.0, 1000.0])
def test_colour_gradient_points_out_of_own_phase(ratio):
    dx = 1e-4
    x = lattice(24, dx)
    phase = np.where(x[:, 1] < 12 * dx, LIQUID, GAS).astype(np.int8)   # liquid below, gas above
    f = surface_fields(x, phase, dx, rho_l=1000.0, rho_g=1000.0 / ratio)
    mid = (x[:, 0] > 6 * dx) & (x[:, 0] < 18 * dx)          # away from the open lattice edges
    liq = mid & f["has"] & (phase == LIQUID)
    gas = mid & f["has"] & (phase == GAS)
    assert liq.sum() > 20 and gas.sum() > 20
    assert np.all(f["gradC"][liq, 1] > 0)            # liquid normals point up, into the gas
    assert np.all(f["gradC"][gas, 1] < 0)            # gas normals point down, into the liquid
    assert np.allclose(f["normals"][liq | gas, 0], 0, atol=1e-9)
    # magnitude scales with rho_i/(rho_i + rho_j): the liquid side carries ratio/(1+ratio)
    gl = np.abs(f["gradC"][liq, 1]).max()
    gg = np.abs(f["gradC"][gas, 1]).max()
    assert np.isclose(gl / gg, ratio, rtol=0.02)
    # flat interface: zero curvature
    assert np.all(np.abs(f["kappa"][liq | gas]) < 1e-6 / dx)


def weighted_curvature(f, phase, ph):
    """|gradC| V weighted mean curvature of one phase: the weight the force (Eq. 9) gives each particle."""
    m = f["has"] & (phase == ph)
    w = f["mag"][m] * f["V"][m]
    return np.sum(f["kappa"][m] * w) / np.sum(w)


@pytest.mark.parametrize("ratio", [1.0, 1000.0])
def test_disk_curvature_both_phases(ratio):
    dx = 1e-4
    x, phase, R = ring_disk(20, dx)
    f = surface_fields(x, phase, dx, rho_g=1000.0 / ratio)
    kl = weighted_curvature(f, phase, LIQUID) * R
    kg = weighted_curvature(f, phase, GAS) * R
    assert 0.9 < kl < 1.1, kl                      # Eq. 13: kappa = +div n > 0 on the liquid
    assert -1.1 < kg < -0.9, kg                    # and < 0 on the gas
    assert np.all(f["kappa"][f["has"] & (phase == LIQUID)] > 0)
    assert np.all(f["kappa"][f["has"] & (phase == GAS)] < 0)


@pytest.mark.parametrize("R_dx", [10, 20, 40])
def test_renormalised_curvature_at_interface_is_accurate(R_dx):
    """Deviations D8 + D9 together: weighted curvature within 0.25/(R/dx) of +-1/R on both phases."""
    dx = 1e-4
    x, phase, R = ring_disk(R_dx, dx)
    f = surface_fields(x, phase, dx, correction=True, scheme="renormalised")
    tol = 0.25 / R_dx                              # the error falls with resolution
    assert abs(weighted_curvature(f, phase, LIQUID) * R - 1) < tol
    assert abs(weighted_curvature(f, phase, GAS) * R + 1) < tol
    p = surface_fields(x, phase, dx)               # the paper's Eq. 13 is biased by several per cent
    assert weighted_curvature(p, phase, LIQUID) * R - 1 > 0.05


def test_renormalised_equals_eq13_for_isotropic_neighbours():
    """Interior of a full lattice (isotropic M): the tensor form reduces to Eq. 13."""
    from refsph.neighbours import PairIndex, find_pairs
    from refsph.kernel import kernel_pair_values
    from refsph import surface_tension as st
    dx = 1.0
    x = lattice(15, dx)
    pl = find_pairs(x, 3 * dx)
    pi = PairIndex(pl.i, pl.j, len(x))
    rx, ry = x[pl.i, 0] - x[pl.j, 0], x[pl.i, 1] - x[pl.j, 1]
    W, F = kernel_pair_values(rx * rx + ry * ry, dx)
    c = x - 7.3
    normals = c / np.linalg.norm(c, axis=1)[:, None]   # a radial field, div = 1/r
    has = np.ones(len(x), bool)
    col = np.ones(len(x), np.int8)
    V = np.ones(len(x))
    k0 = st.curvature(pi, F, rx, ry, rx * rx + ry * ry, normals, has, col, V)
    k1 = st.curvature_renormalised(pi, F, rx, ry, normals, has, col, V)
    inner = np.all(np.abs(x - 7.5) < 3, axis=1) & (np.linalg.norm(c, axis=1) > 1.5)
    assert inner.sum() > 10
    assert np.allclose(k0[inner], k1[inner], rtol=2e-3)


@pytest.mark.parametrize("ratio", [1.0, 1000.0])
def test_surface_tension_points_to_disk_centre(ratio):
    dx = 1e-4
    x, phase, R = ring_disk(20, dx)
    f = surface_fields(x, phase, dx, rho_g=1000.0 / ratio)
    r = np.hypot(x[:, 0], x[:, 1])
    band = f["has"] & (np.abs(r - R) < 2.5 * dx)
    radial = np.einsum("ij,ij->i", f["fS"][band], x[band]) / r[band]
    assert band.sum() > 100
    assert np.all(radial < 0)
    # integrated force per unit length of interface ~ sigma/R (Laplace): sum f V over the band / (2 pi R)
    tot = -np.sum(np.einsum("ij,ij->i", f["fS"][f["has"]], x[f["has"]]) / r[f["has"]] * f["V"][f["has"]])
    assert 0.9 < tot / (2 * np.pi * R) / (0.072 / R) < 1.2


def test_no_threshold_gas_carries_normals_at_1000():
    dx = 1e-4
    x, phase, R = ring_disk(10, dx)
    f = surface_fields(x, phase, dx, rho_g=1.0)
    gas = f["has"] & (phase == GAS)
    assert gas.sum() > 50                         # gas particles keep their normals at 1000:1
    assert np.all(np.linalg.norm(f["normals"][gas], axis=1) > 0.999)


def _lattice_pairs(x, L, h):
    from refsph.kernel import kernel, kernel_pair_values
    from refsph.neighbours import PairIndex, find_pairs
    L = np.broadcast_to(np.asarray(L, dtype=np.float64), (2,))
    pl = find_pairs(x, 3 * h, boxsize=L)
    r = x[pl.i] - x[pl.j]
    r -= L * np.round(r / L)
    W, F = kernel_pair_values((r ** 2).sum(1), h)
    pi = PairIndex(pl.i, pl.j, len(x))
    nd = pi.sum_sym(W) + kernel(np.zeros(1), h)[0]
    return pi, F, r[:, 0], r[:, 1], 1.0 / nd


def test_gradient_correction_matrix_is_the_identity_on_a_lattice_and_sees_a_gap():
    """L_i = sum_j V_j r_ji (x) grad W_ij (the tensor of the renormalised curvature, D9) is the lattice's
    second-moment sum (0.99754 I at h = dx: the aliasing error of r^2 F, 10x that of sum W), and its normal part
    drops next to a gap."""
    from refsph.surface_tension import gradient_correction_matrix
    dx, n = 1e-4, 30
    x = lattice(n, dx)
    pi, F, rx, ry, V = _lattice_pairs(x, n * dx, dx)
    Lm = gradient_correction_matrix(pi, F, rx, ry, V)
    assert np.allclose(Lm[:, 0, 0], Lm[:, 1, 1], rtol=1e-12)
    assert np.allclose(Lm[:, 0, 0], 1.0, atol=3e-3) and np.allclose(Lm[:, 0, 1], 0.0, atol=1e-12)
    # open a gap of 0.3 dx: shift the upper half of the lattice up (the box grows by 0.3 dx in y)
    y = x.copy()
    y[y[:, 1] > 0.5 * n * dx, 1] += 0.3 * dx
    pi, F, rx, ry, V = _lattice_pairs(y, [n * dx, n * dx + 0.3 * dx], dx)
    Lg = gradient_correction_matrix(pi, F, rx, ry, V)
    edge = np.abs(y[:, 1] - 0.5 * n * dx) < dx           # the row just below the gap
    assert np.all(Lg[edge, 1, 1] < Lg[edge, 0, 0] - 0.02)


@pytest.mark.parametrize("scene_name", ["square-drop", "sessile"])
def test_band_index_space_equals_the_full_index_computation(scene_name):
    """The interface stages (refsph.pipeline) run Eqs. 9-14 in the band's own index space (band-sized arrays) and spreads
    the results back.  The same stage functions over the band pairs in the full index space (n-sized arrays)
    give the same arrays to the last bit, and zero off the band."""
    from refsph.scenes import builtin_scene
    from refsph.simulation import Simulation
    from refsph.surface_tension import (colour_gradient, colour_pairs, curvature_at_interface,
                                        curvature_renormalised, interface_distance, interface_particles,
                                        other_phase_fraction, surface_tension_force, unit_normals)
    from refsph.neighbours import PairIndex
    sc = builtin_scene(scene_name).replace(nx=40, box_x=4e-3, box_y=2e-3 if scene_name == "sessile" else 4e-3,
                                           lump_x=1.6e-3, lump_y=0.8e-3 if scene_name == "sessile" else 1.6e-3)
    assert sc.numerics.curvature == "renormalised" and sc.numerics.interface_curvature
    sim = Simulation(sc)
    for _ in range(20):
        sim.step()
    ev = sim.evaluate(sim.x, sim.u)
    pg, bp, n = ev.pairs, sim.band_pairs, sim.n
    gi, gj = pg.index.i[bp], pg.index.j[bp]
    rx, ry, r2, W, F = pg.rx[bp], pg.ry[bp], pg.r2[bp], pg.W[bp], pg.F[bp]
    if sim.contact_on:
        di, dj, *geo = sim.dd_pairs
        gi, gj = np.concatenate([gi, di]), np.concatenate([gj, dj])
        rx, ry, r2, W, F = (np.concatenate([a, b]) for a, b in zip((rx, ry, r2, W, F), geo))
    bi = PairIndex(gi, gj, n)
    col = sim.colour
    cross = colour_pairs(bi, W, col)
    gradC = colour_gradient(bi.subset(cross), F[cross], rx[cross], ry[cross], ev.density, ev.volume)
    has = interface_particles(bi, cross)
    normals, _ = unit_normals(gradC, has)
    use = bi.gather_i(has) & bi.gather_j(has) & (W > 0)
    kappa = curvature_renormalised(bi.subset(use), F[use], rx[use], ry[use], normals, has, col, ev.volume)
    assert np.array_equal(kappa, ev.curvature_raw)
    kappa = curvature_at_interface(kappa, interface_distance(other_phase_fraction(bi, W, cross, ev.volume), sim.h))
    fs = surface_tension_force(kappa, gradC, sc.sigma, has)
    fs[sim.nf:] = 0.0
    for name, full, band in (("grad_c", gradC, ev.grad_c), ("has_normal", has, ev.has_normal),
                             ("normals", normals, ev.normals), ("f_tension", fs, ev.out["surface_tension"]["f_tension"])):
        assert np.array_equal(full, band), name
    assert np.array_equal(kappa, ev.curvature)
    off = np.ones(n, bool)
    off[sim.band_nodes] = False
    assert off.any() and has.sum() > 20 and not np.any(ev.grad_c[off]) and not np.any(ev.curvature[off])
