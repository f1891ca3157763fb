"""Checkpoints and resume: a resumed run reproduces the uninterrupted run bit for bit."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from refsph.checkpoint import CheckpointError, load_checkpoint, read_checkpoint, save_checkpoint
from refsph.cli import main
from refsph.run import run
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation

EVAL_FIELDS = ("density", "pressure", "volume", "ghost_velocity", "has_normal", "curvature", "f_surface", "f_pair",
               "acceleration")
FIELDS = ("positions", "velocities", "density", "pressure", "colour", "time", "step")


def periodic_drop(**kw):
    """576-particle periodic square drop, perturbed so that it moves and the neighbour list is rebuilt."""
    return builtin_scene("square-drop").replace(nx=24, box_x=2.4e-3, box_y=2.4e-3, lump_x=1.2e-3, lump_y=1.2e-3,
                                                perturbation=0.1, seed=5, **kw)


# the method these cases were written for: Eq. 21 with the line through p, h = dx, three dummy layers
EQ21 = {"numerics.h_factor": 1.0, "wall.layers": 3, "contact": "virtual-interface", "contact.adjust": "eq21"}


def walled_sessile(method=EQ21, **kw):
    """40x20 sessile drop with walls, gravity and the contact-angle method; a thin skin forces rebuilds."""
    return builtin_scene("sessile").replace(nx=40, box_x=4e-3, box_y=2e-3, lump_x=1.6e-3, lump_y=0.8e-3).override(
        {**method, "numerics.skin": 0.02, **kw})


MEASURED = {**EQ21, "contact.adjust": "measured-angle"}
SCENES = {"periodic": periodic_drop(), "sessile-contact": walled_sessile(),
          "sessile-pc-dilts-adami": walled_sessile(**{"numerics.integrator": "pc", "contact.detection": "dilts",
                                                      "wall": "adami"}),
          # D21: the integral of the measured-angle force is state that a checkpoint must carry
          "sessile-young-integral": walled_sessile(MEASURED, **{"contact.adjust.integral_time": 1e-5,
                                                                "contact.adjust.integral_window": 90.0})}


def assert_same_state(a: Simulation, b: Simulation):
    sa, sb = a.state_arrays(), b.state_arrays()
    for k in FIELDS + (("curvature",) if "curvature" in sa else ()):
        assert np.array_equal(sa[k], sb[k]), k
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)          # also the same (sorted) row order
    assert np.array_equal(a.fluid_props["ids"], b.fluid_props["ids"])
    assert np.array_equal(a.young_integral, b.young_integral)
    adjust = a.scene.method.contact.adjust if a.scene.method.contact is not None else None
    if getattr(adjust, "integral_time", 0.0) > 0:
        assert len(a.young_integral) == 2 and np.all(a.young_integral != 0.0)
    assert a.time == b.time and a.step_count == b.step_count and a.last_dt == b.last_dt
    assert np.array_equal(a.verlet.pairs.i, b.verlet.pairs.i) and np.array_equal(a.verlet.pairs.j, b.verlet.pairs.j)


@pytest.mark.parametrize("name", list(SCENES))
def test_resume_from_every_kind_of_step_is_bit_identical(name, tmp_path):
    """Checkpoints taken between steps with and without a re-sort due at the next step (pending from a rebuild
    inside the last evaluation, or predicted for the next one: `_rebuild_due_this_step`), each resumed to the end
    with at least one neighbour rebuild after the checkpoint, end in the uninterrupted run's state."""
    sc, n_end = SCENES[name], 60
    ref = Simulation(sc)
    saved = {}
    while ref.step_count < n_end:
        ref.step()
        if 20 <= ref.step_count <= 45:
            due = ref.resort_pending or ref._rebuild_due_this_step()
            kind = "resort pending" if due else "no resort pending"
            if kind not in saved:
                ev = ref.last_eval
                outputs = {k: getattr(ev, k).copy() for k in EVAL_FIELDS if getattr(ev, k) is not None}
                saved[kind] = (save_checkpoint(tmp_path / f"{ref.step_count}.npz", ref), ref.verlet.builds, outputs)
    assert set(saved) == {"resort pending", "no resort pending"}
    for kind, (path, builds, outputs) in saved.items():
        sim, _ = load_checkpoint(path)
        assert sim.verlet.builds == builds
        for k, v in outputs.items():                # the last evaluation, as observers saw it before the save
            assert np.array_equal(getattr(sim.last_eval, k), v), k
        while sim.step_count < n_end:
            sim.step()
        assert sim.verlet.builds > builds, "no neighbour rebuild between checkpoint and end"
        assert_same_state(ref, sim)
        assert sim.evaluations == ref.evaluations and sim.verlet.builds == ref.verlet.builds


def _interrupt_at(k):
    def observer(sim):
        if sim.step_count == k:
            os.kill(os.getpid(), signal.SIGINT)       # the run loop's handler sets its interrupt flag
    return observer


@pytest.mark.parametrize("name", ["periodic", "sessile-contact"])
def test_sigint_writes_checkpoint_and_resume_reproduces_run(name, tmp_path):
    sc, n = SCENES[name], 50
    ref = run(sc, tmp_path / "ref", steps=n, record=False, progress=False, checkpoint_every=0)
    assert ref["status"] == "completed"
    cut = run(sc, tmp_path / "cut", steps=n, record=False, progress=False, checkpoint_every=0,
              observers=[_interrupt_at(25)])
    assert cut["status"] == "interrupted" and cut["steps"] == 25 and "--resume" in cut["reason"]
    ck = tmp_path / "cut" / "checkpoint.npz"
    arrays, meta = read_checkpoint(ck)
    assert meta["step"] == 25 and meta["run"]["max_steps"] == n
    res = run(None, tmp_path / "res", resume=ck, record=False, progress=False, checkpoint_every=0)
    assert res["status"] == "completed" and res["steps"] == n and res["resumed_from"]["step"] == 25
    assert_same_state(ref["simulation"], res["simulation"])
    for k in ("sim_time", "last_dt", "limiting_dt_counts", "neighbour_builds", "force_evaluations", "mass_drift",
              "final_kinetic_energy"):
        assert res[k] == ref[k], k
    assert res["neighbour_builds"] > cut["neighbour_builds"]
    a = np.load(tmp_path / "ref" / "state.npz")
    b = np.load(tmp_path / "res" / "state.npz")
    assert set(a.files) == set(b.files) and all(np.array_equal(a[k], b[k]) for k in a.files)


def test_cli_periodic_checkpoints_and_extended_resume(tmp_path):
    """--checkpoint-every N writes OUT/checkpoint.npz; --resume with a later --steps extends the run, and the
    recording of the resumed part goes to its own file."""
    args = ["--quiet", "--set", "nx=24", "--set", "box_x=2.4e-3", "--set", "box_y=2.4e-3", "--set", "lump_x=1.2e-3",
            "--set", "lump_y=1.2e-3", "--set", "perturbation=0.1"]
    assert main(["run", "square-drop", "--steps", "40", "--no-record", "--out", str(tmp_path / "ref")] + args) == 0
    assert main(["run", "square-drop", "--steps", "30", "--checkpoint-every", "15", "--no-record",
                 "--out", str(tmp_path / "a")] + args) == 0
    ck = tmp_path / "a" / "checkpoint.npz"
    assert read_checkpoint(ck)[1]["step"] == 30
    assert not list((tmp_path / "a").glob("*.tmp"))
    assert main(["run", "--resume", str(ck), "--steps", "40", "--quiet", "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "b" / "run-from-step-30.rrd").exists()
    s = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert s["steps"] == 40 and s["resumed_from"]["step"] == 30
    a = np.load(tmp_path / "ref" / "state.npz")
    b = np.load(tmp_path / "b" / "state.npz")
    assert all(np.array_equal(a[k], b[k]) for k in a.files)


def test_resume_rejects_scene_arguments(tmp_path, capsys):
    sim = Simulation(periodic_drop())
    sim.step()
    ck = save_checkpoint(tmp_path / "c.npz", sim)
    assert main(["run", "sessile", "--resume", str(ck)]) == 2
    assert main(["run", "--resume", str(ck), "--set", "sigma=0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("--resume takes the scene from the checkpoint") == 2 and "Traceback" not in err


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    """A failure while writing leaves the previous checkpoint intact and no temporary file behind."""
    sim = Simulation(periodic_drop())
    sim.step()
    path = save_checkpoint(tmp_path / "c.npz", sim)
    before = path.read_bytes()
    sim.step()

    def fail(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        save_checkpoint(path, sim)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz"]
    assert read_checkpoint(path)[1]["step"] == 1


def test_foreign_and_corrupt_files_are_refused(tmp_path):
    sim = Simulation(periodic_drop())
    sim.step()
    good = save_checkpoint(tmp_path / "c.npz", sim).read_bytes()
    bad = tmp_path / "bad.npz"
    cases = {"truncated": good[: len(good) // 2], "flipped": good[:2000] + bytes([good[2000] ^ 0xFF]) + good[2001:],
             "text": b"not a checkpoint\n", "empty": b""}
    for what, data in cases.items():
        bad.write_bytes(data)
        with pytest.raises(CheckpointError, match="bad.npz"):
            read_checkpoint(bad)
    np.savez(bad, **sim.state_arrays())
    with pytest.raises(CheckpointError, match="not a refsph checkpoint"):
        read_checkpoint(bad)


def test_sigint_to_a_cli_process_writes_a_resumable_checkpoint(tmp_path):
    """A real SIGINT to `refsph run`: exit code 130, summary `interrupted`, a checkpoint at the last step."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "refsph.cli", "run", "square-drop", "--steps", "100000", "--checkpoint-every", "5",
           "--no-record", "--quiet", "--out", str(out), "--set", "nx=24", "--set", "box_x=2.4e-3",
           "--set", "box_y=2.4e-3", "--set", "lump_x=1.2e-3", "--set", "lump_y=1.2e-3"]
    p = subprocess.Popen(cmd, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    ck = out / "checkpoint.npz"
    t0 = time.monotonic()
    while not ck.exists() and time.monotonic() - t0 < 60 and p.poll() is None:
        time.sleep(0.05)
    assert ck.exists(), p.stderr.read().decode() if p.poll() is not None else "no checkpoint within 60 s"
    p.send_signal(signal.SIGINT)
    rc = p.wait(timeout=60)
    assert rc == 130, p.stderr.read().decode()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    assert read_checkpoint(ck)[1]["step"] == s["steps"]
    sim, saved = load_checkpoint(ck)
    assert sim.step_count == s["steps"] and saved["max_steps"] == 100000


def test_resume_between_contact_line_updates_is_bit_identical(tmp_path):
    """D42: a checkpoint taken at each step of the cycle of contact.update_every = 3 (right after an update and
    on the held steps) resumes to the uninterrupted run's state: the held contact points, typing and sensor
    reading are part of the state."""
    sc = builtin_scene("sessile", "refsph").replace(nx=40, box_x=4e-3, box_y=2e-3, lump_x=1.6e-3,
                                                    lump_y=0.8e-3).override({"contact.update_every": 3})
    ref, saved, n_end = Simulation(sc), [], 40
    while ref.step_count < n_end:
        ref.step()
        if 21 <= ref.step_count <= 23:
            af = ref.last_eval.out["adjusting_force"]
            saved.append((save_checkpoint(tmp_path / f"{ref.step_count}.npz", ref), af["f_adjust"].copy()))
    for path, f_adjust in saved:
        sim, _ = load_checkpoint(path)
        assert np.array_equal(sim.last_eval.out["adjusting_force"]["f_adjust"], f_adjust)
        while sim.step_count < n_end:
            sim.step()
        assert_same_state(ref, sim)
        assert sim.sensor_theta == ref.sensor_theta
