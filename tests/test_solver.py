import numpy as np
import pytest

from refsph import LIQUID
from refsph.scene import Scene
from refsph.scenes import builtin_scene
from refsph.simulation import InstabilityError, Simulation
from refsph.neighbours import VerletList, find_pairs
from refsph.integrator import corrector_step, drift, kick, predictor_half_step


def small_drop(**kw):
    """A periodic square drop at h = dx; case fields and dotted method fields (numerics.integrator) by name."""
    base = dict(kind="square-drop", name="t", boundary="periodic", box_x=2.4e-3, box_y=2.4e-3, nx=24,
                lump_x=1.2e-3, lump_y=1.0e-3, gravity=0.0)
    method = {k: kw.pop(k) for k in list(kw) if "." in k}
    base.update(kw)
    return Scene(**base).override({"numerics.h_factor": 1.0, **method})


@pytest.mark.parametrize("integrator", ["kdk", "pc"])
def test_periodic_run_conserves_momentum(integrator):
    """Pressure and viscous forces are pairwise antisymmetric (sigma = 0: CSF surface tension is not)."""
    sim = Simulation(small_drop(**{"numerics.integrator": integrator}, perturbation=0.1, seed=3, sigma=0.0))
    assert sim.scene.numerics.integrator == integrator
    for _ in range(60):
        sim.step()
    m = sim.fluid_props["mass"][:, None]
    p = (m * sim.u).sum(axis=0)
    scale = (m * np.abs(sim.u)).sum()
    assert scale > 0
    assert np.all(np.abs(p) < 1e-10 * scale)


def test_zero_sigma_skips_surface_tension_and_gravity_stage_listing():
    sim = Simulation(small_drop(sigma=0.0))
    interface = {"colour_gradient", "normals", "curvature", "surface_tension", "adjusting_force"}
    assert not interface & {s.name for s in sim.stages}
    assert not any(s.split()[0] in interface for s in sim.active_stages)
    assert sim.gravity_vec is None                         # g = 0: no gravity term in the acceleration stage
    ev = sim.evaluate(sim.x, sim.u)
    assert ev.curvature is None and ev.f_surface is None
    assert np.all(ev.acceleration == ev.f_pair[:sim.nf] / sim.fluid_props["mass"][:, None])
    wall = Simulation(builtin_scene("sessile"))
    names = [s.name for s in wall.stages]
    assert interface <= set(names) and "wall_summation" in names
    assert any(s.startswith("wall_summation") for s in wall.active_stages)
    assert np.array_equal(wall.gravity_vec, [0.0, -9.81])


def test_lattice_at_rest_stays_at_rest_single_phase():
    """Reference density from the lattice sum (D5): a uniform lattice feels no force."""
    sim = Simulation(small_drop(rho_g=1000.0, sigma=0.0))
    a = sim.evaluate(sim.x, sim.u).acceleration
    assert np.max(np.abs(a)) < 1e-9


def test_sessile_short_run_symmetric_and_inside():
    sim = Simulation(builtin_scene("sessile"))
    for _ in range(150):
        sim.step()
    liq = sim.fluid_props["phase"] == LIQUID
    xc = sim.x[liq, 0].mean()
    assert abs(xc - 0.5 * sim.scene.box_x) < 0.05 * sim.dx
    x0, x1, y0, y1 = sim.walls.fluid_region
    assert np.all((sim.x[:, 1] > y0) & (sim.x[:, 1] < y1) & (sim.x[:, 0] > x0) & (sim.x[:, 0] < x1))


def test_nan_stops_with_diagnosis():
    sim = Simulation(small_drop())
    sim.step()
    k = 17
    pid = int(sim.fluid_props["ids"][k])
    sim.u[k, 0] = np.nan
    with pytest.raises(InstabilityError) as e:
        sim.step()
    msg = str(e.value)
    assert "non-finite" in msg and e.value.step == sim.step_count
    assert list(e.value.particles) == [pid] and str(pid) in msg


def test_wall_crossing_is_detected():
    sim = Simulation(builtin_scene("sessile"))
    sim.step()
    sim.x[5, 1] = -0.6 * sim.dx
    with pytest.raises(InstabilityError, match="crossed a wall"):
        sim.check_invariants()


def test_verlet_list_contains_all_close_pairs(rng):
    h = 1.0
    x = rng.uniform(0, 20, (600, 2))
    vl = VerletList(3 * h, 0.4 * h)
    vl.build(x)
    moved = x + rng.uniform(-1, 1, x.shape) * 0.14 * h         # < skin/2 per particle
    assert not vl.needs_rebuild(moved)
    exact = find_pairs(moved, 3 * h)
    have = set(zip(vl.pairs.i.tolist(), vl.pairs.j.tolist()))
    assert set(zip(exact.i.tolist(), exact.j.tolist())) <= have
    assert vl.needs_rebuild(moved + np.array([[0.21, 0]]) * np.eye(len(x))[:, :1])


def test_periodic_pairs_use_minimum_image():
    x = np.array([[0.05, 0.5], [0.95, 0.5], [0.5, 0.5]])
    pl = find_pairs(x, 0.2, boxsize=(1.0, 1.0))
    assert list(zip(pl.i, pl.j)) == [(0, 1)]
    d = x[0] - x[1] + pl.shift[0]
    assert np.allclose(d, [0.1, 0.0])


@pytest.mark.parametrize("step", ["kdk", "pc"])
def test_integrators_second_order(step):
    """Harmonic oscillator a = -x: global error falls as dt^2."""
    def err(dt):
        x, u = np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])
        a = -x
        for _ in range(int(round(2.0 / dt))):
            if step == "kdk":
                uh, x = drift(x, u, a, dt)
                a = -x
                u = kick(uh, a, dt)
            else:
                xs, us = predictor_half_step(x, u, -x, dt)
                x, u = corrector_step(x, u, -xs, dt)
        return abs(x[0, 0] - np.cos(2.0))
    e1, e2 = err(0.02), err(0.01)
    assert 3.5 < e1 / e2 < 4.5
