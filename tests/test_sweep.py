"""refsph sweep: a grid on a local Dask cluster, skip and resume on a re-run, failing tasks, bad sweep files."""
import csv
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from refsph.cli import main
from refsph.run import run
from refsph.sweep import load_sweep

# a sessile drop in a 4.4 x 2 mm box at the spacing of the paper's 50x25 (dx = 0.2 mm, 22 x 10 particles; room
# for the 60 deg drop to rest, preflight.check_rest_drop_fits): about 0.1 s a step
TINY = """
scene = "sessile"
steps = {steps}
[fixed]
box_x = 4.4e-3
box_y = 2e-3
resolution = "50x25"
lump_x = 1.6e-3
lump_y = 1e-3
"""


def sweep_file(tmp_path, body, steps=20, name="sweep.toml"):
    p = tmp_path / name
    p.write_text(TINY.format(steps=steps) + textwrap.dedent(body))
    return p


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def scheduler():
    """A two-worker local cluster shared by the tests that pass --scheduler."""
    pytest.importorskip("distributed")
    from dask.distributed import LocalCluster
    from refsph.sweep import _worker_env
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                           env=_worker_env())
    yield cluster.scheduler_address
    cluster.close()


def test_grid_on_two_local_workers_then_skipped(tmp_path, capsys):
    pytest.importorskip("distributed")
    p = sweep_file(tmp_path, """
        [grid]
        theta_eq_deg = [60, 90]
        preset = ["paper", "refsph"]
        """)
    out = tmp_path / "out"
    assert main(["sweep", str(p), "--workers", "2", "--out", str(out)]) == 0
    rows = read_csv(out / "table.csv")
    assert len(rows) == 4
    assert sorted((r["theta_eq_deg"], r["preset"]) for r in rows) == [
        ("60.0", "paper"), ("60.0", "refsph"), ("90.0", "paper"), ("90.0", "refsph")]
    pids = set()
    for r in rows:
        folder = out / r["folder"]
        task = json.loads((folder / "task.json").read_text())
        assert task["overrides"]["theta_eq_deg"] == float(r["theta_eq_deg"])
        assert task["overrides"]["preset"] == r["preset"] and task["overrides"]["resolution"] == "50x25"
        s = json.loads((folder / "summary.json").read_text())
        assert s["status"] == r["status"] == "completed" and s["steps"] == 20 == int(r["steps"])
        assert s["scene"]["theta_eq_deg"] == float(r["theta_eq_deg"]) and s["scene"]["nx"] == 22
        assert s["scene"]["method"]["numerics"]["h_factor"] == (1.0 if r["preset"] == "paper" else 1.5)
        assert float(r["contact_angle_deg"]) == pytest.approx(s["contact_angle_deg"])
        assert float(r["error_deg"]) == pytest.approx(s["contact_angle_deg"] - s["scene"]["theta_eq_deg"])
        assert float(r["cpu_time"]) > 0 and float(r["wall_time"]) > 0 and int(r["n_fluid"]) == 220
        assert not (folder / "run.rrd").exists()                # record = false by default
        pids.add(json.loads((folder / "result.json").read_text())["pid"])
    assert len(pids) == 2                                       # both workers ran tasks
    table = json.loads((out / "table.json").read_text())
    assert [t["id"] for t in table] == [r["id"] for r in rows]
    assert {t["overrides"]["preset"] for t in table} == {"paper", "refsph"}
    assert (out / "angle.png").stat().st_size > 0 and (out / "error_vs_time.png").stat().st_size > 0
    # a re-run skips the finished tasks: no run, the same summaries
    stamps = {r["folder"]: (out / r["folder"] / "summary.json").stat().st_mtime_ns for r in rows}
    capsys.readouterr()
    assert main(["sweep", str(p), "--workers", "2", "--out", str(out)]) == 0
    assert "4 finished before (skipped)" in capsys.readouterr().out
    assert stamps == {r["folder"]: (out / r["folder"] / "summary.json").stat().st_mtime_ns for r in rows}
    assert len(read_csv(out / "table.csv")) == 4


def test_interrupted_task_resumes_from_its_checkpoint(tmp_path, scheduler):
    p = sweep_file(tmp_path, """
        [grid]
        theta_eq_deg = [60, 120]
        """)
    out = tmp_path / "out"
    sw = load_sweep(p, out=str(out))
    assert len(sw.tasks) == 2
    # a run of the first task killed after its checkpoint at step 8: a checkpoint and no summary
    t = sw.tasks[0]
    run(t.scene, t.folder, steps=8, checkpoint_every=8, record=False, progress=False)
    (t.folder / "summary.json").unlink()
    assert (t.folder / "checkpoint.npz").exists()
    assert main(["sweep", str(p), "--scheduler", scheduler, "--out", str(out)]) == 0
    s0 = json.loads((t.folder / "summary.json").read_text())
    assert s0["status"] == "completed" and s0["steps"] == 20
    assert s0["resumed_from"]["step"] == 8
    s1 = json.loads((sw.tasks[1].folder / "summary.json").read_text())
    assert s1["steps"] == 20 and "resumed_from" not in s1
    rows = {r["id"]: r for r in json.loads((out / "table.json").read_text())}
    assert rows[t.id]["resumed_from_step"] == 8 and rows[sw.tasks[1].id]["resumed_from_step"] is None
    assert rows[t.id]["theta_eq_deg"] == 60 and rows[sw.tasks[1].id]["theta_eq_deg"] == 120


def test_failing_tasks_are_reported_and_the_others_finish(tmp_path, scheduler, capsys):
    # cases: a stable run; CFL factors at their maxima (the walled drop goes unstable within a few tens of steps);
    # a lump filling the box (valid fields, but the build has no gas phase and raises)
    p = sweep_file(tmp_path, """
        [[cases]]
        theta_eq_deg = 90
        [[cases]]
        "numerics.cfl_c" = 2.0
        "numerics.cfl_s" = 2.0
        [[cases]]
        lump_x = 4.4e-3
        lump_y = 2e-3
        """, steps=40)
    out = tmp_path / "out"
    assert main(["sweep", str(p), "--scheduler", scheduler, "--out", str(out)]) == 1
    rows = json.loads((out / "table.json").read_text())
    assert [r["status"] for r in rows] == ["completed", "unstable", "failed"]
    assert rows[0]["steps"] == 40 and rows[0]["contact_angle_deg"] is not None
    assert rows[1]["steps"] < 40 and rows[1]["reason"]
    assert rows[2]["reason"].startswith("SceneError: lump_x") and rows[2]["steps"] is None
    csv_rows = read_csv(out / "table.csv")
    assert [r["status"] for r in csv_rows] == ["completed", "unstable", "failed"]
    assert "SceneError" in csv_rows[2]["reason"]
    text = capsys.readouterr().out
    assert "2 failed" in text and "2 of 3 tasks did not complete" in text


BAD = {
    "unknown grid field": ("[grid]\nthetaeq = [30, 60]\n", "grid.thetaeq: unknown field"),
    "empty grid list": ("[grid]\ntheta_eq_deg = []\n", "grid.theta_eq_deg = []: must be a non-empty list"),
    "no grid, no cases": ("[grid]\n", "nothing to sweep"),
    "grid not a list": ("[grid]\ntheta_eq_deg = 60\n", "grid.theta_eq_deg = 60: must be a non-empty list"),
    "wrong value type": ("[grid]\ntheta_eq_deg = [\"sixty\"]\n", "theta_eq_deg = 'sixty': must be a number"),
    "out of range": ("[grid]\ntheta_eq_deg = [60, 200]\n", "theta_eq_deg = 200.0: allowed range (0.0, 180.0)"),
    "unknown method field": ("[grid]\n\"numerics.hfactor\" = [1.0]\n", "unknown method field 'numerics.hfactor'"),
    "bad preset": ("[grid]\npreset = [\"papers\"]\n", "preset = 'papers': allowed values"),
    "bad resolution": ("[grid]\nresolution = [\"20by10\"]\n", "resolution = '20by10': expected NXxNY"),
    "resolution not a string": ("[grid]\nresolution = [20]\n", "resolution = 20: must be a string"),
    "table value": ("[grid]\ntheta_eq_deg = [{a = 1}]\n", "grid.theta_eq_deg = {'a': 1}: must be a number"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_sweep_file_is_a_one_line_error(tmp_path, capsys, case):
    body, message = BAD[case]
    p = sweep_file(tmp_path, body)
    assert main(["sweep", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("refsph: error: ") and message in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, message", [
    ('scene = "sessil"\n[grid]\nseed = [1]\n', "scene = 'sessil': allowed values"),
    ('scene = "sessile"\nsteps = "ten"\n[grid]\nseed = [1]\n', "steps = 'ten': must be an integer >= 1"),
    ('scene = "sessile"\nsteps = 0\n[grid]\nseed = [1]\n', "steps = 0: must be an integer >= 1"),
    ('scene = "sessile"\nt_end = -1\n[grid]\nseed = [1]\n', "t_end = -1.0: must be a number > 0"),
    ('scene = "sessile"\nrecord = 1\n[grid]\nseed = [1]\n', "record = 1: must be true or false"),
    ('scene = "sessile"\nrepeat = 3\n[grid]\nseed = [1]\n', "unknown key(s) 'repeat'"),
    ('scene = "sessile"\n[grid\n', "not valid TOML"),
    ('[grid]\nseed = [1]\n', "scene = None: must be"),
])
def test_bad_sweep_keys(tmp_path, capsys, text, message):
    p = tmp_path / "s.toml"
    p.write_text(text)
    assert main(["sweep", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_bad_worker_count(tmp_path, capsys):
    p = sweep_file(tmp_path, "[grid]\nseed = [1]\n")
    assert main(["sweep", str(p), "--workers", "0"]) == 2
    assert "--workers 0: must be >= 1" in capsys.readouterr().err


def test_task_folders_are_stable_and_distinct(tmp_path):
    p = sweep_file(tmp_path, """
        [grid]
        theta_eq_deg = [60, 90]
        "numerics.h_factor" = [1.5, 1.25]
        [[cases]]
        theta_eq_deg = 60
        "numerics.h_factor" = 1.5
        """)
    a, b = load_sweep(p), load_sweep(p)
    ids = [t.id for t in a.tasks]
    assert ids == [t.id for t in b.tasks] and len(set(ids)) == 4      # the case repeats a grid task: merged
    assert ids[0].startswith("theta_eq_deg-60_h_factor-1.5-")
    assert [t.scene.h for t in a.tasks] == pytest.approx([1.5 * 2e-4, 1.25 * 2e-4] * 2)
    p2 = sweep_file(tmp_path, "[grid]\ntheta_eq_deg = [60, 90]\n\"numerics.h_factor\" = [1.5, 1.25]\n", steps=21,
                    name="other.toml")
    assert not set(ids) & {t.id for t in load_sweep(p2).tasks}        # another step count: other folders


def test_refsph_runs_without_dask():
    code = ("import sys, refsph.cli, refsph.sweep, refsph.run; "
            "assert not any(m.split('.')[0] in ('dask', 'distributed') for m in sys.modules), 'dask imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parent.parent)


def test_a_task_folder_holding_a_run_of_another_scene_is_refused(tmp_path):
    """A folder is named by the task's overrides, not by the defaults they apply to: after a default changed, the
    old run must not pass for the task's.  A summary.json written before contact.update_every existed (key absent:
    the line updated every step) is accepted by a task that pins update_every = 1 and refused by one on the
    refsph preset's 10, the message naming the field; a checkpoint is checked in the same way."""
    from refsph.checkpoint import save_checkpoint
    from refsph.simulation import Simulation
    from refsph.sweep import SweepError, check_task_folder
    pinned = load_sweep(sweep_file(tmp_path, '"contact.update_every" = 1\n[grid]\ntheta_eq_deg = [60]\n',
                                   name="pinned.toml"), out=str(tmp_path / "a")).tasks[0]
    current = load_sweep(sweep_file(tmp_path, "[grid]\ntheta_eq_deg = [60]\n", name="current.toml"),
                         out=str(tmp_path / "b")).tasks[0]
    assert current.scene.method.contact.update_every == 10
    old = pinned.scene.to_dict()
    del old["method"]["contact"]["update_every"]                      # as written before the field existed
    for t in (pinned, current):
        t.folder.mkdir(parents=True)
        (t.folder / "summary.json").write_text(json.dumps(dict(status="completed", scene=old)))
    check_task_folder(pinned)
    with pytest.raises(SweepError, match=r"update_every = 1 there, 10 in the task"):
        check_task_folder(current)
    (current.folder / "summary.json").unlink()
    save_checkpoint(current.folder / "checkpoint.npz", Simulation(pinned.scene))
    with pytest.raises(SweepError, match=r"checkpoint.npz: a run of another scene"):
        check_task_folder(current)
