"""Faults during a run lose no work and print no traceback: full disk (a file-size limit) under the recorder,
failing writes of the checkpoint and the final state, a read-only folder, two runs into one folder, stale locks
and temporary files, SIGTERM / SIGHUP / a second SIGINT, interrupts during start-up, a final state that breaks
the invariants with check_every = 0, impossible contact angles, and the stop reason."""
import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from refsph.checkpoint import load_checkpoint, read_checkpoint
from refsph.cli import main
from refsph.preflight import LOCK_NAME, PreflightError
from refsph.run import run
from refsph.scenes import builtin_scene

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--set", "nx=28", "--set", "box_x=5.6e-3", "--set", "box_y=2.4e-3", "--set", "lump_x=2.4e-3", "--set",
        "lump_y=1.2e-3"]


def tiny(**kw):
    return builtin_scene("sessile").replace(nx=28, box_x=5.6e-3, box_y=2.4e-3, lump_x=2.4e-3, lump_y=1.2e-3, **kw)


def cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "refsph.cli", *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


# --- output location ---------------------------------------------------------------------------------
def test_read_only_output_folder_fails_before_any_step(tmp_path, monkeypatch, capsys):
    """A folder the run cannot write into (os.access says so; as root a chmod is not enforced, hence the
    injection): exit 2 at once, one line, no step run, nothing written."""
    out = tmp_path / "ro"
    out.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m, **k: False if Path(p) == out else real(p, m, **k))
    steps = []
    monkeypatch.setattr("refsph.simulation.Simulation.step", lambda self: steps.append(1))
    assert main(["run", "sessile", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not writable" in err and str(out) in err and "Traceback" not in err
    assert not steps and not list(out.iterdir())


def test_lock_file_that_cannot_be_created_is_one_line(tmp_path, monkeypatch, capsys):
    """The lock is the first file written: EACCES there (a read-only folder) is exit 2 and one line."""
    import refsph.preflight as pf
    real = os.open

    def fake(path, flags, *a):
        if str(path).endswith(LOCK_NAME):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real(path, flags, *a)
    monkeypatch.setattr(pf.os, "open", fake)
    assert main(["run", "sessile", *TINY, "--out", str(tmp_path / "o"), "--quiet", "--steps", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write into it (Permission denied)" in err


def _limited(limit):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)         # writes past the limit fail with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return pre


def test_full_disk_under_the_recorder_stops_the_run_and_keeps_checkpoint_summary_and_state(tmp_path):
    """A file-size limit above the checkpoint but below the recording: the recorder's writer dies mid-run; the
    run notices at the next flush and stops at once (status error, never a completed run over a lost
    recording), with one line naming run.rrd and the cause; the checkpoint of the step it stopped at, the
    state and the summary are written and the run resumes from that checkpoint; exit 1, no traceback."""
    out = tmp_path / "full"
    p = cli("run", "sessile", *TINY, "--steps", "40", "--log-every", "1", "--checkpoint-every", "10", "--quiet",
            "--out", str(out), preexec_fn=_limited(400_000))
    _, err = p.communicate(timeout=300)
    assert p.returncode == 1, err
    assert "Traceback" not in err
    mine = [ln for ln in err.splitlines() if ln.startswith("refsph:")]
    assert len(mine) == 1 and "run.rrd" in mine[0] and "writer failed at step" in mine[0], err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "error" and "the run stopped" in s["reason"] and 0 < s["steps"] < 40
    # rerun either reports the dead writer at the flush or the flush times out (a race inside rerun)
    assert s["recording"]["status"] == "failed"
    assert "File-writer" in s["recording"]["error"] or "timed out" in s["recording"]["error"]
    failed_at = int(s["recording"]["error"].split("step ")[1].split(":")[0])
    assert failed_at == s["steps"]                            # stopped at the step the failure was seen
    sim, _ = load_checkpoint(out / "checkpoint.npz")
    assert sim.step_count == s["steps"]
    assert len(np.load(out / "state.npz")["positions"]) == s["n_fluid"] + s["n_dummy"]
    # nothing lost: the run goes on from that checkpoint (without a recording here) to the 40 steps asked
    assert main(["run", "--resume", str(out / "checkpoint.npz"), "--steps", "40", "--no-record",
                 "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["steps"] == 40


def test_recording_lost_at_the_final_flush_is_an_error_not_a_completed_run(tmp_path, monkeypatch, capsys):
    """The writer dies at the very end (the close's flush/disconnect): the simulation reached its end, but the run
    is not reported as completed over a lost recording: status error with the recording's cause and the end the
    simulation reached, state and checkpoint of the final step kept, one line on stderr, exit 1."""
    import refsph.recording as rmod
    real = rmod.Recorder._finish

    def dying(self):
        self._fail(OSError(errno.ENOSPC, "No space left on device"))
        real(self)
    monkeypatch.setattr(rmod.Recorder, "_finish", dying)
    out = tmp_path / "o"
    assert main(["run", "sessile", *TINY, "--steps", "3", "--quiet", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.rrd" in err and "No space left on device" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "error" and s["recording"]["status"] == "failed"
    assert "No space left on device" in s["reason"] and "reached the step count" in s["reason"]
    sim, _ = load_checkpoint(out / "checkpoint.npz")
    assert sim.step_count == s["steps"] == 3
    assert len(np.load(out / "state.npz")["positions"]) == s["n_fluid"] + s["n_dummy"]


def test_failing_final_state_write_leaves_no_truncated_file(tmp_path, monkeypatch, capsys):
    """ENOSPC while state.npz is written: no truncated state.npz, no temporary file; the summary and the
    command line name the file that failed (exit 1)."""
    import refsph.run as rmod
    real = np.savez

    def savez(f, *a, **k):
        if ".state.npz." in str(getattr(f, "name", f)):
            f.write(b"PK\x03\x04 half a file")
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(f, *a, **k)
    monkeypatch.setattr(rmod.np, "savez", savez)
    out = tmp_path / "o"
    assert main(["run", "sessile", *TINY, "--steps", "3", "--no-record", "--quiet", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"writing {out / 'state.npz'} failed (No space left on device)" in err
    assert not (out / "state.npz").exists()
    assert sorted(q.name for q in out.iterdir()) == ["checkpoint.npz", "summary.json"]
    s = json.loads((out / "summary.json").read_text())
    assert any("state.npz" in e for e in s["write_errors"])


def test_failing_checkpoint_write_stops_the_run_and_keeps_the_last_good_one(tmp_path, monkeypatch, capsys):
    """EACCES on the second periodic checkpoint: the run stops at once (status error, exit 1, one line naming
    checkpoint.npz); the first checkpoint stays valid and resumable."""
    import refsph.checkpoint as cmod
    calls = []

    def fake_open(path, mode="r", *a, **k):
        if ".checkpoint.npz." in str(path):
            calls.append(path)
            if len(calls) == 2:
                raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return open(path, mode, *a, **k)
    monkeypatch.setattr(cmod, "open", fake_open, raising=False)
    out = tmp_path / "o"
    assert main(["run", "sessile", *TINY, "--steps", "30", "--checkpoint-every", "5", "--no-record", "--quiet",
                 "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "checkpoint.npz failed at step 10 (Permission denied)" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "error" and s["steps"] == 10 and "last checkpoint" in s["reason"]
    sim, _ = load_checkpoint(out / "checkpoint.npz")
    assert sim.step_count == 5
    assert not list(out.glob(".*.tmp"))


# --- one run per folder ------------------------------------------------------------------------------
def test_second_run_into_a_folder_in_use_exits_2_and_touches_nothing(tmp_path):
    """Run A holds the folder; run B into it exits 2 naming A's pid and leaves A's files alone; SIGTERM then
    ends A like SIGINT (checkpoint, summary, state; exit 143) and removes the lock."""
    out = tmp_path / "shared"
    a = cli("run", "sessile", *TINY, "--steps", "100000", "--checkpoint-every", "5", "--quiet", "--log-every", "10",
            "--out", str(out))
    try:
        ck = out / "checkpoint.npz"
        t0 = time.monotonic()
        while not ck.exists() and time.monotonic() - t0 < 120 and a.poll() is None:
            time.sleep(0.05)
        assert ck.exists(), a.stderr.read() if a.poll() is not None else "no checkpoint"
        assert (out / LOCK_NAME).read_text().split()[0] == str(a.pid)
        before = sorted(q.name for q in out.iterdir())
        b = subprocess.run([sys.executable, "-m", "refsph.cli", "run", "sessile", *TINY, "--steps", "3", "--quiet",
                            "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert b.returncode == 2, b.stderr
        assert b.stderr.count("\n") == 1 and f"in use by another refsph run (pid {a.pid}" in b.stderr
        assert ck.exists() and not (out / "summary.json").exists()
        assert sorted(q.name for q in out.iterdir() if not q.name.endswith(".tmp")) == \
            sorted(n for n in before if not n.endswith(".tmp"))
        a.send_signal(signal.SIGTERM)
        rc = a.wait(timeout=120)
    finally:
        if a.poll() is None:
            a.kill()
            a.wait()
    assert rc == 128 + signal.SIGTERM, a.stderr.read()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["signal"] == "SIGTERM" and f"SIGTERM at step {s['steps']}" in s["reason"]
    assert read_checkpoint(ck)[1]["step"] == s["steps"]
    assert (out / "state.npz").exists() and not (out / LOCK_NAME).exists()
    from refsph.replay import read_recording
    assert read_recording(out / "run.rrd").status()[2] == "interrupted"


def test_sighup_is_handled_like_sigint(tmp_path):
    out = tmp_path / "hup"
    p = cli("run", "sessile", *TINY, "--steps", "100000", "--checkpoint-every", "5", "--no-record", "--quiet",
            "--out", str(out))
    try:
        t0 = time.monotonic()
        while not (out / "checkpoint.npz").exists() and time.monotonic() - t0 < 120 and p.poll() is None:
            time.sleep(0.05)
        p.send_signal(signal.SIGHUP)
        rc = p.wait(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert rc == 128 + signal.SIGHUP
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["signal"] == "SIGHUP"
    sim, _ = load_checkpoint(out / "checkpoint.npz")
    assert sim.step_count == s["steps"]


def test_stale_lock_of_a_dead_run_is_taken_over(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    pid = dead_pid()
    (out / LOCK_NAME).write_text(f"{pid}\n")
    assert main(["run", "sessile", *TINY, "--steps", "2", "--no-record", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"took over the stale lock of pid {pid}" in text
    assert not (out / LOCK_NAME).exists() and (out / "summary.json").exists()


def test_lock_of_a_live_run_blocks_the_api_too(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / LOCK_NAME).write_text(f"{os.getpid()}\n")
    with pytest.raises(PreflightError, match="in use by another refsph run"):
        run(tiny(), out, steps=2, record=False, progress=False)
    assert [q.name for q in out.iterdir()] == [LOCK_NAME]


def test_stale_temporary_files_are_removed_at_start(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    pid = dead_pid()
    stale = out / f".checkpoint.npz.{pid}.tmp"
    stale.write_bytes(b"half a checkpoint")
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live = out / f".checkpoint.npz.{other.pid}.tmp"           # a running process's: kept
        live.write_bytes(b"x")
        assert main(["run", "sessile", *TINY, "--steps", "2", "--no-record", "--out", str(out)]) == 0
    finally:
        other.kill()
        other.wait()
    assert not stale.exists() and live.exists()
    assert f".checkpoint.npz.{pid}.tmp" in capsys.readouterr().out


# --- signals -------------------------------------------------------------------------------------------
def _signal_at_step(monkeypatch, n, sig):
    from refsph.simulation import Simulation
    real = Simulation.step

    def step(self):
        real(self)
        if self.step_count == n:
            os.kill(os.getpid(), sig)
    monkeypatch.setattr(Simulation, "step", step)


def test_sigterm_in_the_loop_checkpoints_and_resumes_bit_for_bit(tmp_path, monkeypatch, capsys):
    _signal_at_step(monkeypatch, 4, signal.SIGTERM)
    out = tmp_path / "o"
    assert main(["run", "sessile", *TINY, "--steps", "10", "--no-record", "--quiet", "--out", str(out)]) == 143
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["steps"] == 4 and s["exit_status"] == 143
    monkeypatch.undo()
    res = run(None, tmp_path / "r", resume=out / "checkpoint.npz", record=False, progress=False)
    ref = run(tiny(), tmp_path / "ref", steps=10, record=False, progress=False)
    assert res["steps"] == 10 and np.array_equal(res["simulation"].x, ref["simulation"].x)


def test_second_sigint_during_the_close_is_one_line(tmp_path, monkeypatch, capsys):
    """Ctrl-C, then Ctrl-C again while the outputs are written: the outputs are finished, one line, exit 130."""
    import refsph.run as rmod
    _signal_at_step(monkeypatch, 3, signal.SIGINT)
    real = rmod._write_atomic

    def write(path, fn, errors):
        os.kill(os.getpid(), signal.SIGINT)
        return real(path, fn, errors)
    monkeypatch.setattr(rmod, "_write_atomic", write)
    out = tmp_path / "o"
    assert main(["run", "sessile", *TINY, "--steps", "10", "--quiet", "--out", str(out)]) == 130
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err and cap.err.count("\n") == 1 and "SIGINT while writing the outputs" in cap.err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["steps"] == 3
    assert (out / "state.npz").exists() and read_checkpoint(out / "checkpoint.npz")[1]["step"] == 3


@pytest.mark.parametrize("sig, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_interrupt_during_start_up_is_one_line(sig, rc, tmp_path, monkeypatch, capsys):
    """A signal while the particles are built (before the run loop): one line, exit 128 + signal, no output."""
    import refsph.run as rmod
    real = rmod.Simulation

    def build(scene):
        os.kill(os.getpid(), sig)
        return real(scene)
    monkeypatch.setattr(rmod, "Simulation", build)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "sessile", *TINY, "--steps", "5", "--quiet"]) == rc
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1 and "interrupted" in err
    assert not list(tmp_path.iterdir())


# --- impossible results ---------------------------------------------------------------------------------
def test_final_state_is_checked_with_check_every_0(tmp_path):
    """A state that blew up after the last periodic check (here: check_every = 0, a particle thrown out of the
    box on the last step) ends `unstable` with the diagnosis, and no checkpoint of it is written."""
    def throw(sim):
        if sim.step_count == 6:
            sim.x[5] = (0.1, 0.1)
            sim.u[5] = (131.0, 0.0)
    out = tmp_path / "o"
    res = run(tiny(check_every=0), out, steps=6, record=False, progress=False, checkpoint_every=4, observers=[throw])
    assert res["status"] == "unstable" and "crossed a wall" in res["reason"] and "step 6" in res["reason"]
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "unstable"
    assert read_checkpoint(out / "checkpoint.npz")[1]["step"] == 4      # the last good one
    # an exploded state has no contact angle: null with the reason, never a number
    assert s["contact_angle_deg"] is None and "unstable" in s["contact_angle_reason"]


def test_periodic_checkpoint_of_a_broken_state_is_refused(tmp_path):
    def throw(sim):
        if sim.step_count == 4:
            sim.x[5] = (0.1, 0.1)
    out = tmp_path / "o"
    res = run(tiny(check_every=0), out, steps=8, record=False, progress=False, checkpoint_every=4, observers=[throw])
    assert res["status"] == "unstable" and res["steps"] == 4
    assert not (out / "checkpoint.npz").exists()


def test_impossible_contact_angles_are_null_with_a_reason(tmp_path, monkeypatch):
    """Every angle of the summary (the Young angle, the local and the circle fits) outside (0, 180) deg or not
    finite is null, with its reason."""
    import refsph.contact.measure as m
    monkeypatch.setattr(m, "young_angle", lambda *a, **k: dict(theta_deg=200.0, rms_dx=0.1, n_points=9, reason=None))
    monkeypatch.setattr(m, "measure_contact_angles_curved",
                        lambda *a, **k: dict(left_deg=-12.5, right_deg=75.0, p_left=[0.0, 0.0], p_right=[1.0, 0.0]))
    monkeypatch.setattr(m, "measure_contact_angles", lambda *a, **k: dict(left_deg=float("nan"), right_deg=250.0))
    res = run(tiny(), tmp_path / "o", steps=2, record=False, progress=False)
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["contact_angle_deg"] is None and "200 deg lies outside (0, 180)" in s["contact_angle_reason"]
    assert s["contact_angle_local_left_deg"] is None and s["contact_angle_local_right_deg"] == 75.0
    assert s["contact_angle_circle_left_deg"] is None and s["contact_angle_circle_right_deg"] is None
    why = s["contact_angle_null_reasons"]
    assert set(why) == {"contact_angle_deg", "contact_angle_local_left_deg", "contact_angle_circle_left_deg",
                        "contact_angle_circle_right_deg"}
    assert "-12.5 deg lies outside (0, 180)" in why["contact_angle_local_left_deg"]
    assert "non-finite" in why["contact_angle_circle_left_deg"]
    assert "250 deg lies outside (0, 180)" in why["contact_angle_circle_right_deg"]
    assert res["status"] == "completed"


def test_young_angle_refusal_is_null_with_its_reason(tmp_path, monkeypatch):
    import refsph.contact.measure as m
    monkeypatch.setattr(m, "young_angle", lambda *a, **k: dict(theta_deg=None, rms_dx=None, n_points=0,
                                                               reason="the liquid is 2 bodies, not one drop"))
    run(tiny(), tmp_path / "o", steps=2, record=False, progress=False)
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["contact_angle_deg"] is None and s["contact_angle_reason"] == "the liquid is 2 bodies, not one drop"
    assert s["contact_angle_null_reasons"]["contact_angle_deg"] == s["contact_angle_reason"]


# --- smaller ------------------------------------------------------------------------------------------------
def test_stop_reason_names_what_stopped_the_run(tmp_path):
    a = run(tiny(max_steps=1000, t_end=2e-5), tmp_path / "a", record=False, progress=False)
    assert a["reason"] == "reached t_end" and a["steps"] < 1000
    b = run(tiny(), tmp_path / "b", steps=3, record=False, progress=False)
    assert b["reason"] == "reached the step count"


def test_resume_of_a_finished_run_without_a_later_end_is_an_error(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "sessile", *TINY, "--steps", "3", "--no-record", "--quiet", "--out", str(out)]) == 0
    assert main(["run", "--resume", str(out / "checkpoint.npz"), "--quiet", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the saved run's end" in err and "--steps" in err
    assert not (tmp_path / "r").exists()


@pytest.mark.filterwarnings("ignore:Converting data for 'log_every'")     # the value rerun drops
def test_check_of_a_recording_with_a_huge_log_every(tmp_path, capsys):
    """rerun drops an integer above int64 (log_every = 1e20 through the API): `refsph check` says so."""
    run(tiny(), tmp_path / "o", steps=3, log_every=10 ** 20, progress=False)
    assert main(["check", str(tmp_path / "o" / "run.rrd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "lacks /recording log_every" in err
