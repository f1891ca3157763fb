import json
import subprocess
import sys

import numpy as np
import pytest

from refsph.cli import main


def test_run_writes_summary_and_state(tmp_path):
    out = tmp_path / "run"
    rc = main(["run", "square-drop", "--steps", "5", "--out", str(out), "--no-record", "--quiet",
               "--set", "nx=24", "--set", "box_x=2.4e-3", "--set", "box_y=2.4e-3", "--set", "lump_x=1.2e-3",
               "--set", "lump_y=1.2e-3"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    for k in ("scene", "steps", "sim_time", "wall_time", "limiting_dt_criterion", "final_kinetic_energy", "mass_drift"):
        assert k in s
    assert s["steps"] == 5 and abs(s["mass_drift"]) < 1e-14
    st = np.load(out / "state.npz")
    n = 24 * 24
    assert st["positions"].shape == (n, 2) and st["positions"].dtype == np.float64
    for k in ("velocities", "phase", "density", "pressure", "mass", "time"):
        assert k in st
    assert set(np.unique(st["phase"])) == {0, 1}
    assert np.isclose(st["mass"].sum(), (1000 * 144 + 1 * (576 - 144)) * 1e-8)


@pytest.mark.parametrize("args, text", [
    (["run", "nosuchscene"], "unknown scene"),
    (["run", "sessile", "--set", "nx=-1"], "nx"),
    (["run", "sessile", "--set", "rho_g=0"], "rho_g"),
    (["run", "sessile", "--set", "bogus=1"], "unknown scene field"),
    (["run", "sessile", "--set", "sigma"], "FIELD=VALUE"),
    (["run", "sessile", "--steps", "0"], "--steps"),
    (["run", "missing.toml"], "cannot be read"),
])
def test_bad_input_clear_error(args, text, capsys):
    rc = main(args)
    assert rc == 2
    assert text in capsys.readouterr().err


def test_help_lists_scene_fields():
    r = subprocess.run([sys.executable, "-m", "refsph.cli", "run", "--help"], capture_output=True, text=True)
    assert r.returncode == 0
    for f in ("--t-end", "--steps", "--set", "--preset", "--out", "sigma", "theta_eq_deg", "wall.slip",
              "numerics.integrator", "numerics.h_factor", "contact.adjust"):
        assert f in r.stdout


def test_sessile_summary_has_contact_angles_and_typing(tmp_path):
    out = tmp_path / "s"
    rc = main(["run", "sessile", "--steps", "3", "--out", str(out), "--no-record", "--quiet", "--set", "resolution=50x25"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    # the initial square lump meets the floor at 90 degrees on both sides
    assert abs(s["contact_angle_local_left_deg"] - 90) < 3 and abs(s["contact_angle_local_right_deg"] - 90) < 3
    assert len(s["contact_points"]) == 2
    st = np.load(out / "state.npz")
    dummy = st["phase"] == 2
    assert set(np.unique(st["colour"][dummy])) == {0, 1}           # liquid-typed dummies under the drop
    liquid_dummies = st["positions"][dummy & (st["colour"] == 1)]
    assert np.all(np.abs(liquid_dummies[:, 0] - 5e-3) < 2.5e-3)


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")   # the NaN the test provokes
def test_unstable_run_stops_with_diagnosis_and_keeps_outputs(tmp_path):
    from refsph.run import run
    from refsph.scenes import builtin_scene
    sc = builtin_scene("square-drop").replace(nx=24, box_x=2.4e-3, box_y=2.4e-3, lump_x=1.2e-3, lump_y=1.2e-3)

    hit = {}

    def inject(sim):
        if sim.step_count == 3:
            sim.u[7, 1] = np.inf
            hit["id"] = int(sim.fluid_props["ids"][7])
    res = run(sc, tmp_path / "u", steps=10, record=True, log_every=1, progress=False, observers=[inject])
    assert res["status"] == "unstable" and "step 3" in res["reason"] and "non-finite velocities" in res["reason"]
    assert f"particle(s) [{hit['id']}]" in res["reason"]
    s = json.loads((tmp_path / "u" / "summary.json").read_text())
    assert s["status"] == "unstable" and s["steps"] == 3
    assert (tmp_path / "u" / "state.npz").exists()
    from rerun.chunk import RrdReader
    store = RrdReader(str(tmp_path / "u" / "run.rrd")).store()
    assert "/status" in {str(c.entity_path) for c in store.stream().to_chunks()}


def test_closed_box_square_drop_runs():
    from refsph.simulation import Simulation
    from refsph.scenes import builtin_scene
    sim = Simulation(builtin_scene("square-drop").replace(boundary="box", nx=24, box_x=2.4e-3, box_y=2.4e-3,
                                                          lump_x=1.2e-3, lump_y=1.2e-3))
    assert sim.nw > 0 and not sim.contact_on
    for _ in range(30):
        sim.step()
    assert np.isfinite(sim.u).all()


def test_default_run_is_the_fig9_case_run_to_rest(tmp_path):
    """`refsph run` with no scene: the paper's Fig. 9 case (60 deg, 2.6 x 1.3 mm lump, the spacing of 50x25) in
    the 6 x 3 mm box (D41) with the at-rest stop (D17); t_end is only a cap."""
    from refsph.scenes import builtin_scene
    f, s = builtin_scene("fig9"), builtin_scene("sessile")
    assert f.stop_at_rest and f.mu_l == 0.1 and f.t_end >= 0.05
    for k in ("kind", "lump_x", "lump_y", "theta_eq_deg", "gravity", "sigma", "rho_l", "rho_g", "mu_g", "dx"):
        assert getattr(f, k) == getattr(s, k), k
    assert (f.box_x, f.box_y, f.nx) == (6e-3, 3e-3, 30)
    assert f.method == s.method and f.contact_on            # the same method (numerics, wall, contact model)
    out = tmp_path / "d"
    assert main(["run", "--steps", "2", "--out", str(out), "--no-record", "--quiet"]) == 0
    summ = json.loads((out / "summary.json").read_text())
    assert summ["scene"]["name"] == "fig9" and summ["scene"]["stop_at_rest"] is True
    assert summ["t_rest"] is None and summ["steps"] == 2
