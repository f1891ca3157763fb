"""refsph check (re-simulation against a recording), refsph replay (viewer command), and recordings of runs
stopped by an instability, an exception or SIGINT."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
import pyarrow as pa  # noqa: E402
from rerun.chunk import Chunk, RrdReader  # noqa: E402

from refsph.cli import main  # noqa: E402
from refsph.initial_state import initial_arrays, simulation_from_initial  # noqa: E402
from refsph.recording import Recorder  # noqa: E402
from refsph.replay import (RecordingError, check, deviation, read_recording, viewer_command,  # noqa: E402
                           web_address)
from refsph.run import run  # noqa: E402
from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene  # noqa: E402
from refsph.simulation import Simulation  # noqa: E402

TINY = ["--set", "nx=40"]           # sessile 40x20 with the contact-angle method: every stage is logged


@pytest.fixture(autouse=True)
def strict():
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(False)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A fresh 24-step run of the tiny sessile scene, fields every 6 steps, through the CLI."""
    out = tmp_path_factory.mktemp("rec") / "run"
    assert main(["run", "sessile", *TINY, "--steps", "24", "--log-every", "6", "--out", str(out), "--quiet"]) == 0
    return out / "run.rrd"


def tamper(src, dst, entity, column, step, factor):
    """Copy a recording, multiplying one logged value of one entity at one step by `factor`."""
    hit = []

    def fn(c):
        if str(c.entity_path) != entity or c.is_static:
            return c
        rb = c.to_record_batch()
        kind = [(f.metadata or {}).get(b"rerun:kind") for f in rb.schema]
        si = [i for i, f in enumerate(rb.schema) if f.name == "step" and kind[i] == b"index"][0]
        steps = rb.column(si).to_pylist()
        ci = [i for i, f in enumerate(rb.schema) if f.name == column and kind[i] == b"data"]
        if step not in steps or not ci:
            return c
        ci = ci[0]
        rows = rb.column(ci).to_pylist()
        k = steps.index(step)
        rows[k] = [v * factor for v in rows[k]]
        cols = [rb.column(i) for i in range(rb.num_columns)]
        cols[ci] = pa.array(rows, type=rb.schema.field(ci).type)
        hit.append(step)
        return Chunk.from_record_batch(pa.RecordBatch.from_arrays(cols, schema=rb.schema))[0]
    r = RrdReader(str(src))
    rid = r.recordings()[0]
    r.stream().map(fn).write_rrd(str(dst), application_id=rid.application_id, recording_id=rid.recording_id)
    assert hit == [step]


def test_fresh_run_passes_check(recorded, capsys):
    assert main(["check", str(recorded)]) == 0
    out = capsys.readouterr().out
    assert "check passed" in out
    for stage in ("/particles", "/stages/normals", "/stages/contact/triple_points", "/scalars/contact_angle/left",
                  "/scalars/adjusting_force/eq21_right", "/stages/dummies"):
        assert f"\n{stage} " in out


def test_check_fails_on_tampered_recording(recorded, tmp_path, capsys):
    bad = tmp_path / "tampered.rrd"
    tamper(recorded, bad, "/particles", "pressure", 12, 1 + 1e-7)
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "FAIL /particles pressure: max rel 1.000e-07" in out and "at step 12" in out and "check FAILED" in out
    assert "FAIL /particles density" not in out            # only the perturbed value deviates
    # a looser tolerance accepts it
    assert main(["check", str(bad), "--tol", "1e-6"]) == 0


def test_check_fails_with_changed_parameter(recorded, capsys):
    assert main(["check", str(recorded), "--set", "sigma=0.0721"]) == 1
    out = capsys.readouterr().out
    assert "re-simulated with sigma=0.0721" in out and "FAIL /particles density" in out


def test_check_detects_perturbed_stage_in_writer(tmp_path):
    """A recorder that perturbs one stage (the normals) at one step is caught at that step and stage only."""
    class Perturbed(Recorder):
        def _emit(self, entity, columns, static=False):
            if entity == "/stages/normals" and self.sim.step_count == 4:
                columns = dict(columns, **{"Arrows2D:vectors": columns["Arrows2D:vectors"] * (1 + 1e-5)})
            super()._emit(entity, columns, static)
    sim = Simulation(builtin_scene("sessile").replace(nx=40))
    rec = Perturbed(tmp_path / "p.rrd", sim, log_every=4)
    for _ in range(8):
        sim.step()
        rec.log_step()
    rec.close("completed: test")
    lines = []
    assert not check(tmp_path / "p.rrd", out=lines.append)
    fails = [ln for ln in lines if ln.startswith("  FAIL")]
    assert len(fails) == 1 and "/stages/normals Arrows2D:vectors" in fails[0] and "at step 4" in fails[0]


def test_deviation_measure():
    a = np.array([1.0, -2.0, 4.0])
    assert deviation(a, a.copy()) == (0.0, 0.0)
    assert deviation(a, a + np.array([0, 0, 1e-3])) == pytest.approx((1e-3, 2.5e-4))
    assert deviation(a, a[:2]) == (np.inf, np.inf)                          # shape
    assert deviation(np.array([np.nan, 1.0]), np.array([np.nan, 1.0])) == (0.0, 0.0)
    assert deviation(np.array([np.inf, 1.0]), np.array([1.0, 1.0]))[1] == np.inf
    f32 = np.array([0.1, 0.2], np.float32)                                  # stored float32 vs float64 re-sim
    assert deviation(f32, np.array([0.1, 0.2])) == (0.0, 0.0)
    assert deviation(np.array(["l", "g"], object), np.array(["l", "p"], object))[1] == np.inf


def test_simulation_from_initial_is_bit_identical_and_checks_inputs():
    sc = builtin_scene("sessile").replace(nx=40, perturbation=0.1, seed=3)
    a = Simulation(sc)
    ini = initial_arrays(a)
    b = simulation_from_initial(sc, **ini)
    for _ in range(3):
        a.step()
        b.step()
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    with pytest.raises(ValueError, match="initial phase"):
        simulation_from_initial(sc, **dict(ini, phase=np.zeros_like(ini["phase"])))
    with pytest.raises(ValueError, match="initial positions"):
        simulation_from_initial(sc, **dict(ini, positions=ini["positions"][:-1]))
    with pytest.raises(ValueError, match="steps"):
        initial_arrays(a)


@pytest.mark.parametrize("cmd", ["check", "replay"])
def test_missing_or_unreadable_recording_is_a_clear_error(cmd, tmp_path, capsys):
    assert main([cmd, str(tmp_path / "nope.rrd")]) == 2
    assert "nope.rrd: no such file" in capsys.readouterr().err
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"not a recording" * 10)
    assert main([cmd, str(junk)]) == 2
    err = capsys.readouterr().err
    assert "junk.rrd: not a readable rerun recording" in err and "Traceback" not in err


def test_check_rejects_bad_tolerance(recorded, capsys):
    assert main(["check", str(recorded), "--tol", "-1"]) == 2
    assert "--tol" in capsys.readouterr().err


def test_replay_viewer_command_display_decision(recorded, monkeypatch, capsys):
    argv, url = viewer_command("run.rrd", env={}, exe="rerun")
    assert argv[:2] == ["rerun", "run.rrd"] and "--web-viewer" in argv and url == web_address(9090, 9876)
    assert url.startswith("http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Frelay")
    for env in ({"DISPLAY": ":0"}, {"WAYLAND_DISPLAY": "wayland-0"}):
        argv, url = viewer_command("run.rrd", env=env, exe="rerun")
        assert argv == ["rerun", "run.rrd"] and url is None
    argv, url = viewer_command("run.rrd", web=True, web_port=9191, grpc_port=9877, env={"DISPLAY": ":0"}, exe="rerun")
    assert "--web-viewer" in argv and "9191" in argv and url == web_address(9191, 9877)
    # through the CLI without starting a viewer
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["replay", str(recorded), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "--web-viewer" in out and "web viewer: http://127.0.0.1:9090/" in out
    assert main(["replay", str(recorded), "--dry-run", "--web-port", "0"]) == 2


def test_unstable_run_leaves_readable_recording_that_checks(tmp_path):
    """A time-step collapse (dt_floor just below the drop of dt in the first steps) stops the run; the
    recording holds every step up to there, a final fields frame and the status; the check reproduces it."""
    # the equal-B gas: its acoustic step (Eq. 15) sits below Eq. 16's and falls slowly as the gas speeds up (with
    # D37's matched gas the step falls from the first step on)
    sc = apply_overrides(builtin_scene("sessile").replace(nx=40, dt_floor=0.9998), ["numerics.c_g_rule=equal-B"])
    res = run(sc, tmp_path / "u", steps=200, log_every=4, progress=False)
    assert res["status"] == "unstable" and "time step collapsed" in res["reason"]
    n = res["steps"]
    assert 4 < n < 200
    r = read_recording(tmp_path / "u" / "run.rrd")
    step, text, status = r.status()
    assert status == "unstable" and step == n and "time step collapsed" in text and f"step {n}" in text
    assert r.steps("/scalars/dt/used", "Scalars:scalars") == list(range(1, n + 1))
    assert r.steps("/particles", "density")[-1] == n
    lines = []
    assert check(tmp_path / "u" / "run.rrd", out=lines.append), "\n".join(lines)


def test_exception_in_run_closes_recording(tmp_path):
    def boom(sim):
        if sim.step_count == 3:
            raise RuntimeError("observer failed")
    with pytest.raises(RuntimeError):
        run(builtin_scene("sessile").replace(nx=40), tmp_path / "e", steps=10, log_every=2, progress=False,
            observers=[boom])
    r = read_recording(tmp_path / "e" / "run.rrd")
    assert r.status() == (3, "error: RuntimeError: observer failed", "error")
    assert r.steps("/scalars/time", "Scalars:scalars") == [1, 2, 3]
    assert r.steps("/particles", "density") == [2, 3]       # every K = 2 steps, and the last step at close


def test_sigint_leaves_readable_recording(tmp_path):
    out = tmp_path / "sig"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "refsph.cli", "run", "sessile", *TINY, "--steps", "100000",
                          "--log-every", "10", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env, cwd=Path(__file__).resolve().parents[1])
    try:
        for line in p.stdout:                        # the SIGINT handler is installed after this line
            if line.startswith("stages"):
                break
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        rc = p.wait(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert rc == 130, p.stderr.read()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    n = s["steps"]
    r = read_recording(out / "run.rrd")
    step, text, status = r.status()
    assert status == "interrupted" and step == n and f"SIGINT at step {n}" in text
    assert r.steps("/scalars/kinetic_energy/liquid", "Scalars:scalars") == list(range(1, n + 1))
    assert r.steps("/particles", "density")[-1] == n


def test_recording_without_footer_or_status_is_read_and_checked(tmp_path):
    """A writer that never closed (killed): the file has no footer and no /status; it is read by a whole-file
    scan and the check compares the steps it holds."""
    sim = Simulation(builtin_scene("sessile").replace(nx=40))
    path = tmp_path / "open.rrd"
    rec = Recorder(path, sim, log_every=3)
    for _ in range(7):
        sim.step()
        rec.log_step()
    rec.rec.flush()                        # on disk, stream still open: no footer, no /status yet
    r = read_recording(path)
    assert r.status() is None and r.steps("/particles", "density") == [3, 6]
    assert r.steps("/scalars/dt/used", "Scalars:scalars") == list(range(1, 7))   # sent with the step-6 frame
    lines = []
    assert check(path, out=lines.append), "\n".join(lines)
    assert "no /status entry" in lines[0]
    rec.close("completed: test")


def test_check_prints_progress_unless_quiet(recorded, monkeypatch, capsys):
    import refsph.replay as rp
    monkeypatch.setattr(rp, "PROGRESS_EVERY", 0.0)             # a line after every step
    assert main(["check", str(recorded)]) == 0
    out = capsys.readouterr().out
    assert "re-simulating" in out and "24 steps" in out
    lines = [ln for ln in out.splitlines() if ln.startswith("  step ")]
    assert len(lines) >= 20 and "of 24" in lines[-1] and "steps/s" in lines[-1]
    assert main(["check", str(recorded), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "re-simulating" not in out and "  step " not in out and "check passed" in out
