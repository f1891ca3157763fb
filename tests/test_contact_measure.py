"""Contact-angle measurement (refsph.contact.measure) on synthetic sessile caps of known angle.

Two samplings of a circular cap of radius R and contact angle theta on the floor y = 0 (centre at
(xc, -R cos theta)):
* lattice caps: cells (k + 1/2) dx, liquid inside the circle, gas outside, plus floor dummies (ignored by
  the measurement).  The interface is a staircase.
* ring caps: particles on rings concentric with the circle at radii R -+ (m + 1/2) dx (as in
  tests/conftest.py `ring_disk`), cut at y = 0: the interface lies halfway between two rings, like a
  relaxed SPH interface.

R = max(25 dx, 12 dx/(1 - cos theta)): the cap is at least 12 dx high (at R = 25 dx a 25-30 degree cap is
only 2-3 dx high, below the 1.5-6 dx fit band).

Measured accuracy (this file's sweeps): the circle fit is within about 1 degree on lattice caps and 0.02 on
ring caps; the local fit is within about 0.6 degree on ring caps, but on lattice caps it is not
identifiable: the staircase inside the 1.5-6 dx band is the same for 90 and 99 degrees
(test_local_fit_on_a_staircase_is_not_identifiable), so the 3-degree bound is asserted on ring caps only.
"""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from refsph import GAS, LIQUID, WALL
from refsph.neighbours import find_pairs
from refsph.contact.measure import (
    LEFT, RIGHT, angle_from_slope, contact_angle_circle_fit, contact_angle_local_fit, interface_curvature_local,
    interface_apex_height, interface_points, kasa_circle, measure_contact_angles, side_band,
)

DX = 1e-4
H = DX


def cap_radius(theta):
    return max(25.0, 12.0 / (1.0 - np.cos(np.radians(theta)))) * DX


def lattice_cap(theta, R, x_off=0.0, margin=6, layers=3):
    """Lattice cells in a box around the cap; centre at x = x_off dx.  Returns (x, phase, xc)."""
    yc = -R * np.cos(np.radians(theta))
    half = R * np.sin(np.radians(theta)) if theta <= 90 else R
    nx = int(np.ceil(half / DX)) + margin
    ny = int(np.ceil((yc + R) / DX)) + margin
    X, Y = np.meshgrid((np.arange(-nx, nx) + 0.5) * DX, (np.arange(-layers, ny) + 0.5) * DX)
    x = np.stack([X.ravel(), Y.ravel()], 1)
    xc = x_off * DX
    ph = np.full(len(x), GAS, np.int8)
    ph[((x[:, 0] - xc) ** 2 + (x[:, 1] - yc) ** 2 < R * R) & (x[:, 1] > 0)] = LIQUID
    ph[x[:, 1] < 0] = WALL
    return x, ph, xc


def ring_cap(theta, R, phase=0.0, x_off=0.0, margin=8):
    """Particles on rings concentric with the cap circle (spacing ~dx along each ring, angular phase
    `phase` in units of the ring spacing; 0 or 1/2 keeps the mirror symmetry), kept above y = 0."""
    yc = -R * np.cos(np.radians(theta))
    xc = x_off * DX
    nin = int(np.floor(R / DX - 0.5))
    radii = np.concatenate([R - (np.arange(nin) + 0.5) * DX, R + (np.arange(margin) + 0.5) * DX])
    pts, ph = [], []
    for r in radii:
        if yc + r <= 0:
            continue
        m = max(1, int(round(2 * np.pi * r / DX)))
        a = np.pi / 2 + (np.arange(m) + phase) * 2 * np.pi / m
        p = np.stack([xc + r * np.cos(a), yc + r * np.sin(a)], 1)
        p = p[p[:, 1] > 0]
        pts.append(p)
        ph.append(np.full(len(p), LIQUID if r < R else GAS, np.int8))
    return np.concatenate(pts), np.concatenate(ph), xc


def exact_contacts(theta, R, xc):
    half = R * np.sin(np.radians(theta))
    return xc - half, xc + half


def points_of(x, ph):
    pl = find_pairs(x, 1.5 * H)
    return interface_points(x, ph, pl.i, pl.j, H)


# ---------------------------------------------------------------- building blocks

def test_angle_from_slope_convention():
    """theta = angle inside the liquid between the wall and the tangent (x'(y), 1) leaving the wall."""
    assert np.isclose(angle_from_slope(0.0, RIGHT), 90.0) and np.isclose(angle_from_slope(0.0, LEFT), 90.0)
    # right contact point, liquid on the left: interface leaning over the liquid (x decreasing) -> acute
    assert np.isclose(angle_from_slope(-1.0, RIGHT), 45.0)
    assert np.isclose(angle_from_slope(+1.0, RIGHT), 135.0)
    assert np.isclose(angle_from_slope(+1.0, LEFT), 45.0)
    assert np.isclose(angle_from_slope(-np.sqrt(3.0), LEFT), 150.0)


@pytest.mark.parametrize("theta", [30.0, 90.0, 150.0])
def test_interface_points_lie_on_the_staircase_of_the_circle(theta):
    """Midpoints of liquid-gas pairs (d < 1.5h) of a lattice cap are within dx/sqrt(2) of the circle and
    unbiased on average; walls are ignored."""
    R = cap_radius(theta)
    x, ph, xc = lattice_cap(theta, R, 0.3)
    p = points_of(x, ph)
    yc = -R * np.cos(np.radians(theta))
    dist = np.hypot(p[:, 0] - xc, p[:, 1] - yc) - R
    assert len(p) > 50
    assert np.abs(dist).max() <= DX / np.sqrt(2) + 1e-12
    assert abs(dist.mean()) < 0.05 * DX
    assert p[:, 1].min() > 0


def test_kasa_circle_exact():
    a = np.linspace(0.3, 2.0, 40)
    p = np.stack([1e-3 + 2e-3 * np.cos(a), -5e-4 + 2e-3 * np.sin(a)], 1)
    assert np.allclose(kasa_circle(p), (1e-3, -5e-4, 2e-3), rtol=0, atol=1e-12)


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
def test_local_fit_on_exact_circle_points(theta):
    """Dense points on the circle itself: the rotated-frame quadratic recovers theta within 0.5 degree and
    the contact x within 0.05 dx on both sides; the literal x(y) quadratic is biased by > 2 degrees at 150
    (strongly curved x(y)), which is why it is not the default."""
    R, xc = cap_radius(theta), 0.0
    yc = -R * np.cos(np.radians(theta))
    a = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    p = np.stack([xc + R * np.cos(a), yc + R * np.sin(a)], 1)
    p = p[p[:, 1] > 0]
    xl, xr = exact_contacts(theta, R, xc)
    for side, xg in ((LEFT, xl + 0.4 * DX), (RIGHT, xr - 0.3 * DX)):
        t, xcon = contact_angle_local_fit(p, side, 0.0, xg, DX, x_split=xc)
        assert abs(t - theta) < 0.5
        assert abs(xcon - (xl if side == LEFT else xr)) < 0.05 * DX
    t_xy, _ = contact_angle_local_fit(p, RIGHT, 0.0, xr, DX, x_split=xc, frame="xy")
    if theta == 150.0:
        assert abs(t_xy - theta) > 2.0
    # window selection (no x_split, 3 ymax = 18 dx) picks the same points when the other side is far
    if theta >= 90.0:
        assert np.isclose(contact_angle_local_fit(p, RIGHT, 0.0, xr, DX)[0],
                          contact_angle_local_fit(p, RIGHT, 0.0, xr, DX, x_split=xc)[0])


def _circle_cap_points(theta, spacing=0.5):
    """Points every `spacing` dx on the cap circle of angle theta (cap_radius) above the floor y = 0."""
    R = cap_radius(theta)
    yc = -R * np.cos(np.radians(theta))
    a = np.linspace(0, 2 * np.pi, int(2 * np.pi * R / (spacing * DX)), endpoint=False)
    p = np.stack([R * np.cos(a), yc + R * np.sin(a)], 1)
    return p[p[:, 1] > 0], R


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
def test_fixed_curvature_fit_d27_on_exact_circle_points(theta):
    """D22: the side's curvature from the 1.5-12 dx band is 1/R within 4% (convex: > 0) on both sides; the
    angle band's quadratic with its curvature fixed to 1/R reads theta within 0.5 deg, and with a curvature
    of 0 it is off by more than 5 deg (the curvature is used, and it matters over the 1.5 dx extrapolation)."""
    p, R = _circle_cap_points(theta)
    xr = R * np.sin(np.radians(theta))
    for side in (LEFT, RIGHT):
        k = interface_curvature_local(p, side, 0.0, 0.0, DX, 1.5 * DX, 12 * DX)
        assert abs(k * R - 1.0) < 0.04
        t = contact_angle_local_fit(p, side, 0.0, side * xr, DX, x_split=0.0, curvature=1.0 / R)[0]
        assert abs(t - theta) < 0.5
        t0 = contact_angle_local_fit(p, side, 0.0, side * xr, DX, x_split=0.0, curvature=0.0)[0]
        assert abs(t0 - theta) > 5.0
    straight = np.stack([np.full(40, 3 * DX), np.linspace(0.2, 14, 40) * DX], 1)       # a 90 deg line
    assert abs(interface_curvature_local(straight, RIGHT, 0.0, 0.0, DX, 1.5 * DX, 12 * DX)) < 1e-6 / DX
    assert np.isnan(interface_curvature_local(straight[:3], RIGHT, 0.0, 0.0, DX, 1.5 * DX, 12 * DX))
    # a circle of radius 2 dx fixed on the 1.5-6 dx band of a vertical line bends away before the wall: nan
    t, xw = contact_angle_local_fit(straight, RIGHT, 0.0, 3 * DX, DX, x_split=0.0, curvature=0.5 / DX)
    assert np.isnan(t) and np.isnan(xw)


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
def test_fixed_curvature_reading_d27_scatters_less_than_the_free_fit(theta):
    """D22 against D20's free quadratic on the cap circle with 0.05 dx Gaussian noise on its points (60 draws,
    seeded): the fixed-curvature reading (curvature from the 1.5-12 dx band) scatters by less than 0.4x the
    free fit's standard deviation (measured: 0.14-0.26x), and its mean stays within 0.5 deg of theta."""
    p, R = _circle_cap_points(theta)
    xr = R * np.sin(np.radians(theta))
    rng = np.random.default_rng(1)
    free, fixed = [], []
    for _ in range(60):
        q = p + rng.normal(0.0, 0.05 * DX, p.shape)
        free.append(contact_angle_local_fit(q, RIGHT, 0.0, xr, DX, x_split=0.0)[0])
        k = interface_curvature_local(q, RIGHT, 0.0, 0.0, DX, 1.5 * DX, 12 * DX)
        fixed.append(contact_angle_local_fit(q, RIGHT, 0.0, xr, DX, x_split=0.0, curvature=k)[0])
    assert np.std(fixed) < 0.4 * np.std(free)
    assert abs(np.mean(fixed) - theta) < 0.5


def test_side_band_and_too_few_points():
    p = np.array([[0.0, 2 * DX], [1 * DX, 3 * DX], [-1 * DX, 3 * DX], [2 * DX, 9 * DX]])
    assert len(side_band(p, RIGHT, 0.0, 0.5 * DX, 1.5 * DX, 6 * DX)) == 1
    assert np.isnan(contact_angle_local_fit(p, RIGHT, 0.0, 0.0, DX)[0])
    assert np.isnan(contact_angle_circle_fit(p[:2], 0.0, DX)["left_deg"])


# ---------------------------------------------------------------- accuracy sweeps

@settings(max_examples=30, deadline=None)
@given(theta=st.floats(25.0, 155.0), x_off=st.floats(0.0, 1.0), r_off=st.floats(0.0, 1.0))
def test_circle_fit_on_lattice_caps(theta, x_off, r_off):
    """Kasa circle fit of a staircase cap with random sub-dx placement: within 2 degrees, contact points
    within one dx."""
    R = cap_radius(theta) + r_off * DX
    x, ph, xc = lattice_cap(theta, R, x_off)
    m = measure_contact_angles(x, ph, 0.0, H, DX, method="circle")
    assert m["method"] == "circle"
    assert abs(m["left_deg"] - theta) <= 2.0 and abs(m["right_deg"] - theta) <= 2.0
    xl, xr = exact_contacts(theta, R, xc)
    assert abs(m["x_left"] - xl) <= DX and abs(m["x_right"] - xr) <= DX


@settings(max_examples=30, deadline=None)
@given(theta=st.floats(25.0, 155.0), x_off=st.floats(0.0, 1.0), r_off=st.floats(0.0, 1.0),
       phase=st.floats(0.0, 1.0))
def test_local_and_circle_fit_on_ring_caps(theta, x_off, r_off, phase):
    """Resolved (ring-sampled) caps: local fit within 3 degrees (measured: 0.6), circle fit within 2
    (measured: 0.02), contact x within dx/2, on both sides."""
    R = cap_radius(theta) + r_off * DX
    x, ph, xc = ring_cap(theta, R, phase, x_off)
    xl, xr = exact_contacts(theta, R, xc)
    m = measure_contact_angles(x, ph, 0.0, H, DX)
    assert m["method"] == "local"
    assert abs(m["left_deg"] - theta) <= 3.0 and abs(m["right_deg"] - theta) <= 3.0
    assert abs(m["x_left"] - xl) <= 0.5 * DX and abs(m["x_right"] - xr) <= 0.5 * DX
    c = measure_contact_angles(x, ph, 0.0, H, DX, method="circle")
    assert abs(c["left_deg"] - theta) <= 2.0 and abs(c["right_deg"] - theta) <= 2.0


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
@pytest.mark.parametrize("kind, offset", [("ring", 0.0), ("ring", 0.5), ("lattice", 0.0), ("lattice", 0.5)])
def test_left_right_symmetry(theta, kind, offset):
    """Mirror-symmetric placements (ring phase 0 or 1/2; lattice centre on a cell edge or centre): the
    local fit's left and right angles agree within 0.5 degree and the contact points are mirror images."""
    R = cap_radius(theta)
    if kind == "ring":
        x, ph, xc = ring_cap(theta, R, phase=offset)
    else:
        x, ph, xc = lattice_cap(theta, R, x_off=offset)
    m = measure_contact_angles(x, ph, 0.0, H, DX)
    assert abs(m["left_deg"] - m["right_deg"]) <= 0.5
    assert abs((m["x_left"] + m["x_right"]) / 2 - xc) < 1e-3 * DX
    if kind == "ring":
        assert abs(m["left_deg"] - theta) <= 3.0


def test_local_fit_on_a_staircase_is_not_identifiable():
    """Why the local-fit bound is asserted on ring caps only: the lattice caps (90 deg, R = 25 dx) and
    (99 deg, R = 21.75 dx) have the same cells within 7 dx of the floor near their right contact points,
    so every fit restricted to the 1.5-6 dx band returns the same angle for both: one of them is at least
    4.5 degrees off, whatever the fit."""
    xa, pa, ca = lattice_cap(90.0, 25 * DX, 0.3, margin=12)
    xb, pb, cb = lattice_cap(99.0, 21.75 * DX, 2.95, margin=12)
    xr = ca + 25 * DX

    def window(x, ph):
        sel = (x[:, 1] > 0) & (x[:, 1] < 7 * DX) & (np.abs(x[:, 0] - xr) < 6 * DX)
        k = np.round(x[sel] / DX - 0.5).astype(int)
        order = np.lexsort((k[:, 0], k[:, 1]))
        return k[order], ph[sel][order]

    (ka, oa), (kb, ob) = window(xa, pa), window(xb, pb)
    assert np.array_equal(ka, kb) and np.array_equal(oa, ob)
    ta = contact_angle_local_fit(points_of(xa, pa), RIGHT, 0.0, xr, DX, x_split=ca)[0]
    tb = contact_angle_local_fit(points_of(xb, pb), RIGHT, 0.0, xr, DX, x_split=cb)[0]
    assert ta == pytest.approx(tb, abs=1e-9)
    assert max(abs(ta - 90.0), abs(tb - 99.0)) >= 4.5
    # the circle fit, which uses the whole cap, tells them apart
    assert abs(measure_contact_angles(xa, pa, 0.0, H, DX, method="circle")["right_deg"] - 90.0) < 2.0
    assert abs(measure_contact_angles(xb, pb, 0.0, H, DX, method="circle")["right_deg"] - 99.0) < 2.0


def test_measure_api_edge_cases():
    x, ph, _ = lattice_cap(60.0, 25 * DX)
    with pytest.raises(ValueError):
        measure_contact_angles(x, ph, 0.0, H, DX, method="bogus")
    gas_only = np.where(ph == LIQUID, GAS, ph).astype(np.int8)
    m = measure_contact_angles(x, gas_only, 0.0, H, DX)
    assert set(m) == {"left_deg", "right_deg", "x_left", "x_right", "method"}
    assert np.isnan(m["left_deg"]) and np.isnan(m["right_deg"])


# ---------------------------------------------------------------------------------------------------------
# profile distance (shape validation against a reference drop profile)

def _lattice_inside(profile_x, profile_y, nx=80, ny=30):
    """Lattice cells (k + 1/2) dx above the floor y = 0: liquid inside the closed profile, gas outside."""
    from refsph.contact.measure import points_in_polygon
    gx, gy = np.meshgrid((np.arange(nx) - nx / 2 + 0.5) * DX, (np.arange(ny) + 0.5) * DX)
    x = np.stack([gx.ravel(), gy.ravel()], 1)
    prof = np.stack([profile_x, profile_y], 1)
    phase = np.where(points_in_polygon(x, prof), LIQUID, GAS)
    return x, phase


def _interface(x, phase):
    pl = find_pairs(x, 1.5 * DX)
    return interface_points(x, phase, pl.i, pl.j, DX)


@pytest.mark.parametrize("theta", [40.0, 60.0, 90.0, 120.0])
def test_profile_distance_of_a_lattice_drop_to_its_own_profile_is_below_half_a_spacing(theta):
    """Lattice cells filled inside the Young-Laplace drop (2.6 x 1.3 mm of water, gravity): their interface
    points lie within half a spacing of the profile in RMS and unbiased within 0.15 dx."""
    from verification.analytic.young_laplace import sessile_drop
    from refsph.contact.measure import profile_distance
    d = sessile_drop(2.6e-3 * 1.3e-3, theta, 0.072, 999.0, 9.81)
    x, phase = _lattice_inside(d["x"], d["y"])
    r = profile_distance(_interface(x, phase), d["x"], d["y"], DX)
    assert r["n"] > 30
    assert r["rms_dx"] < 0.5
    assert abs(r["mean_signed_dx"]) < 0.15
    assert r["max_dx"] < 1.0


def test_profile_distance_sees_a_profile_one_spacing_too_high():
    """Against the same profile raised by 1 dx the points sit about 1 dx inside it: signed mean near -1 dx."""
    from verification.analytic.young_laplace import sessile_drop
    from refsph.contact.measure import profile_distance
    d = sessile_drop(2.6e-3 * 1.3e-3, 60.0, 0.072, 999.0, 9.81)
    x, phase = _lattice_inside(d["x"], d["y"])
    pts = _interface(x, phase)
    r = profile_distance(pts, d["x"], d["y"] + DX, DX)
    assert -1.2 < r["mean_signed_dx"] < -0.6
    assert 0.6 < r["rms_dx"] < 1.3


@given(st.floats(0.1, 0.9), st.floats(0.1, 0.9))
@settings(max_examples=30, deadline=None)
def test_points_in_polygon_matches_the_unit_disk(px, py):
    from refsph.contact.measure import points_in_polygon
    t = np.linspace(0, 2 * np.pi, 721)[:-1]
    circle = np.stack([0.5 + 0.4 * np.cos(t), 0.5 + 0.4 * np.sin(t)], 1)
    r = np.hypot(px - 0.5, py - 0.5)
    if abs(r - 0.4) > 1e-3:
        assert points_in_polygon([[px, py]], circle)[0] == (r < 0.4)


# ---------------------------------------------------------------- the drop's top (shape angles from area and height)

@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
def test_interface_apex_height_on_exact_circle_points_and_ring_caps(theta):
    """Points on the cap circle: the vertex of the quadratic is its top yc + R within 0.002 dx (the circle's
    quartic term over +-5 dx).  Ring caps with random radius, phase and centre: the interface points' apex is
    the circle's top within 0.01 dx (measured 0.003)."""
    p, R = _circle_cap_points(theta)
    yc = -R * np.cos(np.radians(theta))
    assert abs(interface_apex_height(p, 0.0, 0.0, DX) - (yc + R)) < 2e-3 * DX
    rng = np.random.default_rng(int(theta))
    for _ in range(5):
        Rk = R + rng.uniform() * DX
        x, ph, xc = ring_cap(theta, Rk, rng.uniform(), rng.uniform())
        top = -Rk * np.cos(np.radians(theta)) + Rk
        assert abs(interface_apex_height(points_of(x, ph), xc, 0.0, DX) - top) < 1e-2 * DX


@pytest.mark.parametrize("theta", [60.0, 120.0])
def test_interface_apex_height_scatters_less_than_the_top_particle(theta):
    """0.05 dx Gaussian noise on a ring cap's particles (40 draws): the apex of the interface points scatters
    less than 0.7 times the highest liquid particle's height (+ dx/2; measured 0.33-0.62 over 5 angles and 3
    placements) and stays unbiased within 0.01 dx, while the highest particle is biased up by the noise (the
    largest of many; measured +0.02 to +0.06 dx).  The highest particle is what the one-particle cap reads."""
    R = cap_radius(theta) + 0.3 * DX
    top = R - R * np.cos(np.radians(theta))
    x, ph, xc = ring_cap(theta, R, 0.25, 0.4)
    rng = np.random.default_rng(7)
    apex, high = [], []
    for _ in range(40):
        xn = x + rng.normal(0.0, 0.05 * DX, x.shape)
        apex.append(interface_apex_height(points_of(xn, ph), xc, 0.0, DX) - top)
        high.append(xn[ph == LIQUID, 1].max() + 0.5 * DX - top)
    assert np.std(apex) < 0.7 * np.std(high)
    assert abs(np.mean(apex)) < 0.01 * DX < np.mean(high)


def test_interface_apex_height_on_the_axis_flat_tops_and_too_few_points():
    """The fit is read on the axis: a flat top (a young square lump) gives its height, a parabola its value at
    the axis, off its vertex too; points outside the window or in the lower half do not count; fewer than 5
    points: nan, not a number from a bad fit."""
    u = np.linspace(-4, 4, 9) * DX
    assert np.isnan(interface_apex_height(np.zeros((0, 2)), 0.0, 0.0, DX))
    assert np.isnan(interface_apex_height(np.stack([u[:3], np.full(3, 5 * DX)], 1), 0.0, 0.0, DX))
    assert interface_apex_height(np.stack([u, np.full(9, 5 * DX)], 1), 0.0, 0.0, DX) == pytest.approx(5 * DX)
    par = np.stack([u, 5 * DX - u * u / (10 * DX)], 1)
    assert interface_apex_height(par, 0.0, 0.0, DX) == pytest.approx(5 * DX)
    assert interface_apex_height(par, DX, 0.0, DX) == pytest.approx(4.9 * DX)
    far = np.array([[7.0, 4.0], [0.0, 1.0], [-8.0, 4.5]]) * DX         # off the window, in the lower half
    assert interface_apex_height(np.vstack([par, far]), 0.0, 0.0, DX) == pytest.approx(5 * DX)


# ------------------------------------------------------------------------------------------------------------
# D36: the arc sensor's curve bends with gravity as the Young-Laplace law says
def _exact_young_laplace_points(theta, dx, g, spacing=0.5):
    """Points every `spacing` dx along the exact 2D sessile drop (refsph.analytic.sessile_drop) of the Fig. 9 lump's
    area, water, with gravity g; returns (points, half width)."""
    from refsph.analytic import sessile_drop
    d = sessile_drop(2.6e-3 * 1.3e-3, theta, 0.072, 1000.0, g, n=4000)
    x, y = d["x"], d["y"]
    s = np.r_[0.0, np.cumsum(np.hypot(np.diff(x), np.diff(y)))]
    ss = np.arange(0.0, s[-1], spacing * dx)
    return np.c_[np.interp(ss, s, x), np.interp(ss, s, y)], d["half_width"]


def _arc_sensor(pts, a, side, dx, gradient):
    k, at = interface_curvature_local(pts, side, 0.0, 0.0, dx, 1.5 * dx, 12 * dx, with_centroid=True)
    return contact_angle_local_fit(pts, side, 0.0, side * a, dx, 1.5 * dx, 6 * dx, x_split=0.0, curvature=k,
                                   curvature_at=at, curvature_gradient=gradient)[0]


@pytest.mark.parametrize("theta", [30, 60, 90, 120, 150])
def test_gravity_arc_sensor_d36_reads_the_exact_young_laplace_drop(theta):
    """On the exact Young-Laplace drop with gravity (Bond number 0.46) the D36 sensor reads theta_eq within 0.2 deg
    at dx = 0.1 mm and 0.03 deg at 0.05 mm on both sides, converging with dx; the constant circle of D22 (no
    gradient) reads it 1.5-2.7 deg low at 0.1 mm, which is what put the refsph preset's drops 2 deg high."""
    g = 9.81
    G = np.array([0.0, -(1000.0 - 1.0) * g / 0.072])
    err = {}
    for dx in (2e-4, 1e-4, 5e-5):
        pts, a = _exact_young_laplace_points(theta, dx, g)
        err[dx] = max(abs(_arc_sensor(pts, a, side, dx, G) - theta) for side in (LEFT, RIGHT))
    assert err[1e-4] < 0.2 and err[5e-5] < 0.03
    assert err[5e-5] < err[1e-4] < err[2e-4]
    pts, a = _exact_young_laplace_points(theta, 1e-4, g)
    assert _arc_sensor(pts, a, RIGHT, 1e-4, None) - theta < -1.5


def test_gravity_arc_sensor_d36_without_gravity_is_the_circle_exactly():
    """G = 0 (or None) gives D22's circle bit for bit; on points of an exact circle both read the angle to 1e-4 deg."""
    pts, a = _exact_young_laplace_points(75.0, 1e-4, 0.0)
    for side in (LEFT, RIGHT):
        assert _arc_sensor(pts, a, side, 1e-4, None) == _arc_sensor(pts, a, side, 1e-4, np.zeros(2))
        assert abs(_arc_sensor(pts, a, side, 1e-4, None) - 75.0) < 1e-4


@settings(max_examples=60, deadline=None)
@given(k0=st.floats(-0.2, 0.2), s_max=st.floats(0.5, 4.0))
def test_young_laplace_curve_with_constant_curvature_is_the_circle(k0, s_max):
    """young_laplace_curve with kt = kn = 0 is the circle (1 - sqrt(1 - k^2 s^2))/k of D22 to the trapezoidal rule's
    accuracy, and g(0) = g'(0) = 0."""
    from refsph.contact.measure import _circle_term, young_laplace_curve, young_laplace_term
    grid = np.linspace(-s_max, s_max, 4000)
    curve = young_laplace_curve(k0, 0.0, 0.0, grid)
    s = np.linspace(-s_max, s_max, 37)
    g, dg = young_laplace_term(s, curve)
    gc, dgc = _circle_term(s, 0.5 * k0)
    assert np.allclose(g, gc, atol=1e-6) and np.allclose(dg, dgc, atol=1e-6)
    assert young_laplace_term(0.0, curve)[0] == 0.0 and young_laplace_term(0.0, curve)[1] == 0.0


@settings(max_examples=60, deadline=None)
@given(k0=st.floats(-0.5, 0.5), kt=st.floats(-0.05, 0.05), kn=st.floats(-0.05, 0.05), a=st.floats(-30.0, 10.0),
       b=st.floats(-30.0, 10.0), n=st.integers(1, 400))
def test_young_laplace_curve_is_the_loop_ports_two_directions(k0, kt, kn, a, b, n):
    """The vectorised curve (both directions from s = 0 in one padded array) equals the loop port's two separate
    sweeps (tests/loop_contact.py) node for node, nan from the same node on, for grids on either side of 0 or
    across it."""
    from refsph.contact.measure import young_laplace_curve
    from tests import loop_contact as lc
    grid = np.linspace(min(a, b), max(a, b), n)
    got = young_laplace_curve(k0, kt, kn, grid)
    want = lc.young_laplace_curve(k0, kt, kn, grid.tolist())
    for g, w in zip(got, want):
        w = np.array(w)
        assert g.shape == w.shape and np.array_equal(np.isnan(g), np.isnan(w))
        assert np.allclose(g[~np.isnan(g)], w[~np.isnan(w)], rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(k0=st.floats(0.01, 0.1), kt=st.floats(-0.01, 0.01), kn=st.floats(-0.01, 0.01))
def test_young_laplace_curve_has_the_curvature_it_was_given(k0, kt, kn):
    """The curve's own curvature w'' / (1 + w'^2)^(3/2), by finite differences, is k0 + kt s + kn w (the law): to the
    trapezoidal rule's accuracy in k0 and kt, and the small correction kn w to within 2% (it is taken from the
    first pass's w)."""
    from refsph.contact.measure import young_laplace_curve
    z, w, dw = young_laplace_curve(k0, kt, kn, np.linspace(-4.0, 4.0, 8000))
    ok = np.isfinite(w) & np.r_[True, np.diff(z) > 0]          # the inserted s = 0 node once
    z, w, dw = z[ok], w[ok], dw[ok]
    ddw = np.gradient(dw, z)
    k = ddw / (1.0 + dw * dw) ** 1.5
    inner = slice(5, -5)
    err = np.abs(k - (k0 + kt * z + kn * w))[inner]
    assert err.max() <= 2e-5 + 0.02 * abs(kn) * np.abs(w).max()
