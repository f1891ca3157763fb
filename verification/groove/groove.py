"""Drops in a sinusoidal groove (paper section 4.3, Figs. 19-22) against the analytic Young-Laplace shape.

Runs a groove scene (TOML case in verification/groove/cases/, or a built-in scene name) for --t-end, or reads
a final state.npz of an earlier run (--state), and compares the drop with verification/analytic/young_laplace.py
groove_drop for the SPH drop's liquid area (buoyant density rho_l - rho_g, angle from the LOCAL wall tangent):

  contact points  measured (local interface fit crossing the wall) vs analytic (+-x0, y_w(x0)), in dx
  local angle     measured against the local wall tangent vs theta_eq
  apex height     highest interface point within 2 dx of the groove centre vs the analytic apex, in dx
  profile         RMS distance of the interface points (farther than 1.5 dx from the wall) to the analytic
                  profile, in dx
  centre          midpoint of the measured contact points minus the groove centre, in dx (Fig. 22)
  near line       the interface points (pairs within 1.5 h, as the profile's) 1.5-6 dx from the wall and
                  within 10 dx of each analytic contact point
                  fitted as the analytic profile displaced along its normal by a + s tan(d) (`profile_relative`):
                  the interface's rotation d (deg) and its offset a at the line (dx, + outwards), and the local
                  angle of that displaced profile at its own wall crossing, theta_eq + d - kappa_w a / sin(theta)
                  (kappa_w the wall's convex curvature there; `wall_turn_deg_per_dx` = kappa_w dx in deg). The
                  local angle above extrapolates a free quadratic 1.5 dx down to the wall, and that reading moves
                  by several degrees with the pair radius of the interface points (`angle_spread.py`); this
                  one takes the curvature from the analytic profile and fits only a line

Targets (issue): contact points within 1.5 dx, local angle within 3 deg, off-centre lump centred within 1 dx.
The cases (`base = "groove"`) start from the `refsph` preset; the README's commands set the contact model each
reference row was measured with (--set contact.adjust=..., as refsph run --set).  A run also writes <out>/adjust.csv (per contact point: p', the measured angle, F and I of D20/D21) and, with
--keep-states, every sample's state under <out>/states/ (compared by verification/groove/creep.py).
Writes <out>/groove_compare.json and <out>/groove_compare.png (particles, dummies by colour type, analytic
profile, wall) and prints a markdown table row.

    python -m verification.groove.groove verification/groove/cases/fig21_x0_1p5.toml --t-end 0.2
    python -m verification.groove.groove verification/groove/cases/fig21_x0_1p5.toml --state logs/x/state.npz
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import GAS, LIQUID, WALL  # noqa: E402
from refsph.contact.measure import (distance_to_polyline, interface_points, measure_contact_angles_curved,  # noqa: E402
                                    points_in_polygon)
from refsph.neighbours import find_pairs  # noqa: E402
from refsph.scene import apply_overrides  # noqa: E402
from refsph.scenes import builtin_scene, groove_walls, load_toml  # noqa: E402
from refsph.walls import project_on_curve  # noqa: E402
from verification.analytic.young_laplace import groove_drop  # noqa: E402

TARGET_CONTACT_DX, TARGET_ANGLE_DEG, TARGET_CENTRE_DX = 1.5, 3.0, 1.0


def load_scene(arg):
    return load_toml(arg) if arg.endswith(".toml") else builtin_scene(arg)


def curvature_band(scene) -> float:
    """Upper edge (dx) of the band whose curvature the arc reading (D22) uses: the measured-angle force's own,
    else that model's default."""
    from refsph.method import MeasuredAngleForce
    c = scene.method.contact
    a = c.adjust if c is not None else None
    return a.curvature_band if isinstance(a, MeasuredAngleForce) else MeasuredAngleForce().curvature_band


def profile_relative(points, prof, dx, curve, band=(1.5, 6.0), s_max=10.0):
    """Per side (left, right) of the analytic profile `prof` (polyline from the left to the right contact
    point, liquid below it): (d_deg, a_dx, n) of `points` (interface points) whose wall distance lies in
    `band` dx and whose nearest profile point lies within s_max dx (arc) of that side's contact point, fitted as
    the profile displaced along its normal by a + s tan(d) (signed offset: + outside the profile's polygon).
    (nan, nan, n) with fewer than 3 points."""
    from scipy.spatial import cKDTree
    p = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(prof, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.linspace(0.0, arc[-1], max(2000, int(arc[-1] / (0.02 * dx))))
    dense = np.stack([np.interp(u, arc, prof[:, 0]), np.interp(u, arc, prof[:, 1])], 1)
    k = cKDTree(dense).query(p)[1]
    off = distance_to_polyline(p, prof) * np.where(points_in_polygon(p, np.concatenate([prof, prof[:1]])), -1, 1)
    dw = project_on_curve(p, curve)["distance"]
    out = []
    for s in (u[k], arc[-1] - u[k]):                     # arc length from the left / the right contact point
        m = (dw >= band[0] * dx) & (dw <= band[1] * dx) & (s < s_max * dx)
        if m.sum() < 3:
            out.append((float("nan"), float("nan"), int(m.sum())))
            continue
        slope, a = np.linalg.lstsq(np.vander(s[m], 2), off[m], rcond=None)[0]
        out.append((float(np.degrees(np.arctan(slope))), float(a / dx), int(m.sum())))
    return out


def near_line_theta(theta_eq_deg, rel, kaps, dx):
    """The near-line model's local angle per side (module docstring, "near line"): theta_eq + d - kappa_w a /
    sin(theta_eq), with (d_deg, a_dx, n) per side from `profile_relative` and kaps the wall's convex curvature
    (1/m, `convex_curvature`) at each side's contact point."""
    th = np.radians(theta_eq_deg)
    return [float(theta_eq_deg + d - np.degrees(k * a * dx / np.sin(th))) for (d, a, _), k in zip(rel, kaps)]


def convex_curvature(scene, x):
    """Convex curvature (1/m, > 0 where the floor bends down, e.g. on a crest) of the groove floor at x."""
    q = 2.0 * np.pi / scene.groove_wavelength
    xc = 0.5 * scene.box_x
    y1 = scene.groove_amplitude * q * np.sin(q * (x - xc))
    y2 = scene.groove_amplitude * q * q * np.cos(q * (x - xc))
    return float(-y2 / (1.0 + y1 * y1) ** 1.5)


def compare(scene, positions, phase, wall_positions=None, wall_colour=None):
    """The comparison of one state with the analytic groove drop (module docstring); returns a dict."""
    dx, h = scene.dx, scene.h
    walls = groove_walls(scene)
    curve = walls.curve
    xc = 0.5 * scene.box_x
    liq = phase == LIQUID
    area = float(liq.sum()) * dx * dx
    out = dict(case=scene.name, area_mm2=area * 1e6, theta_eq_deg=scene.theta_eq_deg, b=scene.groove_amplitude,
               L=scene.groove_wavelength, dx=dx)
    m = measure_contact_angles_curved(positions, phase, curve, h, dx)
    pl, pr = np.array(m["p_left"]), np.array(m["p_right"])
    out.update(theta_left_deg=m["left_deg"], theta_right_deg=m["right_deg"], p_left=pl.tolist(), p_right=pr.tolist(),
               centre_offset_dx=float((0.5 * (pl[0] + pr[0]) - xc) / dx))
    fl = (phase == LIQUID) | (phase == GAS)
    pp = find_pairs(positions[fl], 1.5 * h)
    pts = interface_points(positions[fl], phase[fl], pp.i, pp.j, h)
    top = pts[np.abs(pts[:, 0] - xc) < 2 * dx]
    out["apex_height_mm"] = float(top[:, 1].max() * 1e3) if len(top) else float("nan")
    try:
        ana = groove_drop(area, scene.theta_eq_deg, scene.sigma, scene.rho_l - scene.rho_g, scene.gravity,
                          scene.groove_amplitude, scene.groove_wavelength)
    except ValueError as e:
        out["analytic_error"] = str(e)
        return out, None, pts
    x0, yc = ana["x0"], ana["contact_height"]
    al, ar = np.array([xc - x0, yc]), np.array([xc + x0, yc])
    prof = np.stack([ana["x"] + xc, ana["y"]], 1)
    far = pts[project_on_curve(pts, curve)["distance"] > 1.5 * dx] if len(pts) else pts
    seg_d = distance_to_polyline(far, prof)
    out.update(x0_mm=x0 * 1e3, analytic_apex_mm=ana["apex_height"] * 1e3,
               contact_err_left_dx=float(np.linalg.norm(pl - al) / dx),
               contact_err_right_dx=float(np.linalg.norm(pr - ar) / dx),
               angle_err_left_deg=float(m["left_deg"] - scene.theta_eq_deg),
               angle_err_right_deg=float(m["right_deg"] - scene.theta_eq_deg),
               apex_err_dx=float((out["apex_height_mm"] * 1e-3 - ana["apex_height"]) / dx),
               profile_rms_dx=float(np.sqrt(np.mean(seg_d ** 2)) / dx) if len(seg_d) else float("nan"))
    ok = (max(out["contact_err_left_dx"], out["contact_err_right_dx"]) <= TARGET_CONTACT_DX
          and max(abs(out["angle_err_left_deg"]), abs(out["angle_err_right_deg"])) <= TARGET_ANGLE_DEG)
    if scene.lump_offset_x != 0:
        ok = ok and abs(out["centre_offset_dx"]) <= TARGET_CENTRE_DX
    out["targets_met"] = bool(ok)
    # the near-line interface against the analytic profile (module docstring, "near line")
    rel = profile_relative(pts, prof, dx, curve)
    (dl, al, _), (dr, ar, _) = rel
    kap = [convex_curvature(scene, xc + s * x0) for s in (-1, 1)]
    model = near_line_theta(scene.theta_eq_deg, rel, kap, dx)
    out.update(rotation_left_deg=dl, rotation_right_deg=dr, line_offset_left_dx=al, line_offset_right_dx=ar,
               theta_model_left_deg=float(model[0]), theta_model_right_deg=float(model[1]),
               wall_turn_deg_per_dx=float(np.degrees(max(kap, key=abs) * dx)))
    # the same model on the interface points of contact.measure (pairs < 1.5 dx, the lattice's axis and diagonal
    # neighbours whatever h is): at the crest the two point sets differ by up to 0.2 dx in offset, 3-4 deg there
    pq = find_pairs(positions[fl], 1.5 * dx)
    pts_dx = interface_points(positions[fl], phase[fl], pq.i, pq.j, dx)
    rel2 = profile_relative(pts_dx, prof, dx, curve)
    model2 = near_line_theta(scene.theta_eq_deg, rel2, kap, dx)
    out.update(theta_model_dx_left_deg=model2[0], theta_model_dx_right_deg=model2[1],
               line_offset_dx_left_dx=rel2[0][1], line_offset_dx_right_dx=rel2[1][1])
    # the fixed-curvature reading of D22 (the drop's own curvature, no analytic profile) and its wall crossings
    arc = measure_contact_angles_curved(positions, phase, curve, h, dx, curvature_band=curvature_band(scene))
    ql, qr = np.array(arc["p_left"]), np.array(arc["p_right"])
    out.update(theta_arc_left_deg=arc["left_deg"], theta_arc_right_deg=arc["right_deg"],
               contact_err_arc_left_dx=float(np.linalg.norm(ql - np.array([xc - x0, yc])) / dx),
               contact_err_arc_right_dx=float(np.linalg.norm(qr - np.array([xc + x0, yc])) / dx),
               centre_offset_arc_dx=float((0.5 * (ql[0] + qr[0]) - xc) / dx))
    return out, prof, pts


class History:
    """Observer for refsph.run.run: every 1/samples of the run a row of out/history.csv (t, kinetic energy,
    local angles L/R against the local tangent, contact-point x L/R, liquid max |u|, steps, wall s), one row
    per contact point of out/adjust.csv (`_adjust_rows`) and the state in out/state.npz (written to a
    temporary file, then renamed), so a stopped run leaves all three; with keep_states also
    out/states/state_<t in ms>.npz (with the fluid's velocities and ids, for `creep.py`)."""

    def __init__(self, out, scene, t_end, steps, samples, append=False, keep_states=False):
        self.out, self.scene, self.keep_states = Path(out), scene, keep_states
        self.t_end = scene.t_end if t_end is None and steps is None else t_end
        self.steps, self.samples, self.next = steps, samples, 0.0
        self.t0 = None
        (self.out / "scene.json").write_text(json.dumps(scene.to_dict(), indent=1))
        self.wall0 = 0.0
        if append and (self.out / "history.csv").exists():     # a resumed run continues its history
            rows = (self.out / "history.csv").read_text().splitlines()
            if len(rows) > 1:
                self.wall0 = float(rows[-1].split(",")[-1])     # wall clock so far, continued
            return
        (self.out / "history.csv").write_text("t_s,kinetic_energy_J_per_m,theta_left_deg,theta_right_deg,"
                                              "x_left_m,x_right_m,umax_liquid_m_per_s,steps,wall_s\n")
        (self.out / "adjust.csv").write_text("t_s,side,x_wall_m,y_wall_m,theta_measured_deg,force_N_per_m,"
                                             "integral\n")

    def __call__(self, sim):
        import time
        self.t0 = self.t0 or time.perf_counter()
        now = sim.step_count / self.steps if self.steps else sim.time / self.t_end
        if now < self.next:
            return
        self.next = (np.floor(now * self.samples) + 1.0) / self.samples   # a resumed run: no catch-up rows
        ph = sim.fluid_props["phase"]
        m = measure_contact_angles_curved(sim.x, ph, sim.walls.curve, self.scene.h, self.scene.dx)
        ke = sim.kinetic_energy()
        umax = float(np.linalg.norm(sim.u[ph == LIQUID], axis=1).max())
        row = (sim.time, ke["liquid"] + ke["gas"], m["left_deg"], m["right_deg"], m["p_left"][0], m["p_right"][0],
               umax, sim.step_count, self.wall0 + time.perf_counter() - self.t0)
        with open(self.out / "history.csv", "a") as f:
            f.write(",".join(f"{v:.8g}" for v in row) + "\n")
        self._adjust_rows(sim)
        pos = np.concatenate([sim.x, sim.wall_x])
        phase = np.concatenate([ph, np.full(len(sim.wall_x), WALL, ph.dtype)])
        colour = np.concatenate([np.full(len(sim.x), -1, np.int8), np.asarray(sim.wall_colour, np.int8)])
        tmp = self.out / "state.tmp.npz"
        np.savez(tmp, positions=pos, phase=phase, colour=colour, time=sim.time)
        tmp.replace(self.out / "state.npz")
        if self.keep_states:                  # every sample's state kept as well (a diagnosis of slow drifts)
            (self.out / "states").mkdir(exist_ok=True)
            np.savez(self.out / "states" / f"state_{sim.time * 1e3:08.4f}ms.npz", positions=pos, phase=phase,
                     colour=colour, time=sim.time, velocities=sim.u, ids=sim.fluid_props["ids"])

    def _adjust_rows(self, sim):
        """One row per contact point to out/adjust.csv: p', the measured angle the measured-angle force used
        (D20), that force F (N/m) and the integral I of D21 (nan where the contact model does not use them)."""
        ev = getattr(sim, "last_eval", None)
        adj = ev.out.get("adjusting_force", {}) if ev is not None else {}
        th = adj.get("theta_measured")
        fo = adj.get("young_force")
        integral = getattr(sim, "young_integral", None)
        rows = []
        for k, c in enumerate(sim.contacts or []):
            pick = lambda a: float(a[k]) if a is not None and len(a) == len(sim.contacts) else float("nan")
            rows.append(",".join(f"{v:.8g}" for v in (sim.time, c.side, c.p_wall[0], c.p_wall[1], pick(th),
                                                       pick(fo), pick(integral))))
        if rows and (self.out / "adjust.csv").exists():
            with open(self.out / "adjust.csv", "a") as f:
                f.write("\n".join(rows) + "\n")


def plot(path, scene, positions, phase, prof, wall_positions, wall_colour, res):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    dx, xc = scene.dx, 0.5 * scene.box_x
    fig, ax = plt.subplots(figsize=(9, 4.5))
    liq, gas = phase == LIQUID, phase == GAS
    ax.scatter(positions[gas, 0] * 1e3, positions[gas, 1] * 1e3, s=0.5, c="0.8", lw=0)
    ax.scatter(positions[liq, 0] * 1e3, positions[liq, 1] * 1e3, s=2, c="tab:blue", lw=0, label="liquid")
    if wall_positions is not None:
        wl = wall_colour == LIQUID
        ax.scatter(wall_positions[wl, 0] * 1e3, wall_positions[wl, 1] * 1e3, s=2, c="tab:cyan", lw=0,
                   label="liquid-typed dummies")
        ax.scatter(wall_positions[~wl, 0] * 1e3, wall_positions[~wl, 1] * 1e3, s=2, c="tab:red", lw=0,
                   label="gas-typed dummies")
    xs = np.linspace(0, scene.box_x, 2000)
    w = groove_walls(scene).curve.function
    ax.plot(xs * 1e3, w(xs) * 1e3, "k-", lw=0.8, label="wall")
    if prof is not None:
        ax.plot(prof[:, 0] * 1e3, prof[:, 1] * 1e3, "m-", lw=1.2, label="analytic (Young-Laplace)")
    for key in ("p_left", "p_right"):
        if np.all(np.isfinite(res[key])):
            ax.plot(res[key][0] * 1e3, res[key][1] * 1e3, "k*", ms=8)
    half = 0.6 * scene.groove_wavelength + 3 * dx
    ax.set_xlim((xc - half) * 1e3, (xc + half) * 1e3)
    ax.set_ylim(-0.4, min(scene.box_y, 2.2 * scene.groove_amplitude + 3e-3) * 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    arc = (f"; D22 reading {res['theta_arc_left_deg']:.1f} / {res['theta_arc_right_deg']:.1f}"
           if "theta_arc_left_deg" in res else "")
    ax.set_title(f"{res['case']}, t = {res.get('time', float('nan')):.3f} s: free fit {res['theta_left_deg']:.1f} / "
                 f"{res['theta_right_deg']:.1f}{arc} deg (target {scene.theta_eq_deg:g})", fontsize=8)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def table_row(r, t):
    f = lambda k, fmt="{:.2f}": fmt.format(r[k]) if k in r and r[k] is not None and np.isfinite(r[k]) else "-"
    return (f"| {r['case']} | {t:.4f} | {f('area_mm2', '{:.3f}')} | {f('x0_mm', '{:.3f}')} | "
            f"{f('contact_err_left_dx')} / {f('contact_err_right_dx')} | {f('theta_left_deg', '{:.1f}')} / "
            f"{f('theta_right_deg', '{:.1f}')} | {f('apex_err_dx')} | {f('profile_rms_dx')} | "
            f"{f('centre_offset_dx')} | {'yes' if r.get('targets_met') else 'no'} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="groove case TOML or built-in scene name")
    ap.add_argument("--t-end", type=float, help="run the case for this physical time (s)")
    ap.add_argument("--steps", type=int, help="or for this many steps")
    ap.add_argument("--state", help="compare an existing state.npz instead of running")
    ap.add_argument("--resume", metavar="CHECKPOINT",
                    help="continue the run saved in CHECKPOINT (e.g. OUT/checkpoint.npz) to --t-end, appending to "
                         "OUT/history.csv (the scene is the checkpoint's; --set is not allowed)")
    ap.add_argument("--out", help="output folder (default logs/groove/<case name>)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override a scene field (as refsph run --set; give the same with --state)")
    ap.add_argument("--samples", type=int, default=200,
                    help="history rows over the run: <out>/history.csv and a <out>/state.npz snapshot each")
    ap.add_argument("--keep-states", action="store_true",
                    help="also keep every sample's state as <out>/states/state_<t in ms>.npz (with the fluid's "
                         "velocities and ids)")
    a = ap.parse_args(argv)
    if a.resume and (a.set or a.state):
        ap.error("--resume continues the checkpoint's own scene: give neither --set nor --state")
    if a.resume:
        from refsph.checkpoint import load_checkpoint
        scene = load_checkpoint(a.resume)[0].scene
    else:
        scene = apply_overrides(load_scene(a.scene), a.set)
    if scene.kind != "groove":
        ap.error(f"scene {a.scene!r} is kind {scene.kind!r}, not 'groove'")
    out = Path(a.out) if a.out else ROOT / "logs" / "groove" / scene.name
    out.mkdir(parents=True, exist_ok=True)
    if a.state:
        st = np.load(a.state)
        ph, pos = st["phase"], st["positions"]
        fl = ph != WALL
        positions, phase, wpos, wcol = pos[fl], ph[fl], pos[~fl], st["colour"][~fl]
        t, status = float(st["time"]), "from " + a.state
    else:
        from refsph.run import run
        hist = History(out, scene, a.t_end, a.steps, a.samples, append=bool(a.resume), keep_states=a.keep_states)
        res = run(scene, out, t_end=a.t_end, steps=a.steps, record=False, progress=True, observers=(hist,),
                  resume=a.resume)
        sim = res["simulation"]
        positions, phase, wpos, wcol = sim.x, sim.fluid_props["phase"], sim.wall_x, sim.wall_colour
        t, status = sim.time, res["status"]
    r, prof, _ = compare(scene, positions, phase)
    r.update(time=t, status=status)
    (out / "groove_compare.json").write_text(json.dumps(r, indent=1, default=float))
    plot(out / "groove_compare.png", scene, positions, phase, prof, wpos, wcol, r)
    print("| case | t (s) | area mm^2 | analytic x0 mm | contact err L/R (dx) | theta L/R (deg) | apex err (dx) "
          "| profile RMS (dx) | centre (dx) | targets |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print(table_row(r, t))
    print(f"wrote {out}/groove_compare.json, groove_compare.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
