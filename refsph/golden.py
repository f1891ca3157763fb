"""Port conformance kit: golden per-stage data of one time step (`write_golden`) and a stage-by-stage comparator
(`compare`).  See PORTING.md for the layout and the conventions, `refsph.stages` for the stage graph.

The golden writer is an observer: it advances a canonical Simulation, runs ONE solver step and reads every
stage's output from the solver itself (`Simulation.outputs()`, by the arrays of `refsph.stages`, for the stages
of `Simulation.stages`).  It computes no physics; it only maps the solver's spatially sorted particle order back
to the original ids and puts pair arrays in canonical (i, j) order.

Layout of a golden (or port) directory:
    manifest.json                 stage order, arrays, shapes, units, equations, tolerances, cases
    <case>/input.npz              the input state of the step
    <case>/<stage>.npz            one file per stage, arrays named as in the manifest

Adding a canonical case is one entry in `CASES`.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from . import GAS, LIQUID, __version__
from .kernel import CUTOFF_Q2
from .scene import Scene, apply_overrides
from .scenes import build, builtin_scene
from .stages import (CATALOGUE, INPUT, STAGE_BY_NAME, TOLERANCE_JUSTIFICATION, TOLERANCE_RULE, Array, Stage)

FORMAT = "refsph-golden"
FORMAT_VERSION = 1


class GoldenError(ValueError):
    """A golden or port directory that cannot be read (missing manifest, bad layout)."""


# ------------------------------------------------------------------------------------------------------------
# canonical cases
@dataclass(frozen=True)
class GoldenCase:
    name: str
    description: str
    scene: Scene
    steps: int                                   # steps advanced before the captured step
    particles: Callable[[Scene], tuple] | None = None   # (positions, phase, walls) instead of the scene builder


def disk_particles(radius: float):
    """A builder: the scene's lattice (with its seeded perturbation) and walls, liquid inside a disk of `radius`
    about the box centre (instead of the square lump)."""
    def make(scene: Scene):
        pos, _, walls = build(scene)
        c = np.array([0.5 * scene.box_x, 0.5 * scene.box_y])
        d2 = np.einsum("ij,ij->i", pos - c, pos - c)
        phase = np.where(d2 < radius * radius, LIQUID, GAS).astype(np.int8)
        return pos, phase, walls
    return make


# The method of the first canonical cases: Eq. 21 with the line through p (D14), h = dx, three dummy layers,
# the renormalised curvature referred to the interface (D8, D9), KDK, the line updated every step (as printed)
EQ21 = ("numerics.h_factor=1.0", "wall.layers=3", "contact=virtual-interface", "contact.adjust=eq21",
        "contact.update_every=1")


def _scene(builtin, preset_name="refsph", overrides=(), **case):
    return apply_overrides(builtin_scene(builtin, preset_name).replace(**case), list(overrides))


CASES: tuple[GoldenCase, ...] = (
    GoldenCase(
        "disk-periodic",
        "water disk R = 8 dx (208 particles) in air, periodic 30 x 30 box (900 particles), lattice perturbed by "
        "0.01 dx (seed 1) so that no lattice symmetry cancels a sum, g = 0, h = dx; state after 10 steps (the "
        "perturbation's pressure noise drives the gas to about 1 m/s)",
        _scene("square-drop", overrides=("numerics.h_factor=1.0",), name="golden-disk", box_x=3e-3, box_y=3e-3,
               nx=30, lump_x=1.6e-3, lump_y=1.6e-3, perturbation=0.01, seed=1),
        steps=10, particles=disk_particles(0.8e-3)),
    GoldenCase(
        "sessile-mid",
        "sessile drop relaxing from the square lump (90 deg) towards theta_eq = 60 deg: 2.6 x 1.3 mm lump in a "
        "5 x 2.5 mm box at 40 x 20 (800 fluid particles, 3 dummy layers), gravity, contact model: virtual "
        "interface through p (D14) with Eq. 21, h = dx; state after 400 steps (0.35 ms): the contact line has "
        "started to move, the angle is still far from theta_eq; summation wall (D12)",
        _scene("sessile", overrides=EQ21, name="golden-sessile", box_x=5e-3, box_y=2.5e-3, nx=40),
        steps=400),
    GoldenCase(
        "sessile-adami",
        "the sessile-mid scene with the Adami wall (wall = 'adami': extrapolated dummy pressure, D18/D13) "
        "instead of the summation wall, after the same 400 steps",
        _scene("sessile", overrides=EQ21 + ("wall=adami",), name="golden-sessile-adami", box_x=5e-3, box_y=2.5e-3,
               nx=40),
        steps=400),
    GoldenCase(
        "groove-mid",
        "drop relaxing in a sinusoidal groove (Eq. 28, b = 0.3 mm, L = 3.63 mm, groove bottom at the box centre): "
        "2.0 x 1.0 mm lump in a 4 x 2 mm box at 40 x 20, theta_eq = 60 deg against the local tangent, gravity, "
        "summation wall on the curved floor, the sessile-mid method; state after 200 steps",
        _scene("groove", overrides=EQ21, name="golden-groove", box_x=4e-3, box_y=2e-3, nx=40, lump_x=2.0e-3,
               lump_y=1.0e-3, groove_amplitude=0.3e-3, groove_wavelength=3.63e-3, theta_eq_deg=60.0),
        steps=200),
    GoldenCase(
        "sessile-paper",
        "the sessile-mid case with the `paper` preset: Eq. 13 as printed, no D8, the desired line through p' "
        "(Eq. 27 as printed), Eq. 21, h = dx, three dummy layers; state after 400 steps",
        _scene("sessile", "paper", name="golden-sessile-paper", box_x=5e-3, box_y=2.5e-3, nx=40),
        steps=400),
    GoldenCase(
        "sessile-refsph",
        "the sessile-mid case with the `refsph` preset (h = 1.5 dx, five dummy layers, the measured-angle force "
        "of Eq. 19 read by the fixed-curvature sensor, the line updated every 10 steps: D42); state after 300 steps",
        _scene("sessile", "refsph", name="golden-sessile-refsph", box_x=5e-3, box_y=2.5e-3, nx=40),
        steps=300),
)
CASE_BY_NAME = {c.name: c for c in CASES}


def case_simulation(case: GoldenCase):
    """The Simulation of a case, advanced `case.steps` steps (deterministic: seeded, float64)."""
    from .simulation import Simulation
    sim = Simulation(case.scene, None if case.particles is None else case.particles(case.scene))
    for _ in range(case.steps):
        sim.step()
    return sim


# ------------------------------------------------------------------------------------------------------------
# capture: one solver step, every stage's arrays in original-id order
def _canonical_pairs(i, j, orig):
    """Original ids (a < b) of internal pairs (i, j), the permutation sorting them by (a, b) and the swap flags."""
    oi, oj = orig[i], orig[j]
    swap = oi > oj
    a, b = np.where(swap, oj, oi), np.where(swap, oi, oj)
    perm = np.lexsort((b, a))
    return a[perm].astype(np.int64), b[perm].astype(np.int64), swap[perm], perm


class _PairMap:
    def __init__(self, i, j, keep, orig):
        self.keep = np.nonzero(keep)[0]
        self.pair_i, self.pair_j, self.swap, self.perm = _canonical_pairs(i[self.keep], j[self.keep], orig)

    def __call__(self, values, odd=False):
        v = np.asarray(values)[self.keep][self.perm].astype(np.float64)
        if odd:
            v = np.where(self.swap, -v, v)
        return v

    def keys(self):
        return dict(pair_i=self.pair_i, pair_j=self.pair_j)


def captured_stages(sim) -> tuple:
    """The stages a golden step of `sim` holds, in the order they run: the static dummy-dummy pairs (a contact
    model), then the step's own stages (`Simulation.stages`, each once)."""
    seen, out = set(), []
    if sim.contact_on:
        out.append(STAGE_BY_NAME["wall_pairs"])
    for st in sim.stages:
        if st.name not in seen and st.arrays:
            seen.add(st.name)
            out.append(st)
    return tuple(out)


def capture_step(sim) -> tuple[dict, dict]:
    """Run one `sim.step()` and return ({stage: {array: ndarray}}, info) with every stage output of that step,
    read from `Simulation.outputs()` by the arrays the stage catalogue declares (stage "input" is the state at
    the start of the step), in original-id order.

    The spatial re-sort that a step starts with after a neighbour rebuild is done first, so that the input
    state is the one the stages see.  KDK only (the predictor-corrector evaluates twice a step).
    """
    s = sim.scene
    if s.method.numerics.integrator != "kdk":
        raise GoldenError(f"numerics.integrator = {s.method.numerics.integrator!r}: the golden step is captured "
                          f"for 'kdk' only")
    if sim.a is None:
        raise GoldenError("capture_step: advance the simulation by at least one step first (a^n is needed)")
    if sim.step_count % sim.contact_every:
        raise GoldenError(f"capture_step at step {sim.step_count}: the captured step must update the contact line "
                          f"(a step count that is a multiple of contact.update_every = {sim.contact_every}, D42)")
    if sim.resort_pending:
        sim.sort_and_rebuild()              # the step's own first action, done here to fix the input order
    nf, nw, n = sim.nf, sim.nw, sim.n
    fp = sim.fluid_props
    ids = fp["ids"].copy()
    order = np.argsort(ids)
    orig = np.concatenate([ids, np.arange(nf, n)])
    out = {"input": dict(
        positions=np.concatenate([sim.x[order], sim.wall_x]), velocities=sim.u[order], acceleration=sim.a[order],
        phase=np.concatenate([fp["phase"][order], np.full(nw, 2, np.int8)]).astype(np.int8),
        mass=fp["mass"][order], rho0=fp["rho0"][order], sound_speed=fp["c"][order].astype(np.float64),
        gamma=fp["gamma"][order].astype(np.float64), viscosity=fp["mu"][order].astype(np.float64),
        wall_colour=sim.wall_colour.astype(np.int8).copy(), time=np.float64(sim.time),
        step=np.int64(sim.step_count))}
    if sim.summation_wall:                      # the dummy Tait law's constants (D12)
        out["input"].update(wall_n0=np.array(sim.wall_n0, np.float64),
                            wall_static_number_density=np.array(sim.wall_nd_static, np.float64),
                            wall_B=np.float64(sim.wall_B))
    evals_before = sim.evaluations

    sim.step()

    if not np.array_equal(sim.fluid_props["ids"], ids):
        raise AssertionError("particles were re-sorted inside the captured step")
    ev = sim.last_eval
    if ev.x is not sim.x:
        raise AssertionError("the last evaluation is not the integrator's evaluation at x^{n+1}")
    pg = ev.pairs
    pm = _PairMap(pg.index.i, pg.index.j, pg.F < 0, orig)          # F < 0 exactly inside the cutoff (D4)
    outputs = sim.outputs()
    if sim.contact_on:
        di, dj, rx, ry, r2, W, Fd = sim.dd_pairs
        wm = _PairMap(di, dj, Fd < 0, orig)
        out["wall_pairs"] = dict(wm.keys(), rx=wm(rx, odd=True), ry=wm(ry, odd=True), r2=wm(r2), W=wm(W), F=wm(Fd))
    for st in captured_stages(sim):
        if st.name == "wall_pairs":
            continue
        got = outputs.get(st.name)
        if got is None:
            continue                            # e.g. the adjusting force of a step without contact points
        d = {}
        for spec in st.arrays:
            if spec.name in ("pair_i", "pair_j"):
                d.update(pm.keys())
                continue
            if spec.name not in got:
                continue
            d[spec.name] = _to_id_order(spec, got[spec.name], nf, order, ids, pm)
        out[st.name] = d
    # diagnostics for the manifest
    q2 = pg.r2 * (1.0 / (sim.h * sim.h))
    info = dict(n_fluid=nf, n_dummy=nw, n_pairs=int(len(pm.pair_i)), n_contacts=len(sim.contacts),
                step_captured=int(out["input"]["step"]), evaluations_in_step=sim.evaluations - evals_before,
                cutoff_margin=float(np.min(np.abs(q2 - CUTOFF_Q2)) / 9.0) if len(q2) else math.inf)
    if sim.contact_on:
        from .contact.measure import measure_contact_angles
        try:
            for key, method in (("contact_angle_deg", "local"), ("contact_angle_circle_deg", "circle")):
                m = measure_contact_angles(sim.x, fp["phase"], sim.walls.fluid_region[2], sim.h, sim.dx, method=method)
                info[key] = [float(m["left_deg"]), float(m["right_deg"])]
        except (ValueError, IndexError, np.linalg.LinAlgError):
            info["contact_angle_deg"] = None
    return out, info


def _to_id_order(spec: Array, a, nf, order, ids, pm):
    """One stage output array in the golden layout of its kind (fluid rows by id, then dummies; pairs by key)."""
    dt = np.dtype(spec.dtype)
    if spec.kind == "scalar":
        return dt.type(a)
    a = np.asarray(a)
    if spec.kind == "fluid":
        v = a[:nf][order]
    elif spec.kind == "particle":
        v = np.concatenate([a[:nf][order], a[nf:]])
    elif spec.kind == "pair":
        v = pm(a, odd=spec.parity == "odd")
    else:                                       # dummy, contact: as they are
        v = a
    if spec.index:                              # fluid rows -> particle ids (-1 stays)
        v = np.where(v >= 0, ids[np.maximum(v, 0)], -1)
    return v.astype(dt, copy=False)


def row_scales(arrays: dict, scene: Scene) -> dict:
    """Per-row tolerance scales of the sums that cancel, from the golden arrays themselves (magnitudes only):

    f_pair:       T_i + |F_i|,  T_i = sum_j |s_ij| |r_ij| (the size of the Eq. 7 terms summed into F_i)
    acceleration: (T_i + |F_i|)/m_i + |f^S_i|/rho_i + |g|
    u_new:        |u^{n+1/2}_i| + dt/2 (acceleration scale)_i

    At 1000:1 a gas particle's pressure terms per mass are ~1e4-1e5 times its net acceleration (P_b acts on a
    mass 1000 times smaller than the liquid's), so one tolerance for the whole array, referred to its largest
    value, would demand round-off below eps for the gas; each row is referred to its own terms instead.
    Returns {"stage.array": (rows,) scale}."""
    nf = len(arrays["input"]["mass"])
    pf, geo = arrays["pair_forces"], arrays["neighbours"]
    t = np.abs(pf["pressure_coefficient"]) * np.sqrt(geo["r2"])
    n = len(arrays["input"]["phase"])
    T = (np.bincount(geo["pair_i"], t, n) + np.bincount(geo["pair_j"], t, n))[:nf]
    sf = T + np.linalg.norm(pf["f_pair"], axis=1)
    sa = sf / arrays["input"]["mass"] + scene.gravity
    fs = arrays.get("adjusting_force", {}).get("f_surface")
    if fs is None:
        fs = arrays.get("surface_tension", {}).get("f_tension")
    if fs is not None:
        sa = sa + np.linalg.norm(fs[:nf], axis=1) / arrays["density"]["density"][:nf]
    su = np.linalg.norm(arrays["integrator_drift"]["u_half"], axis=1) + 0.5 * arrays["time_step"]["dt"] * sa
    return {"pair_forces.f_pair": sf, "acceleration.acceleration": sa, "integrator_kick.u_new": su}


# ------------------------------------------------------------------------------------------------------------
# writing
def _array_digest(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    return hashlib.sha256(str(a.dtype).encode() + str(a.shape).encode() + a.tobytes()).hexdigest()


def _check_dtype(stage: Stage, spec: Array, a: np.ndarray):
    want = np.dtype(spec.dtype)
    if a.dtype != want:
        raise AssertionError(f"{stage.name}.{spec.name}: dtype {a.dtype}, expected {want}")


def stage_manifest() -> dict:
    """The case-independent part of the manifest: every stage with its arrays, units, equations, tolerances."""
    def arr(a: Array):
        d = dict(kind=a.kind, shape=a.shape_text(), unit=a.unit, dtype=a.dtype, doc=a.doc)
        if a.kind == "pair" and a.name not in ("pair_i", "pair_j"):
            d["parity"] = a.parity
        return d
    st = {}
    for s in (INPUT,) + CATALOGUE:
        if not s.arrays:
            continue
        st[s.name] = dict(title=s.title, equation=s.equation, evaluated_at=s.at,
                          functions=list(s.functions), inputs=list(s.inputs), notes=s.notes,
                          rtol=s.rtol, atol_factor=s.atol_factor, arrays={a.name: arr(a) for a in s.arrays})
    return st


def write_golden(out_dir, cases=CASES, progress=None) -> dict:
    """Write the golden data of `cases` into out_dir (manifest.json + one folder per case); returns the manifest."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest = dict(
        format=FORMAT, format_version=FORMAT_VERSION, refsph=__version__,
        stage_order=[], tolerance_rule=TOLERANCE_RULE, tolerance_justification=TOLERANCE_JUSTIFICATION,
        conventions=dict(
            units="SI; 2D, per unit depth (mass kg/m, pair force N/m); float64",
            particle_order="rows of particle arrays: fluid particles by original id 0..Nf-1, then dummies Nf..N-1",
            pairs="one row per pair (pair_i, pair_j), pair_i < pair_j, original ids, sorted by (pair_i, pair_j); "
                  "r_ij = r_i - r_j (periodic: minimum image); grad_i W_ij = F_ij r_ij; 'odd' arrays flip sign "
                  "when i and j swap",
            pair_set="pairs with (|r_ij|/h)^2 < 9 (1 - 1e-9) (D4): fluid-fluid and fluid-dummy in 'neighbours'; "
                     "dummy-dummy in 'wall_pairs'",
            normals="gradC and n point out of the particle's own phase (liquid normals out of the liquid)",
            curvature="kappa = +div n: positive on the liquid of a liquid drop, negative on its gas side",
            surface_tension="f^S = -sigma kappa |gradC| n (per volume, N/m^3)",
            tangent="wall tangent tau_w at a contact point points from the liquid to the gas",
            colours="phase 0 gas, 1 liquid, 2 wall dummy; colour types 0 gas, 1 liquid, -1 none"),
        stages=stage_manifest(), cases={})
    for case in cases:
        sim = case_simulation(case)
        arrays, info = capture_step(sim)
        order = [s.name for s in captured_stages(sim)]
        manifest["stage_order"] += [s for s in order if s not in manifest["stage_order"]]
        d = out / case.name
        d.mkdir(exist_ok=True)
        files = {}
        rows = row_scales(arrays, case.scene)
        row_atol = {}
        for sname in ["input"] + order:
            if sname not in arrays:
                continue
            stage = STAGE_BY_NAME[sname]
            specs = {a.name: a for a in stage.arrays}
            data = arrays[sname]
            unknown = set(data) - set(specs)
            if unknown:
                raise AssertionError(f"{sname}: arrays {sorted(unknown)} are not in the stage table")
            meta = {}
            for name in stage.array_names:           # table order
                if name not in data:
                    continue
                a = np.asarray(data[name])
                _check_dtype(stage, specs[name], a)
                m = dict(shape=list(a.shape), dtype=str(a.dtype), sha256=_array_digest(a))
                if not specs[name].exact and sname != "input":
                    key = f"{sname}.{name}"
                    if key in rows:
                        row_atol[key] = stage.atol_factor * rows[key]
                        m.update(rtol=stage.rtol, atol=f"per row: tolerances.npz[{key}]",
                                 atol_max=float(row_atol[key].max()), scale="per row: size of the summed terms "
                                 "(golden.row_scales)")
                    else:
                        finite = np.abs(a[np.isfinite(a)])
                        scale = float(finite.max()) if finite.size else 0.0
                        m.update(rtol=stage.rtol, atol=stage.atol_factor * scale, scale=scale)
                meta[name] = m
            fname = f"{case.name}/{sname}.npz"
            np.savez_compressed(out / fname, **{k: np.asarray(data[k]) for k in meta})
            files[sname] = dict(file=fname, bytes=(out / fname).stat().st_size, arrays=meta)
        np.savez_compressed(d / "tolerances.npz", **row_atol)
        info["cancellation_ratio"] = {k: float(v.max() / max(np.abs(arrays[k.split(".")[0]][k.split(".")[1]]).max(),
                                                             1e-300)) for k, v in rows.items()}
        manifest["cases"][case.name] = dict(
            description=case.description, scene=case.scene.to_dict(), steps_before=case.steps,
            particle_builder=None if case.particles is None else "disk (see description)",
            method=case.scene.method.describe().split("\n"), stages=[s for s in order if s in arrays], **info,
            files=files,
            tolerance_file=f"{case.name}/tolerances.npz",
            tolerance_file_bytes=(d / "tolerances.npz").stat().st_size)
        if progress:
            progress(case.name, manifest["cases"][case.name])
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, default=_json_default) + "\n")
    return manifest


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(f"not JSON serialisable: {type(v).__name__}")


# ------------------------------------------------------------------------------------------------------------
# comparing
@dataclass
class StageResult:
    case: str
    stage: str
    ok: bool
    max_abs: float = 0.0
    max_rel: float = 0.0
    worst: str = "-"                 # particle / pair / contact of the largest error relative to its tolerance
    worst_array: str = ""
    tol_ratio: float = 0.0           # max |err| / tol over the stage (> 1: fails)
    unit: str = ""
    message: str = ""


def load_manifest(golden_dir) -> dict:
    p = Path(golden_dir) / "manifest.json"
    if not p.is_file():
        raise GoldenError(f"golden directory {str(golden_dir)!r}: no manifest.json (write one with 'refsph golden')")
    try:
        m = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise GoldenError(f"{p}: not valid JSON ({e})") from None
    except UnicodeDecodeError as e:
        raise GoldenError(f"{p}: not UTF-8 text, so not a manifest ({e.reason} at byte {e.start})") from None
    except (OSError, RecursionError, MemoryError) as e:
        raise GoldenError(f"{p}: cannot be read ({getattr(e, 'strerror', None) or type(e).__name__})") from None
    if not isinstance(m, dict):
        raise GoldenError(f"{p}: not a refsph golden manifest (a JSON {type(m).__name__}, expected an object)")
    if m.get("format") != FORMAT:
        raise GoldenError(f"{p}: not a refsph golden manifest (format {m.get('format')!r})")
    _check_manifest(m, p)
    return m


def _check_manifest(m: dict, p):
    """The layout compare() reads: stage_order, stages, cases with their sizes, stages and files."""
    def bad(where, want):
        raise GoldenError(f"{p}: not a usable refsph golden manifest ({where}: {want})")
    order = m.get("stage_order")
    if not (isinstance(order, list) and all(isinstance(x, str) for x in order)):
        bad("'stage_order'", "missing or not a list of stage names")
    stages = m.get("stages")
    if not isinstance(stages, dict):
        bad("'stages'", "missing or not an object")
    for sname in order:
        if not (isinstance(stages.get(sname), dict) and isinstance(stages[sname].get("arrays"), dict)):
            bad(f"stages.{sname}", "missing or without its 'arrays' object")
    cases = m.get("cases")
    if not isinstance(cases, dict):
        bad("'cases'", "missing or not an object of cases")
    if not cases:
        bad("'cases'", "holds no case")
    for cname, c in cases.items():
        if not isinstance(c, dict):
            bad(f"cases.{cname}", "not an object")
        for k in ("n_fluid", "n_dummy"):
            if not (isinstance(c.get(k), int) and not isinstance(c.get(k), bool) and c[k] >= 0):
                bad(f"cases.{cname}.{k}", "missing or not an integer >= 0")
        if not (isinstance(c.get("stages"), list) and all(isinstance(x, str) for x in c["stages"])):
            bad(f"cases.{cname}.stages", "missing or not a list of stage names")
        files = c.get("files")
        if not isinstance(files, dict):
            bad(f"cases.{cname}.files", "missing or not an object")
        for sname in c["stages"]:
            if sname not in order:
                continue
            f = files.get(sname)
            if not (isinstance(f, dict) and isinstance(f.get("file"), str) and isinstance(f.get("arrays"), dict)):
                bad(f"cases.{cname}.files.{sname}", "missing, or without 'file' and 'arrays'")


def _label(kind, k, nf, keys=None):
    if kind in ("particle", "fluid"):
        return f"{'dummy' if k >= nf else 'particle'} {k}"
    if kind == "dummy":
        return f"dummy {nf + k}"
    if kind == "pair":
        return f"pair ({keys[0][k]}, {keys[1][k]})"
    if kind == "contact":
        return f"contact point {k}"
    return "-"


def _match_pairs(ref_i, ref_j, got_i, got_j, n):
    """Index of each golden pair in the port's arrays and the sign for odd arrays; raises ValueError with a
    clear message on missing, extra, duplicated or malformed pairs."""
    gi, gj = np.asarray(got_i), np.asarray(got_j)
    if gi.shape != gj.shape or gi.ndim != 1:
        raise ValueError(f"pair_i {gi.shape} and pair_j {gj.shape} must be 1-D of equal length")
    if not (np.issubdtype(gi.dtype, np.integer) and np.issubdtype(gj.dtype, np.integer)):
        raise ValueError(f"pair_i/pair_j must be integers (got {gi.dtype}, {gj.dtype})")
    if len(gi) and (min(gi.min(), gj.min()) < 0 or max(gi.max(), gj.max()) >= n):
        raise ValueError(f"pair ids must lie in [0, {n})")
    if np.any(gi == gj):
        k = int(np.nonzero(gi == gj)[0][0])
        raise ValueError(f"self pair ({gi[k]}, {gj[k]})")
    swap = gi > gj
    a, b = np.where(swap, gj, gi).astype(np.int64), np.where(swap, gi, gj).astype(np.int64)
    key = a * n + b
    rkey = ref_i.astype(np.int64) * n + ref_j.astype(np.int64)
    u, cnt = np.unique(key, return_counts=True)
    if np.any(cnt > 1):
        k = u[cnt > 1][0]
        raise ValueError(f"{int((cnt > 1).sum())} duplicated pair(s), e.g. ({k // n}, {k % n})")
    pos = np.searchsorted(rkey, key)
    pos_c = np.minimum(pos, max(len(rkey) - 1, 0))
    found = (pos < len(rkey)) & (rkey[pos_c] == key) if len(rkey) else np.zeros(len(key), bool)
    msgs = []
    if not np.all(found):
        e = key[~found]
        msgs.append(f"{len(e)} extra pair(s) not in the golden set, e.g. "
                    + ", ".join(f"({k // n}, {k % n})" for k in e[:3]))
    have = np.zeros(len(rkey), bool)
    have[pos[found]] = True
    if not np.all(have):
        mk = rkey[~have]
        msgs.append(f"{len(mk)} golden pair(s) missing, e.g. " + ", ".join(f"({k // n}, {k % n})" for k in mk[:3]))
    if msgs:
        raise ValueError("; ".join(msgs))
    idx = np.empty(len(rkey), np.int64)
    idx[pos] = np.arange(len(key))
    sign = np.where(swap, -1.0, 1.0)[idx]
    return idx, sign


def _compare_stage(case, cinfo, sname, stage_doc, golden_dir, port_dir) -> StageResult:
    finfo = cinfo["files"][sname]
    nf, n = cinfo["n_fluid"], cinfo["n_fluid"] + cinfo["n_dummy"]
    res = StageResult(case, sname, True)
    pf = Path(port_dir) / finfo["file"]
    if not pf.is_file():
        res.ok, res.message = False, f"missing file {finfo['file']} in the port directory"
        return res
    try:
        got = dict(np.load(pf, allow_pickle=False))
    except Exception as e:  # noqa: BLE001  (a corrupt file of any kind is a clear failure, not a traceback)
        res.ok, res.message = False, f"cannot read {finfo['file']}: {e}"
        return res
    ref = dict(np.load(Path(golden_dir) / finfo["file"], allow_pickle=False))
    names = list(finfo["arrays"])
    missing = [a for a in names if a not in got]
    if missing:
        res.ok, res.message = False, f"{finfo['file']}: missing array(s) {', '.join(missing)}"
        return res
    specs = stage_doc["arrays"]
    idx = sign = None
    if "pair_i" in names:
        try:
            idx, sign = _match_pairs(ref["pair_i"], ref["pair_j"], got["pair_i"], got["pair_j"], n)
        except ValueError as e:
            res.ok, res.message, res.worst_array = False, f"pairs: {e}", "pair_i/pair_j"
            return res
    keys = (ref.get("pair_i"), ref.get("pair_j"))
    worst_ratio = -1.0
    for name in names:
        if name in ("pair_i", "pair_j"):
            continue
        spec, meta = specs[name], finfo["arrays"][name]
        r, g = ref[name], np.asarray(got[name])
        if spec["kind"] == "pair":
            if g.shape[:1] != (len(idx),):
                res.ok, res.message = False, f"{name}: shape {g.shape}, expected {tuple(r.shape)} (one row per pair)"
                return res
            g = g[idx]
            if spec.get("parity") == "odd" and np.issubdtype(g.dtype, np.number):
                g = g * (sign if g.ndim == 1 else sign[:, None])
        if g.shape != r.shape:
            res.ok, res.message = False, f"{name}: shape {g.shape}, golden {tuple(r.shape)}"
            return res
        ncol = r.shape[1] if r.ndim == 2 else 1     # flat element index -> row
        if spec["dtype"] != "float64":
            if not (np.issubdtype(g.dtype, np.integer) or g.dtype == bool):
                res.ok, res.message = False, f"{name}: dtype {g.dtype}, expected {spec['dtype']} (exact)"
                return res
            bad = np.asarray(g != r).ravel()
            if bad.any():
                k = int(np.nonzero(bad)[0][0])
                row = k // ncol
                res.ok = False
                res.worst, res.worst_array = _label(spec["kind"], row, nf, keys), name
                res.message = (f"{name}: {int(bad.sum())} of {bad.size} values differ (exact match required), first "
                               f"at {res.worst}: port {g.ravel()[k]}, golden {r.ravel()[k]}")
                res.tol_ratio = math.inf
                return res
            continue
        if not np.issubdtype(g.dtype, np.number):
            res.ok, res.message = False, f"{name}: dtype {g.dtype}, expected float64"
            return res
        g = g.astype(np.float64)
        rf, gf = r.ravel(), g.ravel()
        same = (gf == rf) | (np.isnan(rf) & np.isnan(gf))      # equal values, equal infinities, NaN at both
        with np.errstate(invalid="ignore"):
            d = np.abs(gf - rf)
        d = np.where(same, 0.0, np.where(np.isnan(d), math.inf, d))
        atol = meta["atol"]
        if isinstance(atol, str):           # per-row absolute tolerance stored with the golden data
            key = f"{sname}.{name}"
            with np.load(Path(golden_dir) / cinfo["tolerance_file"]) as tz:
                atol = np.repeat(tz[key], r.shape[1]) if r.ndim == 2 else tz[key]
        tol = atol + meta["rtol"] * np.where(np.isfinite(rf), np.abs(rf), 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(d == 0, 0.0, np.where(tol > 0, d / tol, math.inf))
            rel = np.where(d == 0, 0.0, np.where(np.abs(rf) > 0, d / np.abs(rf), math.inf))
        if d.size:
            k = int(np.argmax(ratio))
            if ratio[k] > worst_ratio and ratio[k] > 0:       # the stage reports its worst array
                worst_ratio = float(ratio[k])
                res.tol_ratio = worst_ratio
                res.max_abs, res.max_rel = float(d.max()), float(rel.max())
                res.worst, res.worst_array, res.unit = _label(spec["kind"], k // ncol, nf, keys), name, spec["unit"]
                if ratio[k] > 1:
                    res.message = (f"{name}: |err| {d[k]:.3e} {spec['unit']} > tol {tol[k]:.3e} at {res.worst} "
                                   f"(port {gf[k]:.17g}, golden {rf[k]:.17g}; {int((ratio > 1).sum())} value(s) "
                                   f"out of tolerance)")
            if np.any(ratio > 1):
                res.ok = False
    return res


def compare(golden_dir, port_dir, stages=None, cases=None) -> list[StageResult]:
    """Compare a port directory with a golden one, stage by stage in step order.  `stages` / `cases` restrict
    the comparison (names); a stage the golden case has but the port lacks is a failure."""
    m = load_manifest(golden_dir)
    if not Path(port_dir).is_dir():
        raise GoldenError(f"port directory {str(port_dir)!r} does not exist")
    all_cases = list(m["cases"])
    if cases:
        bad = [c for c in cases if c not in m["cases"]]
        if bad:
            raise GoldenError(f"case(s) {', '.join(bad)} not in the golden manifest (have: {', '.join(all_cases)})")
    if stages:
        bad = [s for s in stages if s not in m["stage_order"]]
        if bad:
            raise GoldenError(f"stage(s) {', '.join(bad)} unknown (stages: {', '.join(m['stage_order'])})")
    out = []
    for cname in (cases or all_cases):
        cinfo = m["cases"][cname]
        for sname in cinfo["stages"]:                 # the case's own stage order (its step, as it ran)
            if stages and sname not in stages:
                continue
            out.append(_compare_stage(cname, cinfo, sname, m["stages"][sname], golden_dir, port_dir))
    return out


def first_failure(results: list[StageResult], case: str | None = None) -> StageResult | None:
    for r in results:
        if not r.ok and (case is None or r.case == case):
            return r
    return None


def format_report(results: list[StageResult], manifest: dict | None = None) -> str:
    lines = []
    cur = None
    for r in results:
        if r.case != cur:
            cur = r.case
            if manifest is not None:
                c = manifest["cases"][cur]
                lines.append(f"case {cur}: {c['n_fluid']} fluid + {c['n_dummy']} dummy particles, {c['n_pairs']} pairs")
            else:
                lines.append(f"case {cur}")
            lines.append(f"  {'stage':<20} {'result':<6} {'max abs err':>12} {'max rel err':>12} {'err/tol':>9}  worst")
        worst = f"{r.worst} ({r.worst_array})" if r.worst_array else r.worst
        lines.append(f"  {r.stage:<20} {'pass' if r.ok else 'FAIL':<6} {r.max_abs:12.3e} {r.max_rel:12.3e} "
                     f"{r.tol_ratio:9.2e}  {worst}")
        if not r.ok and r.message:
            lines.append(f"      {r.message}")
    cases = list(dict.fromkeys(r.case for r in results))
    fails = [first_failure(results, c) for c in cases]
    fails = [f for f in fails if f is not None]
    if not results:
        lines.append("nothing compared")
    elif fails:
        for f in fails:
            lines.append(f"FAIL: case {f.case}: first failing stage (in step order): {f.stage}: {f.message}")
    else:
        lines.append(f"PASS: {len(results)} stage(s) of {len(cases)} case(s) within tolerance")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------------------
# command line hooks (refsph golden / refsph compare)
def add_subcommands(sub):
    g = sub.add_parser("golden", help="write the port conformance kit's golden per-stage data (see PORTING.md)")
    g.add_argument("out_dir", help="output directory (manifest.json + one folder per case)")
    g.add_argument("--case", action="append", default=[], help=f"only this case (repeatable; {', '.join(CASE_BY_NAME)})")
    c = sub.add_parser("compare", help="compare a port's per-stage outputs with golden data, stage by stage")
    c.add_argument("golden_dir", help="directory written by 'refsph golden'")
    c.add_argument("port_dir", help="the port's outputs in the same layout (<case>/<stage>.npz)")
    c.add_argument("--case", action="append", default=[], help="only this case (repeatable)")
    c.add_argument("--stages", help="comma-separated stage names to compare (default: all)")


def golden_main(a) -> int:
    import sys
    bad = [c for c in a.case if c not in CASE_BY_NAME]
    if bad:
        print(f"refsph: error: --case {bad[0]!r}: unknown case (allowed: {', '.join(CASE_BY_NAME)})", file=sys.stderr)
        return 2
    cases = [CASE_BY_NAME[c] for c in a.case] or list(CASES)

    def show(name, c):
        sizes = [f["bytes"] for f in c["files"].values()] + [c["tolerance_file_bytes"]]
        print(f"{name}: {c['n_fluid']} fluid + {c['n_dummy']} dummy particles, {c['n_pairs']} pairs, "
              f"{len(c['stages'])} stages, {len(sizes)} files, {sum(sizes) / 1024:.0f} kB "
              f"(largest {max(sizes) / 1024:.0f} kB)", flush=True)
    try:
        write_golden(a.out_dir, cases, progress=show)
    except OSError as e:
        print(f"refsph: error: cannot write golden data to {a.out_dir!r}: {e.strerror or e}", file=sys.stderr)
        return 2
    print(f"wrote {Path(a.out_dir) / 'manifest.json'}")
    return 0


def compare_main(a) -> int:
    import sys
    stages = [s.strip() for s in a.stages.split(",") if s.strip()] if a.stages else None
    try:
        m = load_manifest(a.golden_dir)
        res = compare(a.golden_dir, a.port_dir, stages=stages, cases=a.case or None)
    except GoldenError as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
    print(format_report(res, m))
    return 0 if res and all(r.ok for r in res) else 1
