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
