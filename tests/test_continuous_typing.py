"""The continuous virtual interface (refsph.contact.continuous_typing): the smooth step, the signed distance,
the fractional colour's limits, Eq. 12's linearity in a dummy's fraction, the paper's typed computation as the
sharp limit (exactly), and the continuity that is the point of the model."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from refsph import GAS, LIQUID
from refsph.contact.continuous_typing import (fractional_colour, fractional_colour_gradient, signed_line_distance,
                                              smooth_step)
from refsph.contact.virtual_interface import desired_line_direction, liquid_side_of_line, type_dummies
from refsph.neighbours import PairIndex, find_pairs
from refsph.kernel import kernel_pair_values
from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation
from refsph.walls import box_walls

BOX = (6e-3, 3e-3)
AREA = 2.6e-3 * 1.3e-3


def shifted_lines(lines, d):
    """Copies of the desired lines with their wall points moved by d along their own wall tangents."""
    return [dataclasses.replace(c, p_wall=np.asarray(c.p_wall) + d * np.asarray(c.tangent)) for c in lines]


def cap_state(theta_deg=60.0, shift=0.3, nx=30, h_factor=1.0, theta_eq=60.0, adjust_delta=1.0, model=None):
    """A lattice-sampled circular cap of the Fig. 9 area on the floor of a small box: (scene, particles, x_c).
    model: None (the paper's virtual interface with Eq. 21 of delta adjust_delta, the line through p) or a dict of
    the continuous virtual interface's fields."""
    dx = BOX[0] / nx
    layers = 3 if h_factor <= 1 else 5
    sc = builtin_scene("sessile", "paper").replace(box_x=BOX[0], box_y=BOX[1], nx=nx, gravity=0.0,
                                                   theta_eq_deg=theta_eq)
    ov = [f"numerics.h_factor={h_factor}", f"wall.layers={layers}", "numerics.curvature=renormalised",
          "numerics.interface_curvature=true", "contact.anchor=p"]
    if model is None:
        ov += ["contact.adjust=eq21", f"contact.adjust.delta={adjust_delta}"]
    else:
        ov += ["contact=continuous-virtual-interface"] + (["contact.adjust=eq21", f"contact.adjust.delta={adjust_delta}"]
                                                         if adjust_delta > 0 else [])
        ov += [f"contact.{k}={v}" for k, v in model.items()]
    sc = apply_overrides(sc, ov)
    g = (np.arange(nx) + 0.5) * dx, (np.arange(int(round(BOX[1] / dx))) + 0.5) * dx
    X, Y = np.meshgrid(*g, indexing="xy")
    pos = np.stack([X.ravel(), Y.ravel()], 1)
    th = math.radians(theta_deg)
    R = math.sqrt(AREA / (th - math.sin(th) * math.cos(th)))
    xc, yc = 0.5 * BOX[0] + shift * dx, -R * math.cos(th)
    phase = np.where(((pos - [xc, yc]) ** 2).sum(1) < R * R, LIQUID, GAS).astype(np.int8)
    return sc, (pos, phase, box_walls(BOX[0], BOX[1], dx, layers, -1)), xc


def test_smooth_step_limits_symmetry_and_c1():
    q = np.linspace(-1.5, 1.5, 301)
    S = smooth_step(q)
    assert np.all(S[q <= -1] == 0.0) and np.all(S[q >= 1] == 1.0)
    assert smooth_step(0.0) == 0.5
    np.testing.assert_allclose(smooth_step(-q), 1.0 - S, atol=1e-15)
    assert np.all(np.diff(S) >= 0)
    eps = 1e-6                                   # C1: the slope vanishes at both ends
    assert abs(smooth_step(1 - eps) - 1) / eps < 1e-5 and abs(smooth_step(-1 + eps)) / eps < 1e-5


@pytest.mark.parametrize("theta", [30.0, 90.0, 135.0])
@pytest.mark.parametrize("side", [1, -1])
def test_signed_distance_sign_and_size(theta, side):
    tau, nrm, pw = np.array([side, 0.0]), np.array([0.0, 1.0]), np.array([0.4, 0.0])
    t = desired_line_direction(theta, tau, nrm)
    pts = np.random.default_rng(1).uniform(-1, 1, (200, 2))
    s = signed_line_distance(pts, pw, t, tau, nrm)
    assert np.array_equal(s > 0, liquid_side_of_line(pts, pw, t, tau, nrm))
    # the distance is Euclidean: the foot p + s n_line lies on the line
    nl = np.array([-t[1], t[0]]) / np.hypot(*t)
    foot = pts - (s * np.sign(tau[0] * nrm[1] - tau[1] * nrm[0]))[:, None] * nl
    d = foot - pw
    np.testing.assert_allclose(t[0] * d[:, 1] - t[1] * d[:, 0], 0.0, atol=1e-14)


def _typed(theta_act=60.0, **kw):
    sc, parts, _ = cap_state(theta_act, **kw)
    sim = Simulation(sc, particles=parts)
    sim.update_contact_line()
    return sim


def test_sharp_fraction_is_the_papers_typing():
    sim = _typed(66.0)
    th = sim.scene.theta_eq_deg
    for d in (0.0, 0.37 * sim.dx, -0.81 * sim.dx):
        lines = shifted_lines(sim.contact_lines, d)
        typed = type_dummies(sim.wall_x, lines, th, reach=sim.typing_reach())
        frac = fractional_colour(sim.walls, lines, th, sim.typing_reach(), 1e-9 * sim.dx)
        assert np.array_equal(frac, (typed == LIQUID).astype(float))
        wide = fractional_colour(sim.walls, lines, th, sim.typing_reach(), 1.0 * sim.dx)
        assert np.any((wide > 0) & (wide < 1)) and np.all((wide >= 0) & (wide <= 1))
        # far from the lines (beyond the step's half-width) the wide fraction is the typing too
        far = np.ones(len(frac), bool)
        for c in lines:
            s = signed_line_distance(sim.wall_x, c.p_wall, desired_line_direction(th, c.tangent, c.normal),
                                     c.tangent, c.normal)
            far &= np.abs(s) > sim.dx
        assert np.array_equal(wide[far], frac[far])


def _pairs(x, h):
    pl = find_pairs(x, 3 * h)
    rx, ry = x[pl.i, 0] - x[pl.j, 0], x[pl.i, 1] - x[pl.j, 1]
    W, F = kernel_pair_values(rx * rx + ry * ry, h)
    return PairIndex(pl.i, pl.j, len(x)), W, F, rx, ry


def test_colour_gradient_is_affine_in_a_dummy_fraction():
    """Fluid rows of Eq. 12 are affine in each dummy's c; a dummy's own gradient keeps its direction through
    c = 1/2 (no cancellation of the two readings)."""
    rng = np.random.default_rng(3)
    dx = 1e-4
    g = (np.arange(12) + 0.5) * dx
    X, Y = np.meshgrid(g, g - 3 * dx, indexing="xy")
    x = np.stack([X.ravel(), Y.ravel()], 1) + rng.uniform(-0.1, 0.1, (144, 2)) * dx
    fluid = x[:, 1] > 0
    c = np.where(x[:, 0] < 6 * dx, 1.0, 0.0)
    crho = np.where(c > 0.5, 1000.0, 1.0) * (1 + 0.01 * rng.uniform(-1, 1, len(x)))
    V = np.full(len(x), dx * dx)
    pi, W, F, rx, ry = _pairs(x, dx)
    k = int(np.nonzero(~fluid & (np.abs(x[:, 0] - 6 * dx) < dx) & (x[:, 1] > -dx))[0][0])
    out = []
    for ck in (0.0, 0.3, 1.0, 0.5):
        cc = c.copy()
        cc[k] = ck
        out.append(fractional_colour_gradient(pi, F, rx, ry, cc, fluid, crho, V, 1000.0, 1.0))
    g0, g3, g1, g5 = out
    np.testing.assert_allclose(g3[fluid], 0.7 * g0[fluid] + 0.3 * g1[fluid], rtol=1e-12, atol=1e-9)
    assert np.abs(g1[fluid] - g0[fluid]).max() > 1.0          # the dummy's fraction does change them
    m = g5[k] / np.hypot(*g5[k])
    assert np.hypot(*g5[k]) > 0.1 * min(np.hypot(*g0[k]), np.hypot(*g1[k]))
    # both readings are oriented liquid -> gas (dummy rows: c G^L - (1 - c) G^G), so the mixture points with both
    assert m @ (g1[k] / np.hypot(*g1[k])) > 0 and m @ (g0[k] / np.hypot(*g0[k])) > 0


@pytest.mark.parametrize("h_factor,theta_act", [(1.0, 52.0), (1.5, 70.0)])
@pytest.mark.parametrize("delta", [0.0, 1.0])
def test_sharp_limit_is_the_papers_force_exactly(h_factor, theta_act, delta):
    """width -> 0 and q_ref = 0: Eqs. 9-14 (+ Eq. 21) with fractional colour are the stock typed computation."""
    sc, parts, _ = cap_state(theta_act, h_factor=h_factor, adjust_delta=delta)
    ref = Simulation(sc, particles=parts)
    ref.update_contact_line()
    e0 = ref.evaluate(ref.x, ref.u)
    sc1, _, _ = cap_state(theta_act, h_factor=h_factor, adjust_delta=delta, model=dict(width=1e-9, q_ref=0.0, anchor="p"))
    sim = Simulation(sc1, particles=parts)
    sim.update_contact_line()
    e1 = sim.evaluate(sim.x, sim.u)
    assert np.array_equal(sim.wall_fraction, (ref.wall_colour == LIQUID).astype(float))
    scale = np.abs(e0.f_surface).max()
    assert np.abs(e1.f_surface - e0.f_surface).max() < 1e-9 * scale
    assert np.array_equal(e1.has_normal, e0.has_normal)


def _net_liquid_force_x(sim, ev, xc):
    liq = sim.fluid_props["phase"] == LIQUID
    f = ev.f_surface[:sim.nf, 0] * ev.volume[:sim.nf]
    return float(f[liq & (sim.x[:, 0] > xc)].sum())


def test_continuous_in_the_line_position():
    """Moving the desired lines across one dx in 16 steps: the right half's Eq. 9 force jumps where a typed dummy
    flips; with the fractional colour (width 1 dx) the largest step is several times smaller."""
    sc, parts, xc = cap_state(60.0, h_factor=1.5, adjust_delta=0.0, model=dict(width=1.0, anchor="p"))
    sim = Simulation(sc, particles=parts)
    sim.update_contact_line()
    base = sim.contact_lines
    th = sc.theta_eq_deg
    stock, cont = [], []
    for d in np.linspace(0.0, sim.dx, 17):
        lines = shifted_lines(base, d)
        for frac, out in ((type_dummies(sim.wall_x, lines, th, reach=sim.typing_reach()) == LIQUID, stock),
                          (fractional_colour(sim.walls, lines, th, sim.typing_reach(), 0.5 * sim.dx), cont)):
            sim.wall_fraction = np.asarray(frac, float)
            out.append(_net_liquid_force_x(sim, sim.evaluate(sim.x, sim.u), xc))
    js, jc = np.abs(np.diff(stock)).max(), np.abs(np.diff(cont)).max()
    assert js > 1e-4                                  # the typed line does kick (N/m)
    assert jc < js / 3, (js, jc)


@pytest.mark.parametrize("theta_eq", [60.0, 120.0])
def test_cap_young_force_is_restoring(theta_eq):
    """The right half's net tangential force beyond the free arc's -sigma (1 - cos theta_act) (its Young force)
    grows with theta_act, by at least half the ideal sigma (cos(theta_eq - 15) - cos(theta_eq + 15)) across
    +-15 deg: a cap steeper than the other is pushed outward harder (a restoring contact model).  The static
    angle itself is not asserted: at 30 x 15 particles the virtual interface holds caps several degrees off."""
    FY = []
    for dth in (-15.0, 15.0):
        th = theta_eq + dth
        sc, parts, xc = cap_state(th, nx=30, h_factor=1.5, theta_eq=theta_eq, adjust_delta=0.0,
                                  model=dict(width=1.0, anchor="p"))
        sim = Simulation(sc, particles=parts)
        sim.update_contact_line()
        F = _net_liquid_force_x(sim, sim.evaluate(sim.x, sim.u), xc)
        FY.append(F + sc.sigma * (1 - math.cos(math.radians(th))))
    ideal = sc.sigma * (math.cos(math.radians(theta_eq - 15)) - math.cos(math.radians(theta_eq + 15)))
    assert FY[1] - FY[0] > 0.5 * ideal, (FY, ideal)


def _wedge(theta_deg, x0, dx=1e-4, h_factor=1.5, side=1):
    """A lattice (cell centres) above the floor y = 0 with liquid behind the straight interface through (x0, 0)
    at theta (inside the liquid): (positions, liquid, V, wall distance, contact point with p' = (0, 0))."""
    from refsph.contact.virtual_interface import ContactPoint
    from refsph.kernel import lattice_kernel_sum
    h = h_factor * dx
    g = (np.arange(-20, 20) + 0.5) * dx
    X, Y = np.meshgrid(g, (np.arange(16) + 0.5) * dx)
    pos = np.stack([X.ravel(), Y.ravel()], 1)
    liq = side * (pos[:, 0] - x0) < -pos[:, 1] / np.tan(np.radians(theta_deg))
    V = np.full(len(pos), 1.0 / lattice_kernel_sum(h, dx))
    c = ContactPoint(side, 0, 0, 0, np.array([0.0, 0.5 * dx]), np.zeros(2), np.array([float(side), 0.0]),
                     np.array([0.0, 1.0]))
    return pos, liq, V, pos[:, 1].copy(), c, h, dx


def test_smooth_anchor_vertical_interface_between_columns_is_exact():
    from refsph.contact.continuous_typing import smooth_anchor
    for side in (1, -1):
        pos, liq, V, d, c, h, dx = _wedge(90.0, 0.0, side=side)
        a = smooth_anchor(pos, liq, V, d, c, 90.0, h, dx)
        assert abs(a.p_wall[0]) < 1e-9 * dx and a.p_wall[1] == 0.0


@pytest.mark.parametrize("theta", [45.0, 60.0, 120.0])
def test_smooth_anchor_follows_a_rigid_translation_continuously(theta):
    """The fluid moved along the wall by s (p' fixed): the anchor moves by s (to 2% of dx) and continuously
    (the D14 anchor through two particles' midpoint would stay put and then jump)."""
    from refsph.contact.continuous_typing import smooth_anchor
    pos, liq, V, d, c, h, dx = _wedge(theta, 0.31e-4)
    a0 = smooth_anchor(pos, liq, V, d, c, theta, h, dx).p_wall[0]
    for s in np.linspace(0.05, 0.6, 12) * dx:
        a = smooth_anchor(pos + [s, 0.0], liq, V, d, c, theta, h, dx).p_wall[0]
        assert abs((a - a0) - s) < 0.02 * dx, (s / dx, (a - a0) / dx)


@pytest.mark.parametrize("theta", [50.0, 130.0])
def test_smooth_anchor_mirror_symmetry(theta):
    """The mirror image of a right contact point is a left one: its anchor is the mirror image."""
    from refsph.contact.continuous_typing import smooth_anchor
    pos, liq, V, d, c, h, dx = _wedge(theta, 0.27e-4, side=1)
    ar = smooth_anchor(pos, liq, V, d, c, theta, h, dx).p_wall
    pos_m = pos * [-1.0, 1.0]
    cm = type(c)(-1, 0, 0, 0, c.p * [-1, 1], c.p_wall * [-1, 1], np.array([-1.0, 0.0]), c.normal)
    al = smooth_anchor(pos_m, liq, V, d, cm, theta, h, dx).p_wall
    assert abs(al[0] + ar[0]) < 1e-9 * dx and abs(ar[0]) > 0


def test_curved_floor_path_reduces_to_the_flat_one():
    """A 'curve' of zero amplitude: the unrolled-frame fraction and the curve-following anchor are the flat ones."""
    from refsph.contact.continuous_typing import smooth_anchor
    from refsph.walls import curved_floor_walls, sinusoid
    sim = _typed(66.0)
    dx, th = sim.dx, sim.scene.theta_eq_deg
    flat = sim.walls
    curved = curved_floor_walls(BOX[0], BOX[1], dx, sim.scene.method.wall.layers, sinusoid(0.0, 8e-3, 0.5 * BOX[0]), -1)
    assert curved.curve is not None and np.allclose(curved.positions, flat.positions, atol=1e-9 * dx)
    lines = shifted_lines(sim.contact_lines, 0.23 * dx)
    a = fractional_colour(flat, lines, th, sim.typing_reach(), 0.5 * dx)
    b = fractional_colour(curved, lines, th, sim.typing_reach(), 0.5 * dx)
    assert np.abs(a - b).max() < 1e-6 and np.any((a > 0) & (a < 1))
    liq = sim.fluid_props["phase"] == LIQUID
    V = sim.last_eval.volume[:sim.nf]
    for c in sim.contacts:
        p = smooth_anchor(sim.x, liq, V, sim.x[:, 1], c, th, sim.h, dx)
        q = smooth_anchor(sim.x, liq, V, sim.x[:, 1], c, th, sim.h, dx, curve=curved.curve)
        assert np.abs(p.p_wall - q.p_wall).max() < 1e-6 * dx and p.p_wall[0] != c.p_wall[0]
        np.testing.assert_allclose(q.tangent, c.tangent, atol=1e-9)
