"""Curved floors (paper section 4.3, Eqs. 28-30): surface points, dummy layers, projection, the groove scene,
contact points / dummy typing / invariants / contact angles on the curve, and the flat special case b = 0."""
import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from refsph import GAS, LIQUID
from refsph.contact.curved import contact_points_curved, type_dummies_curved
from refsph.contact.measure import contact_angle_local_fit_curved, interface_points, measure_contact_angles_curved
from refsph.contact.virtual_interface import ContactPoint
from refsph.scene import SceneError
from refsph.scenes import build, builtin_scene
from refsph.neighbours import find_pairs
from refsph.simulation import InstabilityError, Simulation
from refsph.walls import box_walls, curved_floor_walls, project_on_curve, sample_curve, sinusoid

DX = 1e-4
B, L = 1e-3, 3.63e-3              # the paper's tightest groove (crest radius 3.3 dx)


def groove_walls(box_x=4e-3, box_y=3e-3, b=B, wl=L, layers=3):
    f = sinusoid(b, wl, 0.5 * box_x)
    return f, curved_floor_walls(box_x, box_y, DX, layers, f)


# the method these tests were written for: h = dx, three dummy layers, Eq. 21 with the line through p
EQ21 = {"numerics.h_factor": 1.0, "wall.layers": 3, "contact": "virtual-interface", "contact.adjust": "eq21"}


def small_groove(**kw):
    """A small groove scene (80 x 30 particles) for short runs."""
    base = dict(box_x=8e-3, box_y=3e-3, nx=80, lump_x=2.4e-3, lump_y=1.4e-3, groove_amplitude=0.5e-3,
                groove_wavelength=4e-3, name="groove-test")
    method = {k: kw.pop(k) for k in list(kw) if "." in k}
    base.update(kw)
    return builtin_scene("groove").replace(**base).override(EQ21).override(method)


# --- surface points and dummies -------------------------------------------------------------------------------

def test_sinusoid_surface_points_normals_tangents_and_spacing():
    f = sinusoid(B, L, 0.0)
    pts, n, t, arc, S = sample_curve(f, 0.0, 3 * L, DX)
    assert np.allclose(pts[:, 1], f(pts[:, 0]), rtol=0, atol=1e-15)          # on the curve (Eq. 28)
    q = 2 * np.pi / L
    dy = B * q * np.sin(q * pts[:, 0])
    ta = np.stack([np.ones_like(dy), dy], 1) / np.hypot(1, dy)[:, None]
    assert np.abs(t - ta).max() < 0.02                  # Eq. 30 vs analytic derivative (central difference)
    assert np.allclose(n, np.stack([-t[:, 1], t[:, 0]], 1)) and np.all(n[:, 1] > 0)
    chord = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.all(np.abs(chord / DX - 1) < 0.01)         # uniform along the arc within 1%
    assert np.allclose(np.diff(arc), S / len(pts)) and abs(S / len(pts) / DX - 1) < 0.01
    # arc length against the analytic integral
    xs = np.linspace(0, 3 * L, 200001)
    S_ref = np.trapezoid(np.sqrt(1 + (B * q * np.sin(q * xs)) ** 2), xs)
    assert S == pytest.approx(S_ref, rel=1e-6)


def test_flat_curve_reproduces_box_walls():
    w0 = box_walls(60 * DX, 20 * DX, DX, 3)
    w1 = curved_floor_walls(60 * DX, 20 * DX, DX, 3, lambda x: 0.0 * x)
    assert w0.n == w1.n
    assert np.allclose(w0.positions, w1.positions, rtol=0, atol=1e-9 * DX)
    assert np.array_equal(w0.anchor, w1.anchor)
    assert np.allclose(w0.depth, w1.depth, rtol=0, atol=1e-9 * DX)
    assert np.allclose(w0.surface_points, w1.surface_points, rtol=0, atol=1e-9 * DX)
    assert np.array_equal(w0.surface_normals, w1.surface_normals)
    assert np.array_equal(w0.surface_tangents, w1.surface_tangents)
    floor = np.isfinite(w1.curve.dummy_s)
    assert np.allclose(w1.curve.dummy_s[floor], w1.positions[floor, 0], rtol=0, atol=1e-9 * DX)


@pytest.mark.parametrize("b,wl", [(B, L), (1e-3, 8e-3), (0.5e-3, 3.63e-3)])
def test_dummy_layers_depth_spacing_and_fluid_clearance(b, wl):
    box_x = round(2 * wl / DX) * DX
    sc = builtin_scene("groove").replace(box_x=box_x, nx=int(round(box_x / DX)), box_y=4e-3, groove_amplitude=b,
                                         groove_wavelength=wl, lump_x=0.4 * wl, lump_y=2e-3).override(EQ21)
    pos, phase, w = build(sc)
    on = np.isfinite(w.curve.dummy_s)
    inner = on & (w.curve.dummy_s > w.curve.arc[0]) & (w.curve.dummy_s < w.curve.arc[-1])   # not past the ends
    pr = project_on_curve(w.positions[inner], w.curve)
    # each curve dummy sits at its depth (l - 1/2) dx below the surface, hung from its foot
    assert np.allclose(-pr["distance"], w.depth[inner], rtol=0, atol=0.04 * DX)   # chord sagitta < 0.04 dx
    assert set(np.round(w.depth[on] / DX, 9)) == {0.5, 1.5, 2.5}
    # hung from its foot: position = x(s_f) - d n(s_f), with x(s) and n(s) of the analytic sinusoid
    f, q = w.curve.function, 2 * np.pi / wl
    xs = np.linspace(0, box_x, 400001)
    slope = lambda x: b * q * np.sin(q * (x - 0.5 * box_x))
    arc = np.concatenate([[0], np.cumsum(np.hypot(np.diff(xs), np.diff(f(xs))))])
    xf = np.interp(w.curve.dummy_s[on], arc, xs)
    nf = np.stack([-slope(xf), np.ones_like(xf)], 1) / np.hypot(1, slope(xf))[:, None]
    hung = np.stack([xf, f(xf)], 1) - w.depth[on][:, None] * nf
    assert np.allclose(hung, w.positions[on], rtol=0, atol=0.01 * DX)
    # no bunching (crests) and no gaps (troughs): nearest-neighbour spacing within a layer about dx
    d, _ = cKDTree(w.positions).query(w.positions, 2)
    assert d[:, 1].min() >= 0.5 * DX and d[on, 1].max() <= 1.05 * DX
    # fluid only outside the solid, never overlapping the dummies
    assert project_on_curve(pos, w.curve)["distance"].min() >= 0.4 * DX
    assert cKDTree(w.positions).query(pos)[0].min() >= 0.85 * DX


def test_projection_onto_the_curve_matches_brute_force():
    f, w = groove_walls()
    rng = np.random.default_rng(3)
    x = rng.uniform(0.5e-3, 3.5e-3, 300)
    q = np.stack([x, f(x) + rng.uniform(-2.5 * DX, 6 * DX, 300)], 1)
    pr = project_on_curve(q, w.curve)
    xs = np.linspace(0, 4e-3, 400001)
    dense = np.stack([xs, f(xs)], 1)
    dref, k = cKDTree(dense).query(q)
    above = q[:, 1] > f(q[:, 0])
    # chord sagitta on the tightest crest/trough (radius 3.3 dx): below 0.04 dx
    assert np.allclose(np.abs(pr["distance"]), dref, rtol=0, atol=0.04 * DX)
    clear = dref > 0.05 * DX
    assert np.array_equal(pr["distance"][clear] > 0, above[clear])
    # the foot: well conditioned close to the wall; towards a centre of curvature (R = 3.3 dx here) a chord
    # error e moves it by e R/(R - d)
    near = dref < 0.5 * DX
    assert near.sum() > 30
    assert np.allclose(pr["foot"][near], dense[k[near]], rtol=0, atol=0.05 * DX)
    assert np.allclose(pr["foot"], dense[k], rtol=0, atol=0.2 * DX)


@pytest.mark.parametrize("layers", [4, 5, 6])
def test_layers_deeper_than_the_crest_radius_are_level_sets_without_holes(layers):
    """D15: on the paper's tightest crest (radius 3.3 dx) layers 4-6 are deeper than the radius; their folds
    are cut, so every dummy sits at its depth from the curve, none closer than 0.5 dx to another, and every
    solid point within the dummy band has a dummy within 0.75 dx (no hole under the crest)."""
    f, w = groove_walls(layers=layers)
    on = np.isfinite(w.curve.dummy_s)
    pr = project_on_curve(w.positions[on], w.curve)
    assert pr["distance"].max() < 0                                           # all inside the solid
    assert np.allclose(-pr["distance"], w.depth[on], rtol=0, atol=0.2 * DX)  # at their depth
    assert cKDTree(w.positions).query(w.positions, 2)[0][:, 1].min() >= 0.5 * DX
    X, Y = np.meshgrid(np.linspace(0.5e-3, 3.5e-3, 300), np.linspace(-0.6e-3, 2.1e-3, 270))
    q = np.stack([X.ravel(), Y.ravel()], 1)
    q = q[q[:, 1] < f(q[:, 0])]
    q = q[-project_on_curve(q, w.curve)["distance"] <= (layers - 0.5) * DX]
    assert cKDTree(w.positions).query(q)[0].max() <= 0.75 * DX
    # the crest's fold removed points: fewer dummies in a deep layer under the crest than surface points
    deep = on & np.isclose(w.depth, (layers - 0.5) * DX)
    assert deep.sum() < len(w.curve.points)


def test_folding_crest_is_a_clear_scene_error():
    with pytest.raises(SceneError, match="groove_amplitude"):
        builtin_scene("groove").replace(groove_amplitude=1e-3, groove_wavelength=1e-3)
    with pytest.raises(SceneError, match="groove_amplitude"):
        builtin_scene("groove").replace(groove_amplitude=2e-3)
    with pytest.raises(SceneError, match="boundary"):
        builtin_scene("groove").override({"boundary": "periodic", "contact": "none"})


# --- contact line on the curve --------------------------------------------------------------------------------

def test_flat_groove_equals_sessile_contact_points_and_typing():
    """b = 0: the groove machinery (curve projection, unrolled typing) gives the flat implementation's
    contact points, l/g and dummy colours step by step."""
    ss = builtin_scene("sessile").replace(nx=40, box_x=4e-3, box_y=2e-3, lump_x=1.6e-3, lump_y=0.8e-3).override(EQ21)
    g = builtin_scene("groove").replace(box_x=ss.box_x, box_y=ss.box_y, nx=ss.nx, lump_x=ss.lump_x,
                                        lump_y=ss.lump_y, theta_eq_deg=ss.theta_eq_deg, groove_amplitude=0.0,
                                        method=ss.method)
    a, b = Simulation(ss), Simulation(g)
    assert b.walls.curve is not None and np.array_equal(a.x, b.x)
    for _ in range(25):
        a.step()
        b.step()
        assert [(c.side, c.drop, c.l, c.g) for c in a.contacts] == [(c.side, c.drop, c.l, c.g) for c in b.contacts]
        assert len(a.contacts) == 2
        for ca, cb in zip(a.contacts, b.contacts):
            assert np.allclose(ca.p_wall, cb.p_wall, rtol=0, atol=1e-9 * DX)
            assert np.allclose(ca.tangent, cb.tangent) and np.allclose(ca.normal, cb.normal)
        assert np.array_equal(a.wall_colour, b.wall_colour)


def test_contact_points_on_a_groove_lattice():
    sc = small_groove()
    pos, phase, w = build(sc)
    sim = Simulation(sc)
    ev = sim.evaluate(sim.x, sim.u)
    cps = contact_points_curved(sim.x, sim.fluid_props["phase"], ev.has_normal[:sim.nf], w.curve, DX)
    assert len(cps) == 2 and list(cps["side"]) == [-1, 1]
    cx = 0.5 * sc.box_x
    for c in cps:
        assert abs(project_on_curve(c["p_wall"][None], w.curve)["distance"][0]) < 1e-3 * DX   # p' on the wall
        assert abs(c["p_wall"][0] - (cx + c["side"] * 0.5 * sc.lump_x)) < 1.5 * DX
        t_curve = project_on_curve(c["p_wall"][None], w.curve)["tangent"][0]
        assert np.allclose(c["tangent"], c["side"] * t_curve)       # tau_w from the liquid to the gas
        assert c["tangent"] @ c["normal"] == pytest.approx(0.0, abs=1e-12)
    # mirror symmetric lump: mirror symmetric contact points
    assert cps["p_wall"][0, 0] + cps["p_wall"][1, 0] == pytest.approx(2 * cx, abs=1e-9 * DX)


def curve_contacts(w, s_left, s_right):
    out = []
    for side, s in ((-1, s_left), (1, s_right)):
        x = np.interp(s, w.curve.arc, w.curve.points[:, 0])
        pr = project_on_curve(np.array([[x, w.curve.function(x)]]), w.curve)
        out.append(ContactPoint(side, 0, -1, -1, pr["foot"][0], pr["foot"][0], side * pr["tangent"][0],
                                pr["normal"][0]))
    return out


@pytest.mark.parametrize("theta", [40.0, 90.0, 140.0])
def test_typing_on_the_curve(theta):
    f, w = groove_walls()
    mid = 0.5 * w.curve.length
    cs = curve_contacts(w, mid - 12.3 * DX, mid + 12.3 * DX)
    col = type_dummies_curved(w, cs, theta, reach=6 * DX)
    on = np.isfinite(w.curve.dummy_s)
    s = w.curve.dummy_s
    under = on & (np.abs(s - mid) < 3 * DX)
    far = on & (np.abs(s - mid) > 25 * DX)
    assert np.all(col[under] == LIQUID) and np.all(col[far] == GAS) and np.all(col[~on] == GAS)
    if theta == 90.0:     # the virtual interface continues along the local normal: liquid iff foot inside
        inside = on & (s > mid - 12.3 * DX) & (s < mid + 12.3 * DX)
        assert np.array_equal(col == LIQUID, inside)
    # the liquid region below the wall shrinks as theta grows (at the same contact points)
    n = [np.sum(type_dummies_curved(w, cs, th, 6 * DX) == LIQUID) for th in (40.0, 90.0, 140.0)]
    assert n[0] > n[1] > n[2]


def test_particle_through_the_curved_floor_is_caught():
    sim = Simulation(small_groove())
    sim.check_invariants()
    pr = project_on_curve(sim.x, sim.walls.curve)
    k = int(np.argmin(np.abs(sim.x[:, 0] - 0.4 * sim.scene.box_x) + pr["distance"]))
    foot, n = pr["foot"][k], pr["normal"][k]
    sim.x[k] = foot - 0.4 * DX * n           # within dx/2 of the solid side: allowed
    sim.check_invariants()
    sim.x[k] = foot - 0.6 * DX * n
    with pytest.raises(InstabilityError, match="curved floor"):
        sim.check_invariants()


def test_short_groove_run_keeps_particles_out_of_the_solid():
    sim = Simulation(small_groove(theta_eq_deg=60.0))
    for _ in range(20):
        sim.step()                               # check_invariants every step (through the wall: raises)
        assert len(sim.contacts) == 2
    assert project_on_curve(sim.x, sim.walls.curve)["distance"].min() > -0.5 * DX
    m = measure_contact_angles_curved(sim.x, sim.fluid_props["phase"], sim.walls.curve, sim.h, sim.dx)
    assert np.isfinite(m["left_deg"]) and np.isfinite(m["right_deg"])
    assert abs(m["left_deg"] - m["right_deg"]) < 1.0      # symmetric scene


# --- contact angle against the local tangent ------------------------------------------------------------------

def arc_meeting_wall(w, f, xP, theta, side, R=20 * DX):
    """Points on a circle of radius R leaving the wall at x = xP at angle theta (inside the liquid, from
    the local tangent), liquid on the -side side, spaced dx/4 along the arc for 10 dx."""
    P = np.array([xP, f(xP)])
    pr = project_on_curve(P[None], w.curve)
    tau, n = side * pr["tangent"][0], pr["normal"][0]
    th = np.radians(theta)
    t_up = np.cos(th) * (-tau) + np.sin(th) * n
    m = np.array([-t_up[1], t_up[0]]) * side           # towards the liquid
    C = P + R * m
    a0 = np.arctan2(*(P - C)[::-1])
    sig = np.arange(0, 14 * DX, 0.25 * DX)
    for sgn in (1, -1):
        pts = C + R * np.stack([np.cos(a0 + sgn * sig / R), np.sin(a0 + sgn * sig / R)], 1)
        if (pts[1] - pts[0]) @ t_up > 0:
            return pts, P, pr["s"][0]


# (x of the contact point, side, theta): flank below/above the crest (0.8, 3.2 mm: the crests are at 0.185
# and 3.815 mm), the steep flanks (1.5, 2.5 mm) where the arc stays in the fluid; theta 30..150
ARCS = [(0.8e-3, 1, 30.0), (0.8e-3, 1, 90.0), (0.8e-3, 1, 150.0), (0.8e-3, -1, 60.0), (0.8e-3, -1, 120.0),
        (1.5e-3, 1, 60.0), (1.5e-3, 1, 90.0), (1.5e-3, -1, 120.0), (1.5e-3, -1, 150.0),
        (2.5e-3, 1, 120.0), (2.5e-3, 1, 150.0), (2.5e-3, -1, 60.0), (2.5e-3, -1, 90.0),
        (3.2e-3, 1, 60.0), (3.2e-3, 1, 120.0), (3.2e-3, -1, 30.0), (3.2e-3, -1, 90.0), (3.2e-3, -1, 150.0)]


@pytest.mark.parametrize("xP,side,theta", ARCS)
def test_local_angle_on_a_sinusoid(xP, side, theta):
    f, w = groove_walls()
    pts, P, sP = arc_meeting_wall(w, f, xP, theta, side)
    d = project_on_curve(pts, w.curve)["distance"]
    assert np.all(d[1:] > 0) and d.max() > 6 * DX           # a valid synthetic interface
    th, pc = contact_angle_local_fit_curved(pts, side, w.curve, sP - side * 30 * DX, DX)
    assert th == pytest.approx(theta, abs=1.5)             # (largest misses at 30 deg: 1.1)
    assert np.linalg.norm(pc - P) < 0.1 * DX


def test_local_angle_flat_curve_equals_flat_fit():
    from refsph.contact.measure import contact_angle_local_fit
    f = lambda x: 0.0 * x
    w = curved_floor_walls(4e-3, 2e-3, DX, 3, f)
    for theta in (45.0, 100.0):
        pts, P, sP = arc_meeting_wall(w, f, 2e-3, theta, 1)
        a, pc = contact_angle_local_fit_curved(pts, 1, w.curve, sP - 30 * DX, DX)
        b, xc = contact_angle_local_fit(pts, 1, 0.0, 2e-3, DX, x_split=2e-3 - 30 * DX)
        # the curved fit crosses the wall on CURVE_SAMPLES linear samples, the flat one at the quadratic's root
        assert a == pytest.approx(b, abs=1e-4) and pc[0] == pytest.approx(xc, abs=1e-4 * DX)


def test_cli_groove_run(tmp_path):
    from refsph.cli import main
    out = tmp_path / "g"
    rc = main(["run", "groove", "--steps", "3", "--set", "nx=100", "--no-record", "--quiet", "--out", str(out)])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["scene"]["kind"] == "groove"
    for side in ("left", "right"):
        assert 0.0 < s[f"contact_angle_local_{side}_deg"] < 180.0   # finite: a failed fit gives None
    assert len(s["contact_points"]) == 2
    assert "local tangent" in s["contact_angle_local_method"]


def test_initial_fluid_over_a_curved_floor_fills_its_area():
    """D16: body-fitted rows plus the lattice hold area/dx^2 particles (a plain lattice cut at 0.4 dx from the
    floor left 1.6% fewer on this groove: under-dense fluid standing 1 dx off the floor), never closer than
    0.45 dx to the floor or 0.95 dx to a dummy; the flat floor gives the lattice itself, in lattice order."""
    from scipy.integrate import quad
    from refsph.scenes import build, curved_floor_fluid
    sc = builtin_scene("groove").replace(box_x=7.3e-3, nx=73, box_y=4.5e-3, groove_wavelength=L, lump_x=3e-3,
                                         lump_y=2e-3).override({"numerics.h_factor": 1.5, "wall.layers": 5})
    pos, _, w = build(sc)
    area = sc.box_x * sc.box_y - quad(w.curve.function, 0, sc.box_x, limit=200)[0]
    assert abs(len(pos) / (area / DX ** 2) - 1) < 3e-3
    assert project_on_curve(pos, w.curve)["distance"].min() >= 0.45 * DX
    assert cKDTree(w.positions).query(pos)[0].min() >= 0.95 * DX
    flat = sc.replace(groove_amplitude=0.0)
    pos0, _, w0 = build(flat)
    X, Y = np.meshgrid((np.arange(73) + 0.5) * DX, (np.arange(45) + 0.5) * DX, indexing="xy")
    lattice = np.stack([X.ravel(), Y.ravel()], 1)
    assert pos0.shape == lattice.shape and np.allclose(pos0, lattice, rtol=0, atol=1e-9 * DX)
    again = curved_floor_fluid(lattice, w0.curve, flat.box_x, DX)
    assert np.array_equal(again, pos0)


def test_projection_cache_returns_the_same_as_a_fresh_projection_and_is_read_only():
    f, w = groove_walls()
    rng = np.random.default_rng(5)
    q = np.stack([rng.uniform(0.5e-3, 3.5e-3, 200), rng.uniform(0, 2.5e-3, 200)], 1)
    a = project_on_curve(q, w.curve)
    b = project_on_curve(q.copy(), w.curve)                 # equal positions: served from the cache
    w.curve._last = None
    c = project_on_curve(q, w.curve)                        # recomputed
    for k in a:
        assert np.array_equal(a[k], c[k]) and np.array_equal(b[k], c[k])
    with pytest.raises(ValueError):
        b["distance"][0] = 0.0
    q2 = q.copy()
    q2[7, 1] += 1e-6                                         # one particle moved: not served from the cache
    d = project_on_curve(q2, w.curve)
    assert d["distance"][7] != a["distance"][7]


# --- variant 'young' (D20) on a curved floor: the measured angle against the local tangent -----------------

def _contacts_on(w, xl, xr):
    pr = project_on_curve(np.array([[xl, 0.0], [xr, 0.0]]), w.curve)
    out = []
    for k, side in ((0, -1), (1, 1)):
        out.append(ContactPoint(side=side, drop=0, l=0, g=0, p=pr["foot"][k], p_wall=pr["foot"][k],
                                tangent=side * pr["tangent"][k], normal=pr["normal"][k]))
    return out


@pytest.mark.parametrize("theta", [40.0, 90.0, 140.0])
def test_young_angles_on_a_groove_against_the_local_tangent(theta):
    from refsph.contact.virtual_interface import contact_angles_at_curved
    f, w = groove_walls()
    xl, xr = 1.0e-3, 3.0e-3                      # both flanks of the groove (centre 2 mm), 20 dx apart
    sides = []
    for x0, side in ((xl, -1), (xr, 1)):          # each side's interface within 8 dx of its contact point
        pts, P, _ = arc_meeting_wall(w, f, x0, theta, side)
        sides.append(pts[np.linalg.norm(pts - P, axis=1) < 8 * DX])
    th = contact_angles_at_curved(np.concatenate(sides), _contacts_on(w, xl, xr), w.curve, DX)
    assert np.allclose(th, theta, atol=1.5)


@pytest.mark.parametrize("theta", [40.0, 90.0, 140.0])
def test_young_arc_sensor_d27_on_a_groove_against_the_local_tangent(theta):
    """D22 (young_sensor = 'arc'): on circle arcs (R = 20 dx) leaving both flanks, the curvature of the side's
    points up to 12 dx from the wall fixes the angle band's quadratic; the reading is theta within 1 deg, and
    the free fit's reading within 1.5 deg (the same points, no noise)."""
    from refsph.contact.measure import interface_curvature_local_curved
    from refsph.contact.virtual_interface import contact_angles_at_curved
    f, w = groove_walls()
    xl, xr = 1.0e-3, 3.0e-3
    sides = []
    for x0, side in ((xl, -1), (xr, 1)):
        pts, P, _ = arc_meeting_wall(w, f, x0, theta, side)
        sides.append(pts[np.linalg.norm(pts - P, axis=1) < 10 * DX])        # not past the groove's middle
    pts = np.concatenate(sides)
    s_mid = float(project_on_curve(np.array([[2.0e-3, 0.0]]), w.curve)["s"][0])
    for side in (-1, 1):
        k = interface_curvature_local_curved(pts, side, w.curve, s_mid, DX, 1.5 * DX, 12 * DX)
        assert abs(k * 20 * DX - 1.0) < 1e-6                # exact points: Pratt's circle is exact
    cs = _contacts_on(w, xl, xr)
    th = contact_angles_at_curved(pts, cs, w.curve, DX, curvature_band=12.0)
    assert np.allclose(th, theta, atol=1.0)
    assert np.allclose(contact_angles_at_curved(pts, cs, w.curve, DX), theta, atol=1.5)
    # too few points for the curvature: nan, as the free fit with too few points
    assert np.all(np.isnan(contact_angles_at_curved(pts[:3], cs, w.curve, DX, curvature_band=12.0)))


@pytest.mark.parametrize("theta", [40.0, 90.0, 140.0])
def test_young_fit_crossings_lie_on_the_wall_at_the_arcs_contact_points(theta):
    """D27 reads the fits' crossings with the wall: on arcs leaving a groove's flanks at known points they lie
    on the curve, within 0.1 dx of those points; the angles are the ones returned without crossings."""
    from refsph.contact.virtual_interface import contact_angles_at_curved
    f, w = groove_walls()
    xl, xr = 1.0e-3, 3.0e-3
    sides, Ps = [], []
    for x0, side in ((xl, -1), (xr, 1)):
        pts, P, _ = arc_meeting_wall(w, f, x0, theta, side)
        sides.append(pts[np.linalg.norm(pts - P, axis=1) < 8 * DX])
        Ps.append(P)
    cs = _contacts_on(w, xl, xr)
    th, cross = contact_angles_at_curved(np.concatenate(sides), cs, w.curve, DX, crossings=True)
    assert th == contact_angles_at_curved(np.concatenate(sides), cs, w.curve, DX)
    assert cross.shape == (2, 2)
    assert np.allclose(project_on_curve(cross, w.curve)["distance"], 0.0, atol=1e-3 * DX)
    assert np.all(np.linalg.norm(cross - np.array(Ps), axis=1) < 0.1 * DX)


def test_young_curved_angles_on_a_flat_curve_equal_the_flat_ones():
    from refsph.contact.virtual_interface import contact_angles_at, contact_angles_at_curved
    f = lambda x: 0.0 * x
    w = curved_floor_walls(4e-3, 2e-3, DX, 3, f)
    sides = []
    for x0, side in ((1.2e-3, -1), (2.8e-3, 1)):
        pts, P, _ = arc_meeting_wall(w, f, x0, 70.0, side)
        sides.append(pts[np.linalg.norm(pts - P, axis=1) < 8 * DX])
    pts = np.concatenate(sides)
    cs = _contacts_on(w, 1.2e-3, 2.8e-3)
    a = contact_angles_at_curved(pts, cs, w.curve, DX)
    b = contact_angles_at(pts, cs, 0.0, DX)
    assert np.allclose(a, b, atol=1e-6) and np.allclose(a, 70.0, atol=1.5)


def test_short_groove_run_with_the_measured_angle_force():
    sim = Simulation(small_groove(**{"contact.adjust": "measured-angle"}, theta_eq_deg=60.0))
    assert sim.scene.method.contact.adjust.sensor == "fit"
    for _ in range(30):
        sim.step()
    th = sim.outputs()["adjusting_force"]["theta_measured"]
    F = sim.outputs()["adjusting_force"]["young_force"]
    assert len(th) == 2 and np.all(np.isfinite(th))
    # Eq. 19 at the measured angle: F > 0 spreads where the angle is above theta_eq
    assert np.allclose(F, 0.072 * (np.cos(np.radians(60.0)) - np.cos(np.radians(th))))


def test_short_groove_run_with_the_arc_sensor_d27_reads_nan_on_a_cornered_lump():
    """D22 in a run: the square lump's sides reach over its top corners within 12 dx of the wall, so the side's
    circle (curvature above 0.1 /dx, radius under 10 dx) bends away before it meets the wall: the reading is
    nan and the Eq. 19 part exactly 0 (no integral: D21 off), where the free fit reads its 126 deg."""
    from refsph.contact.measure import interface_curvature_local_curved
    sim = Simulation(small_groove(**{"contact.adjust": "measured-angle", "contact.adjust.sensor": "arc"},
                                  theta_eq_deg=60.0))
    for _ in range(30):
        sim.step()
    th = sim.outputs()["adjusting_force"]["theta_measured"]
    assert len(th) == 2 and np.all(np.isnan(th))
    assert np.array_equal(sim.outputs()["adjusting_force"]["young_force"], [0.0, 0.0])
    x, ph = sim.x[:sim.nf], sim.fluid_props["phase"]
    pl = find_pairs(x, 1.5 * DX)
    pts = interface_points(x, ph, pl.i, pl.j, DX)
    s = sorted(project_on_curve(np.array([c.p_wall for c in sim.contacts]), sim.walls.curve)["s"])
    for side in (-1, 1):
        k = interface_curvature_local_curved(pts, side, sim.walls.curve, 0.5 * (s[0] + s[1]), DX, 1.5 * DX, 12 * DX)
        assert k * DX > 0.1
