"""Replay and replay-check of a run's rerun recording.

`refsph replay RUN.rrd` opens the recording in the rerun viewer: the native viewer when a display is set
($DISPLAY or $WAYLAND_DISPLAY), else the web viewer served on localhost (the address is printed).

`refsph check RUN.rrd` re-simulates the run from the scene and the initial fluid state stored in the
recording (/scene, /initial, /recording: log_every and stages), produces the same entities with the same
code (`refsph.recording.FrameLog`) at the same steps, and compares every logged stage at every logged step.
Deviation of a stage at a step: the largest absolute difference, and that divided by the largest magnitude
of the recorded values (relative); values rerun stores as float32 (positions, arrows, lines) are compared
after rounding the re-simulated values the same way.  The check fails if a relative deviation exceeds the
tolerance, a value is missing on either side, or the re-simulation ends differently (unstable or not).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

import numpy as np

from .recording import FORMAT, FrameLog
from .scene import Scene, SceneError, apply_overrides

SKIP_COLUMNS = {"rerun.controls.RowId", "step", "sim_time", "log_time"}
NOT_COMPARED = {"/status"}        # the reason text names how the run was stopped (t_end, step count, SIGINT)
PROGRESS_EVERY = 5.0              # s between progress lines of the re-simulation (as refsph run)


class RecordingError(ValueError):
    """A recording that is missing, unreadable or lacks what a check needs (one-line message)."""


# --- reading ------------------------------------------------------------------------------------------
@dataclass
class Recording:
    path: str
    static: dict = field(default_factory=dict)     # entity -> column -> value
    frames: dict = field(default_factory=dict)     # entity -> column -> step -> value

    def status(self):
        """(step, text, status) of the /status entry, or None."""
        st = self.frames.get("/status", {})
        texts = st.get("TextLog:text", {})
        if not texts:
            return None
        k = max(texts)
        kind = st.get("status", {}).get(k)
        return k, str(texts[k][0]), (str(kind[0]) if kind is not None else str(texts[k][0]).split(":")[0])

    def steps(self, entity, column):
        return sorted(self.frames.get(entity, {}).get(column, {}))


def _rows(arr):
    """Per-row values of a rerun list column: 1-D numpy arrays (nested lists flattened), None for nulls."""
    import pyarrow as pa
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    n = len(arr)
    valid = ~np.asarray(arr.is_null().to_numpy(zero_copy_only=False), dtype=bool)
    start, end = np.arange(n), np.arange(n) + 1
    cur = arr
    while True:
        t = cur.type
        if pa.types.is_list(t) or pa.types.is_large_list(t):
            off = np.asarray(cur.offsets.to_numpy(zero_copy_only=False), dtype=np.int64)
            start, end = off[start], off[end]
            cur = cur.values
        elif pa.types.is_fixed_size_list(t):
            size = t.list_size
            base = cur.offset
            start, end = (start + base) * size, (end + base) * size
            cur = cur.values
        else:
            break
    flat = cur.to_numpy(zero_copy_only=False)
    return [flat[s:e] if ok else None for s, e, ok in zip(start, end, valid)]


def open_reader(path):
    """rerun's RrdReader on an existing .rrd file holding a recording; RecordingError otherwise."""
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{path}: no such file")
    if not p.is_file():
        raise RecordingError(f"{path}: not a file")
    try:
        from rerun.chunk import RrdReader
    except ImportError as e:                                                 # pragma: no cover
        raise RecordingError(f"reading {path} needs rerun-sdk ({e})") from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reader = RrdReader(str(p))
            if not reader.recordings():
                raise RecordingError(f"{path}: holds no recording")
    except (RuntimeError, ValueError, OSError) as e:
        if isinstance(e, RecordingError):
            raise
        raise RecordingError(f"{path}: not a readable rerun recording ({e})") from None
    return reader


def read_recording(path) -> Recording:
    """All entities of a .rrd file (static and per step) as numpy values; RecordingError if unreadable."""
    reader = open_reader(path)
    p = Path(path)
    try:
        try:
            chunks = reader.store().stream().to_chunks()
        except (RuntimeError, ValueError):             # no footer (writer killed): whole-file scan
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chunks = reader.stream().to_chunks()
    except (RuntimeError, ValueError, OSError) as e:
        raise RecordingError(f"{path}: not a readable rerun recording ({e})") from None
    rec = Recording(str(p))
    for c in chunks:
        ent = str(c.entity_path)
        if ent.startswith("/__"):
            continue
        rb = c.to_record_batch()
        data, steps = [], None
        for i, f in enumerate(rb.schema):
            kind = (f.metadata or {}).get(b"rerun:kind", b"").decode()
            if kind == "index" and f.name == "step":
                steps = rb.column(i).to_numpy(zero_copy_only=False)
            elif kind == "data" and f.name not in SKIP_COLUMNS:
                data.append((f.name, rb.column(i)))
        if c.is_static:
            tgt = rec.static.setdefault(ent, {})
            for n, col in data:
                rows = _rows(col)
                if rows and rows[-1] is not None:
                    tgt[n] = rows[-1]
            continue
        if steps is None:
            continue
        tgt = rec.frames.setdefault(ent, {})
        for n, col in data:
            for k, v in zip(steps, _rows(col)):
                if v is not None:
                    tgt.setdefault(n, {})[int(k)] = v
    return rec


# --- re-simulation ------------------------------------------------------------------------------------
class Collector(FrameLog):
    """FrameLog sink that keeps every entity in memory (Recording layout), for the comparison."""

    def __init__(self, sim, log_every, stages):
        super().__init__(sim, log_every, stages)
        self.out = Recording("re-simulation")
        self._step = 0

    def _set_time(self, step, t):
        self._step = int(step)

    def _emit(self, entity, columns, static=False):
        for k, v in columns.items():
            if isinstance(v, str):
                val = np.array([v], dtype=object)
            elif isinstance(v, (list, tuple)) and v and isinstance(v[0], str):
                val = np.array(v, dtype=object)
            elif isinstance(v, (list, tuple)):
                val = np.concatenate([np.ravel(a) for a in v]) if len(v) else np.zeros(0)
            else:
                val = np.ravel(np.asarray(v))
            if static:
                self.out.static.setdefault(entity, {})[k] = val
            else:
                self.out.frames.setdefault(entity, {}).setdefault(k, {})[self._step] = val


def recorded_inputs(rec: Recording):
    """(scene dict, initial arrays, log_every, stages) stored in a recording; RecordingError if absent."""
    need = ("/scene", "/recording", "/initial")
    missing = [e for e in need if e not in rec.static]
    if missing:
        raise RecordingError(f"{rec.path}: no {', '.join(missing)} entity: not a refsph recording with the "
                             f"initial state (needs format {FORMAT})")
    meta = rec.static["/recording"]
    fmt = int(meta.get("format", [0])[0])
    if fmt != FORMAT:
        raise RecordingError(f"{rec.path}: recording format {fmt}, this refsph reads format {FORMAT}")
    ini = rec.static["/initial"]
    lost = [f"/recording {k}" for k in ("log_every", "stages") if k not in meta] + \
        [f"/initial {k}" for k in ("x", "y", "u", "v", "phase", "mass", "at_step") if k not in ini] + \
        (["/scene text"] if "TextDocument:text" not in rec.static["/scene"] else [])
    if lost:
        raise RecordingError(f"{rec.path}: the recording lacks {', '.join(lost)} (not written by the recorder, e.g. "
                             f"a --log-every above {2 ** 63 - 1}); it cannot be checked")
    try:
        scene = json.loads(str(rec.static["/scene"]["TextDocument:text"][0]))["scene"]
    except (ValueError, KeyError, TypeError, IndexError) as e:
        raise RecordingError(f"{rec.path}: its /scene entry is not a refsph scene ({type(e).__name__})") from None
    if not isinstance(scene, dict):
        raise RecordingError(f"{rec.path}: its /scene entry is not a refsph scene")
    if int(ini["at_step"][0]) != 0:
        raise RecordingError(f"{rec.path}: the stored initial state is at step {int(ini['at_step'][0])}, not 0")
    arrays = dict(positions=np.stack([ini["x"], ini["y"]], 1), velocities=np.stack([ini["u"], ini["v"]], 1),
                  phase=np.asarray(ini["phase"], np.int8), mass=np.asarray(ini["mass"], np.float64))
    log_every = int(meta["log_every"][0])
    if log_every < 1:
        raise RecordingError(f"{rec.path}: /recording log_every = {log_every}: must be >= 1")
    return scene, arrays, log_every, [str(s) for s in meta["stages"]]


def resimulate(scene: Scene, arrays: dict, log_every: int, stages, final_step: int, stopped: bool = False,
               progress=None):
    """Run the scene from the arrays to `final_step` with a Collector, as `refsph.run` does; `stopped`: the
    recorded run ended by an error (unstable, exception), so one more step is tried when none occurred by
    `final_step` (a time-step collapse stops before the step count moves); `progress`: called with a line
    every PROGRESS_EVERY seconds.  Returns (Recording, status)."""
    from .initial_state import simulation_from_initial
    from .simulation import InstabilityError
    sim = simulation_from_initial(scene, **arrays)
    col = Collector(sim, log_every, stages)
    col.start()
    status, reason = "completed", "reached the recorded final step"
    t0 = last = time.perf_counter()
    try:
        while sim.step_count < final_step:
            sim.step()
            col.log_step()
            if progress is not None and time.perf_counter() - last > PROGRESS_EVERY:
                last = time.perf_counter()
                progress(f"  step {sim.step_count} of {final_step}  t = {sim.time:.5f} s  "
                         f"{sim.step_count / max(last - t0, 1e-9):.0f} steps/s")
        if stopped:
            sim.step()
            col.log_step()
    except InstabilityError as e:
        status, reason = "unstable", str(e)
    except Exception as e:                   # the recorded run may have stopped on the same exception
        status, reason = "error", f"{type(e).__name__}: {e}"
    col.close(f"{status}: {reason}")
    return col.out, status


# --- comparison ---------------------------------------------------------------------------------------
def deviation(recorded, resim):
    """(absolute, relative) deviation of two value arrays; (inf, inf) if they cannot be compared."""
    a = np.asarray(recorded)
    b = np.asarray(resim)
    if a.shape != b.shape:
        return math.inf, math.inf
    if a.dtype == object or b.dtype == object:
        same = a.dtype == b.dtype and all(str(x) == str(y) for x, y in zip(a, b))
        return (0.0, 0.0) if same else (math.inf, math.inf)
    if a.dtype == np.bool_ or b.dtype == np.bool_:
        return (0.0, 0.0) if np.array_equal(a, b) else (math.inf, math.inf)
    if a.dtype == np.float32:
        b = b.astype(np.float32)            # rerun's storage of positions and arrows
    a = a.astype(np.float64)
    b = b.astype(np.float64)
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not np.array_equal(fa, fb) or not np.array_equal(a[~fa], b[~fb], equal_nan=True):
        return math.inf, math.inf
    if not fa.any():
        return 0.0, 0.0
    d = float(np.max(np.abs(a[fa] - b[fa])))
    ref = float(np.max(np.abs(a[fa])))
    return d, (d / ref if ref > 0 else (0.0 if d == 0 else math.inf))


@dataclass
class ValueResult:
    """Deviation of one logged value (entity, column) over the steps both sides hold."""
    entity: str
    column: str
    steps: list
    max_abs: float
    max_rel: float
    worst_step: int | None
    note: str = ""

    def ok(self, tol):
        return not self.note and self.max_rel <= tol


def compare(recorded: Recording, resim: Recording, partial: bool = False) -> list[ValueResult]:
    """Deviation of every (entity, column) over every logged step; values missing on either side are
    reported in `note` (and fail).  partial: the recording was cut off (no /status), so re-simulated values
    the file does not hold are not counted as missing."""
    out = []
    for ent in sorted((set(recorded.frames) | set(resim.frames)) - NOT_COMPARED):
        ra, rb = recorded.frames.get(ent, {}), resim.frames.get(ent, {})
        for colname in sorted(set(ra) | set(rb)):
            A, B = ra.get(colname, {}), rb.get(colname, {})
            only_a, only_b = sorted(set(A) - set(B)), sorted(set(B) - set(A))
            notes = []
            if only_a:
                notes.append(f"not re-simulated at {len(only_a)} step(s), first {only_a[0]}")
            if only_b and not partial:
                notes.append(f"missing in the recording at {len(only_b)} step(s), first {only_b[0]}")
            ma = mr = 0.0
            worst = None
            both = sorted(set(A) & set(B))
            for k in both:
                d, r = deviation(A[k], B[k])
                if worst is None or (r, d) > (mr, ma):
                    worst = k
                ma, mr = max(ma, d), max(mr, r)
            out.append(ValueResult(ent, colname, both, ma, mr, worst, "; ".join(notes)))
    return out


def stage_table(values: list[ValueResult], tol: float) -> list[str]:
    """One line per stage entity: values and steps compared, the largest relative deviation with its
    absolute value, the value and step where it occurs, ok/FAIL; then one line per failing value."""
    by = {}
    for v in values:
        by.setdefault(v.entity, []).append(v)
    w = max([len(e) for e in by] + [5])
    lines = [f"{'stage':<{w}}  {'values':>6}  {'steps':>5}  {'max rel dev':>11}  {'max abs dev':>11}  "
             f"{'worst (value @ step)':<34}  result"]
    for ent, vs in by.items():
        worst = max(vs, key=lambda v: (v.max_rel, v.max_abs))
        steps = len(set().union(*[set(v.steps) for v in vs]))
        where = "-" if worst.worst_step is None or (worst.max_rel == 0 and worst.max_abs == 0) else \
            f"{worst.column} @ {worst.worst_step}"
        ok = all(v.ok(tol) for v in vs)
        lines.append(f"{ent:<{w}}  {len(vs):>6}  {steps:>5}  {worst.max_rel:>11.3e}  {worst.max_abs:>11.3e}  "
                     f"{where:<34}  {'ok' if ok else 'FAIL'}")
    for v in values:
        if not v.ok(tol):
            lines.append(f"  FAIL {v.entity} {v.column}: max rel {v.max_rel:.3e}, max abs {v.max_abs:.3e} at step "
                         f"{v.worst_step}" + (f" ({v.note})" if v.note else ""))
    return lines


def check(path, tol: float = 1e-9, overrides=(), out=print, progress: bool = False) -> bool:
    """Re-simulate a recording and compare every logged stage (module docstring); prints a table; True if
    every stage is within `tol` (relative).  progress: a line before the re-simulation and one every
    PROGRESS_EVERY seconds during it (through `out`)."""
    rec = read_recording(path)
    scene_d, arrays, log_every, stages = recorded_inputs(rec)
    try:
        scene = Scene.from_dict(scene_d)
    except (TypeError, AttributeError) as e:
        raise RecordingError(f"{path}: its scene is not valid for this refsph ({e})") from None
    if overrides:
        scene = apply_overrides(scene, list(overrides))
    st = rec.status()
    if st is None:
        frame_steps = [k for e in rec.frames.values() for c in e.values() for k in c]
        if not frame_steps:
            raise RecordingError(f"{path}: holds no logged steps")
        final, status = max(frame_steps), None
        out(f"note: {path} has no /status entry (the writer was killed): comparing the {final} steps it holds, "
            f"values it lost are not counted as missing")
    else:
        final, _, status = st
    if progress:
        out(f"re-simulating {path}: scene {scene.name!r}, {len(arrays['phase'])} fluid particles, {final} steps "
            f"from the recorded initial state")
    try:
        resim, re_status = resimulate(scene, arrays, log_every, stages, final, stopped=status in ("unstable", "error"),
                                      progress=out if progress else None)
    except ValueError as e:
        raise RecordingError(f"{path}: cannot rebuild the run: {e}") from None
    values = compare(rec, resim, partial=st is None)
    if status is not None and (status in ("unstable", "error") or re_status != "completed") and status != re_status:
        values.append(ValueResult("/status", "how the run ended", [final], math.inf, math.inf, final,
                                  f"recorded {status!r}, re-simulation {re_status!r}"))
    out(f"check {path}: scene {scene.name!r}, {final} steps, fields every {log_every} steps, "
        f"stages {', '.join(stages)}" + (f"; re-simulated with {' '.join(overrides)}" if overrides else ""))
    for line in stage_table(values, tol):
        out(line)
    bad = [v for v in values if not v.ok(tol)]
    worst = max([v.max_rel for v in values], default=0.0)
    n_st = len({v.entity for v in values})
    if bad:
        out(f"check FAILED: {len({v.entity for v in bad})} of {n_st} stages ({len(bad)} values) beyond the "
            f"tolerance {tol:g} (relative) or missing")
    else:
        out(f"check passed: {n_st} stages ({len(values)} values), largest relative deviation {worst:.3e} "
            f"(tolerance {tol:g})")
    return not bad


# --- viewer -------------------------------------------------------------------------------------------
def has_display(env=None) -> bool:
    env = os.environ if env is None else env
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def rerun_executable():
    """The rerun viewer binary shipped with rerun-sdk (or `rerun` on PATH); None if neither exists."""
    import importlib.util
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        exe = Path(spec.origin).parent / ("rerun.exe" if sys.platform.startswith("win") else "rerun")
        if exe.exists():
            return str(exe)
    return shutil.which("rerun")


def web_address(web_port: int, grpc_port: int) -> str:
    """The address the web viewer of `viewer_command` serves (rerun-sdk 0.47: its relay at /relay)."""
    return f"http://127.0.0.1:{web_port}/?url=" + quote(f"rerun+http://127.0.0.1:{grpc_port}/relay", safe="")


def viewer_command(path, web: bool | None = None, web_port: int = 9090, grpc_port: int = 9876, env=None,
                   exe: str | None = None):
    """(argv, web address or None): the native viewer with a display, else (or with web=True) the web
    viewer on 127.0.0.1."""
    exe = exe or rerun_executable()
    if exe is None:
        raise RecordingError("no rerun viewer found (the rerun-sdk package ships one: pip install rerun-sdk)")
    use_web = (not has_display(env)) if web is None else web
    if not use_web:
        return [exe, str(path)], None
    argv = [exe, str(path), "--web-viewer", "--web-viewer-port", str(web_port), "--port", str(grpc_port),
            "--bind", "127.0.0.1"]
    return argv, web_address(web_port, grpc_port)


def replay(path, web=None, web_port=9090, grpc_port=9876, dry_run=False, out=print) -> int:
    """Open a recording in the viewer (waits until it exits); dry_run: print the command only."""
    open_reader(path)          # a clear error for a missing or unreadable file before a viewer starts
    argv, url = viewer_command(path, web, web_port, grpc_port)
    if dry_run:
        out(" ".join(argv))
        if url:
            out(f"web viewer: {url}")
        return 0
    if url:
        out(f"no display: serving the web viewer; open {url}  (Ctrl-C stops it)")
    proc = subprocess.Popen(argv)
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        return proc.wait()
    except KeyboardInterrupt:            # Ctrl-C or SIGTERM: stop the viewer too (it may not have seen the signal)
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        return 0
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def _say(line):
    print(line, flush=True)            # progress lines show up at once through a pipe too


def command(a) -> int:
    """CLI entry for `replay` and `check` (argparse namespace from refsph.cli)."""
    try:
        if a.cmd == "replay":
            for name in ("web_port", "grpc_port"):
                v = getattr(a, name)
                if not 0 < v < 65536:
                    raise SceneError(f"--{name.replace('_', '-')} {v}: allowed range [1, 65535]")
            if a.web_port == a.grpc_port:
                raise SceneError(f"--web-port {a.web_port} and --grpc-port {a.grpc_port}: must differ (the viewer "
                                 f"serves two ports)")
            return replay(a.recording, web=True if a.web else None, web_port=a.web_port, grpc_port=a.grpc_port,
                          dry_run=a.dry_run)
        if not (a.tol >= 0 and math.isfinite(a.tol)):
            raise SceneError(f"--tol {a.tol}: must be a finite number >= 0 (relative deviation)")
        return 0 if check(a.recording, tol=a.tol, overrides=a.set, progress=not a.quiet, out=_say) else 1
    except (RecordingError, SceneError) as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
