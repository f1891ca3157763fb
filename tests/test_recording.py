import json

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from refsph import LIQUID  # noqa: E402
from refsph.contact.measure import measure_contact_angles  # noqa: E402
from refsph.contact.virtual_interface import young_force_eq19  # noqa: E402
from refsph.recording import STAGES, Recorder, parse_stages  # noqa: E402
from refsph.replay import read_recording  # noqa: E402
from refsph.scene import Scene, SceneError  # noqa: E402
from refsph.scenes import builtin_scene  # noqa: E402
from refsph.simulation import Simulation  # noqa: E402


@pytest.fixture(autouse=True)
def strict():
    rr.set_strict_mode(True)          # a malformed log call raises
    yield
    rr.set_strict_mode(False)


def tiny_sessile(**kw):
    """The sessile case at 40x20 with Eq. 21 (h = dx, three dummy layers), whose force the recording sums."""
    return builtin_scene("sessile").replace(nx=40, **kw).override(
        {"numerics.h_factor": 1.0, "wall.layers": 3, "contact": "virtual-interface", "contact.adjust": "eq21"})


def by_id(values, ids):
    out = np.empty_like(values)
    out[np.asarray(ids, int)] = values
    return out


def test_recording_holds_stages_and_solver_values(tmp_path):
    sim = Simulation(Scene(kind="square-drop", name="rec", boundary="periodic", box_x=2.4e-3, box_y=2.4e-3, nx=24,
                           lump_x=1.2e-3, lump_y=1.2e-3, gravity=0.0))
    path = tmp_path / "run.rrd"
    rec = Recorder(path, sim, log_every=5)
    snap = {}
    for _ in range(10):
        sim.step()
        rec.log_step()
        if sim.step_count % 5 == 0:
            order = np.argsort(sim.fluid_props["ids"])
            snap[sim.step_count] = (sim.x[order].copy(), sim.last_eval.pressure[:sim.nf][order].copy())
    rec.close("test done")
    store = RrdReader(str(path)).store()
    chunks = store.stream().filter(content="/particles", is_static=False).to_chunks()
    seen = set()
    for c in chunks:
        rb = c.to_record_batch()
        if "pressure" not in rb.schema.names:
            continue
        b = {k: rb.column(k).to_pylist() for k in ("step", "ids", "Points2D:positions", "pressure")}
        for k, step in enumerate(b["step"]):
            if step not in snap or b["pressure"][k] is None:
                continue
            ids = np.asarray(b["ids"][k], dtype=int)
            pos = np.asarray(b["Points2D:positions"][k], dtype=float).reshape(-1, 2)
            pres = np.asarray(b["pressure"][k], dtype=float)
            x, P = snap[step]
            assert np.allclose(pos, x[ids], rtol=1e-6, atol=1e-9)          # float32 storage
            assert np.array_equal(pres, P[ids])                             # float64 values
            seen.add(step)
    assert seen == {5, 10}
    ents = {str(c.entity_path) for c in store.stream().to_chunks()}
    for e in ("/particles", "/stages/normals", "/stages/surface_tension", "/scalars/dt/used", "/scene", "/status",
              "/initial", "/recording", "/stages/interface"):
        assert e in ents
    for e in ("/stages/dummies", "/stages/contact/triple_points"):          # no walls, no contact method
        assert e not in ents
    assert len(RrdReader(str(path)).blueprints()) >= 1


def test_sessile_recording_every_stage_equals_solver(tmp_path):
    """Contact-angle run: per-step scalars at every step, fields every K steps, each equal to the solver's
    own values at that step; the static scene and initial state reproduce the run's inputs."""
    scene = tiny_sessile()
    sim = Simulation(scene)
    x0 = sim.x.copy()
    path = tmp_path / "run.rrd"
    rec = Recorder(path, sim, log_every=4)
    steps = 9
    ke, fields = {}, {}
    for _ in range(steps):
        sim.step()
        rec.log_step()
        ke[sim.step_count] = sim.kinetic_energy()
        if sim.step_count % 4 == 0:
            ev = sim.last_eval
            fp = sim.fluid_props
            m = measure_contact_angles(sim.x, fp["phase"], sim.walls.fluid_region[2], sim.h, sim.dx)
            members = ev.adjust_members
            eq21 = {("right" if c.side > 0 else "left"): float(np.sum(ev.f_adjust[i] @ c.tangent * ev.volume[i]))
                    for c, i in zip(sim.contacts, members)}
            fields[sim.step_count] = dict(
                ids=fp["ids"].copy(), density=ev.density[:sim.nf].copy(), curvature=ev.curvature[:sim.nf].copy(),
                grad_c=np.linalg.norm(ev.grad_c[:sim.nf], axis=1), colour=sim.wall_colour.copy(), angles=m,
                eq21=eq21, n_contacts=len(sim.contacts), interface=np.sort(fp["ids"][ev.has_normal[:sim.nf]]))
    rec.close("completed: test")
    r = read_recording(path)
    # static: scene, initial state (float64, exact), recording parameters
    assert json.loads(str(r.static["/scene"]["TextDocument:text"][0]))["scene"] == scene.to_dict()
    ini = r.static["/initial"]
    assert np.array_equal(np.stack([ini["x"], ini["y"]], 1), x0)
    assert np.array_equal(ini["phase"], sim.fluid_props["phase"][np.argsort(sim.fluid_props["ids"])])
    assert int(r.static["/recording"]["log_every"][0]) == 4
    assert [str(s) for s in r.static["/recording"]["stages"]] == list(STAGES)
    assert "/walls/surface" in r.static and "/walls/dummies" in r.static
    # every step: scalars
    assert r.steps("/scalars/kinetic_energy/liquid", "Scalars:scalars") == list(range(1, steps + 1))
    for k, e in ke.items():
        assert r.frames["/scalars/kinetic_energy/liquid"]["Scalars:scalars"][k][0] == e["liquid"]
        assert r.frames["/scalars/kinetic_energy/gas"]["Scalars:scalars"][k][0] == e["gas"]
    assert r.steps("/scalars/adjusting_force/eq21_left", "Scalars:scalars") == list(range(1, steps + 1))
    assert str(r.frames["/dt_limit"]["criterion"][steps][0]) == sim.last_criterion
    # every K steps (and the last step at close): fields
    assert r.steps("/particles", "density") == [4, 8, 9]
    assert r.steps("/particles", "Points2D:positions") == [0, 4, 8, 9]
    assert r.steps("/scalars/contact_angle/left", "Scalars:scalars") == [4, 8, 9]
    for k, f in fields.items():
        P = r.frames["/particles"]
        ids = P["ids"][k]
        assert np.array_equal(ids, f["ids"])
        assert np.array_equal(P["density"][k], f["density"])
        assert np.array_equal(P["curvature"][k], f["curvature"])
        assert np.array_equal(P["grad_c"][k], f["grad_c"])
        assert np.array_equal(np.sort(r.frames["/stages/interface"]["ids"][k]), f["interface"])
        assert np.array_equal(r.frames["/stages/dummies"]["colour"][k], f["colour"])
        assert (f["colour"] == LIQUID).any()
        for side in ("left", "right"):
            th = r.frames[f"/scalars/contact_angle/{side}"]["Scalars:scalars"][k][0]
            assert th == f["angles"][f"{side}_deg"]
            assert r.frames[f"/scalars/adjusting_force/eq19_{side}"]["Scalars:scalars"][k][0] == \
                young_force_eq19(scene.sigma, scene.theta_eq_deg, th)
            assert r.frames[f"/scalars/adjusting_force/eq21_{side}"]["Scalars:scalars"][k][0] == f["eq21"][side]
        tp = r.frames["/stages/contact/triple_points"]
        assert [str(s) for s in tp["Points2D:labels"][k]] == ["l", "g", "p", "p'"] * f["n_contacts"]
        assert len(r.frames["/stages/contact/desired_lines"]["LineStrips2D:strips"][k]) == 2 * 2 * f["n_contacts"]
    assert r.status() == (steps, "completed: test", "completed")
    assert len(RrdReader(str(path)).blueprints()) == 1


def test_record_stages_selection_and_validation(tmp_path):
    assert parse_stages("all") == tuple(STAGES)
    assert parse_stages("normals, scalars") == ("scalars", "normals")       # canonical order
    with pytest.raises(SceneError, match="unknown stage.*'bogus'.*allowed: scalars, particles"):
        parse_stages("scalars,bogus")
    with pytest.raises(SceneError, match="no stage given"):
        parse_stages(" , ")
    sim = Simulation(tiny_sessile())
    rec = Recorder(tmp_path / "r.rrd", sim, log_every=2, stages=("scalars", "contact_line"))
    for _ in range(2):
        sim.step()
        rec.log_step()
    rec.close("completed: test")
    r = read_recording(tmp_path / "r.rrd")
    ents = set(r.frames)
    assert "/scalars/dt/used" in ents and "/stages/contact/desired_lines" in ents
    for e in ("/particles", "/stages/normals", "/stages/dummies", "/scalars/contact_angle/left",
              "/scalars/adjusting_force/eq21_left"):
        assert e not in ents


def test_cli_rejects_unknown_record_stage(capsys):
    from refsph.cli import main
    rc = main(["run", "sessile", "--steps", "1", "--record-stages", "particles,velocity", "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--record-stages" in err and "'velocity'" in err and "contact_angles" in err


def test_recording_draws_y_up_with_a_legend(tmp_path):
    """Drawing: view coordinates y up at the root, a legend of five labelled classes in clearly different
    colours, typed dummies with their own class ids, the mass series a drift (0 here), view bounds = the box."""
    from refsph import GAS, WALL
    from refsph.recording import CLASSES, DUMMY_GAS, DUMMY_LIQUID, view_bounds
    sim = Simulation(tiny_sessile())
    path = tmp_path / "run.rrd"
    rec = Recorder(path, sim, log_every=2)
    for _ in range(2):
        sim.step()
        rec.log_step()
    rec.close("completed: test")
    r = read_recording(path)
    assert [int(v) for v in r.static["/"]["ViewCoordinates:xyz"]] == [3, 1, 6]     # right, up, back
    ctx = str(r.static["/"]["AnnotationContext:context"])
    for _, label, _ in CLASSES:
        assert f"'{label}'" in ctx
    assert [str(s) for s in r.static["/legend"]["Points2D:labels"]] == [c[1] for c in CLASSES]
    rgb = np.array([c[2] for c in CLASSES], float)
    assert {c[0] for c in CLASSES} == {GAS, LIQUID, WALL, DUMMY_LIQUID, DUMMY_GAS}
    d = np.linalg.norm(rgb[:, None] - rgb[None], axis=2)
    assert d[np.triu_indices(len(rgb), 1)].min() > 60                    # no two classes look alike
    cls = r.frames["/stages/dummies"]["Points2D:class_ids"][2]
    col = r.frames["/stages/dummies"]["colour"][2]
    assert np.array_equal(cls == DUMMY_LIQUID, col == LIQUID) and np.array_equal(cls == DUMMY_GAS, col == GAS)
    assert (cls == DUMMY_LIQUID).any() and (cls == DUMMY_GAS).any()
    assert "/scalars/total_mass" not in r.frames
    assert abs(r.frames["/scalars/mass_drift"]["Scalars:scalars"][2][0]) < 1e-14      # fixed particle masses
    (x0, x1), (y0, y1) = view_bounds(sim)
    w = sim.walls.positions
    assert x0 < w[:, 0].min() and x1 > w[:, 0].max() and y0 < w[:, 1].min() and y1 > w[:, 1].max()
    assert y1 > r.static["/legend"]["Points2D:positions"].reshape(-1, 2)[:, 1].max()
    assert x1 - x0 < sim.scene.box_x + 12 * sim.dx                          # fitted: the box and its walls


def test_views_follow_the_stage_list():
    """A view is recorded only when the run's step holds a stage it shows: no contact-line views without the
    contact-line stages (wall-normal model, square drop), all of them with the virtual interface."""
    from refsph.recording import VIEW_STAGES, FrameLog
    from refsph.scene import apply_overrides
    from refsph.scenes import builtin_scene
    from refsph.simulation import Simulation
    for overrides, expect in ((["contact=wall-normal"], False), (["contact=virtual-interface"], True)):
        s = apply_overrides(builtin_scene("sessile").replace(box_x=4e-3, box_y=2e-3, nx=20, lump_x=1.6e-3,
                                                             lump_y=1.0e-3), overrides)
        log = FrameLog(Simulation(s))
        names = {st.name for st in log.sim.stages}
        for view in ("contact_line", "contact_angles", "adjusting_force"):
            assert log._on(view) == expect == any(x in names for x in VIEW_STAGES[view])
        assert log._on("particles") and log._on("dummies")
    drop = FrameLog(Simulation(builtin_scene("square-drop")))
    assert not drop._on("dummies") and drop._on("normals")
