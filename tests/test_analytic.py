"""Reference drop shapes in verification/analytic/young_laplace.py: circle limit, area, symmetry, puddle
limit, elliptic (paper Eqs. 25-26 corrected) versus shooting, and the drop in a sinusoidal groove (Eq. 28)."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from verification.analytic import young_laplace as yl

SIGMA, RHO = 0.072, 1000.0
G_PAPER = SIGMA / (RHO * 2.7e-3**2)          # capillary length exactly 2.7 mm (paper, Fig. 13-15)
LC = 2.7e-3
AREA_PAPER = 2.6e-3 * 1.3e-3                 # l_x l_y of Fig. 13
L_GROOVE, B_GROOVE = 3.63e-3, 1e-3


def shoelace(x, y):
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


# ------------------------------------------------------------------------------------------------ circle
@pytest.mark.parametrize("theta", [30.0, 60.0, 120.0, 150.0])
def test_circular_cap_closed_form(theta):
    area = 2e-6
    c = yl.circular_cap(area, theta, n=4000)
    th = math.radians(theta)
    assert c["area_check"] == pytest.approx(area, rel=1e-14)
    # polygon of the sampled arc closed along the floor: O(1/n^2) discretisation error only
    assert shoelace(c["x"], c["y"]) == pytest.approx(area, rel=1e-6)
    assert c["y"][0] == pytest.approx(0.0, abs=1e-18) and c["y"][-1] == pytest.approx(0.0, abs=1e-18)
    assert c["half_width"] == pytest.approx(c["R"] * math.sin(th), rel=1e-14)
    assert c["y"].max() == pytest.approx(c["height"], rel=1e-12)
    # every point is at distance R from the centre (0, -R cos theta)
    assert np.allclose(np.hypot(c["x"], c["y"] + c["R"] * math.cos(th)), c["R"], rtol=1e-13)


@pytest.mark.parametrize("theta", [30.0, 60.0, 120.0, 150.0])
def test_circle_limit_of_sessile_drop(theta):
    area = AREA_PAPER
    c = yl.circular_cap(area, theta, n=200)
    s = yl.sessile_drop(area, theta, SIGMA, RHO, 1e-9, n=200)     # Bond number ~ 5e-11
    R = c["R"]
    for key in ("half_width", "height", "apex_curvature"):
        assert s[key] == pytest.approx(c[key], rel=1e-4)
    assert np.abs(s["x"] - c["x"]).max() < 1e-4 * R
    assert np.abs(s["y"] - c["y"]).max() < 1e-4 * R
    s0 = yl.sessile_drop(area, theta, SIGMA, RHO, 0.0, n=200)     # g = 0 exactly is the circle
    assert np.abs(s0["x"] - c["x"]).max() < 1e-10 * R and np.abs(s0["y"] - c["y"]).max() < 1e-10 * R


# -------------------------------------------------------------------------------------- sessile, shooting
@pytest.mark.parametrize("theta", [30.0, 90.0, 150.0])
def test_sessile_area_matched(theta):
    s = yl.sessile_drop(AREA_PAPER, theta, SIGMA, RHO, G_PAPER, n=4000)
    assert abs(s["area_check"] / AREA_PAPER - 1.0) < 1e-8
    assert abs(shoelace(s["x"], s["y"]) / AREA_PAPER - 1.0) < 1e-6


@pytest.mark.parametrize("theta", [30.0, 90.0, 150.0])
def test_sessile_symmetric_and_on_floor(theta):
    s = yl.sessile_drop(AREA_PAPER, theta, SIGMA, RHO, G_PAPER, n=301)
    x, y = s["x"], s["y"]
    assert len(x) == 2 * 301 - 1
    np.testing.assert_array_equal(x, -x[::-1])
    np.testing.assert_array_equal(y, y[::-1])
    assert x[300] == 0.0 and y[300] == pytest.approx(s["height"], rel=1e-14) and np.argmax(y) == 300
    assert y[0] == pytest.approx(0.0, abs=1e-15) and y[-1] == pytest.approx(0.0, abs=1e-15)
    assert x[-1] == pytest.approx(s["half_width"], rel=1e-14)
    assert y.min() >= -1e-15


@pytest.mark.parametrize("theta", [30.0, 90.0, 150.0])
def test_contact_angles_30_90_150(theta):
    """All angles work; psi runs past 90 degrees for non-wetting drops, which overhang."""
    th = math.radians(theta)
    s = yl.sessile_drop(AREA_PAPER, theta, SIGMA, RHO, G_PAPER, n=4001)
    assert s["half_psi"][-1] == pytest.approx(th, abs=1e-12)
    assert np.all(np.diff(s["half_psi"]) > 0)
    # interface tangent at the right contact from the sampled points (one-sided, second order)
    xh, yh = s["half_x"], s["half_y"]
    dx = 1.5 * xh[-1] - 2.0 * xh[-2] + 0.5 * xh[-3]
    dy = 1.5 * yh[-1] - 2.0 * yh[-2] + 0.5 * yh[-3]
    assert math.atan2(-dy, dx) == pytest.approx(th, abs=1e-5)
    # first integral 1 - cos(psi) = b z + z^2 / (2 lc^2) at the contact (z = height)
    b, H = s["apex_curvature"], s["height"]
    assert b * H + H * H / (2 * LC**2) == pytest.approx(1.0 - math.cos(th), rel=1e-9)
    if theta > 90:
        assert s["max_half_width"] > s["half_width"] * (1 + 1e-3)
    else:
        assert s["max_half_width"] == pytest.approx(s["half_width"], rel=1e-14)


@pytest.mark.parametrize("theta", [30.0, 90.0, 150.0])
def test_puddle_limit(theta):
    H = yl.puddle_height(theta, LC)
    assert H == pytest.approx(2 * LC * math.sin(math.radians(theta) / 2), rel=1e-15)
    s = yl.sessile_drop(20 * LC * H, theta, SIGMA, RHO, G_PAPER)     # half width about 10 lc
    assert s["half_width"] > 9 * LC
    assert abs(s["height"] / H - 1.0) < 0.01
    assert s["apex_curvature"] * LC < 1e-3
    # a drop half as wide is further from the limit: the height increases monotonically to it
    s2 = yl.sessile_drop(5 * LC * H, theta, SIGMA, RHO, G_PAPER)
    assert s2["height"] < s["height"] < H


# ------------------------------------------------------------------------------------------- elliptic
def test_reciprocal_modulus_elliptic_integrals():
    """F, E of modulus k0 > 1 (paper's Eqs. 25-26) against direct quadrature of their integrands."""
    k0 = 1.37
    for phi in (0.1, 0.4, 0.9 * math.asin(1 / k0)):
        F, E = yl._FE_k0(k0, math.asin(k0 * math.sin(phi)))
        Fq = quad(lambda t: 1.0 / math.sqrt(1 - k0**2 * math.sin(t) ** 2), 0, phi, epsabs=1e-15)[0]
        Eq = quad(lambda t: math.sqrt(1 - k0**2 * math.sin(t) ** 2), 0, phi, epsabs=1e-15)[0]
        assert F == pytest.approx(Fq, rel=1e-12) and E == pytest.approx(Eq, rel=1e-12)


@pytest.mark.parametrize("theta", [60.0, 120.0])
def test_elliptic_matches_shooting(theta):
    r = yl.elliptic_vs_shooting(AREA_PAPER, theta, SIGMA, RHO, G_PAPER)
    assert r["max_distance"] < 1e-6
    assert r["max_distance"] < 1e-10          # both are exact to round-off here
    assert r["apex_curvature_rel_diff"] < 1e-8
    ep = r["elliptic"]
    assert abs(ep["area_check"] / AREA_PAPER - 1.0) < 1e-8
    # Eq. 26 structure: c0 lc = 2 k0 cos(phi_c) is the curvature at the triple point, y(contact) = 0
    assert ep["contact_curvature"] * ep["lc"] == pytest.approx(2 * ep["k0"] * math.cos(ep["phi_c"]), rel=1e-12)
    assert ep["contact_curvature"] == pytest.approx(ep["apex_curvature"] + ep["height"] / ep["lc"] ** 2, rel=1e-10)
    assert ep["phi0"] == pytest.approx(math.asin(1 / ep["k0"]), rel=1e-14)


# --------------------------------------------------------------------------------------------- groove
def test_groove_flat_limit_is_sessile_drop():
    area = 1e-6
    gd = yl.groove_drop(area, 60.0, SIGMA, RHO, 9.81, 1e-10, L_GROOVE, n=200)
    sd = yl.sessile_drop(area, 60.0, SIGMA, RHO, 9.81, n=200)
    assert gd["x0"] == pytest.approx(sd["half_width"], rel=1e-6)
    assert gd["apex_height"] == pytest.approx(sd["height"], rel=1e-6)
    assert gd["apex_curvature"] == pytest.approx(sd["apex_curvature"], rel=1e-6)
    assert np.abs(gd["x"] - sd["x"]).max() < 1e-9 and np.abs(gd["y"] - sd["y"]).max() < 1e-9
    assert abs(gd["area_check"] / area - 1.0) < 1e-8


def _angle_between(u, v):
    return math.atan2(abs(u[0] * v[1] - u[1] * v[0]), u[0] * v[0] + u[1] * v[1])


@pytest.mark.parametrize("theta,x0", [(60.0, 1.8e-3), (60.0, 1.5e-3), (60.0, 0.9e-3), (30.0, 0.9e-3),
                                      (120.0, 1.2e-3), (150.0, 1.8e-3)])
def test_groove_contact_angle_from_local_tangent(theta, x0):
    th = math.radians(theta)
    q = 2 * math.pi / L_GROOVE
    r = yl.groove_drop_for_x0(x0, theta, SIGMA, RHO, 9.81, B_GROOVE, L_GROOVE, n=801)
    assert r["valid"]
    slope = B_GROOVE * q * math.sin(q * x0)                      # dy_w/dx at the right contact
    # contact points on the wall
    yw = B_GROOVE * (1 - math.cos(q * x0))
    assert r["x"][-1] == pytest.approx(x0, rel=1e-12) and r["x"][0] == pytest.approx(-x0, rel=1e-12)
    assert abs(r["y"][-1] - yw) < 1e-15 and abs(r["y"][0] - yw) < 1e-15
    psi = r["psi_contact"]
    # right contact: wall into the wetted part (-1, -slope), interface towards the apex (-cos psi, sin psi)
    ang_r = _angle_between((-1.0, -slope), (-math.cos(psi), math.sin(psi)))
    # left contact (mirror): wall into the wetted part (1, -slope), interface to the apex (cos psi, sin psi)
    ang_l = _angle_between((1.0, -slope), (math.cos(psi), math.sin(psi)))
    assert abs(ang_r - th) < 1e-6 and abs(ang_l - th) < 1e-6
    # the sampled profile has that tangent at the contact (one-sided difference, so a loose tolerance)
    xh, yh = r["half_x"], r["half_y"]
    t = (1.5 * xh[-1] - 2.0 * xh[-2] + 0.5 * xh[-3], 1.5 * yh[-1] - 2.0 * yh[-2] + 0.5 * yh[-3])
    assert abs(_angle_between((-1.0, -slope), (-t[0], -t[1])) - th) < 1e-3


def _groove_area_by_shooting(x0, theta_deg, sigma, rho, g, b, L):
    """The groove drop's area, computed here independently of `young_laplace`: the interface from the apex
    in arc length s, with phi its descent angle and d its depth below the apex,
        dx/ds = cos phi,  dd/ds = sin phi,  dphi/ds = k_a + (rho g / sigma) d,
    the apex curvature k_a found by brentq so that phi = theta - alpha(x0) (alpha the wall's slope angle) where
    x reaches x0; area = 2 [y_a x0 - int_0^x0 y_w dx - int_0^x0 d dx], y_a = y_w(x0) + d(x0)."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq
    q = 2 * math.pi / L
    c = rho * g / sigma
    psi_c = math.radians(theta_deg) - math.atan(b * q * math.sin(q * x0))

    def shoot(k_a):
        def rhs(_s, u):                       # u = x, d, phi, int d dx
            return [math.cos(u[2]), math.sin(u[2]), k_a + c * u[1], u[1] * math.cos(u[2])]
        hit = lambda _s, u: u[0] - x0         # noqa: E731
        hit.terminal, hit.direction = True, 1
        sol = solve_ivp(rhs, (0.0, 10 * x0), [0.0, 0.0, 0.0, 0.0], events=hit, rtol=1e-12, atol=1e-15)
        if len(sol.y_events[0]) == 0:         # turned back before x0: steeper than any contact angle
            return [x0, 0.0, math.pi, 0.0]
        return sol.y_events[0][0]

    k_a = brentq(lambda k: shoot(k)[2] - psi_c, -0.5 / x0, 2.0 / x0, xtol=1e-14, rtol=1e-14)
    _, d0, _, int_d = shoot(k_a)
    y_a = b * (1 - math.cos(q * x0)) + d0
    int_wall = b * (x0 - math.sin(q * x0) / q)
    return 2.0 * (y_a * x0 - int_wall - int_d)


def test_groove_area_and_reference_cases():
    """Areas giving x0 = 1.8, 1.5, 0.9 mm (L = 3.63 mm, b = 1 mm, theta = 60, g = 9.81) against an independent
    shooting of the same Young-Laplace problem (`_groove_area_by_shooting`) and the polygon area of the
    returned profile; groove_drop inverts."""
    q = 2 * math.pi / L_GROOVE
    areas = {}
    for x0 in (1.8e-3, 1.5e-3, 0.9e-3):
        r = yl.groove_drop_for_x0(x0, 60.0, SIGMA, RHO, 9.81, B_GROOVE, L_GROOVE, n=4000)
        areas[x0] = _groove_area_by_shooting(x0, 60.0, SIGMA, RHO, 9.81, B_GROOVE, L_GROOVE)
        assert r["area"] == pytest.approx(areas[x0], rel=1e-8)
        # polygon: interface (left -> right) then the wall back from x0 to -x0
        xw = np.linspace(x0, -x0, 8001)[1:-1]
        xs = np.concatenate([r["x"], xw])
        ys = np.concatenate([r["y"], B_GROOVE * (1 - np.cos(q * xw))])
        assert shoelace(xs, ys) == pytest.approx(r["area"], rel=1e-6)
    # at x0 = 0.9 mm the wall's slope is 59.98 deg: the interface is almost flat at y_w(x0), so the area is
    # close to the closed form 2 b (sin(q x0)/q - x0 cos(q x0))
    x0 = 0.9e-3
    flat = 2 * B_GROOVE * (math.sin(q * x0) / q - x0 * math.cos(q * x0))
    assert areas[x0] == pytest.approx(flat, rel=1e-3)
    gd = yl.groove_drop(areas[1.5e-3], 60.0, SIGMA, RHO, 9.81, B_GROOVE, L_GROOVE)
    assert gd["x0"] == pytest.approx(1.5e-3, rel=1e-7)
    assert abs(gd["area_check"] / areas[1.5e-3] - 1.0) < 1e-8
    with pytest.raises(ValueError):
        yl.groove_drop(1e-5, 60.0, SIGMA, RHO, 9.81, B_GROOVE, L_GROOVE)   # does not fit in one groove


def test_groove_energy_is_stationary_at_the_young_angle():
    """Independent check of the local-tangent sign: among Young-Laplace drops of the same area with the
    contact point moved to x0 (1 +- h) (their contact angle then differs from theta), the free energy
    sigma L_lg - sigma cos(theta) L_sl + rho g int y dA is smallest at the groove_drop solution."""
    from scipy.optimize import brentq

    theta, area, g = 60.0, 3e-6, 9.81
    ct = math.cos(math.radians(theta))
    q = 2 * math.pi / L_GROOVE
    x_star = yl.groove_drop(area, theta, SIGMA, RHO, g, B_GROOVE, L_GROOVE)["x0"]

    def energy(x0):
        t = brentq(lambda t: yl.groove_drop_for_x0(x0, t, SIGMA, RHO, g, B_GROOVE, L_GROOVE, n=20)["area"] - area,
                   20.0, 150.0, xtol=1e-12)
        r = yl.groove_drop_for_x0(x0, t, SIGMA, RHO, g, B_GROOVE, L_GROOVE, n=20001)
        xx = np.linspace(0.0, x0, 20001)
        yw = B_GROOVE * (1 - np.cos(q * xx))
        l_sl = 2 * np.trapezoid(np.hypot(1.0, B_GROOVE * q * np.sin(q * xx)), xx)
        pot = 2 * (np.trapezoid(r["half_y"] ** 2 / 2, r["half_x"]) - np.trapezoid(yw**2 / 2, xx))
        return SIGMA * 2 * r["half_s"][-1] - SIGMA * ct * l_sl + RHO * g * pot

    h = 0.005
    e0, em, ep = energy(x_star), energy(x_star * (1 - h)), energy(x_star * (1 + h))
    assert em > e0 and ep > e0
    assert abs(ep - em) < 0.05 * (ep + em - 2 * e0)     # the minimum sits at x_star within ~1e-4 x0
