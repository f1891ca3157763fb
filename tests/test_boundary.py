"""Boundary particles (Dilts 2000) and triple contact points (paper section 3.3, method notes section 6)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from refsph import GAS, LIQUID, WALL
from refsph.neighbours import find_pairs
from refsph.contact.boundary import (
    CONTACT_DTYPE, LEFT, RIGHT, contact_points_flat, dilts_boundary, first_layer_interface,
    lowest_interface_particles, split_wrapping_arcs,
)

DX = 1e-4
H = DX


def floor_scene(liquid_fn, nx, ny, layers=3, x0=0.0):
    """Lattice cells (k + 1/2) dx of [x0, x0 + nx dx] x [0, ny dx] (gas, liquid where liquid_fn) on top of
    `layers` rows of floor dummies (y < 0).  The floor surface is y = 0."""
    gx = x0 + (np.arange(nx) + 0.5) * DX
    gy = (np.arange(-layers, ny) + 0.5) * DX
    X, Y = np.meshgrid(gx, gy)
    x = np.stack([X.ravel(), Y.ravel()], 1)
    ph = np.full(len(x), GAS, np.int8)
    ph[liquid_fn(x) & (x[:, 1] > 0)] = LIQUID
    ph[x[:, 1] < 0] = WALL
    return x, ph


def cap_fn(xc, R, theta_deg):
    yc = -R * np.cos(np.radians(theta_deg))
    return lambda p: (p[:, 0] - xc) ** 2 + (p[:, 1] - yc) ** 2 < R * R


def first_row_chord_ends(xc, R, theta_deg):
    """Where the cap circle crosses the first lattice row y = dx/2: l is the last liquid cell centre before
    it and g the next one, so p' = (x_l + x_g)/2 lies within dx/2 of it."""
    yc = -R * np.cos(np.radians(theta_deg))
    half = np.sqrt(R * R - (0.5 * DX - yc) ** 2)
    return np.array([xc - half, xc + half])


def both_boundaries(x, ph, radius=1.5 * H, pair_radius=3 * H, wall="half-plane"):
    """Dilts boundary flags of the liquid and the gas; wall="dummies": cover = same phase | dummies (method
    notes section 6); wall="half-plane": cover = same phase, the floor y = 0 covers beyond its surface."""
    pl = find_pairs(x, pair_radius)
    liq, gas, dummy = ph == LIQUID, ph == GAS, ph == WALL
    if wall == "dummies":
        bl = dilts_boundary(x, liq, liq | dummy, radius, pl.i, pl.j)
        bg = dilts_boundary(x, gas, gas | dummy, radius, pl.i, pl.j)
    else:
        bl = dilts_boundary(x, liq, liq, radius, pl.i, pl.j, wall_distance=x[:, 1])
        bg = dilts_boundary(x, gas, gas, radius, pl.i, pl.j, wall_distance=x[:, 1], wall_normal=(0.0, 1.0))
    return bl, bg, pl


def probe_boundary(x, interest, cover, radius, eps=1e-6):
    """Independent exact check: the uncovered part of i's circle, if any, starts at the end of some arc, so
    i is a boundary particle iff a direction just past an arc end (phi + alpha + eps) is covered by no
    neighbour, using the point test s . (x_j - x_i) > d^2/(2r) (method notes section 6)."""
    out = np.zeros(len(x), bool)
    for i in np.nonzero(interest)[0]:
        d = x[cover] - x[i]
        dd = np.einsum("ij,ij->i", d, d)
        ok = (dd > 0) & (dd < 4 * radius * radius)
        d, dd = d[ok], dd[ok]
        if len(d) == 0:
            out[i] = True
            continue
        ends = np.arctan2(d[:, 1], d[:, 0]) + np.arccos(np.sqrt(dd) / (2 * radius)) + eps
        s = np.stack([np.cos(ends), np.sin(ends)], 1)
        out[i] = not ((s @ d.T) > dd / (2 * radius)).any(axis=1).all()
    return out


# ---------------------------------------------------------------- Dilts test itself

def test_split_wrapping_arcs():
    o, a, b = split_wrapping_arcs(np.array([0, 1]), np.array([6.0, 1.0]), np.array([7.0, 2.0]))
    assert np.array_equal(o, [0, 1, 0])
    assert np.allclose(a, [6.0, 1.0, 0.0]) and np.allclose(b, [2 * np.pi, 2.0, 7.0 - 2 * np.pi])


def test_dilts_trivial_cases():
    # an isolated particle and a pair are boundary particles; no particle of interest -> all False
    x = np.array([[0.0, 0.0], [DX, 0.0], [10 * DX, 0.0]])
    pl = find_pairs(x, 3 * H)
    allm = np.ones(3, bool)
    assert dilts_boundary(x, allm, allm, 1.5 * H, pl.i, pl.j).all()
    assert not dilts_boundary(x, np.zeros(3, bool), allm, 1.5 * H, pl.i, pl.j).any()
    # empty pair list
    e = np.zeros(0, np.intp)
    assert dilts_boundary(x, allm, allm, 1.5 * H, e, e).all()


def test_dilts_periodic_lattice_has_no_boundary():
    """A periodic lattice is all interior: needs both pair directions and the image shifts."""
    n = 12
    g = (np.arange(n) + 0.5) * DX
    X, Y = np.meshgrid(g, g)
    x = np.stack([X.ravel(), Y.ravel()], 1)
    L = n * DX
    pl = find_pairs(x, 3 * H, boxsize=(L, L))
    shift = np.zeros((len(pl.i), 2))
    shift[pl.shifted] = pl.shift
    m = np.ones(len(x), bool)
    assert not dilts_boundary(x, m, m, 1.5 * H, pl.i, pl.j, shift).any()
    # without the shifts the box edges are open: exactly the outer ring of the lattice is boundary
    b = dilts_boundary(x, m, m, 1.5 * H, pl.i, pl.j)
    k = np.round(x / DX - 0.5).astype(int)
    ring = (k == 0).any(1) | (k == n - 1).any(1)
    assert np.array_equal(b, ring)


@pytest.mark.parametrize("wall", ["dummies", "half-plane"])
def test_dilts_block_on_floor_marks_exactly_the_outer_layer(wall):
    """Liquid block 16 x 6 on a floor: the liquid boundary is the top row and the two side columns (the
    bottom row is covered by the wall; the right column's gap straddles phi = 0, i.e. the split arcs)."""
    x, ph = floor_scene(lambda p: (p[:, 0] > 12 * DX) & (p[:, 0] < 28 * DX) & (p[:, 1] < 6 * DX), 40, 20)
    bl, bg, _ = both_boundaries(x, ph, wall=wall)
    k = np.round(x / DX - 0.5).astype(int)
    liq = ph == LIQUID
    expect_l = liq & ((k[:, 1] == 5) | (k[:, 0] == 12) | (k[:, 0] == 27))
    assert np.array_equal(bl, expect_l)
    # gas: the axis-adjacent ring around the block, plus the open edges of the gas domain
    ring = (~liq) & (ph == GAS) & (
        ((k[:, 1] == 6) & (k[:, 0] >= 12) & (k[:, 0] <= 27))
        | (((k[:, 0] == 11) | (k[:, 0] == 28)) & (k[:, 1] <= 5)))
    edges = (ph == GAS) & ((k[:, 0] == 0) | (k[:, 0] == 39) | (k[:, 1] == 19))
    assert np.array_equal(bg, ring | edges)


@pytest.mark.parametrize("radius_h, pair_h", [(1.5, 3.0), (3.0, 6.0)])
def test_dilts_radius_option_same_outer_layer_on_a_lattice(radius_h, pair_h):
    """Paper's r = 3h (with a 6h list) and the default 1.5h select the same outermost layer of a block
    (half-plane wall).  With whole dummy circles at r = 3h the dummies also cover the two lowest cells of
    each side column: the over-covering of wall corners grows with r."""
    x, ph = floor_scene(lambda p: (p[:, 0] > 10 * DX) & (p[:, 0] < 30 * DX) & (p[:, 1] < 8 * DX), 40, 20)
    bl, _, _ = both_boundaries(x, ph, radius_h * H, pair_h * H)
    k = np.round(x / DX - 0.5).astype(int)
    expect = (ph == LIQUID) & ((k[:, 1] == 7) | (k[:, 0] == 10) | (k[:, 0] == 29))
    assert np.array_equal(bl, expect)
    bd, _, _ = both_boundaries(x, ph, radius_h * H, pair_h * H, wall="dummies")
    lost = expect & (k[:, 1] <= 1) & ((k[:, 0] == 10) | (k[:, 0] == 29))
    assert np.array_equal(bd, expect & ~lost) if radius_h == 3.0 else np.array_equal(bd, expect)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), radius_h=st.sampled_from([1.0, 1.5, 3.0]))
def test_dilts_matches_brute_force_point_test(seed, radius_h):
    """Random cloud (density ~1/dx^2, some holes): the vectorised arc union equals the arc-end probe."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 12 * DX, (150, 2))
    interest = rng.random(150) < 0.7
    cover = interest | (rng.random(150) < 0.5)
    r = radius_h * H
    pl = find_pairs(x, 2 * r)
    b = dilts_boundary(x, interest, cover, r, pl.i, pl.j)
    assert np.array_equal(b, probe_boundary(x, interest, cover, r))


# ---------------------------------------------------------------- first-layer rule, l and g, p'

def test_first_layer_interface_on_block():
    """With other-phase neighbours within 1.5h, the first-layer interface of a block is exactly the two
    liquid corner cells and the two gas cells next to them."""
    x, ph = floor_scene(lambda p: (p[:, 0] > 12 * DX) & (p[:, 0] < 28 * DX) & (p[:, 1] < 6 * DX), 40, 20)
    pl = find_pairs(x, 3 * H)
    fl = first_layer_interface(x, ph, pl.i, pl.j, DX, y_wall=0.0, radius=1.5 * H)
    got = sorted(map(tuple, np.round(x[fl] / DX - 0.5).astype(int).tolist()))
    assert got == [(11, 0), (12, 0), (27, 0), (28, 0)]
    # the default (every pair of the list, here 2.5h) is the wider colour band: 2 cells per phase and side
    pl = find_pairs(x, 2.5 * H)
    wide = first_layer_interface(x, ph, pl.i, pl.j, DX, wall_distance=x[:, 1])
    got = sorted(map(tuple, np.round(x[wide] / DX - 0.5).astype(int).tolist()))
    assert got == [(10, 0), (11, 0), (12, 0), (13, 0), (26, 0), (27, 0), (28, 0), (29, 0)]


def contact_rows(x, ph, is_interface):
    cp = contact_points_flat(x, ph, is_interface, 0.0, DX)
    assert cp.dtype == CONTACT_DTYPE
    return cp


def check_same_l_g(x, ph):
    """Dilts (1.5h, half-plane wall) and the first-layer rule give identical contact points; returns them."""
    bl, bg, pl = both_boundaries(x, ph)
    fl = first_layer_interface(x, ph, pl.i, pl.j, DX, y_wall=0.0)
    a, b = contact_rows(x, ph, bl | bg), contact_rows(x, ph, fl)
    assert len(a) == len(b) > 0
    assert np.array_equal(a["l"], b["l"]) and np.array_equal(a["g"], b["g"])
    assert np.array_equal(a["side"], b["side"]) and np.allclose(a["p_wall"], b["p_wall"])
    assert (a["l"] >= 0).all() and (a["g"] >= 0).all()
    assert (ph[a["l"]] == LIQUID).all() and (ph[a["g"]] == GAS).all()
    return a


def test_block_contact_points_geometry_and_agreement():
    x, ph = floor_scene(lambda p: (p[:, 0] > 12 * DX) & (p[:, 0] < 28 * DX) & (p[:, 1] < 6 * DX), 40, 20)
    cp = check_same_l_g(x, ph)
    assert list(cp["side"]) == [LEFT, RIGHT] and list(cp["drop"]) == [0, 0]
    assert np.allclose(x[cp["l"]], [[12.5 * DX, 0.5 * DX], [27.5 * DX, 0.5 * DX]])
    assert np.allclose(x[cp["g"]], [[11.5 * DX, 0.5 * DX], [28.5 * DX, 0.5 * DX]])
    assert np.allclose(cp["p"], [[12 * DX, 0.5 * DX], [28 * DX, 0.5 * DX]])
    assert np.allclose(cp["p_wall"], [[12 * DX, 0.0], [28 * DX, 0.0]])


@pytest.mark.parametrize("theta", [40.0, 60.0, 90.0, 120.0, 150.0])
@pytest.mark.parametrize("x_off", [0.0, 0.37])
def test_lattice_cap_contact_points(theta, x_off):
    """A circular cap (R = 20 dx) sampled on the lattice: both rules agree, p' lies within dx/2 of the
    circle's crossing of the first row and within one dx of the exact contact points xc -+ R sin(theta)."""
    R, xc = 20 * DX, (30 + x_off) * DX
    x, ph = floor_scene(cap_fn(xc, R, theta), 60, 45)
    cp = check_same_l_g(x, ph)
    assert list(cp["side"]) == [LEFT, RIGHT]
    half = R * np.sin(np.radians(theta))
    assert np.allclose(cp["p_wall"][:, 0], [xc - half, xc + half], atol=1.0 * DX)
    assert np.all(np.abs(cp["p_wall"][:, 0] - first_row_chord_ends(xc, R, theta)) <= 0.5 * DX * (1 + 1e-9))
    assert np.allclose(cp["p_wall"][:, 1], 0.0)
    # l is in the first layer and g next to it, on the gas side
    assert np.allclose(x[cp["l"], 1], 0.5 * DX) and np.allclose(x[cp["g"], 1], 0.5 * DX)
    assert np.all(cp["side"] * (x[cp["g"], 0] - x[cp["l"], 0]) > 0)


@pytest.mark.parametrize("theta, phase_at_corner", [(60.0, GAS), (150.0, LIQUID)])
def test_dummy_circles_over_cover_the_contact_corner(theta, phase_at_corner):
    """Why the half-plane wall: with whole dummy circles as cover (method notes section 6), the first-layer
    cell of the contact corner that faces the other phase is covered (g below 90 degrees: by the gas cell
    diagonally above-left and the dummy below-left; l under an overhang above 90: likewise), so Dilts with
    dummies does not flag it and l/g drift to the second layer or to far-away particles."""
    R, xc = 20 * DX, 30 * DX
    x, ph = floor_scene(cap_fn(xc, R, theta), 60, 45)
    fl_pairs = find_pairs(x, 3 * H)
    fl = first_layer_interface(x, ph, fl_pairs.i, fl_pairs.j, DX, y_wall=0.0)
    ref = contact_rows(x, ph, fl)[1]                       # right contact point
    corner = ref["g"] if phase_at_corner == GAS else ref["l"]
    bl, bg, _ = both_boundaries(x, ph, wall="dummies")
    hl, hg, _ = both_boundaries(x, ph)
    assert not (bl | bg)[corner] and (hl | hg)[corner]
    dummies = contact_rows(x, ph, bl | bg)[1]
    assert (dummies["l"], dummies["g"]) != (ref["l"], ref["g"])


def test_two_drops():
    """Two caps (60 and 120 degrees) on one floor: four contact points, ordered left to right, per drop."""
    fa, fb = cap_fn(20 * DX, 12 * DX, 60.0), cap_fn(55 * DX, 8 * DX, 120.0)
    x, ph = floor_scene(lambda p: fa(p) | fb(p), 75, 25)
    cp = check_same_l_g(x, ph)
    assert list(cp["side"]) == [LEFT, RIGHT, LEFT, RIGHT] and list(cp["drop"]) == [0, 0, 1, 1]
    exact = [20 - 12 * np.sin(np.pi / 3), 20 + 12 * np.sin(np.pi / 3), 55 - 8 * np.sin(2 * np.pi / 3),
             55 + 8 * np.sin(2 * np.pi / 3)]
    assert np.allclose(cp["p_wall"][:, 0] / DX, exact, atol=1.0)
    assert np.all(np.diff(cp["p_wall"][:, 0]) > 0)


def test_no_liquid_on_the_wall_gives_no_contact_points():
    x, ph = floor_scene(lambda p: (p[:, 0] - 20 * DX) ** 2 + (p[:, 1] - 10 * DX) ** 2 < (5 * DX) ** 2, 40, 20)
    fl = np.ones(len(x), bool)
    assert len(contact_points_flat(x, ph, fl, 0.0, DX)) == 0


def test_lowest_interface_particles_widen_and_any_wall():
    """A vertical wall x = 0 (wall distance = x, along-wall = y): a liquid column 5 cells wide and 7 high
    against it.  Its top contact point has the liquid on the low along-wall side (side +1).  With the
    first column's interface flags cleared, the search widens to the second column (< 2.5 dx)."""
    g = (np.arange(20) + 0.5) * DX
    X, Y = np.meshgrid(g, g)
    x = np.stack([X.ravel(), Y.ravel()], 1)
    ph = np.where((x[:, 0] < 5 * DX) & (x[:, 1] < 7 * DX), LIQUID, GAS).astype(np.int8)
    pl = find_pairs(x, 3 * H)
    fl = first_layer_interface(x, ph, pl.i, pl.j, DX, wall_distance=x[:, 0], radius=1.5 * H)
    l, g_ = lowest_interface_particles(x, ph, fl, x[:, 0], x[:, 1], DX, RIGHT)
    assert np.allclose(x[l], [0.5 * DX, 6.5 * DX]) and np.allclose(x[g_], [0.5 * DX, 7.5 * DX])
    first_col = x[:, 0] < DX
    l2, g2 = lowest_interface_particles(x, ph, fl | ~first_col, x[:, 0], x[:, 1], DX, RIGHT,
                                        candidates=~first_col)
    assert np.allclose(x[l2], [1.5 * DX, 6.5 * DX]) and np.allclose(x[g2], [1.5 * DX, 7.5 * DX])
    # no liquid interface particle near the wall at all -> (-1, -1)
    assert lowest_interface_particles(x, ph, np.zeros(len(x), bool), x[:, 0], x[:, 1], DX, RIGHT) == (-1, -1)


@settings(max_examples=25, deadline=None)
@given(theta=st.floats(25.0, 155.0), x_off=st.floats(0.0, 1.0), R_dx=st.floats(15.0, 25.0))
def test_rules_agree_over_a_sweep_of_lattice_caps(theta, x_off, R_dx):
    R, xc = R_dx * DX, (30 + x_off) * DX
    x, ph = floor_scene(cap_fn(xc, R, theta), 60, 30)
    cp = check_same_l_g(x, ph)
    assert np.all(np.abs(cp["p_wall"][:, 0] - first_row_chord_ends(xc, R, theta)) <= 0.5 * DX * (1 + 1e-9))
