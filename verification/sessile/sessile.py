"""Sessile drops with the virtual-interface contact angle (paper section 4.1-4.2, Figs. 9-12).

One case per call; results are appended as JSON lines (history of kinetic energy and contact angles, final
angles, time to equilibrium, wall time) to --out.

    python -m verification.sessile.sessile --theta 60 --delta 0 --nx 50 --t-end 0.08 [--g 0] [--preset refsph]

The method is the one the reference drops were measured with: the paper's adjusting force Eq. 21 with the
desired line through p, on `OLD_DEFAULT` of verification/methods.py (h = dx, 3 dummy layers; the Fig. 13-15
runs add --set numerics.h_factor=1.5 --set wall.layers=5); --preset NAME starts from a preset instead.

Time to equilibrium: the first time after which the kinetic energy stays below 1e-3 of its peak and the cap
angle (from the drop's area and height) changes by less than 0.5 deg over the following 5 ms (None if not
reached).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import LIQUID
from refsph.contact.measure import measure_contact_angles
from refsph.scenes import builtin_scene
from refsph.scene import apply_overrides
from refsph.simulation import InstabilityError, Simulation
from refsph.rest import equilibrium_time as rest_time
from verification.methods import old_default


def sessile_scene(theta, delta=0.0, nx=50, gravity=9.81, preset=None, **kw):
    """The sessile drop with theta_eq = theta, delta_theta = delta (Eq. 27) and the method of `OLD_DEFAULT`
    (Eq. 21, h = dx, 3 dummy layers), or of the preset named `preset`; kw: case fields."""
    sc = builtin_scene("sessile", preset) if preset else old_default(builtin_scene("sessile"))
    sc = sc.replace(nx=nx, theta_eq_deg=theta, gravity=gravity, **kw)
    return apply_overrides(sc, [f"contact.delta_theta_deg={float(delta)!r}"]) if sc.method.contact else sc


def angles(sim):
    m = measure_contact_angles(sim.x, sim.fluid_props["phase"], sim.walls.fluid_region[2], sim.h, sim.dx)
    return m["left_deg"], m["right_deg"]


def shape_angles(sim):
    """(cap angle from the liquid's area and height, circle-fit angle): two shape-based estimates, exact for a
    circular cap (g = 0) and less noisy than the local fit."""
    liq = sim.fluid_props["phase"] == LIQUID
    xl = sim.x[liq]
    y0 = sim.walls.fluid_region[2]
    cap = cap_angle_deg(len(xl) * sim.dx ** 2, float(xl[:, 1].max() - y0 + 0.5 * sim.dx))
    c = measure_contact_angles(sim.x, sim.fluid_props["phase"], y0, sim.h, sim.dx, method="circle")
    return cap, 0.5 * (c["left_deg"] + c["right_deg"])


def interface_cap_angle(sim):
    """Cap angle from the liquid's area and the height of its interface at the axis
    (`contact.measure.interface_apex_height`: a quadratic of the interface points within 5 dx of the axis): the
    shape estimate of `shape_angles` without its one-particle height, which jitters by ~0.1 dx at rest."""
    from refsph.contact.measure import interface_apex_height, state_interface_points
    ph = sim.fluid_props["phase"]
    pts = state_interface_points(sim.x, ph, sim.dx)
    liq = ph == LIQUID
    top = interface_apex_height(pts, float(sim.x[liq, 0].mean()), sim.walls.fluid_region[2], sim.dx)
    return cap_angle_deg(np.count_nonzero(liq) * sim.dx ** 2, top) if np.isfinite(top) else float("nan")


def equilibrium_time(hist, ke_frac=1e-3, dtheta=0.5, window=5e-3):
    """t_eq: kinetic energy below ke_frac of its peak and the cap angle (column 4; the local fit swings by
    +-20 deg) within dtheta over `window` (refsph/rest.py)."""
    return rest_time(hist[:, 0], hist[:, 1], (hist[:, 4],), (dtheta,), ke_frac, window)


def cap_angle_deg(area, height):
    """Contact angle of the circular cap with this area and height (exact at g = 0, a shape-based estimate that
    needs no interface fit): H^2/A = (1 - cos t)^2/(t - sin t cos t), monotonic in t."""
    from scipy.optimize import brentq
    f = lambda t: (1 - np.cos(t)) ** 2 / (t - np.sin(t) * np.cos(t)) - height * height / area
    if not f(1e-4) < 0 < f(np.pi - 1e-4):
        return float("nan")                  # no cap has this height and area (a particle thrown off the drop)
    return float(np.degrees(brentq(f, 1e-4, np.pi - 1e-4)))


def run_case(scene, t_end, samples=200, history_csv=None, checkpoint=None, checkpoint_every=5000, resume=False):
    """Run one case to t_end, sampling `samples` history rows (t, KE, local L/R, cap, circle angles, max |u|
    of all fluid and of the liquid; the file adds the cap angle from the interface's apex, `interface_cap_angle`,
    after the step count and wall time).  With history_csv each row is also appended to that file as it is taken,
    so a partial record survives a stop.  With `checkpoint` (a path) the solver state is saved there every
    `checkpoint_every` steps (refsph.checkpoint, atomic); resume=True continues from that checkpoint and the
    rows of history_csv: the state and the history file end bit for bit as the uninterrupted run's; the
    returned means are taken from the rows as written (8 significant digits)."""
    from refsph.checkpoint import load_checkpoint, save_checkpoint
    wall0 = 0.0
    hist, status, next_t, cap_i = [], "completed", 0.0, []
    with_cap_i = True                                        # a file begun before that column keeps its layout
    if resume:
        sim = load_checkpoint(checkpoint)[0]
        rows = np.loadtxt(history_csv, delimiter=",", skiprows=1, ndmin=2)
        rows = rows[rows[:, 8] <= sim.step_count]            # rows written after the checkpoint are redone
        hist = [tuple(r[:8]) for r in rows]
        wall0 = float(rows[-1, 9]) if len(rows) else 0.0
        next_t = (np.floor(sim.time / (t_end / samples)) + 1.0) * (t_end / samples) if len(rows) else 0.0
        head = Path(history_csv).read_text().splitlines()[0]
        with_cap_i = head.endswith(",theta_cap_interface_deg")
        cap_i = [float(r[10]) for r in rows] if with_cap_i else []
        Path(history_csv).write_text(head + "\n" + "".join(",".join(f"{v:.8g}" for v in r[:8]) +
                                                           f",{int(r[8])},{r[9]:.1f}" +
                                                           (f",{r[10]:.8g}" if with_cap_i else "") + "\n"
                                                           for r in rows))
    else:
        sim = Simulation(scene)
    t0 = time.perf_counter() - wall0
    if history_csv is not None and not resume:
        Path(history_csv).parent.mkdir(parents=True, exist_ok=True)
        Path(history_csv).write_text("t_s,kinetic_energy_J_per_m,theta_left_deg,theta_right_deg,theta_cap_deg,"
                                     "theta_circle_deg,umax_m_per_s,umax_liquid_m_per_s,steps,wall_s,"
                                     "theta_cap_interface_deg\n")
    try:
        while sim.time < t_end:
            sim.step()
            if checkpoint is not None and sim.step_count % checkpoint_every == 0:
                save_checkpoint(checkpoint, sim, dict(t_end=t_end, wall_time=time.perf_counter() - t0))
            if sim.time >= next_t:
                ke = sim.kinetic_energy()
                speed = np.linalg.norm(sim.u, axis=1)
                liq_now = sim.fluid_props["phase"] == LIQUID
                hist.append((sim.time, ke["liquid"] + ke["gas"], *angles(sim), *shape_angles(sim),
                             float(speed.max()), float(speed[liq_now].max())))
                cap_i.append(interface_cap_angle(sim))
                next_t += t_end / samples
                if history_csv is not None:
                    with open(history_csv, "a") as f:
                        f.write(",".join(f"{v:.8g}" for v in hist[-1]) +
                                f",{sim.step_count},{time.perf_counter() - t0:.1f}" +
                                (f",{cap_i[-1]:.8g}" if with_cap_i else "") + "\n")
                if len(hist) % 10 == 0:
                    print(f"  t = {sim.time:.4f} s  KE = {hist[-1][1]:.3e} J/m  theta L/R = {hist[-1][2]:.1f} / "
                          f"{hist[-1][3]:.1f} deg  cap {hist[-1][4]:.1f}  circle {hist[-1][5]:.1f}" +
                          (f"  I = {np.round(sim.young_integral, 4).tolist()}" if len(sim.young_integral) else ""),
                          flush=True)
    except InstabilityError as e:
        status = f"unstable: {e}"
    wall = time.perf_counter() - t0
    if checkpoint is not None and status == "completed":      # the end state too, so a longer t_end extends the run
        save_checkpoint(checkpoint, sim, dict(t_end=t_end, wall_time=wall))
    hist = np.array(hist, dtype=float)
    last = hist[hist[:, 0] >= 0.8 * hist[-1, 0]]
    tl, tr = float(np.nanmean(last[:, 2])), float(np.nanmean(last[:, 3]))
    cap_mean, circle_mean = float(np.nanmean(last[:, 4])), float(np.nanmean(last[:, 5]))
    cap_i = np.array(cap_i, dtype=float)[hist[:, 0] >= 0.8 * hist[-1, 0]] if len(cap_i) == len(hist) else []
    cap_i_mean = float(np.nanmean(cap_i)) if len(cap_i) and np.isfinite(cap_i).any() else float("nan")
    liq = sim.fluid_props["phase"] == LIQUID
    xl = sim.x[liq]
    c = scene.method.contact
    return dict(theta_eq=scene.theta_eq_deg, delta=c.delta_theta_deg if c else 0.0, nx=scene.nx,
                gravity=scene.gravity,
                variant=(c.adjust.kind if c.adjust else "none") if c else "no contact model",
                status=status, steps=sim.step_count, sim_time=sim.time, wall_time=wall,
                theta_left=tl, theta_right=tr, err_left=tl - scene.theta_eq_deg, err_right=tr - scene.theta_eq_deg,
                asym=tl - tr, t_equilibrium=equilibrium_time(hist),
                com_x_offset_dx=float((xl[:, 0].mean() - 0.5 * scene.box_x) / scene.dx),
                height=float(xl[:, 1].max() + 0.5 * scene.dx),
                theta_cap=shape_angles(sim)[0],
                theta_cap_mean=cap_mean, theta_circle_mean=circle_mean, theta_cap_interface_mean=cap_i_mean,
                h_factor=scene.numerics.h_factor, wall_layers=scene.method.wall.layers, mu_l=scene.mu_l,
                history=hist.tolist(),
                liquid_positions=xl.tolist()), sim


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--theta", type=float, default=60.0)
    p.add_argument("--delta", type=float, default=0.0)
    p.add_argument("--nx", type=int, default=50)
    p.add_argument("--g", type=float, default=9.81)
    p.add_argument("--t-end", type=float, default=0.08)
    p.add_argument("--preset", default=None, help="start from this method preset (paper, refsph) instead of the "
                   "method of the reference drops (Eq. 21, h = dx, 3 dummy layers)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="as refsph run --set, e.g. numerics.h_factor=1.5, wall.layers=5, mu_l=0.1")
    p.add_argument("--out", default="logs/verification/sessile.jsonl")
    p.add_argument("--tag", default=None, help="also write OUT_DIR/TAG_history.csv (as it runs) and "
                   "OUT_DIR/TAG_state.npz (the final state, format of state.npz)")
    p.add_argument("--samples", type=int, default=200, help="history rows over [0, t_end] (default 200)")
    p.add_argument("--checkpoint-every", type=int, default=0, metavar="STEPS",
                   help="with --tag: save OUT_DIR/TAG_checkpoint.npz every STEPS steps (atomic)")
    p.add_argument("--resume", action="store_true",
                   help="with --tag: continue from OUT_DIR/TAG_checkpoint.npz and the rows of TAG_history.csv "
                        "(a longer --t-end extends a finished run)")
    a = p.parse_args(argv)
    if (a.checkpoint_every or a.resume) and not a.tag:
        p.error("--checkpoint-every and --resume need --tag")
    if a.samples < 1:
        p.error(f"--samples must be >= 1, got {a.samples}")
    sc = apply_overrides(sessile_scene(a.theta, a.delta, a.nx, a.g, preset=a.preset), a.set)
    stem = Path(a.out).parent / a.tag if a.tag else None
    ckpt = f"{stem}_checkpoint.npz" if (a.checkpoint_every or a.resume) else None
    r, sim = run_case(sc, a.t_end, samples=a.samples, history_csv=None if stem is None else f"{stem}_history.csv",
                      checkpoint=ckpt, checkpoint_every=a.checkpoint_every or 5000, resume=a.resume)
    r["overrides"], r["preset"] = a.set, a.preset
    if stem is not None:
        np.savez(f"{stem}_state.npz", **sim.state_arrays())
        r["state"] = f"{stem}_state.npz"
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    with open(a.out, "a") as f:
        f.write(json.dumps(r) + "\n")
    print(f"theta_eq {a.theta:g} delta {a.delta:g} nx {a.nx} g {a.g:g} {a.set}: left {r['theta_left']:.2f} right "
          f"{r['theta_right']:.2f} (err {r['err_left']:+.2f}/{r['err_right']:+.2f}) cap {r['theta_cap_mean']:.2f} "
          f"(interface apex {r['theta_cap_interface_mean']:.2f}) circle {r['theta_circle_mean']:.2f} "
          f"t_eq {r['t_equilibrium']} steps {r['steps']} wall {r['wall_time']:.0f} s {r['status'][:60]}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
