"""The Young angle (refsph.contact.measure.young_angle): the theta_eq of the same-area Young-Laplace drop that
lies closest to the interface, and its refusals."""
import numpy as np
import pytest

from refsph import GAS, LIQUID
from refsph.analytic import sessile_drop
from refsph.contact.measure import points_in_polygon, young_angle
from refsph.walls import box_walls, flat_floor, project_on_curve

SIGMA, RHO, G = 0.072, 1000.0, 9.81
AREA = 2.6e-3 * 1.3e-3


def lattice_drop(theta, dx, g=G, xc=5e-3, nx=None):
    """Particles of a lattice (cell centres) inside the Young-Laplace drop of theta are liquid."""
    d = sessile_drop(AREA, theta, SIGMA, RHO, g, n=400)
    nx = nx or int(round(10e-3 / dx))
    gx, gy = (np.arange(nx) + 0.5) * dx, (np.arange(nx // 2) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy)
    pos = np.stack([X.ravel(), Y.ravel()], 1)
    inside = points_in_polygon(pos, np.stack([d["x"] + xc, d["y"]], 1))
    return pos, np.where(inside, LIQUID, GAS).astype(np.int8)


@pytest.mark.parametrize("theta", [40.0, 90.0, 140.0])
def test_recovers_the_angle_of_a_sampled_young_laplace_drop(theta):
    """A lattice sampling of the exact drop (a staircase, +-dx/2 per point) is read within 1.5 deg at 100x50 and
    the fit lies within half a dx of the points on average (given the drop's area: a staircase's own count of
    lattice cells misses it by about 1%, which alone moves a 140 deg reading by about 1 deg)."""
    pos, ph = lattice_drop(theta, 1e-4)
    r = young_angle(pos, ph, 0.0, 1e-4, SIGMA, RHO, G, area=AREA)
    assert r["reason"] is None
    assert abs(r["theta_deg"] - theta) < 1.5
    assert r["rms_dx"] < 0.5


def test_converges_with_resolution():
    errs = []
    for dx in (2e-4, 1e-4, 5e-5):
        pos, ph = lattice_drop(90.0, dx)
        errs.append(abs(young_angle(pos, ph, 0.0, dx, SIGMA, RHO, G)["theta_deg"] - 90.0))
    assert errs[2] < 0.6 and errs[2] <= max(errs[:2])


def test_gravity_matters():
    """Read as a circle (g = 0), a gravity-flattened drop looks less wetting than it is: the Young angle of the
    same state with g = 0 differs, in that direction."""
    pos, ph = lattice_drop(60.0, 1e-4)
    with_g = young_angle(pos, ph, 0.0, 1e-4, SIGMA, RHO, G)["theta_deg"]
    no_g = young_angle(pos, ph, 0.0, 1e-4, SIGMA, RHO, 0.0)["theta_deg"]
    assert abs(with_g - 60.0) < 1.5 and no_g < with_g - 1.0


def test_mirror_symmetric_and_translation_invariant():
    a = young_angle(*lattice_drop(120.0, 1e-4, xc=5e-3), 0.0, 1e-4, SIGMA, RHO, G)["theta_deg"]
    pos, ph = lattice_drop(120.0, 1e-4, xc=5e-3)
    m = pos.copy()
    m[:, 0] = 10e-3 - m[:, 0]
    b = young_angle(m, ph, 0.0, 1e-4, SIGMA, RHO, G)["theta_deg"]
    assert b == pytest.approx(a, abs=1e-6)


def test_refuses_two_drops_and_a_drop_off_the_floor():
    pos, ph = lattice_drop(90.0, 1e-4)
    two = ph.copy()
    two[(pos[:, 0] > 8.5e-3) & (pos[:, 0] < 9e-3) & (pos[:, 1] < 3e-4)] = LIQUID
    r = young_angle(pos, two, 0.0, 1e-4, SIGMA, RHO, G)
    assert r["theta_deg"] is None and "2 bodies" in r["reason"]
    up = pos.copy()
    up[:, 1] += 1e-3                                             # the whole state lifted by 10 dx
    r = young_angle(up, ph, 0.0, 1e-4, SIGMA, RHO, G)
    assert r["theta_deg"] is None and "floor" in r["reason"]
    r = young_angle(pos, np.full(len(pos), GAS, np.int8), 0.0, 1e-4, SIGMA, RHO, G)
    assert r["theta_deg"] is None


def test_a_flat_floor_is_the_straight_curve():
    """box_walls is curved_floor_walls with the straight floor; its projection is exact: foot (x, 0)."""
    w = box_walls(4e-3, 2e-3, 2e-4, 3)
    assert w.curve is not None and w.curve.straight
    q = np.random.default_rng(1).uniform([0, 0], [4e-3, 2e-3], (50, 2))
    pr = project_on_curve(q, w.curve)
    assert np.array_equal(pr["foot"][:, 0], q[:, 0]) and np.all(pr["foot"][:, 1] == 0.0)
    assert np.array_equal(pr["distance"], q[:, 1])
    assert np.allclose(pr["s"], q[:, 0], rtol=0, atol=1e-15)
    # the same floor given as a general curve (not flagged straight) projects to the same feet
    from refsph.walls import curved_floor_walls
    g = curved_floor_walls(4e-3, 2e-3, 2e-4, 3, lambda x: 0.0 * np.asarray(x))
    assert not g.curve.straight and np.array_equal(g.positions, w.positions)
    pg = project_on_curve(q, g.curve)
    assert np.allclose(pg["foot"], pr["foot"], atol=1e-15) and np.allclose(pg["distance"], pr["distance"], atol=1e-15)
    assert flat_floor(1e-3)(np.zeros(3)).tolist() == [1e-3] * 3


@pytest.mark.parametrize("guess", [91.0, 70.0, 150.0])
def test_a_guess_finds_the_same_minimum(guess):
    """Started from a guess (the at-rest rule's previous reading) the fit finds the minimum of the full search,
    also when the guess is far off (its bracket's edge sends it back to the full range)."""
    pos, ph = lattice_drop(90.0, 2e-4)
    full = young_angle(pos, ph, 0.0, 2e-4, SIGMA, RHO, G)["theta_deg"]
    got = young_angle(pos, ph, 0.0, 2e-4, SIGMA, RHO, G, guess=guess)["theta_deg"]
    assert abs(got - full) < 0.01
