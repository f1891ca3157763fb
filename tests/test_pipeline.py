"""The step is one stage list (refsph.pipeline.build_step): what runs, in which order, which implementation,
and that every observer reads that same list."""
import numpy as np
import pytest

from refsph.golden import captured_stages
from refsph.pipeline import build_step, evaluation_stages, stage_table
from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation
from refsph.stages import STAGE_BY_NAME

SMALL = dict(box_x=4e-3, box_y=2e-3, nx=20, lump_x=1.6e-3, lump_y=0.8e-3)


def names(stages):
    return [s.name for s in stages]


def test_kdk_step_order_with_a_contact_model():
    s = builtin_scene("sessile", "paper")
    st = build_step(s, True)
    assert names(st) == ["boundary_particles", "triple_points", "dummy_typing", "time_step", "integrator_drift",
                         "neighbours", "kernel", "wall_summation", "density", "pressure", "colour_gradient",
                         "normals", "curvature", "surface_tension", "adjusting_force", "pair_forces",
                         "acceleration", "integrator_kick"]
    impl = {x.name: x.implementation for x in st}
    assert impl["curvature"] == "curvature_printed(at_interface=False)"
    assert impl["adjusting_force"] == "adjusting_force_eq21"
    r = {x.name: x.implementation for x in build_step(builtin_scene("sessile", "refsph"), True)}
    assert r["curvature"] == "curvature_renormalised(at_interface=True)"
    assert r["adjusting_force"] == "adjusting_force_measured"


def test_stages_a_scene_does_not_need_are_not_in_its_list():
    drop = builtin_scene("square-drop")                       # periodic, no walls, no contact model, g = 0
    n = names(build_step(drop, False))
    assert not {"boundary_particles", "triple_points", "dummy_typing", "wall_summation", "wall_extrapolation",
                "adjusting_force"} & set(n)
    inert = apply_overrides(drop, ["contact=virtual-interface"])   # a contact model without a floor acts nowhere
    assert names(build_step(inert, False)) == n
    dry = apply_overrides(builtin_scene("sessile"), ["contact=none", "sigma=0.0"])
    n = names(build_step(dry, True))
    assert "colour_gradient" not in n and "curvature" not in n and "wall_summation" in n
    adami = apply_overrides(builtin_scene("sessile"), ["wall=adami"])
    n = names(build_step(adami, True))
    assert "wall_extrapolation" in n and "wall_summation" not in n


def test_predictor_corrector_runs_the_force_stages_twice():
    s = apply_overrides(builtin_scene("square-drop"), ["numerics.integrator=pc"])
    n = names(build_step(s, False))
    ev = names(evaluation_stages(s, False))
    k0, k1 = n.index("pc_begin"), n.index("pc_predict")
    assert n[k0 + 1:k1] == ev and n[k1 + 1:n.index("pc_correct")] == ev


def test_simulation_runs_its_list_and_observers_read_it():
    s = apply_overrides(builtin_scene("sessile", "paper").replace(**SMALL), [])
    sim = Simulation(s)
    assert sim.stages == build_step(s, True)
    assert [a.split(" [")[0] for a in sim.active_stages] == names(sim.stages)
    for _ in range(3):
        sim.step()
    out = sim.outputs()
    run = [x.name for x in sim.stages if x.arrays]
    assert set(run) - {"adjusting_force"} <= set(out)            # every stage with outputs wrote them
    for name, arrays in out.items():                              # and only what the catalogue declares
        declared = set(STAGE_BY_NAME[name].array_names)
        assert set(arrays) <= declared, (name, set(arrays) - declared)
    assert names(captured_stages(sim)) == ["wall_pairs"] + run
    assert np.array_equal(out["integrator_kick"]["u_new"], sim.u)
    assert out["density"]["density"] is sim.last_eval.density


def test_evaluate_is_the_force_part_of_the_step():
    s = builtin_scene("sessile", "paper").replace(**SMALL)
    a, b = Simulation(s), Simulation(s)
    a.step()
    b.step()
    ev = a.evaluate(a.x, a.u)
    a.step()                   # the step after re-evaluating at the same state is the same step
    b.step()
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    assert set(ev.out) == set(names(a.evaluation_stages))


@pytest.mark.parametrize("markdown", [False, True])
def test_stage_table_lists_the_step(markdown):
    s = builtin_scene("sessile")
    t = stage_table(s, markdown=markdown)
    for st in build_step(s, True):
        assert st.name in t
    assert ("| # | stage |" in t) == markdown


LINE = {"boundary_particles", "triple_points", "dummy_typing"}
REF_SMALL = dict(box_x=4e-3, box_y=2e-3, nx=40, lump_x=1.6e-3, lump_y=0.8e-3)       # h = 1.5 dx fits


def test_the_contact_line_is_updated_every_k_steps_and_held_in_between():
    """D42: with contact.update_every = K the contact-line stages run on the steps whose count is a multiple of K
    and on no other; in between the contact points, the dummy typing and the sensor's angle are the last update's,
    and the measured-angle force of a held step is Eq. 19 at that held angle."""
    k = 4
    sim = Simulation(apply_overrides(builtin_scene("sessile", "refsph").replace(**REF_SMALL), [f"contact.update_every={k}"]))
    assert sim.contact_every == k and names(sim.held_stages) == [n for n in names(sim.stages) if n not in LINE]
    assert [a.endswith(f", every {k} steps)") for a in sim.active_stages] == [n in LINE for n in names(sim.stages)]
    updates = 0
    for _ in range(3 * k + 2):
        n0, contacts, colour, theta = sim.step_count, sim.contacts, sim.wall_colour.copy(), sim.sensor_theta
        sim.step()
        out = sim.outputs()
        if n0 % k == 0:
            assert LINE <= set(out)
            updates += 1
        else:
            assert not LINE & set(out)
            assert sim.contacts is contacts and np.array_equal(sim.wall_colour, colour) and sim.sensor_theta is theta
        th = out["adjusting_force"]["theta_measured"]
        assert np.array_equal(th, sim.sensor_theta) and len(th) == len(sim.contacts) == 2
        s = sim.scene
        young = s.sigma * (np.cos(np.radians(s.theta_eq_deg)) - np.cos(np.radians(th)))
        assert np.allclose(out["adjusting_force"]["young_force"], young, rtol=1e-12, atol=1e-12 * s.sigma)
    assert updates == 4


def test_update_every_one_is_the_step_as_printed_and_an_evaluation_outside_a_step_reads_the_line_anew():
    """K = 1 runs every stage in every step (the paper's step, and the `paper` preset's); with K > 1 the first
    step updates (the line exists from step 0 on), and `Simulation.evaluate` between steps (frozen-state studies)
    reads the sensor at the state it is given, not the held angle."""
    assert builtin_scene("sessile", "paper").method.contact.update_every == 1
    base = builtin_scene("sessile", "refsph").replace(**REF_SMALL)
    one, held = (Simulation(apply_overrides(base, [f"contact.update_every={k}"])) for k in (1, 5))
    for sim in (one, held):
        sim.step()
    assert np.array_equal(one.x, held.x) and np.array_equal(one.u, held.u)     # step 0 updates in both
    for _ in range(3):
        one.step()
        assert LINE <= set(one.outputs())
        held.step()
    assert not np.array_equal(one.x, held.x)          # the held line and angle are not the updated ones
    kept = list(held.sensor_theta)
    ev = held.evaluate(held.x, held.u)
    th = ev.out["adjusting_force"]["theta_measured"]
    assert np.array_equal(th, held.sensor_theta) and not np.array_equal(th, kept)
