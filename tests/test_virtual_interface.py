import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refsph import GAS, LIQUID
from refsph.contact.virtual_interface import (ContactPoint, desired_line_direction, liquid_side_of_line,
                                              type_dummies, young_force_eq19)
from refsph.walls import box_walls

DX = 1e-4


def floor_contacts(xl, xr, y=0.0):
    up = np.array([0.0, 1.0])
    mk = lambda side, x: ContactPoint(side, 0, -1, -1, np.array([x, y + DX]), np.array([x, y]),
                                      np.array([float(side), 0.0]), up)
    return [mk(-1, xl), mk(+1, xr)]


def walls():
    return box_walls(60 * DX, 20 * DX, DX, 3)


def test_desired_line_geometry():
    up = np.array([0.0, 1.0])
    right = desired_line_direction(60.0, np.array([1.0, 0.0]), up)
    left = desired_line_direction(60.0, np.array([-1.0, 0.0]), up)
    assert np.allclose(right, [-0.5, np.sqrt(3) / 2]) and np.allclose(left, [0.5, np.sqrt(3) / 2])
    # the angle between -tau (into the liquid) and the line is theta
    for th in (30.0, 90.0, 150.0):
        t = desired_line_direction(th, np.array([1.0, 0.0]), up)
        assert np.isclose(np.degrees(np.arccos(t @ np.array([-1.0, 0.0]))), th)


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
def test_typing_deep_under_drop_liquid_far_outside_gas(theta):
    w = walls()
    xl, xr = 20 * DX, 40 * DX
    col = type_dummies(w.positions, floor_contacts(xl, xr), theta, reach=6 * DX)
    floor = w.positions[:, 1] < 0
    under = floor & (np.abs(w.positions[:, 0] - 30 * DX) < 2 * DX)
    far = floor & ((w.positions[:, 0] < 10 * DX) | (w.positions[:, 0] > 50 * DX))
    assert np.all(col[under] == LIQUID)
    assert np.all(col[far] == GAS)
    assert np.all(col[~floor] == GAS)            # side walls and ceiling stay gas


@pytest.mark.parametrize("theta", [40.0, 90.0, 140.0])
def test_typing_mirror_symmetric(theta):
    w = walls()
    c = 30 * DX
    col = type_dummies(w.positions, floor_contacts(c - 9.3 * DX, c + 9.3 * DX), theta, reach=6 * DX)
    mirror = np.stack([2 * c - w.positions[:, 0], w.positions[:, 1]], 1)
    from scipy.spatial import cKDTree
    d, k = cKDTree(w.positions).query(mirror)
    ok = d < 1e-9 * DX
    assert ok.sum() > 0.9 * len(ok)
    assert np.array_equal(col[ok], col[k[ok]])


def test_typing_line_moves_with_theta():
    """Below the wall, the liquid wedge widens for theta < 90 and narrows for theta > 90."""
    w = walls()
    counts = [np.sum(type_dummies(w.positions, floor_contacts(20 * DX, 40 * DX), th, reach=6 * DX) == LIQUID)
              for th in (30.0, 60.0, 90.0, 120.0, 150.0)]
    assert all(a > b for a, b in zip(counts, counts[1:]))
    # at 90 deg the virtual interface is vertical: exactly the dummies between the contact points
    col = type_dummies(w.positions, floor_contacts(20 * DX, 40 * DX), 90.0, reach=6 * DX)
    floor = w.positions[:, 1] < 0
    inside = floor & (w.positions[:, 0] > 20 * DX) & (w.positions[:, 0] < 40 * DX)
    assert np.array_equal(col[floor] == LIQUID, inside[floor])


def test_liquid_side_sign_convention():
    up = np.array([0.0, 1.0])
    tau = np.array([1.0, 0.0])          # right contact point: liquid on the -x side
    t = desired_line_direction(90.0, tau, up)
    pts = np.array([[-1.0, 0.5], [1.0, 0.5], [-1.0, -0.5], [1.0, -0.5]])
    assert liquid_side_of_line(pts, np.zeros(2), t, tau, up).tolist() == [True, False, True, False]


def test_eq19_sign():
    # theta > theta_eq: positive (outward) unbalanced Young force
    assert young_force_eq19(0.072, 60.0, 80.0) > 0 and young_force_eq19(0.072, 60.0, 40.0) < 0
    assert young_force_eq19(0.072, 60.0, 60.0) == pytest.approx(0.0, abs=1e-15)


def test_eq21_pushes_the_line_inwards_by_delta_kappa_gradc():
    """Eq. 21 as printed: on an interface of constant curvature the liquid particles with normals within r_v of
    p' get f^a = -delta kappa |gradC| tau_w (inwards, -tau), the others none."""
    from refsph.contact.virtual_interface import ContactPoint, adjusting_force
    rng = np.random.default_rng(0)
    pts = rng.uniform(-6e-4, 6e-4, (400, 2))
    pts[:, 1] = np.abs(pts[:, 1])
    n = len(pts)
    liq, has = np.ones(n, bool), np.ones(n, bool)
    kap = np.full(n, 500.0)                                    # 1/R with R = 2 mm everywhere
    gmag = np.full(n, 1e4)
    c = ContactPoint(1, 0, 0, 1, np.zeros(2), np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0]))
    r_v, delta = 3e-4, 0.072
    f_paper, members = adjusting_force(pts, liq, has, kap, gmag, [c], r_v, delta)
    idx = members[0]
    assert len(idx) > 10
    assert set(idx.tolist()) == set(np.nonzero(np.linalg.norm(pts, axis=1) < r_v)[0].tolist())
    np.testing.assert_allclose(f_paper[idx, 0], -delta * 500.0 * 1e4)        # inwards along -tau
    assert np.all(f_paper[idx, 1] == 0)
    out = np.ones(n, bool)
    out[idx] = False
    assert np.all(f_paper[out] == 0)


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
@pytest.mark.parametrize("side", [-1, 1])
def test_anchor_through_p_puts_p_on_the_desired_line(theta, side):
    """D14: the typing line passes through p itself (an interface point half a layer above the wall), meets the
    wall at p' + tau |p - p'| cot(theta), and equals the paper's line through p' at 90 deg."""
    from refsph.contact.virtual_interface import anchor_through_p
    up = np.array([0.0, 1.0])
    c = ContactPoint(side, 0, -1, -1, np.array([3 * DX, 0.5 * DX]), np.array([3 * DX, 0.0]),
                     np.array([float(side), 0.0]), up)
    a = anchor_through_p(c, theta)
    t = desired_line_direction(theta, c.tangent, c.normal)
    d = c.p - a.p_wall
    assert abs(t[0] * d[1] - t[1] * d[0]) < 1e-12 * DX          # p lies on the line through the new anchor
    assert a.p_wall[1] == 0.0                                     # the anchor is on the wall
    assert np.isclose(a.p_wall[0] - c.p_wall[0], side * 0.5 * DX / np.tan(np.deg2rad(theta)), atol=1e-15)
    assert np.array_equal(a.p, c.p) and np.array_equal(a.tangent, c.tangent)


def test_anchor_through_p_on_a_curve_stays_on_the_curve():
    from refsph.contact.curved import anchor_through_p_curved
    from refsph.walls import curved_floor_walls, project_on_curve, sinusoid
    w = curved_floor_walls(4e-3, 3e-3, DX, 3, sinusoid(1e-3, 3.63e-3, x_centre=2e-3))
    pr = project_on_curve(np.array([[2.6e-3, 2e-3]]), w.curve)
    foot, n, tan = pr["foot"][0], pr["normal"][0], pr["tangent"][0]
    c = ContactPoint(1, 0, -1, -1, foot + 0.5 * DX * n, foot, tan, n)
    a = anchor_through_p_curved(c, 60.0, w.curve)
    back = project_on_curve(a.p_wall[None], w.curve)
    assert back["distance"][0] == pytest.approx(0.0, abs=1e-3 * DX)
    # moved towards the gas (along tau) by about 0.5 dx cot(60 deg)
    assert np.dot(a.p_wall - foot, tan) == pytest.approx(0.5 * DX / np.tan(np.pi / 3), rel=0.05)
    assert np.dot(a.tangent, tan) > 0.99


# --- variant 'young' (D20): Eq. 19 at the measured angle ---------------------------------------------------

def _cap_points(theta_deg, R=25 * DX, n=400, xc=0.0):
    """Points on the circular cap of a drop with contact angle theta on the floor y = 0 (ring-sampled)."""
    th = np.deg2rad(theta_deg)
    yc = -R * np.cos(th)
    a = np.linspace(np.pi / 2 - th, np.pi / 2 + th, n)
    return np.stack([xc + R * np.cos(a), yc + R * np.sin(a)], 1), R * np.sin(th)


@pytest.mark.parametrize("theta", [40.0, 60.0, 90.0, 120.0, 140.0])
def test_contact_angles_at_measures_a_cap(theta):
    from refsph.contact.virtual_interface import contact_angles_at
    pts, half = _cap_points(theta)
    cs = floor_contacts(-half, half)
    th = contact_angles_at(pts, cs, 0.0, DX)
    assert np.allclose(th, theta, atol=1.5)       # the local quadratic fit: -1.1 deg at 40 deg, R = 25 dx


@pytest.mark.parametrize("theta", [40.0, 60.0, 90.0, 120.0, 140.0])
def test_contact_angles_at_with_the_arc_sensor_d27_measures_a_cap(theta):
    """D22 on a flat floor: the angle band's quadratic with the curvature of the side's points up to 12 dx
    (Pratt's circle: exact on the cap) reads the cap's angle within 0.3 deg, closer than the free fit's 1.5."""
    from refsph.contact.virtual_interface import contact_angles_at
    pts, half = _cap_points(theta)
    cs = floor_contacts(-half, half)
    th = contact_angles_at(pts, cs, 0.0, DX, curvature_band=12.0)
    assert np.allclose(th, theta, atol=0.3)


def test_young_force_sums_to_eq19_along_tau_and_vanishes_at_theta_eq():
    from refsph.contact.virtual_interface import young_adjusting_force
    rng = np.random.default_rng(3)
    cs = floor_contacts(-20 * DX, 20 * DX)
    x = np.concatenate([rng.uniform([-23 * DX, 0], [-17 * DX, 3 * DX], (40, 2)),
                        rng.uniform([17 * DX, 0], [23 * DX, 3 * DX], (40, 2))])
    liq = np.ones(len(x), bool)
    has = rng.uniform(size=len(x)) > 0.3
    gmag = rng.uniform(1e3, 5e3, len(x))
    V = rng.uniform(0.9, 1.1, len(x)) * DX * DX
    sigma, r_v = 0.072, 3 * DX
    for th, sign in ((80.0, +1), (40.0, -1)):          # theta > theta_eq spreads (+tau), < retracts (-tau)
        f, members, F = young_adjusting_force(x, liq, has, gmag, V, cs, r_v, sigma, 60.0, [th, th])
        for c, m, Fk in zip(cs, members, F):
            assert Fk == pytest.approx(young_force_eq19(sigma, 60.0, th))
            assert np.sign(Fk) == sign and len(m) > 0
            tot = (f[m] * V[m, None]).sum(0)
            assert np.allclose(tot, Fk * c.tangent, rtol=1e-12, atol=1e-18)
            assert np.all(has[m]) and np.all(np.linalg.norm(x[m] - c.p_wall, axis=1) < r_v)
    f, _, F = young_adjusting_force(x, liq, has, gmag, V, cs, r_v, sigma, 60.0, [60.0, np.nan])
    assert np.allclose(F, 0.0) and not f.any()


def _two_line_cloud(seed, n=40):
    """Particles around the two contact points of a floor drop (x = -+20 dx), all liquid with normals, random
    |gradC| and volume dx^2: the inputs of `young_adjusting_force`."""
    rng = np.random.default_rng(seed)
    cs = floor_contacts(-20 * DX, 20 * DX)
    x = np.concatenate([rng.uniform([-23 * DX, 0], [-17 * DX, 3 * DX], (n, 2)),
                        rng.uniform([17 * DX, 0], [23 * DX, 3 * DX], (n, 2))])
    liq, has = np.ones(len(x), bool), np.ones(len(x), bool)
    return cs, x, liq, has, rng.uniform(1e3, 5e3, len(x)), np.full(len(x), DX * DX)


def test_young_integral_adds_sigma_i_to_the_force_along_tau():
    """D21: with an integral I per contact point the spread force sums to sigma (cos theta_eq - cos theta + I)
    tau_w, and at theta = theta_eq it is sigma I alone."""
    from refsph.contact.virtual_interface import young_adjusting_force
    cs, x, liq, has, gmag, V = _two_line_cloud(4)
    sigma = 0.072
    integral = np.array([0.03, -0.05])
    for th in (60.0, 50.0):
        f, members, F = young_adjusting_force(x, liq, has, gmag, V, cs, 3 * DX, sigma, 60.0, [th, th], integral)
        for c, m, Fk, ik in zip(cs, members, F, integral):
            want = young_force_eq19(sigma, 60.0, th) + sigma * ik
            assert Fk == pytest.approx(want, rel=1e-12)
            assert np.allclose((f[m] * V[m, None]).sum(0), want * c.tangent, rtol=1e-12, atol=1e-18)


def test_young_integral_step_integrates_clamps_and_holds_outside_its_window():
    """D21: I_new = I + (cos theta_eq - cos theta) dt / tau_I inside the window, clamped to [-1, 1]; unchanged
    outside the window and where theta is nan."""
    from refsph.contact.virtual_interface import young_integral_step
    I0 = np.array([0.0, 0.1, 0.2, 0.95, -0.3])
    th = np.array([55.0, 65.0, 80.0, 51.0, np.nan])
    out = young_integral_step(I0, 60.0, th, dt=2e-6, tau=1e-4, window_deg=10.0)
    e = np.cos(np.radians(60.0)) - np.cos(np.radians(th))
    assert out[0] == pytest.approx(0.02 * e[0], rel=1e-12) and out[0] < 0      # below theta_eq: retract (I < 0)
    assert out[1] == pytest.approx(0.1 + 0.02 * e[1], rel=1e-12) and out[1] > 0.1
    assert out[2] == 0.2 and out[4] == -0.3                                  # outside the window, nan
    assert out[3] == pytest.approx(0.95 + 0.02 * e[3], rel=1e-12)
    big = young_integral_step(np.array([0.99, -0.99]), 60.0, [69.0, 51.0], dt=1.0, tau=1e-3, window_deg=10.0)
    assert np.array_equal(big, [1.0, -1.0])
    assert np.array_equal(I0, [0.0, 0.1, 0.2, 0.95, -0.3])                  # the input is not changed
    held = young_integral_step(I0[:2], 60.0, [59.5, 61.5], dt=2e-6, tau=1e-4, window_deg=10.0, deadband_deg=1.0)
    assert held[0] == 0.0 and held[1] == pytest.approx(0.1 + 0.02 * (np.cos(np.radians(60.0))
                                                                      - np.cos(np.radians(61.5))), rel=1e-12)


def test_carry_young_integral_matches_side_and_nearest_point():
    """D21: a contact point keeps the integral of the previous one on its side within reach; a new one starts
    at 0; the order of the lists does not matter."""
    from refsph.contact.virtual_interface import carry_young_integral
    old = floor_contacts(-20 * DX, 20 * DX)
    I_old = np.array([0.04, -0.02])
    new = floor_contacts(-19.5 * DX, 21 * DX)[::-1]                          # right first
    assert np.array_equal(carry_young_integral(old, I_old, new, 3 * DX), [-0.02, 0.04])
    far = floor_contacts(-30 * DX, 20 * DX)
    assert np.array_equal(carry_young_integral(old, I_old, far, 3 * DX), [0.0, -0.02])
