"""Run a scene: the step loop, progress line, outputs (summary.json, state.npz, recording) and a clean
stop with a diagnosis on instability or interruption."""
from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from .scene import Scene
from .simulation import InstabilityError, Simulation


SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def _write_atomic(path: Path, write, errors: list) -> bool:
    """write(file object) into a temporary file next to `path`, then os.replace: a failing write leaves no
    truncated `path` (the previous one, if any, stays).  On OSError the reason goes to `errors`; False."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        return True
    except OSError as e:
        errors.append(f"writing {path} failed ({e.strerror or type(e).__name__})")
        return False
    finally:
        try:
            if tmp.exists():
                tmp.unlink()
        except OSError:
            pass


def _angle(v):
    """(value, None) for a contact angle in (0, 180) deg, else (None, reason): never an impossible number."""
    v = float(v)
    if not np.isfinite(v):
        return None, "not measurable (non-finite fit)"
    if not 0.0 < v < 180.0:
        return None, f"measured {v:.6g} deg lies outside (0, 180) deg: not a contact angle"
    return v, None


def run(scene: Scene, out_dir: str | Path, t_end: float | None = None, steps: int | None = None,
        record: bool = True, log_every: int | None = None, stages=None, progress: bool = True,
        observers=(), checkpoint_every: int | None = None, resume=None, out_option: str = "--out") -> dict:
    """Run `scene` (or, with `resume`, the run saved in that checkpoint file) to t_end / `steps`.
    checkpoint_every: write out_dir/checkpoint.npz every N steps and at the end of a completed run (None: about
    10% of the run, see refsph.checkpoint; 0: only on SIGINT, SIGTERM or SIGHUP).

    Before any work (refsph.preflight): the scene's name and scale, the output folder (usable, not in use by
    another run, enough free space); a failure raises PreflightError and writes nothing.  The folder is locked
    for the run (.refsph.lock).  SIGINT, SIGTERM and SIGHUP end the run after the current step with a
    checkpoint, summary and state (status 'interrupted', `signal` in the summary).  The final state is checked
    (Simulation.check_invariants) whatever check_every is.  A failing write (checkpoint, state, summary) is
    listed in summary['write_errors']; a recording whose writer failed stops the run at once (status
    'error', summary['recording'] says why) with a checkpoint of that step, so nothing is lost."""
    from . import preflight
    out = Path(out_dir)
    resumed = None
    if resume is not None:
        from .checkpoint import load_checkpoint
        sim, resumed = load_checkpoint(resume)          # checks the checkpoint's scene (preflight) before building
        scene = sim.scene
        if t_end is None and steps is None:
            t_end, steps = resumed.get("t_end"), resumed.get("max_steps")
            which = "the saved run's end"
        else:
            which = "--t-end" if t_end is not None else "--steps"
        t_end = scene.t_end if t_end is None else t_end
        if steps is not None and steps <= sim.step_count:
            raise preflight.PreflightError(f"{which if which != '--t-end' else '--steps'} {steps}: the checkpoint is "
                                           f"at step {sim.step_count}; give a total step count above it (--steps)")
        if steps is None and t_end <= sim.time * (1 + 1e-12):
            raise preflight.PreflightError(f"{which} {t_end:g} s: the checkpoint is at t = {sim.time:.6g} s; give an "
                                           f"end after it (--t-end)")
        preflight.check_output_dir(out, out_option)
    else:
        preflight.check_scene(scene)
        nf, nw = preflight.estimate_particles(scene)
        preflight.check_output_dir(out, out_option, preflight.expected_output_bytes(nf, nw, 201, record))
        sim = Simulation(scene)
    t_end = scene.t_end if t_end is None else t_end
    max_steps = steps if steps is not None else (scene.max_steps or None)
    from .checkpoint import default_checkpoint_every, save_checkpoint
    if checkpoint_every is None:
        checkpoint_every = default_checkpoint_every(sim, t_end, max_steps)
    lock = preflight.OutputLock(out, out_option)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise preflight.PreflightError(f"{out_option} {str(out)!r}: cannot be created ({e.strerror})") from None
    lock.acquire()
    try:
        return _run_locked(scene, sim, out, t_end, max_steps, record, log_every, stages, progress, observers,
                           checkpoint_every, resume, resumed, lock, save_checkpoint)
    finally:
        lock.release()


def _run_locked(scene, sim, out, t_end, max_steps, record, log_every, stages, progress, observers, checkpoint_every,
                resume, resumed, lock, save_checkpoint):
    from . import preflight
    if lock.note and progress:
        print(lock.note, flush=True)
    gone = preflight.remove_stale_temporaries(out)
    if gone and progress:
        print(f"note: removed {len(gone)} temporary file(s) of runs that no longer run: {', '.join(gone)}", flush=True)
    ckpt_path = out / "checkpoint.npz"
    if resume is None and ckpt_path.exists():
        ckpt_path.unlink()             # a checkpoint of an earlier run in this folder
    step0, wall0 = sim.step_count, (resumed or {}).get("wall_time", 0.0)
    if log_every is None:
        dt0 = sim.time_step()[0]
        n_est = max_steps or int(t_end / dt0) + 1
        log_every = max(1, n_est // 200)
    rec = None
    rec_name = "run.rrd" if resumed is None else f"run-from-step-{step0}.rrd"
    if record:
        from .recording import STAGES, Recorder
        rec = Recorder(out / rec_name, sim, log_every, stages or STAGES)
    if progress:
        print(f"refsph {__version__}: scene {scene.name!r} ({scene.kind}), {sim.nf} fluid + {sim.nw} dummy "
              f"particles, dx = {scene.dx:g} m", flush=True)
        print("stages: " + " -> ".join(st.name for st in sim.stages), flush=True)
        if sim.contact_on and scene.mu_l < 0.01 and scene.method.numerics.h_factor > 1.0:
            print(f"note: mu_l = {scene.mu_l:g} Pa s (water) at h = {scene.method.numerics.h_factor:g} dx: the drop "
                  f"oscillates for a long time and this smoothing gains energy at low viscosity; static angles "
                  f"use mu_l = 0.1 Pa s (the fig9 scene; the shape at rest does not depend on it), water runs "
                  f"--preset paper (h = dx) (docs/limitations.md)", flush=True)
    status, reason = "completed", None
    got = {"sig": None, "closing": False, "noted": False}

    def on_signal(signum, frame):
        if got["closing"]:                  # a second signal while the outputs are written: they are finished first
            if not got["noted"]:
                got["noted"] = True
                print(f"refsph: {signal.Signals(signum).name} while writing the outputs: finishing them first",
                      file=sys.stderr, flush=True)
            return
        if got["sig"] is None:
            got["sig"] = signum
    old = {s: signal.signal(s, on_signal) for s in SIGNALS} if _main_thread() else {}
    t0 = time.perf_counter()
    last_print = t0
    crit_count = dict((resumed or {}).get("limiting_dt_counts", {}))
    write_errors = []
    ce = scene.check_every

    def checkpoint():
        if not (ce and sim.step_count % ce == 0):
            sim.check_invariants()         # never a checkpoint of a state the invariants reject
        save_checkpoint(ckpt_path, sim, dict(t_end=t_end, max_steps=max_steps, limiting_dt_counts=crit_count,
                                             wall_time=wall0 + time.perf_counter() - t0, energy_budget=budget))
    from .rest import check_energy, releasable_energy
    budget = (resumed or {}).get("energy_budget") or releasable_energy(sim)
    rest = t_rest = None
    if scene.stop_at_rest:
        from .rest import RestMonitor
        rest = RestMonitor(scene.rest_window, scene.rest_ke_fraction, scene.rest_contact_dx * scene.dx,
                           _young_angle_track(sim), scene.rest_angle_deg)
    try:
        try:
            while True:
                if got["sig"] is not None:
                    name = signal.Signals(got["sig"]).name
                    status, reason = "interrupted", f"{name} at step {sim.step_count}; resume with --resume {ckpt_path}"
                    break
                if not (sim.time < t_end * (1 - 1e-12) and (max_steps is None or sim.step_count < max_steps)):
                    break
                sim.step()
                crit_count[sim.last_criterion] = crit_count.get(sim.last_criterion, 0) + 1
                if sim.step_count % 10 == 0:
                    check_energy(sim, budget)
                if rec is not None:
                    rec.log_step()
                    if rec.failed:         # a write failure stops the run: never a finished run over a lost recording
                        status, reason = "error", (f"recording {out / rec_name}: {rec.failed}; the run stopped "
                                                   f"(checkpoint.npz holds this step: resume with --resume)")
                        break
                for ob in observers:
                    ob(sim)
                if checkpoint_every and sim.step_count % checkpoint_every == 0:
                    try:
                        checkpoint()
                    except OSError as e:
                        write_errors.append(f"writing {ckpt_path} failed at step {sim.step_count} "
                                            f"({e.strerror or type(e).__name__})")
                        status, reason = "error", (f"{write_errors[-1]}; the run stopped (the last checkpoint "
                                                   f"written before stays valid)")
                        break
                if rest is not None:
                    t_rest = rest.update(sim)
                    if t_rest is not None:
                        angle = f", Young angle within {scene.rest_angle_deg:g} deg" if rest.angle else ""
                        reason = (f"at rest from t = {t_rest:.5f} s (kinetic energy below {scene.rest_ke_fraction:g} "
                                  f"of its peak, contact points within {scene.rest_contact_dx:g} dx{angle} over "
                                  f"{scene.rest_window:g} s)")
                        break
                now = time.perf_counter()
                if progress and now - last_print > 5.0:
                    ke = sim.kinetic_energy()
                    rate = (sim.step_count - step0) / (now - t0)
                    print(f"  t = {sim.time:.5f} s  dt = {sim.last_dt:.3e} s  step {sim.step_count}  "
                          f"{rate:.0f} steps/s  KE = {ke['liquid'] + ke['gas']:.3e} J/m", flush=True)
                    last_print = now
            got["closing"] = True
            rec_failed = rec is not None and rec.failed is not None
            if status in ("completed", "interrupted") or rec_failed:
                sim.check_invariants()     # the final state, whatever check_every is
        except InstabilityError as e:
            status, reason = "unstable", str(e)
        except BaseException as e:           # any other exception: close the recording with the reason, re-raise
            if rec is not None:
                rec.close(f"error: {type(e).__name__}: {e}")
            raise
        got["closing"] = True
        if status == "completed" and reason is None:
            reached_t = not sim.time < t_end * (1 - 1e-12)
            reason = "reached t_end" if reached_t else "reached the step count"
        rec_failed = rec is not None and rec.failed is not None      # (also when the unstable path skipped it)
        if status == "interrupted" or rec_failed or (status == "completed" and checkpoint_every
                                                     and sim.step_count % checkpoint_every):
            try:               # the final state too, so a finished run can be extended (--resume, --t-end)
                save_checkpoint(ckpt_path, sim, dict(t_end=t_end, max_steps=max_steps, limiting_dt_counts=crit_count,
                                                     wall_time=wall0 + time.perf_counter() - t0,
                                                     energy_budget=budget))
            except OSError as e:
                write_errors.append(f"writing {ckpt_path} failed ({e.strerror or type(e).__name__})")
        return _close(scene, sim, out, status, reason, got, rec, rec_name, rest, t_rest, resumed, resume, step0,
                      ckpt_path, crit_count, wall0, t0, write_errors, progress)
    finally:
        for s_, h in old.items():
            signal.signal(s_, h)


def _close(scene, sim, out, status, reason, got, rec, rec_name, rest, t_rest, resumed, resume, step0, ckpt_path,
           crit_count, wall0, t0, write_errors, progress):
    """Summary, state and recording of a finished run (atomic writes; failures go to write_errors)."""
    wall = wall0 + time.perf_counter() - t0
    ke = sim.kinetic_energy()
    mass = float(sim.fluid_props["mass"].sum())
    summary = dict(
        refsph=__version__, scene=scene.to_dict(), status=status, reason=reason, steps=sim.step_count,
        sim_time=sim.time, wall_time=wall, n_fluid=sim.nf, n_dummy=sim.nw,
        limiting_dt_criterion=sim.last_criterion, limiting_dt_counts=crit_count, last_dt=sim.last_dt,
        dt_criteria=sim.last_criteria, final_kinetic_energy=ke["liquid"] + ke["gas"], final_kinetic_energy_phase=ke,
        mass_drift=(mass - sim.initial_mass) / sim.initial_mass, neighbour_builds=sim.verlet.builds,
        force_evaluations=sim.evaluations, active_stages=sim.active_stages,
        us_per_particle_step=wall / max(sim.step_count, 1) / sim.n * 1e6,
    )
    if status == "interrupted":
        summary["signal"] = signal.Signals(got["sig"]).name
        summary["exit_status"] = 128 + int(got["sig"])
    if rest is not None:
        summary["t_rest"] = t_rest           # None: t_end came first
    if resumed is not None:
        summary["resumed_from"] = dict(checkpoint=str(resume), step=step0)
    if ckpt_path.exists():
        summary["checkpoint"] = str(ckpt_path)     # the last one written (or the one resumed from)
    if status == "unstable":         # an exploded state has no contact angle: null with the reason, never a number
        why = "the run went unstable (see reason): its final state is not a drop at rest"
        summary.update(contact_angle_deg=None, contact_angle_reason=why, contact_angle_null_reasons=dict(
            contact_angle_deg=why))
    else:
        _contact_angles(sim, summary)
    _write_atomic(out / "state.npz", lambda f: np.savez(f, **sim.state_arrays()), write_errors)
    if rec is not None:
        rec.close(f"{status}: {reason}")
        summary["recording"] = dict(file=rec_name, status="failed" if rec.failed else "ok")
        if rec.failed:
            summary["recording"]["error"] = rec.failed
            if status == "completed":      # never a finished run over a lost recording, at the final flush too
                status = summary["status"] = "error"
                reason = summary["reason"] = (f"recording {out / rec_name}: {rec.failed} (the simulation reached its "
                                              f"end: {reason}; state.npz and checkpoint.npz hold the final state)")
    if write_errors:
        summary["write_errors"] = list(write_errors)
    text = json.dumps(summary, indent=1, default=float, allow_nan=True)
    _write_atomic(out / "summary.json", lambda f: f.write(text.encode()), write_errors)
    if write_errors:
        summary["write_errors"] = list(write_errors)
    if progress:
        wrote = [n for n in ("summary.json", "state.npz") if not any(f"{out / n} failed" in e for e in write_errors)]
        if rec is not None and not rec.failed:
            wrote.append(rec_name)
        if summary.get("contact_angle_deg") is not None:
            print(f"contact angle (Young angle of the drop): {summary['contact_angle_deg']:.2f} deg"
                  + (f" (theta_eq {scene.theta_eq_deg:g})" if sim.contact_on else ""), flush=True)
        print(f"{status}: {reason}; {sim.step_count} steps, t = {sim.time:.5f} s, wall {wall:.1f} s; "
              f"wrote {out}/" + ", ".join(wrote), flush=True)
    summary["simulation"] = sim
    return summary


def _young_angle_track(sim):
    """The at-rest rule's Young-angle track (`refsph.rest.RestMonitor`): a function of the simulation giving the
    drop's Young angle (deg; None where it has none), each fit started from the previous reading; None where
    the floor is not flat or there is no liquid (then the rule tracks the contact points only)."""
    phase = sim.fluid_props["phase"]
    if sim.walls is None or not sim.walls.curve.straight or not (phase == 1).any():
        return None
    from .contact.measure import young_angle
    s, last = sim.scene, [None]

    def track(sim):
        ya = young_angle(sim.x, sim.fluid_props["phase"], sim.walls.fluid_region[2], sim.dx, s.sigma, s.rho_l,
                         s.gravity, guess=last[0])
        last[0] = ya["theta_deg"]
        return ya["theta_deg"]
    return track


def _contact_angles(sim, summary):
    """The angles of the final state into `summary`: the Young angle of the drop (`contact_angle_deg`, flat floor)
    and, with a contact model, the local and circle fits (`_local_angles`).  An angle that is not a contact
    angle (outside (0, 180) deg, or not measurable) is written as null, its reason in
    `contact_angle_null_reasons` (the Young angle's also in `contact_angle_reason`)."""
    scene, nulls = sim.scene, {}
    phase = sim.fluid_props["phase"]
    if sim.walls is not None and sim.walls.curve.straight and (phase == 1).any():
        # the headline angle: the Young angle of the whole drop (same-area Young-Laplace fit with gravity)
        from .contact.measure import young_angle
        ya = young_angle(sim.x, phase, sim.walls.fluid_region[2], sim.dx, scene.sigma, scene.rho_l, scene.gravity)
        theta, why = (None, ya["reason"]) if ya["theta_deg"] is None else _angle(ya["theta_deg"])
        summary["contact_angle_deg"] = theta
        summary["contact_angle_method"] = ("Young angle: theta_eq of the same-area Young-Laplace drop with gravity "
                                           "closest to the interface points")
        summary["young_fit_rms_dx"] = ya["rms_dx"]
        if theta is None:
            why = why or "not measurable"
            summary["contact_angle_reason"] = nulls["contact_angle_deg"] = why
    if sim.contact_on:
        local, why = _local_angles(sim)
        summary.update(local)
        nulls.update(why)
        summary["contact_points"] = [dict(side=c.side, drop=c.drop, p_wall=c.p_wall.tolist()) for c in sim.contacts]
    if nulls:
        summary["contact_angle_null_reasons"] = nulls


def _local_angles(sim) -> tuple[dict, dict]:
    """Diagnostics: the local fits of the interface 1.5-6 dx from the floor against the local wall tangent (and,
    on a flat floor, the circle fit); an angle outside (0, 180) deg is written as null.  Returns (keys, the
    reason of each null key)."""
    from .contact import measure
    out, nulls = {}, {}

    def put(key, v):
        out[key], why = _angle(v)
        if why:
            nulls[key] = why
    phase = sim.fluid_props["phase"]
    try:
        m = measure.measure_contact_angles_curved(sim.x, phase, sim.walls.curve, sim.h, sim.dx)
        put("contact_angle_local_left_deg", m["left_deg"])
        put("contact_angle_local_right_deg", m["right_deg"])
        out.update(contact_angle_local_method="local fit of the interface 1.5-6 dx from the floor, local tangent",
                   contact_points_measured=[m["p_left"], m["p_right"]])
        if sim.walls.curve.straight:
            c = measure.measure_contact_angles(sim.x, phase, sim.walls.fluid_region[2], sim.h, sim.dx,
                                               method="circle")
            put("contact_angle_circle_left_deg", c["left_deg"])     # circle fit: small Bond number
            put("contact_angle_circle_right_deg", c["right_deg"])
    except (ValueError, IndexError, np.linalg.LinAlgError) as e:   # no drop on the floor any more
        out.update(contact_angle_local_left_deg=None, contact_angle_local_right_deg=None,
                   contact_angle_local_error=str(e))
        nulls = {k: f"not measurable ({e})" for k in ("contact_angle_local_left_deg", "contact_angle_local_right_deg")}
    return out, nulls


def _main_thread():
    import threading
    return threading.current_thread() is threading.main_thread()
