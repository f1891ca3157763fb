"""`refsph sweep SWEEP.toml`: a grid of runs over scene and method fields, run as independent tasks on Dask
distributed, with one run folder per task, skip / resume on a re-run, a progress line, a table and plots.

SWEEP.toml:

    scene = "fig9"                    # a built-in scene or a scene .toml (relative to this file)
    preset = "refsph"                 # optional: the method preset of every task (a grid may vary it)
    out = "logs/sweeps/theta"         # the sweep's folder (default: logs/sweeps/<this file's stem>)
    t_end = 0.05                      # optional: end time of every run (default: the scene's t_end)
    steps = 2000                      # optional: step count of every run
    record = false                    # optional: write each run's rerun recording (big; default false)
    checkpoint_every = 500            # optional: steps between checkpoints (default: about 10% of a run)

    [fixed]                           # overrides of every task: FIELD = value
    mu_l = 0.1
    "numerics.h_factor" = 1.5         # method fields by dotted path (quoted, or as [fixed.numerics] tables)

    [grid]                            # the cartesian product of these lists
    theta_eq_deg = [30, 60, 90]
    resolution = ["50x25", "100x50"]
    preset = ["paper", "refsph"]

    [[cases]]                         # explicit tasks added to the grid (each on top of [fixed])
    theta_eq_deg = 120
    lump_x = 3e-3

Fields are those of `refsph run --set`: case fields, `preset`, `resolution = "NXxNY"` and dotted method paths.

Each task runs in its own folder out/<slug>-<hash> (the slug from the task's grid / case values, the hash of its
whole definition): the run's summary.json, state.npz, checkpoint.npz, task.json (its overrides) and result.json
(CPU time, the error of a task that raised).  A re-run skips the tasks whose summary.json says completed (and
unstable ones, which are deterministic, unless --retry-failed), resumes the others from their checkpoint.npz and
runs the rest.  At the end: out/table.csv, out/table.json, out/angle.png and out/error_vs_time.png.

Dask is imported only here, by `refsph sweep` (optional dependency group `sweep`).
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import re
import shutil
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .fields import SceneError

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
TOP_KEYS = ("scene", "preset", "out", "t_end", "steps", "record", "checkpoint_every", "fixed", "grid", "cases")
# summary.json figures copied into the table (after the overrides, status and reason)
FIGURES = ("contact_angle_deg", "theta_eq_deg", "error_deg", "wall_time", "cpu_time", "steps", "sim_time", "t_rest",
           "young_fit_rms_dx", "n_fluid", "final_kinetic_energy", "mass_drift", "resumed_from_step",
           "contact_angle_reason")
FAILED = ("failed", "unstable", "interrupted")


class SweepError(ValueError):
    """Invalid sweep input (the message names the file, the key and what is allowed)."""


@dataclass
class Task:
    id: str                         # folder name: slug + hash
    overrides: dict                 # every override of the task ([fixed] and its grid / case values)
    varying: dict                   # its grid / case values (the slug, the plots' series)
    scene: object                   # the resolved refsph.scene.Scene
    folder: Path

    @property
    def cost(self) -> int:          # a priority: the bigger runs first
        return self.scene.nx * self.scene.ny


@dataclass
class Sweep:
    path: Path
    scene: str
    preset: str | None
    out: Path
    t_end: float | None
    steps: int | None
    record: bool
    checkpoint_every: int | None
    fixed: dict
    grid: dict
    cases: list
    tasks: list = field(default_factory=list)


# ---------------------------------------------------------------------------------------------------------------
# reading SWEEP.toml
def _flatten(d: dict, where: str, prefix: str = "") -> dict:
    """Nested tables ([fixed.numerics] h_factor = 1.5) as dotted keys ("numerics.h_factor")."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, where, key + "."))
        else:
            out[key] = v
    return out


def _check_value(where: str, key: str, v):
    if isinstance(v, bool) or isinstance(v, (int, float, str)):
        if isinstance(v, float) and not math.isfinite(v):
            raise SweepError(f"{where}.{key} = {v!r}: must be finite")
        return
    raise SweepError(f"{where}.{key} = {v!r}: must be a number, a string or true/false")


def _check_key(where: str, key: str):
    from .scene import FIELD_TYPES
    if key in ("preset", "resolution") or "." in key or key in ("wall", "contact"):
        return
    if key not in FIELD_TYPES:
        raise SweepError(f"{where}.{key}: unknown field {key!r}; allowed: case fields ({', '.join(FIELD_TYPES)}), "
                         f"preset, resolution = \"NXxNY\", or a dotted method path (numerics.h_factor, wall.layers, "
                         f"contact.adjust, ...)")


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v).lower() if isinstance(v, bool) else str(v)


def task_id(varying: dict, definition: dict) -> str:
    """A short stable folder name: a slug of the task's grid / case values and a hash of its whole definition."""
    digest = hashlib.sha1(json.dumps(definition, sort_keys=True, default=str).encode()).hexdigest()[:10]
    slug = "_".join(f"{k.split('.')[-1]}-{_fmt(v)}" for k, v in varying.items())
    slug = re.sub(r"[^A-Za-z0-9_.+-]+", "-", slug).strip("-_.")[:60]
    return f"{slug}-{digest}" if slug else digest


def task_scene(source: str, preset_name: str | None, overrides: dict):
    """The Scene of one task: the scene `source` (built-in name or .toml path) with its preset and overrides."""
    from .method import PRESETS
    from .scene import FIELD_TYPES
    from .scenes import builtin_scene, load_toml
    ov = dict(overrides)
    p = ov.pop("preset", preset_name)
    if p is not None and (not isinstance(p, str) or p not in PRESETS):
        raise SceneError(f"preset = {p!r}: allowed values {', '.join(map(repr, PRESETS))}")
    if source.endswith(".toml"):
        scene = load_toml(source)
        if p is not None:
            scene = scene.override({"preset": p})
    else:
        scene = builtin_scene(source, p)
    res = ov.pop("resolution", None)
    changes = {}
    for k, v in ov.items():
        if "." not in k and FIELD_TYPES.get(k) is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        changes[k] = v
    if res is not None:
        from .scene import nx_for_resolution
        nx = nx_for_resolution(res, changes.get("box_x", scene.box_x), changes.get("box_y", scene.box_y))
        changes["nx"] = nx
    return scene.override(changes)


def load_sweep(path, out: str | None = None) -> Sweep:
    """Read and validate SWEEP.toml; every task's scene is built here, so bad input fails before any run."""
    path = Path(path)
    name = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as e:
        raise SweepError(f"sweep file {name!r}: cannot be read ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"sweep file {name!r}: not valid TOML ({e})") from None
    except UnicodeDecodeError as e:
        raise SweepError(f"sweep file {name!r}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise SweepError(f"{name}: unknown key(s) {', '.join(map(repr, unknown))} (allowed: {', '.join(TOP_KEYS)})")
    scene = data.get("scene")
    if not isinstance(scene, str) or not scene:
        raise SweepError(f"{name}: scene = {scene!r}: must be a built-in scene name (fig9, sessile, square-drop, "
                         f"groove) or a .toml file")
    if scene.endswith(".toml"):
        p = Path(scene)
        if not p.is_absolute() and (path.parent / p).exists():
            p = path.parent / p
        if not p.exists():
            raise SweepError(f"{name}: scene = {scene!r}: no such scene file")
        source = str(p)
    else:
        from .scenes import BUILTIN
        if scene not in BUILTIN:
            raise SweepError(f"{name}: scene = {scene!r}: allowed values {', '.join(map(repr, BUILTIN))} or a .toml "
                             f"file")
        source = scene

    def opt(key, typ, ok, allowed):
        v = data.get(key)
        if v is None:
            return None
        if typ is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if isinstance(v, bool) != (typ is bool) or not isinstance(v, typ) or not ok(v):
            raise SweepError(f"{name}: {key} = {v!r}: {allowed}")
        return v
    t_end = opt("t_end", float, lambda v: 0 < v < math.inf, "must be a number > 0 s")
    steps = opt("steps", int, lambda v: v >= 1, "must be an integer >= 1")
    record = opt("record", bool, lambda v: True, "must be true or false") or False
    ckpt = opt("checkpoint_every", int, lambda v: v >= 0, "must be an integer >= 0 (0: no periodic checkpoints)")
    preset_name = opt("preset", str, lambda v: True, "must be a preset name")
    out_s = out if out is not None else opt("out", str, lambda v: bool(v), "must be a folder path")
    out_dir = Path(out_s) if out_s else Path("logs") / "sweeps" / path.stem

    def table(key):
        v = data.get(key, {})
        if not isinstance(v, dict):
            raise SweepError(f"{name}: {key} = {v!r}: must be a table ([{key}])")
        return _flatten(v, key)
    fixed = table("fixed")
    for k, v in fixed.items():
        _check_key(f"{name}: fixed", k)
        _check_value(f"{name}: fixed", k, v)
    grid = table("grid")
    for k, vals in grid.items():
        _check_key(f"{name}: grid", k)
        if not isinstance(vals, list) or not vals:
            raise SweepError(f"{name}: grid.{k} = {vals!r}: must be a non-empty list of values, e.g. {k} = [a, b]")
        for v in vals:
            _check_value(f"{name}: grid", k, v)
    cases = data.get("cases", [])
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise SweepError(f"{name}: cases = {cases!r}: must be a list of tables ([[cases]])")
    cases = [_flatten(c, f"cases[{i}]") for i, c in enumerate(cases)]
    for i, c in enumerate(cases):
        for k, v in c.items():
            _check_key(f"{name}: cases[{i}]", k)
            _check_value(f"{name}: cases[{i}]", k, v)
    if not grid and not cases:
        raise SweepError(f"{name}: nothing to sweep: [grid] has no fields and there are no [[cases]] (give at least "
                         f"one grid field, e.g. theta_eq_deg = [30, 60, 90], or a [[cases]] table)")
    sw = Sweep(path, scene, preset_name, out_dir, t_end, steps, record, ckpt, fixed, grid, cases)
    variants = [("grid", dict(zip(grid, combo))) for combo in itertools.product(*grid.values())] if grid else []
    variants += [(f"cases[{i}]", c) for i, c in enumerate(cases)]
    seen = set()
    for where, var in variants:
        overrides = {**fixed, **var}
        definition = dict(scene=scene, preset=preset_name, overrides=overrides, t_end=t_end, steps=steps)
        tid = task_id(var, definition)
        if tid in seen:
            continue
        seen.add(tid)
        try:
            sc = task_scene(source, preset_name, overrides)
        except SceneError as e:
            desc = ", ".join(f"{k} = {_fmt(v)}" for k, v in var.items())
            raise SweepError(f"{name}: {where} task ({desc}): {e}") from None
        sw.tasks.append(Task(tid, overrides, var, sc, out_dir / tid))
    return sw


# ---------------------------------------------------------------------------------------------------------------
# one task (runs on a Dask worker)
def _read_json(p: Path):
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def task_state(folder: Path, retry_failed: bool = False) -> str:
    """'done' (a summary.json with status completed, or unstable without retry_failed), 'resume' (a checkpoint of
    an unfinished run) or 'new'."""
    s = _read_json(folder / "summary.json")
    if s is not None and (s.get("status") == "completed" or (s.get("status") == "unstable" and not retry_failed)):
        return "done"
    return "resume" if (folder / "checkpoint.npz").exists() else "new"


def _first_difference(a, b, path=""):
    """The first dotted key at which two scene dicts differ (None if equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _first_difference(a.get(k), b.get(k), f"{path}.{k}" if path else k)
            if d is not None:
                return d
        return None
    return None if a == b else f"{path} = {a!r} there, {b!r} in the task"


def check_task_folder(t) -> None:
    """SweepError when the folder of task `t` holds a run (summary.json or checkpoint.npz) of another scene than
    the task's as this refsph resolves it: the folder name hashes the task's overrides, not the defaults they
    apply to, so after a change of a preset or a default the old run would be taken as the task's (skipped or
    resumed as its own).  Old files that lack a newer field are read with that field's default."""
    from .checkpoint import CheckpointError, read_checkpoint
    from .scene import Scene, SceneError
    s = _read_json(t.folder / "summary.json")
    if s is not None and "scene" in s:
        name, d = "summary.json", s["scene"]
    elif (t.folder / "checkpoint.npz").exists():
        try:
            name, d = "checkpoint.npz", read_checkpoint(t.folder / "checkpoint.npz")[1]["scene"]
        except CheckpointError:
            return                                   # resuming reports an unreadable checkpoint itself
    else:
        return
    try:
        have = Scene.from_dict(d).to_dict()
    except (SceneError, TypeError, KeyError) as e:
        have = {"unreadable": str(e)}
    diff = _first_difference(have, t.scene.to_dict())
    if diff is not None:
        raise SweepError(f"{t.folder / name}: a run of another scene than the task's ({diff}; the refsph defaults "
                         f"changed since it ran): move the folder away, or pin the old value in the sweep file")


def run_task(spec: dict) -> dict:
    """Run (or resume) one task in spec['folder'] and return its table row.  Never raises for a failing run: an
    exception is the row's status 'failed' with the error as its reason."""
    for v in THREAD_VARS:
        os.environ.setdefault(v, "1")
    folder = Path(spec["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "result.json").unlink(missing_ok=True)     # an earlier attempt's
    (folder / "task.json").write_text(json.dumps(dict(id=spec["id"], scene=spec["scene_source"],
                                                      preset=spec["preset"], overrides=spec["overrides"],
                                                      t_end=spec["t_end"], steps=spec["steps"]), indent=1))
    from .checkpoint import CheckpointError
    from .preflight import PreflightError
    from .run import run
    from .scene import Scene
    cpu0 = time.process_time()                           # the run's set-up and steps, not the imports
    w0 = time.perf_counter()
    failure = None
    try:
        kw = dict(t_end=spec["t_end"], steps=spec["steps"], record=spec["record"], progress=False,
                  checkpoint_every=spec["checkpoint_every"])
        ckpt = folder / "checkpoint.npz"
        res = None
        if ckpt.exists() and task_state(folder, spec.get("retry_failed", False)) != "done":
            try:
                res = run(None, folder, resume=ckpt, **kw)
            except (CheckpointError, PreflightError):
                res = None                               # a broken or finished checkpoint: run from the start
        if res is None:
            res = run(Scene.from_dict(spec["scene"]), folder, **kw)
    except Exception as e:                               # the row reports it; the other tasks go on
        failure = f"{type(e).__name__}: {e}".splitlines()[0][:500]
        (folder / "summary.json").unlink(missing_ok=True)
    result = dict(cpu_time=time.process_time() - cpu0, attempt_wall_time=time.perf_counter() - w0, failure=failure,
                  pid=os.getpid())
    (folder / "result.json").write_text(json.dumps(result, indent=1))
    return task_row(spec["id"], spec["overrides"], folder, spec["theta_eq_deg"])


def task_row(tid: str, overrides: dict, folder: Path, theta_eq: float) -> dict:
    """The table row of a task from its folder (summary.json, result.json)."""
    s = _read_json(folder / "summary.json")
    r = _read_json(folder / "result.json") or {}
    row = dict(id=tid, overrides=overrides)
    if s is None:
        if r.get("failure"):
            row.update(status="failed", reason=r["failure"])
        elif (folder / "checkpoint.npz").exists():
            row.update(status="interrupted", reason="unfinished: a re-run resumes it from its checkpoint.npz")
        else:
            row.update(status="not run", reason="not started")
        s = {}
    else:
        row.update(status=s.get("status"), reason=s.get("reason"))
    th = (s.get("scene") or {}).get("theta_eq_deg", theta_eq)
    ang = s.get("contact_angle_deg")
    row.update(contact_angle_deg=ang, theta_eq_deg=th, error_deg=None if ang is None else ang - th,
               wall_time=s.get("wall_time"), cpu_time=r.get("cpu_time") if s else None, steps=s.get("steps"),
               sim_time=s.get("sim_time"), t_rest=s.get("t_rest"), young_fit_rms_dx=s.get("young_fit_rms_dx"),
               n_fluid=s.get("n_fluid"), final_kinetic_energy=s.get("final_kinetic_energy"),
               mass_drift=s.get("mass_drift"), resumed_from_step=(s.get("resumed_from") or {}).get("step"),
               contact_angle_reason=s.get("contact_angle_reason"), folder=folder.name)
    return row


def _spec(sw: Sweep, t: Task, retry_failed: bool) -> dict:
    return dict(id=t.id, folder=str(t.folder.resolve()), scene=t.scene.to_dict(), scene_source=sw.scene,
                preset=sw.preset, overrides=t.overrides, t_end=sw.t_end, steps=sw.steps, record=sw.record,
                checkpoint_every=sw.checkpoint_every, theta_eq_deg=t.scene.theta_eq_deg, retry_failed=retry_failed)


# ---------------------------------------------------------------------------------------------------------------
# progress, table, plots
class Progress:
    """done/total, failures, elapsed: one updating line on a TTY, a plain line per finished task otherwise."""

    def __init__(self, total: int, done: int = 0, stream=None):
        self.total, self.done, self.failed = total, done, 0
        self.stream = stream or sys.stdout
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        if self.tty:
            self._draw("")

    def _line(self) -> str:
        el = int(time.perf_counter() - self.t0)
        return (f"sweep: {self.done}/{self.total} done, {self.failed} failed, elapsed "
                f"{el // 3600}:{el // 60 % 60:02d}:{el % 60:02d}")

    def _draw(self, last: str):
        width = 24
        fill = int(width * self.done / max(self.total, 1))
        self.last = last or getattr(self, "last", "")
        text = f"[{'#' * fill}{'.' * (width - fill)}] {self._line()}" + (f"  last: {self.last}" if self.last else "")
        cols = max(40, shutil.get_terminal_size((100, 24)).columns - 1)
        self.stream.write("\r" + text[:cols].ljust(cols))
        self.stream.flush()

    def tick(self):
        """Redraw the elapsed time (TTY only)."""
        if self.tty:
            self._draw("")

    def update(self, row: dict):
        self.done += 1
        if row["status"] != "completed":
            self.failed += 1
        ang = row.get("contact_angle_deg")
        last = (f"{row['id']}: {row['status']}" + (f", Young angle {ang:.2f} deg" if ang is not None else "")
                + (f" ({row['reason']})" if row["status"] != "completed" else ""))
        if self.tty:
            self._draw(last[:80])
        else:
            print(f"{self._line()}: {last}", file=self.stream, flush=True)

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _columns(rows: list[dict]) -> list[str]:
    keys = []
    for r in rows:
        for k in r["overrides"]:
            if k not in keys and k not in FIGURES:     # theta_eq_deg: the resolved value's column
                keys.append(k)
    return ["id"] + keys + ["status", "reason"] + list(FIGURES) + ["folder"]


def write_table(out: Path, rows: list[dict]) -> tuple[Path, Path]:
    """out/table.csv (the overrides as columns) and out/table.json (a list of rows with an `overrides` table)."""
    cols = _columns(rows)
    csv_path, json_path = out / "table.csv", out / "table.json"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            flat = {**r["overrides"], **{k: v for k, v in r.items() if k != "overrides"}}
            w.writerow(["" if flat.get(c) is None else flat.get(c) for c in cols])
    json_path.write_text(json.dumps(rows, indent=1, default=float))
    return csv_path, json_path


def format_table(rows: list[dict], varying_keys: list[str]) -> str:
    """A plain-text table of the rows (varying overrides, status, Young angle, error, times, steps)."""
    head = varying_keys + ["status", "angle_deg", "theta_eq", "error_deg", "wall_s", "cpu_s", "steps"]

    def f(v, fmt="{:.2f}"):
        return "-" if v is None else fmt.format(v) if isinstance(v, float) else str(v)
    body = [[_fmt(r["overrides"].get(k, "")) for k in varying_keys]
            + [r["status"], f(r["contact_angle_deg"]), f(r["theta_eq_deg"], "{:g}"), f(r["error_deg"], "{:+.2f}"),
               f(r["wall_time"], "{:.1f}"), f(r["cpu_time"], "{:.1f}"), f(r["steps"])] for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)) for b in body]
    return "\n".join(lines)


def write_plots(out: Path, rows: list[dict], varying_keys: list[str]) -> list[Path]:
    """out/angle.png (Young angle against theta_eq, identity line, a series per other grid value) and
    out/error_vs_time.png (|error| against wall time).  Nothing without matplotlib."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    other = [k for k in varying_keys if k != "theta_eq_deg"]
    series: dict[str, list[dict]] = {}
    for r in rows:
        if r["contact_angle_deg"] is None:
            continue
        label = ", ".join(f"{k.split('.')[-1]} = {_fmt(r['overrides'].get(k, '-'))}" for k in other) or "runs"
        series.setdefault(label, []).append(r)
    paths = []
    fig, ax = plt.subplots(figsize=(6, 5))
    ths = [v for r in rows for v in (r["theta_eq_deg"], r["contact_angle_deg"]) if v is not None] or [0, 180]
    lo, hi = min(ths) - 10, max(ths) + 10
    ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="identity")
    for label, rs in series.items():
        rs = sorted(rs, key=lambda r: r["theta_eq_deg"])
        ax.plot([r["theta_eq_deg"] for r in rs], [r["contact_angle_deg"] for r in rs], "o-", label=label)
    ax.set_xlabel("theta_eq (deg)")
    ax.set_ylabel("Young angle (deg)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out / "angle.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 5))
    for label, rs in series.items():
        pts = [(r["wall_time"], abs(r["error_deg"])) for r in rs if r["wall_time"] is not None]
        if pts:
            ax.plot(*zip(*sorted(pts)), "o", label=label)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("|Young angle - theta_eq| (deg)")
    if series:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out / "error_vs_time.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


# ---------------------------------------------------------------------------------------------------------------
# the command
def _worker_env() -> dict:
    """Environment of the local workers: one BLAS / OpenMP thread, and this refsph importable."""
    import refsph
    root = str(Path(refsph.__file__).resolve().parent.parent)
    pp = os.environ.get("PYTHONPATH", "")
    env = {v: "1" for v in THREAD_VARS}
    env["PYTHONPATH"] = root + (os.pathsep + pp if pp else "")
    return env


def start_client(scheduler: str | None, workers: int | None):
    """(Client, LocalCluster or None): the cluster at `scheduler`, or a local one of `workers` processes with one
    thread each (default: all cores)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("refsph sweep needs Dask distributed: pip install 'refsph[sweep]' (or 'dask[distributed]')") \
            from None
    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as e:
            raise SweepError(f"--scheduler {scheduler!r}: cannot connect ({e})") from None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           env=_worker_env())
    return Client(cluster), cluster


def run_sweep(sw: Sweep, scheduler: str | None = None, workers: int | None = None, retry_failed: bool = False,
              stream=None) -> list[dict]:
    """Run the sweep's unfinished tasks on Dask and write the table and plots; returns the rows (task order)."""
    stream = stream or sys.stdout
    sw.out.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict] = {}
    todo, n_resume = [], 0
    for t in sw.tasks:
        check_task_folder(t)
    for t in sw.tasks:
        st = task_state(t.folder, retry_failed)
        if st == "done":
            rows[t.id] = task_row(t.id, t.overrides, t.folder, t.scene.theta_eq_deg)
        else:
            todo.append(t)
            n_resume += st == "resume"
    print(f"sweep {sw.path}: {len(sw.tasks)} tasks in {sw.out}: {len(rows)} finished before (skipped), "
          f"{n_resume} resume from their checkpoint, {len(todo) - n_resume} new", file=stream, flush=True)
    client = cluster = None
    progress = Progress(len(sw.tasks), len(rows), stream)
    progress.failed = sum(r["status"] != "completed" for r in rows.values())
    interrupted = False
    try:
        if todo:
            client, cluster = start_client(scheduler, workers)
            try:
                nw = len(client.scheduler_info(n_workers=-1)["workers"])
            except TypeError:                            # distributed before 2025: every worker by default
                nw = len(client.scheduler_info()["workers"])
            if not progress.tty:
                print(f"sweep: {len(todo)} tasks on {nw} workers", file=stream, flush=True)
            from dask.distributed import wait
            futures = {}
            for t in todo:
                fut = client.submit(run_task, _spec(sw, t, retry_failed), key=f"refsph-sweep-{t.id}",
                                    priority=t.cost, retries=0)
                futures[fut] = t
            pending, finished = set(futures), []
            while pending or finished:
                if not finished:
                    try:
                        done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
                    except TimeoutError:
                        progress.tick()
                        continue
                    finished = sorted(done, key=lambda f: todo.index(futures[f]))
                fut = finished.pop(0)
                t = futures[fut]
                if fut.status == "finished":
                    row = fut.result()
                else:                                    # the worker died (killed, out of memory) or cancelled
                    try:
                        exc = fut.exception()
                        msg = f"{type(exc).__name__}: {exc}".splitlines()[0][:500]
                    except Exception as e:               # a cancelled future
                        msg = f"{type(e).__name__}: {e}".splitlines()[0][:500]
                    row = task_row(t.id, t.overrides, t.folder, t.scene.theta_eq_deg)
                    row.update(status="failed", reason=msg)
                rows[t.id] = row
                progress.update(row)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        progress.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    ordered = [rows[t.id] if t.id in rows else task_row(t.id, t.overrides, t.folder, t.scene.theta_eq_deg)
               for t in sw.tasks]
    varying = []
    for t in sw.tasks:
        varying += [k for k in t.varying if k not in varying]
    csv_path, json_path = write_table(sw.out, ordered)
    plots = write_plots(sw.out, ordered, varying)
    print(format_table(ordered, varying), file=stream)
    print(f"wrote {csv_path}, {json_path}" + "".join(f", {p}" for p in plots), file=stream, flush=True)
    if interrupted:
        print("sweep interrupted: re-run the same command to resume (finished tasks are skipped, unfinished ones "
              "resume from their checkpoints)", file=stream, flush=True)
        raise KeyboardInterrupt
    return ordered


def main(args) -> int:
    """`refsph sweep` (args from refsph.cli)."""
    if args.workers is not None and args.workers < 1:
        print(f"refsph: error: --workers {args.workers}: must be >= 1", file=sys.stderr)
        return 2
    try:
        sw = load_sweep(args.sweep, out=args.out)
        if args.show:
            for t in sw.tasks:
                print(f"{t.id}  " + " ".join(f"{k}={_fmt(v)}" for k, v in t.overrides.items()))
            return 0
        rows = run_sweep(sw, scheduler=args.scheduler, workers=args.workers, retry_failed=args.retry_failed)
    except SweepError as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    n_bad = sum(r["status"] != "completed" for r in rows)
    if n_bad:
        print(f"sweep: {n_bad} of {len(rows)} tasks did not complete (see the status and reason columns)")
    return 1 if n_bad else 0
