"""Run a scene: the step loop, progress line, outputs (summary.json, state.npz, recording) and a clean
stop with a diagnosis on instability or interruption."""
from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import numpy as np

from . import __version__
from .scene import Scene
from .simulation import InstabilityError, Simulation


def run(scene: Scene, out_dir: str | Path, t_end: float | None = None, steps: int | None = None,
        record: bool = True, log_every: int | None = None, stages=None, progress: bool = True,
        observers=(), checkpoint_every: int | None = None, resume=None) -> dict:
    """Run `scene` (or, with `resume`, the run saved in that checkpoint file) to t_end / `steps`.
    checkpoint_every: write out_dir/checkpoint.npz every N steps and at the end of a completed run (None: about
    10% of the run, see refsph.checkpoint; 0: only on SIGINT)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    resumed = None
    if resume is not None:
        from .checkpoint import load_checkpoint
        sim, resumed = load_checkpoint(resume)
        scene = sim.scene
        if t_end is None and steps is None:
            t_end, steps = resumed.get("t_end"), resumed.get("max_steps")
    else:
        sim = Simulation(scene)
    t_end = scene.t_end if t_end is None else t_end
    max_steps = steps if steps is not None else (scene.max_steps or None)
    from .checkpoint import default_checkpoint_every, save_checkpoint
    if checkpoint_every is None:
        checkpoint_every = default_checkpoint_every(sim, t_end, max_steps)
    ckpt_path = out / "checkpoint.npz"
    if resume is None and ckpt_path.exists():
        ckpt_path.unlink()             # a checkpoint of an earlier run in this folder
    step0, wall0 = sim.step_count, (resumed or {}).get("wall_time", 0.0)
    if log_every is None:
        dt0 = sim.time_step()[0]
        n_est = max_steps or int(t_end / dt0) + 1
        log_every = max(1, n_est // 200)
    rec = None
    if record:
        from .recording import STAGES, Recorder
        rec_name = "run.rrd" if resumed is None else f"run-from-step-{step0}.rrd"
        rec = Recorder(out / rec_name, sim, log_every, stages or STAGES)
    if progress:
        print(f"refsph {__version__}: scene {scene.name!r} ({scene.kind}), {sim.nf} fluid + {sim.nw} dummy "
              f"particles, dx = {scene.dx:g} m", flush=True)
        print("stages: " + " -> ".join(st.name for st in sim.stages), flush=True)
    status, reason = "completed", "reached t_end" if max_steps is None else "reached the step count"
    interrupted = {"flag": False}

    def on_sigint(signum, frame):
        interrupted["flag"] = True
    old = signal.signal(signal.SIGINT, on_sigint) if _main_thread() else None
    t0 = time.perf_counter()
    last_print = t0
    crit_count = dict((resumed or {}).get("limiting_dt_counts", {}))

    def checkpoint():
        save_checkpoint(ckpt_path, sim, dict(t_end=t_end, max_steps=max_steps, limiting_dt_counts=crit_count,
                                             wall_time=wall0 + time.perf_counter() - t0, energy_budget=budget))
    from .rest import check_energy, releasable_energy
    budget = (resumed or {}).get("energy_budget") or releasable_energy(sim)
    rest = t_rest = None
    if scene.stop_at_rest:
        from .rest import RestMonitor
        rest = RestMonitor(scene.rest_window, scene.rest_ke_fraction, scene.rest_contact_dx * scene.dx)
    try:
        while sim.time < t_end * (1 - 1e-12) and (max_steps is None or sim.step_count < max_steps):
            sim.step()
            crit_count[sim.last_criterion] = crit_count.get(sim.last_criterion, 0) + 1
            if sim.step_count % 10 == 0:
                check_energy(sim, budget)
            if rec is not None:
                rec.log_step()
            for ob in observers:
                ob(sim)
            if checkpoint_every and sim.step_count % checkpoint_every == 0:
                checkpoint()
            if rest is not None:
                t_rest = rest.update(sim)
                if t_rest is not None:
                    reason = (f"at rest from t = {t_rest:.5f} s (kinetic energy below {scene.rest_ke_fraction:g} of "
                              f"its peak, contact points within {scene.rest_contact_dx:g} dx over "
                              f"{scene.rest_window:g} s)")
                    break
            if interrupted["flag"]:
                checkpoint()
                status, reason = "interrupted", f"SIGINT at step {sim.step_count}; resume with --resume {ckpt_path}"
                break
            now = time.perf_counter()
            if progress and now - last_print > 5.0:
                ke = sim.kinetic_energy()
                rate = (sim.step_count - step0) / (now - t0)
                print(f"  t = {sim.time:.5f} s  dt = {sim.last_dt:.3e} s  step {sim.step_count}  "
                      f"{rate:.0f} steps/s  KE = {ke['liquid'] + ke['gas']:.3e} J/m", flush=True)
                last_print = now
    except InstabilityError as e:
        status, reason = "unstable", str(e)
    except BaseException as e:           # any other exception: close the recording with the reason, re-raise
        if rec is not None:
            rec.close(f"error: {type(e).__name__}: {e}")
        raise
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
    if status == "completed" and checkpoint_every and sim.step_count % checkpoint_every:
        checkpoint()                   # the final state too, so a finished run can be extended (--resume, --t-end)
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
    if rest is not None:
        summary["t_rest"] = t_rest           # None: t_end came first
    if resumed is not None:
        summary["resumed_from"] = dict(checkpoint=str(resume), step=step0)
    if ckpt_path.exists():
        summary["checkpoint"] = str(ckpt_path)     # the last one written (or the one resumed from)
    if sim.walls is not None and sim.walls.curve.straight and (sim.fluid_props["phase"] == 1).any():
        # the headline angle: the Young angle of the whole drop (same-area Young-Laplace fit with gravity)
        from .contact.measure import young_angle
        ya = young_angle(sim.x, sim.fluid_props["phase"], sim.walls.fluid_region[2], sim.dx, scene.sigma,
                         scene.rho_l, scene.gravity)
        summary["contact_angle_deg"] = ya["theta_deg"]
        summary["contact_angle_method"] = ("Young angle: theta_eq of the same-area Young-Laplace drop with gravity "
                                           "closest to the interface points")
        summary["young_fit_rms_dx"] = ya["rms_dx"]
        if ya["reason"]:
            summary["contact_angle_reason"] = ya["reason"]
    if sim.contact_on:
        summary.update(_local_angles(sim))
        summary["contact_points"] = [dict(side=c.side, drop=c.drop, p_wall=c.p_wall.tolist()) for c in sim.contacts]
    np.savez(out / "state.npz", **sim.state_arrays())
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    if rec is not None:
        rec.close(f"{status}: {reason}")
    if progress:
        if summary.get("contact_angle_deg") is not None:
            print(f"contact angle (Young angle of the drop): {summary['contact_angle_deg']:.2f} deg"
                  + (f" (theta_eq {scene.theta_eq_deg:g})" if sim.contact_on else ""), flush=True)
        print(f"{status}: {reason}; {sim.step_count} steps, t = {sim.time:.5f} s, wall {wall:.1f} s; "
              f"wrote {out}/summary.json, state.npz" + (f", {rec_name}" if rec else ""), flush=True)
    summary["simulation"] = sim
    return summary


def _local_angles(sim) -> dict:
    """Diagnostics: the local fits of the interface 1.5-6 dx from the floor against the local wall tangent (and,
    on a flat floor, the circle fit); an angle outside (0, 180) deg is written as null."""
    from .contact.measure import measure_contact_angles, measure_contact_angles_curved

    def fin(v):
        return float(v) if np.isfinite(v) and 0.0 < v < 180.0 else None
    out = {}
    phase = sim.fluid_props["phase"]
    try:
        m = measure_contact_angles_curved(sim.x, phase, sim.walls.curve, sim.h, sim.dx)
        out.update(contact_angle_local_left_deg=fin(m["left_deg"]), contact_angle_local_right_deg=fin(m["right_deg"]),
                   contact_angle_local_method="local fit of the interface 1.5-6 dx from the floor, local tangent",
                   contact_points_measured=[m["p_left"], m["p_right"]])
        if sim.walls.curve.straight:
            c = measure_contact_angles(sim.x, phase, sim.walls.fluid_region[2], sim.h, sim.dx, method="circle")
            out.update(contact_angle_circle_left_deg=fin(c["left_deg"]), contact_angle_circle_right_deg=fin(c["right_deg"]))
    except (ValueError, IndexError, np.linalg.LinAlgError) as e:   # no drop on the floor any more
        out.update(contact_angle_local_left_deg=None, contact_angle_local_right_deg=None,
                   contact_angle_local_error=str(e))
    return out


def _main_thread():
    import threading
    return threading.current_thread() is threading.main_thread()
