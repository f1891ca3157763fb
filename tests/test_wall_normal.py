"""The wall-normal contact condition (refsph.contact.wall_normal) at equation level, and its Simulation stage."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refsph.contact.wall_normal import (blend_normals, blend_weight, blended_surface_tension_force, target_normals,
                                        wall_frame)


UP = np.array([0.0, 1.0])


def interface_normals(theta_deg, side=1):
    """Outward liquid normal and gas normal of a straight interface meeting a floor at theta (inside the liquid)
    at the right (side +1) or left (-1) contact point."""
    th = math.radians(theta_deg)
    n_l = np.array([side * math.sin(th), math.cos(th)])
    return n_l, -n_l


@pytest.mark.parametrize("theta", [20.0, 30.0, 60.0, 90.0, 120.0, 150.0, 165.0])
@pytest.mark.parametrize("side", [1, -1])
def test_correction_vanishes_on_an_interface_at_theta_eq(theta, side):
    n_l, n_g = interface_normals(theta, side)
    normals = np.array([n_l, n_g, n_l, n_g])
    liquid = np.array([True, False, True, False])
    d = np.array([0.0, 0.3, 1.0, 5.0]) * 1e-4
    nw = np.repeat(UP[None], 4, 0)
    nstar, g = target_normals(normals, liquid, nw, theta)
    assert np.allclose(nstar, normals, atol=1e-12) and np.all(g == 1.0)
    out, w = blend_normals(normals, np.ones(4, bool), liquid, d, nw, theta, 0.0, 3e-4)
    assert np.allclose(out, normals, atol=1e-12)
    assert w[0] == 1.0 and w[3] == 0.0


@pytest.mark.parametrize("theta_eq, theta", [(60.0, 80.0), (120.0, 100.0), (90.0, 60.0)])
def test_target_turns_an_interface_towards_theta_eq(theta_eq, theta):
    n_l, n_g = interface_normals(theta)
    nstar, _ = target_normals(np.array([n_l, n_g]), np.array([True, False]), np.repeat(UP[None], 2, 0), theta_eq)
    el, eg = interface_normals(theta_eq)
    assert np.allclose(nstar[0], el) and np.allclose(nstar[1], eg)


def test_blend_weight_limits_and_shapes():
    d = np.linspace(-1.0, 4.0, 501)
    for shape in ("linear", "smooth"):
        f = blend_weight(d, 0.5, 2.5, shape)
        assert np.all(f[d <= 0.5] == 0.0) and np.all(f[d >= 2.5] == 1.0)
        assert np.all(np.diff(f) >= 0.0)
        assert abs(float(blend_weight(1.5, 0.5, 2.5, shape)) - 0.5) < 1e-12
    # the smooth step is C1: zero slope at both edges
    e = 1e-6
    for x0 in (0.5, 2.5):
        s = (blend_weight(x0 + e, 0.5, 2.5, "smooth") - blend_weight(x0 - e, 0.5, 2.5, "smooth")) / (2 * e)
        assert abs(s) < 1e-5
    assert np.array_equal(blend_weight(np.array([0.0, 1.0, 2.0]), 1.0, 1.0), [0.0, 0.0, 1.0])
    with pytest.raises(ValueError):
        blend_weight(d, 0.0, 1.0, "cubic")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=20), st.floats(5.0, 175.0),
       st.floats(-1.0, 5.0), st.floats(-0.5, 0.5))
def test_blended_normals_are_unit(angles, theta_eq, d, tilt):
    a = np.array(angles)
    n = np.stack([np.cos(a), np.sin(a)], 1)
    nw = np.repeat(np.array([[-math.sin(tilt), math.cos(tilt)]]), len(a), 0)
    liquid = np.arange(len(a)) % 2 == 0
    out, w = blend_normals(n, np.ones(len(a), bool), liquid, np.full(len(a), d), nw, theta_eq, 0.0, 2.0)
    mag = np.linalg.norm(out, axis=1)
    assert np.allclose(mag, 1.0)
    assert np.all((w >= 0) & (w <= 1))


def test_parallel_normal_keeps_its_direction_and_the_fade_is_continuous():
    nw = np.repeat(UP[None], 3, 0)
    eps = 1e-9
    n = np.array([[0.0, 1.0], [eps, 1.0], [-eps, 1.0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    out, w = blend_normals(n, np.ones(3, bool), np.ones(3, bool), np.zeros(3), nw, 60.0, 0.0, 1.0)
    assert np.allclose(out, n, atol=1e-7)          # t undefined (or nearly): the correction fades out, no flip
    # and rows without a normal stay zero
    out, _ = blend_normals(n, np.zeros(3, bool), np.ones(3, bool), np.zeros(3), nw, 60.0, 0.0, 1.0)
    assert np.all(out == 0.0)


def test_wall_frame_flat_and_curved():
    from refsph.walls import curved_floor_walls, project_on_curve, sinusoid
    x = np.array([[1e-3, 3e-4], [2e-3, 1e-4]])
    d, n = wall_frame(x, y_wall=1e-4)
    assert np.allclose(d, [2e-4, 0.0]) and np.allclose(n, [[0, 1], [0, 1]])
    w = curved_floor_walls(8e-3, 4e-3, 1e-4, 3, sinusoid(1e-3, 8e-3, 4e-3))
    p = np.array([[3e-3, 1.2e-3], [4e-3, 0.5e-3]])
    d, n = wall_frame(p, curve=w.curve)
    pr = project_on_curve(p, w.curve)
    assert np.allclose(d, pr["distance"]) and np.allclose(n, pr["normal"])


def test_correction_vanishes_against_a_tilted_wall():
    """On a wall tilted by phi (a curved floor's local tangent), an interface at theta_eq to that tangent is
    left unchanged; measured against the horizontal instead it would be corrected."""
    phi = math.radians(25.0)
    t = np.array([math.cos(phi), math.sin(phi)])
    nw = np.array([-math.sin(phi), math.cos(phi)])
    theta = math.radians(70.0)
    n_l = math.sin(theta) * t + math.cos(theta) * nw        # right contact point, liquid on the -t side
    out, _ = blend_normals(np.array([n_l, -n_l]), np.ones(2, bool), np.array([True, False]), np.zeros(2),
                           np.array([nw, nw]), 70.0, 0.0, 1.0)
    assert np.allclose(out, [n_l, -n_l])
    out, _ = blend_normals(np.array([n_l]), np.ones(1, bool), np.array([True]), np.zeros(1), UP[None], 70.0, 0.0, 1.0)
    assert not np.allclose(out, [n_l])


def test_blended_force_direction_and_no_normal_rows():
    k = np.array([2.0, 2.0, 0.0])
    g = np.array([[3.0, 4.0], [0.0, 2.0], [1.0, 0.0]])
    n = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    f = blended_surface_tension_force(k, g, n, 0.5, np.array([True, True, False]))
    assert np.allclose(f, [[-5.0, 0.0], [0.0, -2.0], [0.0, 0.0]])


# ------------------------------------------------------------------------------------------------------------
# the stages (scene override contact=wall-normal) on frozen caps

def _cap_force(theta_eq, theta_act, model="wall_normal", nx=50, hf=1.5, shift=0.25):
    from verification.contact_balance.measure import cap_balance
    from verification.contact_balance.states import cap_scene, make_cap
    sc = cap_scene(nx, hf, theta_eq_deg=theta_eq)
    cap = make_cap(sc, "flat", theta_act, shift)
    return cap_balance(model, sc, cap, sigma_eff=0.072 * 0.96)


def _frozen(model, extra=(), theta_eq=60.0, theta_act=70.0):
    from refsph.simulation import Simulation
    from verification.contact_balance.models import model_scene
    from verification.contact_balance.states import cap_scene, make_cap
    sc = cap_scene(50, 1.5, theta_eq_deg=theta_eq)
    cap = make_cap(sc, "flat", theta_act, 0.3)
    sim = Simulation(model_scene(model, sc, extra=extra), particles=(cap.positions, cap.phase, cap.walls))
    sim.update_contact_line()
    return sim, sim.evaluate(sim.x, sim.u)


def test_stage_without_blend_is_the_stock_surface_tension():
    """With the blend switched off (no particle within outer = 1e-6 h of the floor) the wall-normal stages give
    the force of no contact model (uncoloured dummies); with the default blend they do not."""
    _, ea = _frozen("none")
    _, eb = _frozen("wall_normal", ["contact.inner=0.0", "contact.outer=1e-6"])
    assert "wall_normal" in eb.out and eb.out["wall_normal"]["weight"].max() == 0.0
    scale = np.abs(ea.f_surface).max()
    assert np.allclose(ea.f_surface, eb.f_surface, rtol=1e-10, atol=1e-9 * scale)
    _, ec = _frozen("wall_normal")
    w = ec.out["wall_normal"]["weight"]
    assert w.max() == 1.0 and np.abs(ec.f_surface - ea.f_surface).max() > 1e-3 * scale


@pytest.mark.parametrize("theta_eq", [60.0, 120.0])
def test_cap_young_force_has_the_sign_of_cos_theta_eq_minus_cos_theta(theta_eq):
    """The net tangential force on each half, minus the free arc's part, is outward (spreading) when the cap is
    steeper than theta_eq and inward when it is flatter, as sigma (cos theta_eq - cos theta_act)."""
    for d in (-12.0, 12.0):
        r = _cap_force(theta_eq, theta_eq + d)
        for side in (1, -1):
            assert np.sign(r[side]["analytic"]) == np.sign(r[side]["ideal"]) == np.sign(d)


def test_left_and_right_halves_mirror_on_a_centred_cap():
    r = _cap_force(90.0, 96.0, shift=0.0)
    assert abs(r[1]["F"] - r[-1]["F"]) < 1e-9 * abs(r[1]["F"])


def test_drop_spreads_to_theta_eq_and_not_into_a_film():
    """Dynamic: a 50x25 cap released at 90 deg on a theta_eq = 60 floor (g = 0, mu_l = 0.1 Pa s) is within 3 deg
    of 60 after 8000 steps (17 ms; 61.5 deg measured).  The frozen-state balance alone does not catch a drop that
    keeps spreading: Eq. 9 as printed with the blended curvature passed it and was at 50.5 deg here, on its way
    to a film (docs/deviations.md D35)."""
    from verification.contact_balance.dynamic import run
    circle, _, rows = run("wall_normal", 60.0, 90.0, nx=50, steps=8000, every=4000, log=lambda *a: None)
    assert rows[-1]["step"] == 8000
    assert abs(rows[-1]["circle_deg"] - 60.0) < 3.0, rows[-1]
