"""Checkpoints: the complete solver state of a `Simulation` between two steps, so that a resumed run
reproduces the uninterrupted run bit for bit (same machine, same library versions).

Format: one `.npz` (uncompressed zip of .npy arrays, read with allow_pickle=False) holding the arrays below
and `meta`, a JSON text (0-d unicode array) with the format name `refsph-checkpoint`, the format version,
the refsph version, the scene (every Scene field) and the scalar state.  Arrays (current particle order,
which is the spatial-sort order, not the id order of state.npz):

  x, u (Nf, 2)        fluid positions (m) and velocities (m/s)
  a (Nf, 2)           kick-drift-kick only: the acceleration of the last force evaluation (m/s^2)
  ids (Nf,)           particle id of each row: the accumulated spatial-sort permutation (the per-particle
                      constants mass, rho0, gamma, c, mu, phase are rebuilt from the scene and permuted by it)
  phase (Nf,)         int8 phase of each row and wall_x (Nw, 2) the dummy positions: checked on load against the
                      scene's builder (a Simulation built from other particles cannot be restored from its scene)
  wall_colour (Nw,)   int8 dummy colour types (re-typed by the contact-line stages at each line update)
  time, dt0, last_dt  () float64: physical time, first dt (reference of the dt floor), last dt (NaN if none)
  x_build (N, 2)      all positions at the last neighbour build (Verlet reference); the pair list is rebuilt
                      from them, which gives the identical pair order, image shifts and band lists
  x_eval, u_eval      (Nf, 2) fluid positions and velocities of the last force evaluation; re-evaluated on load
                      so that its stage outputs (interface flags, density, pressure, ...) are the same arrays
  contact_*           the contact points of the last contact-line update (side, drop, l, g, p, p', tau, n)
  sensor_theta (K,)   the measured-angle sensor's last reading (deg), held until the next update (D42)

meta also holds the step count, whether a spatial re-sort is pending, the force-evaluation and neighbour-
build counters, the last limiting dt criterion and criteria, and the run loop's own state (`run`: t_end,
max_steps, counts of the limiting criteria, accumulated wall time).

`save_checkpoint` writes atomically (a temporary file in the same folder, fsync, os.replace), so an
interruption while writing leaves the previous checkpoint intact.  A missing, truncated, corrupt or foreign
file raises `CheckpointError` with a one-line reason.
"""
from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from . import __version__

FORMAT = "refsph-checkpoint"
VERSION = 1
_FLUID_KEYS = ("mass", "rho0", "gamma", "c", "mu", "phase", "ids")


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used (the message names the file and the reason)."""


def _opt(v):
    return np.float64(np.nan if v is None else v)


def _unopt(a):
    v = float(a)
    return None if np.isnan(v) else v


def _put_contacts(arrays, prefix, cs):
    """Store a list of ContactPoint as arrays named prefix + field (nothing for an empty list)."""
    if not cs:
        return
    for k in ("side", "drop", "l", "g"):
        arrays[prefix + k] = np.array([getattr(c, k) for c in cs], np.int64)
    for k in ("p", "p_wall", "tangent", "normal"):
        arrays[prefix + k] = np.array([getattr(c, k) for c in cs], np.float64).reshape(len(cs), 2)


def _get_contacts(arrays, prefix):
    """The list of ContactPoint stored by `_put_contacts` (empty if none)."""
    from .contact.virtual_interface import ContactPoint
    if prefix + "side" not in arrays:
        return []
    return [ContactPoint(*(int(arrays[prefix + n][k]) for n in ("side", "drop", "l", "g")),
                         *(arrays[prefix + n][k].copy() for n in ("p", "p_wall", "tangent", "normal")))
            for k in range(len(arrays[prefix + "side"]))]


def simulation_state(sim) -> tuple[dict, dict]:
    """(arrays, meta) holding the complete state of `sim` between two steps; reads, never changes, `sim`."""
    arrays = dict(x=sim.x, u=sim.u, ids=sim.fluid_props["ids"], phase=sim.fluid_props["phase"], wall_x=sim.wall_x,
                  wall_colour=sim.wall_colour,
                  time=np.float64(sim.time), dt0=_opt(sim.dt0), last_dt=_opt(sim.last_dt))
    if sim.a is not None:
        arrays["a"] = sim.a
    if sim.verlet.x_build is not None:
        arrays["x_build"] = sim.verlet.x_build
    ev = getattr(sim, "last_eval", None)
    if ev is not None:
        arrays["x_eval"] = ev.x
        arrays["u_eval"] = ev.u
    _put_contacts(arrays, "contact_", sim.contacts)
    if len(sim.young_integral):
        arrays["young_integral"] = np.array(sim.young_integral, np.float64)
    if sim.sensor_theta is not None:
        arrays["sensor_theta"] = np.array(sim.sensor_theta, np.float64)
    meta = dict(format=FORMAT, version=VERSION, refsph=__version__, scene=sim.scene.to_dict(),
                nf=sim.nf, nw=sim.nw, step=sim.step_count, resort_pending=bool(sim.resort_pending),
                evaluations=sim.evaluations, neighbour_builds=sim.verlet.builds,
                last_criterion=sim.last_criterion, last_criteria=sim.last_criteria)
    return arrays, meta


def save_checkpoint(path, sim, run_state: dict | None = None) -> Path:
    """Write the state of `sim` (and the run loop's `run_state`, JSON-serialisable) to `path` atomically."""
    path = Path(path)
    arrays, meta = simulation_state(sim)
    meta["run"] = run_state or {}
    arrays["meta"] = np.array(json.dumps(meta))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def read_checkpoint(path) -> tuple[dict, dict]:
    """Read and validate a checkpoint file: (arrays, meta).  Raises CheckpointError naming the file."""
    path = Path(path)
    where = f"checkpoint {str(path)!r}"
    if not path.exists():
        raise CheckpointError(f"{where}: no such file")
    if path.is_dir():
        raise CheckpointError(f"{where}: is a directory, not a checkpoint file")
    from .preflight import MAX_CHECKPOINT_BYTES
    if not path.is_file():
        raise CheckpointError(f"{where}: not a regular file (a device, pipe or socket), not a checkpoint file")
    if path.stat().st_size > MAX_CHECKPOINT_BYTES:
        raise CheckpointError(f"{where}: {path.stat().st_size} bytes, above the checkpoint size limit of "
                              f"{MAX_CHECKPOINT_BYTES} bytes")
    try:
        is_zip = zipfile.is_zipfile(path)
    except OSError as e:
        raise CheckpointError(f"{where}: cannot be read ({e.strerror})") from None
    if not is_zip:
        raise CheckpointError(f"{where}: not a refsph checkpoint (not an .npz file: "
                              f"{'empty' if path.stat().st_size == 0 else 'no zip archive'})")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except CheckpointError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zipfile.LargeZipFile) as e:
        raise CheckpointError(f"{where}: unreadable or corrupt ({type(e).__name__}: {e})") from None
    if "meta" not in arrays:
        raise CheckpointError(f"{where}: not a refsph checkpoint (no 'meta' entry; state.npz is an output, "
                              f"not a checkpoint: use the run's checkpoint.npz)")
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (ValueError, TypeError) as e:
        raise CheckpointError(f"{where}: corrupt 'meta' entry ({e})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{where}: not a refsph checkpoint (format {meta.get('format') if isinstance(meta, dict) else None!r}, "
                              f"expected {FORMAT!r})")
    if meta.get("version") != VERSION:
        raise CheckpointError(f"{where}: checkpoint format version {meta.get('version')!r}; this refsph "
                              f"({__version__}) reads version {VERSION}")
    need = ("scene", "nf", "nw", "step", "resort_pending", "evaluations", "neighbour_builds")
    missing = [k for k in need if k not in meta] + [k for k in ("x", "u", "ids", "phase", "wall_x", "wall_colour",
                                                             "time", "dt0", "last_dt") if k not in arrays]
    if missing:
        raise CheckpointError(f"{where}: incomplete checkpoint (missing {', '.join(missing)})")
    _check_meta(meta, where)
    nf, nw = meta["nf"], meta["nw"]
    shapes = dict(x=(nf, 2), u=(nf, 2), a=(nf, 2), ids=(nf,), phase=(nf,), wall_x=(nw, 2), wall_colour=(nw,),
                  x_build=(nf + nw, 2), x_eval=(nf, 2), u_eval=(nf, 2), time=(), dt0=(), last_dt=())
    for k, shp in shapes.items():
        if k in arrays and arrays[k].shape != shp:
            raise CheckpointError(f"{where}: array {k!r} has shape {arrays[k].shape}, expected {shp}")
    for k in ("x", "u", "a", "x_build", "x_eval", "u_eval", "time"):
        if k in arrays and not (arrays[k].dtype == np.float64 and np.isfinite(arrays[k]).all()):
            raise CheckpointError(f"{where}: array {k!r} is not finite float64")
    ids = arrays["ids"]
    if ids.dtype.kind not in "iu" or not np.array_equal(np.sort(ids), np.arange(nf)):
        raise CheckpointError(f"{where}: array 'ids' is not a permutation of the {nf} fluid particle ids")
    _check_arrays(arrays, meta, where)
    return arrays, meta


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def _check_meta(meta: dict, where: str):
    """Types and ranges of the meta entries (CheckpointError naming the entry)."""
    def bad(key, v, want):
        raise CheckpointError(f"{where}: meta entry {key!r} = {v!r}: {want}")
    for k in ("nf", "nw", "step", "evaluations", "neighbour_builds"):
        v = meta[k]
        if not _is_int(v) or v < (1 if k == "nf" else 0):
            bad(k, v, f"must be an integer >= {1 if k == 'nf' else 0}")
    if not isinstance(meta["resort_pending"], bool):
        bad("resort_pending", meta["resort_pending"], "must be true or false")
    if not isinstance(meta["scene"], dict):
        bad("scene", meta["scene"], "must be a table of scene fields")
    lc = meta.get("last_criterion")
    if lc is not None and not isinstance(lc, str):
        bad("last_criterion", lc, "must be a string or null")
    crit = meta.get("last_criteria")
    if crit is not None and not (isinstance(crit, dict) and all(isinstance(k, str) and isinstance(v, (int, float))
                                                                and not isinstance(v, bool) for k, v in crit.items())):
        bad("last_criteria", crit, "must be a table of criterion names and time steps, or null")
    run = meta.get("run", {})
    if not isinstance(run, dict):
        bad("run", run, "must be a table (t_end, max_steps, limiting_dt_counts, wall_time)")
    for k, v in run.items():
        if k == "t_end" and not (v is None or (_is_num(v) and v > 0)):
            bad("run.t_end", v, "must be a finite number > 0 s or null")
        elif k == "max_steps" and not (v is None or (_is_int(v) and v >= 1)):
            bad("run.max_steps", v, "must be an integer >= 1 or null")
        elif k == "wall_time" and not (_is_num(v) and v >= 0):
            bad("run.wall_time", v, "must be a finite number >= 0 s")
        elif k == "energy_budget" and not (v is None or (_is_num(v) and v >= 0)):
            bad("run.energy_budget", v, "must be a finite number >= 0 J/m or null")
        elif k == "limiting_dt_counts" and not (isinstance(v, dict) and all(
                isinstance(a, str) and _is_int(b) and b >= 0 for a, b in v.items())):
            bad("run.limiting_dt_counts", v, "must be a table of criterion names and step counts")


def _check_arrays(arrays: dict, meta: dict, where: str):
    """Scalar ranges, dtypes and the lengths of the contact-point arrays (CheckpointError naming the array)."""
    def bad(key, what):
        raise CheckpointError(f"{where}: array {key!r} {what}")
    for k in ("dt0", "last_dt"):
        a = arrays[k]
        if a.dtype.kind != "f":
            bad(k, "is not a float64 scalar")
        v = float(a)
        if np.isnan(v):
            if k == "dt0" and meta["step"] > 0:
                bad(k, f"is NaN (no first time step) at step {meta['step']} > 0")
        elif not (np.isfinite(v) and v > 0):
            bad(k, f"= {v!r}: must be a finite time step > 0 s (or NaN before the first step)")
    if not float(arrays["time"]) >= 0:
        bad("time", f"= {float(arrays['time'])!r}: must be >= 0 s")
    for k in ("phase", "wall_colour"):
        if arrays[k].dtype.kind not in "iu":
            bad(k, f"has dtype {arrays[k].dtype}, expected an integer type")
    n = meta["nf"] + meta["nw"]
    for prefix in ("contact_", "line_"):
        present = [k for k in ("side", "drop", "l", "g", "p", "p_wall", "tangent", "normal") if prefix + k in arrays]
        if not present:
            continue
        if len(present) < 8:
            missing = sorted({"side", "drop", "l", "g", "p", "p_wall", "tangent", "normal"} - set(present))
            bad(prefix + missing[0], "is missing (the contact points need all eight arrays)")
        m = arrays[prefix + "side"].shape[0] if arrays[prefix + "side"].ndim == 1 else -1
        for k in ("side", "drop", "l", "g"):
            a = arrays[prefix + k]
            if a.shape != (m,) or a.dtype.kind not in "iu":
                bad(prefix + k, f"has shape {a.shape} and dtype {a.dtype}, expected ({m},) integers")
        for k in ("l", "g"):
            a = arrays[prefix + k]
            if m and not (a.min() >= -1 and a.max() < n):
                bad(prefix + k, f"holds particle indices outside [-1, {n})")
        for k in ("p", "p_wall", "tangent", "normal"):
            a = arrays[prefix + k]
            if a.shape != (m, 2) or a.dtype.kind != "f" or not np.isfinite(a).all():
                bad(prefix + k, f"has shape {a.shape}, expected ({m}, 2) finite floats")
    if "young_integral" in arrays:
        a = arrays["young_integral"]
        if a.ndim != 1 or a.dtype.kind != "f" or not np.isfinite(a).all():
            bad("young_integral", f"has shape {a.shape}, expected a 1-D finite float array")
    if "sensor_theta" in arrays:
        a = arrays["sensor_theta"]
        if a.ndim != 1 or a.dtype.kind != "f":
            bad("sensor_theta", f"has shape {a.shape}, expected a 1-D float array (nan where no reading)")


def restore_simulation(arrays: dict, meta: dict, where: str = "checkpoint"):
    """A Simulation in exactly the saved state (the inverse of `simulation_state`)."""
    from .scene import Scene, SceneError
    from .simulation import Simulation
    from .preflight import check_scene
    try:
        scene = Scene.from_dict(meta["scene"])
        check_scene(scene)
    except (SceneError, TypeError) as e:
        raise CheckpointError(f"{where}: its scene is not valid for this refsph ({e})") from None
    sim = Simulation(scene)
    if (sim.nf, sim.nw) != (meta["nf"], meta["nw"]):
        raise CheckpointError(f"{where}: its scene builds {sim.nf} fluid + {sim.nw} dummy particles, the "
                              f"checkpoint holds {meta['nf']} + {meta['nw']}")
    ids = arrays["ids"].astype(np.intp)
    fp = sim.fluid_props
    for k in _FLUID_KEYS:                 # the initial (id-ordered) constants, permuted to the saved order
        fp[k] = fp[k][ids]
    if not (np.array_equal(fp["phase"], arrays["phase"]) and np.array_equal(sim.wall_x, arrays["wall_x"])):
        raise CheckpointError(f"{where}: its scene builds not the particles it holds (phases or dummy positions "
                              f"differ: a run from custom particles cannot be resumed from its scene)")
    sim.x, sim.u = arrays["x"].copy(), arrays["u"].copy()
    sim.a = arrays["a"].copy() if "a" in arrays else None
    sim.set_wall_colour(arrays["wall_colour"])
    sim.time, sim.step_count = float(arrays["time"]), int(meta["step"])
    sim.dt0, sim.last_dt = _unopt(arrays["dt0"]), _unopt(arrays["last_dt"])
    sim.last_criterion, sim.last_criteria = meta.get("last_criterion"), meta.get("last_criteria")
    sim.contacts = _get_contacts(arrays, "contact_")
    if "young_integral" in arrays:
        sim.young_integral = arrays["young_integral"].copy()
    if "sensor_theta" in arrays:
        sim.sensor_theta = [float(v) for v in arrays["sensor_theta"]]
    if "x_build" in arrays:
        # the same positions give the same cKDTree pairs, order and image shifts; the band lists depend
        # only on the fluid phases (and, with the contact angle, on every fluid-dummy pair), not on the
        # dummy typing of the moment
        sim.build_pairs(arrays["x_build"].copy())
    if "x_eval" in arrays:
        # observers and the next step read the last evaluation's outputs (interface flags, density, pressure)
        # with the sensor's saved reading held (D42): it is the reading that evaluation used, made at it or before
        sim.contact_update = "sensor_theta" not in arrays
        sim.evaluate(arrays["x_eval"].copy(), arrays["u_eval"].copy() if "u_eval" in arrays else sim.u)
        sim.contact_update = True
    sim.resort_pending = bool(meta["resort_pending"])
    sim.evaluations = int(meta["evaluations"])
    sim.verlet.builds = int(meta["neighbour_builds"])
    return sim


def load_checkpoint(path):
    """(Simulation restored from `path`, the run loop state saved with it)."""
    arrays, meta = read_checkpoint(path)
    sim = restore_simulation(arrays, meta, f"checkpoint {str(path)!r}")
    return sim, meta.get("run", {})


def default_checkpoint_every(sim, t_end: float, max_steps: int | None) -> int:
    """About 10% of the (estimated) run, at least 100 and at most 10000 steps apart."""
    n_est = max_steps if max_steps else int(max(t_end - sim.time, 0.0) / sim.time_step()[0]) + 1
    return int(min(max(n_est // 10, 100), 10000))
