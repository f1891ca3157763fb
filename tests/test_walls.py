import pytest
import numpy as np

from refsph.neighbours import find_pairs
from refsph.kernel import kernel_pair_values
from refsph.walls import box_walls, surface_normals_tangents, wall_ghost_velocity, wall_pressure


def fluid_wall_pairs(nx=20, ny=12, dx=1e-4, layers=3):
    w = box_walls(nx * dx, ny * dx, dx, layers)
    g = (np.arange(nx) + 0.5) * dx
    gy = (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(g, gy)
    xf = np.stack([X.ravel(), Y.ravel()], 1)
    x = np.concatenate([xf, w.positions])
    nf = len(xf)
    pl = find_pairs(x, 3 * dx, exclude_from=nf)
    fw = pl.j >= nf
    i, j = pl.i[fw], pl.j[fw]
    rx, ry = x[i, 0] - x[j, 0], x[i, 1] - x[j, 1]
    W, F = kernel_pair_values(rx * rx + ry * ry, dx)
    return w, x, nf, i, j, rx, ry, W


def test_box_walls_geometry():
    dx = 1e-4
    w = box_walls(20 * dx, 10 * dx, dx, 3)
    assert w.n == (26 * 16 - 200)
    assert np.all(w.depth > 0) and np.isclose(w.depth.max(), 2.5 * dx)
    # normals point into the fluid: surface point + n dx/2 lies inside the box
    inside = w.surface_points + 0.5 * dx * w.surface_normals
    assert np.all((inside > 0).all(1) & (inside[:, 0] < 20 * dx) & (inside[:, 1] < 10 * dx))
    assert np.allclose(np.einsum("ij,ij->i", w.surface_normals, w.surface_tangents), 0)


def test_hydrostatic_wall_pressure_is_exact_for_linear_field():
    """Adami 2012 with the body-force term extrapolates a hydrostatic field exactly."""
    w, x, nf, i, j, rx, ry, W = fluid_wall_pairs()
    rho, g, P0 = 1000.0, 9.81, 1500.0
    P = np.zeros(len(x))
    P[:nf] = P0 - rho * g * x[:nf, 1]
    dens = np.full(len(x), rho)
    Pw, sw = wall_pressure(i, j, W, rx, ry, P, dens, np.array([0.0, -g]), w.n, nf)
    seen = sw > 0
    assert seen.sum() > 100
    assert np.allclose(Pw[seen], P0 - rho * g * w.positions[seen, 1], rtol=0, atol=1e-9 * P0)
    floor = seen & (w.positions[:, 1] < 0)
    assert np.all(Pw[floor] > P0)            # below the fluid: larger pressure


def test_ghost_velocity_no_slip():
    w, x, nf, i, j, rx, ry, W = fluid_wall_pairs()
    u = np.zeros((len(x), 2))
    u[:nf] = [0.3, -0.1]
    Pw, sw = wall_pressure(i, j, W, rx, ry, np.zeros(len(x)), np.ones(len(x)), None, w.n, nf)
    gv = wall_ghost_velocity(i, j, W, u, sw, w.n, nf)
    seen = sw > 0
    assert np.allclose(gv[seen], [-0.3, 0.1])


def test_curve_normals_eq29_30():
    """Eqs. 29-30 on a sinusoid against the analytic derivative."""
    L, b = 3.63e-3, 1e-3
    x = np.linspace(0, L, 400)
    y = b * (1 - np.cos(2 * np.pi * x / L))
    n, t = surface_normals_tangents(np.stack([x, y], 1))
    dy = b * 2 * np.pi / L * np.sin(2 * np.pi * x / L)
    ta = np.stack([np.ones_like(x), dy], 1) / np.sqrt(1 + dy ** 2)[:, None]
    assert np.allclose(t[1:-1], ta[1:-1], atol=2e-4)
    assert np.allclose(n, np.stack([-t[:, 1], t[:, 0]], 1))
    assert np.all(n[:, 1] > 0)                 # into the fluid above the surface


def test_per_phase_wall_pressure_keeps_phases_apart():
    """D13: a dummy next to both phases reports each phase's own hydrostatic extrapolation."""
    from refsph.walls import wall_pressure_by_phase
    w, x, nf, i, j, rx, ry, W = fluid_wall_pairs()
    g, P0 = 9.81, 1500.0
    phase = np.where(x[:nf, 1] < 6e-4, 1, 0)
    rho = np.where(phase == 1, 1000.0, 1.0)
    P = np.zeros(len(x))
    # hydrostatic in each phase, continuous at the interface y = 6e-4
    P[:nf] = np.where(phase == 1, P0 + 1000 * g * (6e-4 - x[:nf, 1]), P0 + 1.0 * g * (6e-4 - x[:nf, 1]))
    dens = np.concatenate([rho, np.ones(w.n)])
    out = wall_pressure_by_phase(i, j, W, rx, ry, P, dens, np.array([0.0, -g]), w.n, nf, phase)
    for ph, r in ((1, 1000.0), (0, 1.0)):
        Pw, sw = out[ph]
        seen = sw > 0
        assert seen.sum() > 20
        assert np.allclose(Pw[seen], P0 + r * g * (6e-4 - w.positions[seen, 1]), rtol=0, atol=1e-9 * P0)


def test_polyline_floor_walls():
    """A polyline floor (a V groove with 30-degree flanks): surface points uniform along the
    arc, normals into the fluid, every dummy hung at its depth below the surface, no dummy closer than dx/2."""
    from scipy.spatial import cKDTree
    from refsph.walls import curved_floor_walls, project_on_curve
    dx = 1e-4
    t = np.tan(np.radians(30.0))
    poly = np.array([[0.0, 10 * dx * t], [10 * dx, 0.0], [20 * dx, 10 * dx * t]])
    w = curved_floor_walls(20 * dx, 12 * dx, dx, 3, poly)
    c = w.curve
    assert len(c.points) == int(round(c.length / dx))
    assert c.length == pytest.approx(2 * 10 * dx / np.cos(np.radians(30.0)), rel=1e-12)
    assert np.allclose(np.linalg.norm(np.diff(c.points, axis=0), axis=1)[np.abs(c.points[1:, 0] - 10 * dx) > dx],
                       c.length / len(c.points))
    assert np.all(c.normals[:, 1] > 0) and np.allclose(np.abs(c.normals[2, 0]), 0.5)
    on = np.isfinite(c.dummy_s)
    assert set(np.round(w.depth[on] / dx, 9)) == {0.5, 1.5, 2.5}
    d, _ = cKDTree(w.positions).query(w.positions, 2)
    assert d[:, 1].min() >= 0.5 * dx
    away = on & (np.abs(w.positions[:, 0] - 10 * dx) > 3 * dx)       # the kink: the offset curves round it
    pr = project_on_curve(w.positions[away], c)
    assert np.allclose(-pr["distance"], w.depth[away], rtol=0, atol=1e-9 * dx)
