"""The measured-angle force's angle readings at saved checkpoints of a flat-floor run (D20's free local fit and
D22's fit with the curvature of the 1.5-12 dx arc), with the contact points p', the integral I of D21 and the
offset of D30's typed lines, the curvature at the drop's foot in excess of hydrostatics, and the shape angles
(the cap angle from the top particle and from the interface's apex, and the circle fit).

A long run's history (`sessile.py --tag`) samples the shape angles and the free local fit of
`contact.measure`; it does not hold the reading the force itself used.  Each checkpoint does: restoring it
re-evaluates the state the run evaluated last, so the readings here are the run's own (bit for bit), and the
other sensor's reading is computed from the same interface points.  Copies of the checkpoint taken as the run
goes (one file per save) give its history.

    python -m verification.notebook.sessile.readings CKPT.npz [CKPT.npz ...] [--from T] [--csv OUT.csv]

Prints one row per checkpoint (sorted by time) and, over the checkpoints at t >= T, the range of each reading
and its last - first change (deg), how far each p' moved (dx), how far the drop's top moved (dx) and the range of
the liquid's volume (sum m/rho) over N dx^2.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np



def readings(sim):
    """dict(t, fit (L, R), arc (L, R), p_x (L, R) in m, integral (L, R), volume_ratio, top) of a restored
    flat-floor simulation with two contact points (one drop); L is the contact point with side -1.  Both readings
    use the interface points of the run's last evaluation (`Simulation.young_interface_points`, the force's own).
    volume_ratio: the liquid's volume sum m/rho over its N dx^2; top: its highest particle above the wall (m);
    shape: the shape angles (cap from the top particle, cap from the interface's apex, circle fit; deg)."""
    from refsph import LIQUID
    from refsph.contact.virtual_interface import contact_angles_at
    s = sim.scene
    pts = sim.young_interface_points(sim.last_eval)
    band = (s.young_band, s.young_band + 4.5)
    y0 = sim.walls.fluid_region[2]
    fit = contact_angles_at(pts, sim.contacts, y0, sim.dx, band=band)
    arc = contact_angles_at(pts, sim.contacts, y0, sim.dx, band=band, curvature_band=s.young_curvature_band)
    order = sorted(range(len(sim.contacts)), key=lambda k: sim.contacts[k].side)      # side -1 (left) first
    if len(order) != 2:
        raise ValueError(f"expected 2 contact points (one drop on a flat floor), found {len(order)}")
    integral = np.asarray(getattr(sim, "young_integral", []), dtype=np.float64)
    pick = lambda a: tuple(float(a[k]) for k in order)
    liq = sim.fluid_props["phase"] == LIQUID
    volume = float(np.sum(sim.fluid_props["mass"][liq] / sim.last_eval.density[:sim.nf][liq]))
    from verification.sessile.sessile import interface_cap_angle, shape_angles
    cap_top, circle = shape_angles(sim)
    return dict(t=float(sim.time), fit=pick(fit), arc=pick(arc), play=play_offsets(sim, order),
                shape=(cap_top, interface_cap_angle(sim), circle),
                p_x=tuple(float(sim.contacts[k].p_wall[0]) for k in order),
                integral=pick(integral) if len(integral) == len(sim.contacts) else (np.nan, np.nan),
                volume_ratio=volume / (np.count_nonzero(liq) * sim.dx ** 2),
                top=float(sim.x[liq, 1].max() - y0), foot_excess=foot_curvature_excess(sim, sim.last_eval))


def liquid_interface(sim, ev):
    """The liquid's interface particles at evaluation ev, as the foot excess and `power.py --where` weigh them:
    (height above the wall (m), mask of the liquid fluid particles that carry a normal, |gradC| (their weights),
    curvature (Eq. 13 with D8)), each over the fluid particles."""
    from refsph import LIQUID
    nf = sim.nf
    sel = (sim.fluid_props["phase"] == LIQUID) & ev.has_normal[:nf]
    return (ev.extra["x"][:nf, 1] - sim.walls.fluid_region[2], sel, np.hypot(ev.grad_c[:nf, 0], ev.grad_c[:nf, 1]),
            ev.curvature[:nf])


def foot_curvature_excess(sim, ev, foot=3.0):
    """The curvature (Eq. 13 with D8) of the liquid's interface particles at the foot of the drop, within `foot` dx
    of the wall, in excess of hydrostatics (1/m): kappa_foot - kappa_up - (rho_l - rho_g) |g| (y_up - y_foot) /
    sigma, with |gradC|-weighted means over the foot and over the upper half of the drop (from max(foot, top/2)
    to the top; y the weighted mean heights).  0 for a drop at rest whose interface obeys Young-Laplace
    (sigma kappa = the pressure jump, which grows downwards by (rho_l - rho_g) |g| per metre); a kink at the foot
    shows as a positive excess."""
    from refsph import LIQUID
    s = sim.scene
    y, sel, w, kap = liquid_interface(sim, ev)
    top = float(y[sim.fluid_props["phase"] == LIQUID].max())
    lo = y < foot * sim.dx
    up = y >= max(foot * sim.dx, 0.5 * top)
    if not (np.any(sel & lo) and np.any(sel & up)):
        return np.nan
    mean = lambda a, m: float(np.sum(a[sel & m] * w[sel & m]) / np.sum(w[sel & m]))
    g = 0.0 if sim.gravity_vec is None else float(np.linalg.norm(sim.gravity_vec))
    return (mean(kap, lo) - mean(kap, up) - (s.rho_l - s.rho_g) * g * (mean(y, up) - mean(y, lo)) / s.sigma)


def play_offsets(sim, order):
    """D30: per side (order as `readings`), how far the typed line's wall point lies from the paper's line through
    p (D14), along tau_w (m); +-typing_play dx: dragged, inside: held.  (nan, nan) without the play."""
    from refsph.contact.virtual_interface import anchor_through_p
    s, lines = sim.scene, getattr(sim, "contact_lines", None) or []
    if s.typing_play <= 0 or len(lines) != len(sim.contacts):
        return (np.nan, np.nan)
    theta_in = s.theta_eq_deg + s.delta_theta_deg
    raw = [anchor_through_p(c, theta_in) for c in sim.contacts]
    off = [float(np.dot(lines[k].p_wall - raw[k].p_wall, sim.contacts[k].tangent)) for k in range(len(raw))]
    return tuple(off[k] for k in order)


def summary(rows, t_from):
    """Over rows with t >= t_from: for each reading (fit, arc) and side and each shape angle, (range, last -
    first) in deg, and the largest |p' - p'_first| (m) per side."""
    w = [r for r in rows if r["t"] >= t_from]
    out = {}
    for key in ("fit", "arc"):
        for s, side in enumerate("LR"):
            v = np.array([r[key][s] for r in w])
            out[f"{key} {side}"] = (float(np.nanmax(v) - np.nanmin(v)), float(v[-1] - v[0]))
    for k, name in enumerate(("cap (top particle)", "cap (interface apex)", "circle")):
        v = np.array([r["shape"][k] for r in w])
        out[name] = (float(np.nanmax(v) - np.nanmin(v)), float(v[-1] - v[0]))
    for s, side in enumerate("LR"):
        p = np.array([r["p_x"][s] for r in w])
        out[f"p' {side}"] = float(np.max(np.abs(p - p[0])))
    return out, len(w)


def main(argv=None):
    from refsph.checkpoint import load_checkpoint
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoints", nargs="+")
    p.add_argument("--from", dest="t_from", type=float, default=0.0, help="summary over t >= T (s)")
    p.add_argument("--csv", help="also write the rows to this CSV")
    a = p.parse_args(argv)
    rows = []
    for f in a.checkpoints:
        sim, _ = load_checkpoint(f)
        rows.append(readings(sim))
        dx = sim.dx
    rows.sort(key=lambda r: r["t"])
    sc = sim.scene
    if sc.adjust_variant == "young":
        print(f"sensor of the run's force: {sc.young_sensor} (young_integral_time {sc.young_integral_time:g} s)")
    else:                                   # the readings are then diagnostics only: the force reads no angle
        print(f"the run's force: adjust_variant {sc.adjust_variant!r}, which reads no angle (readings diagnostic)")
    print("| t (s) | fit L / R (deg) | arc (D22) L / R (deg) | p' x L / R (dx from the first) | I L / R | "
          "liquid volume / (N dx^2) | top (dx) | play offset L / R (dx, D30) | foot curvature excess (1/m) | "
          "cap: top particle / interface apex, circle (deg) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    x0 = rows[0]["p_x"]
    for r in rows:
        print(f"| {r['t']:.4f} | {r['fit'][0]:.2f} / {r['fit'][1]:.2f} | {r['arc'][0]:.2f} / {r['arc'][1]:.2f} | "
              f"{(r['p_x'][0] - x0[0]) / dx:+.2f} / {(r['p_x'][1] - x0[1]) / dx:+.2f} | "
              f"{r['integral'][0]:.4f} / {r['integral'][1]:.4f} | {r['volume_ratio']:.6f} | {r['top'] / dx:.3f} | "
              f"{r['play'][0] / dx:+.3f} / {r['play'][1] / dx:+.3f} | {r['foot_excess']:+.1f} | "
              f"{r['shape'][0]:.2f} / {r['shape'][1]:.2f}, {r['shape'][2]:.2f} |")
    s, n = summary(rows, a.t_from)
    moved = [s[k] / dx for k in ("p' L", "p' R")]
    print(f"\nover the {n} checkpoints at t >= {a.t_from:g} s: range / last - first (deg): " +
          ", ".join(f"{k} {v[0]:.2f} / {v[1]:+.2f}" for k, v in s.items() if not k.startswith("p'")) +
          f"; largest p' move L / R {moved[0]:.2f} / {moved[1]:.2f} dx")
    w = [r for r in rows if r["t"] >= a.t_from]
    vr = [r["volume_ratio"] for r in w]
    print(f"top of the drop, last - first: {(w[-1]['top'] - w[0]['top']) / dx:+.3f} dx; liquid volume / (N dx^2) "
          f"{min(vr):.6f}-{max(vr):.6f}")
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("t_s,fit_left_deg,fit_right_deg,arc_left_deg,arc_right_deg,p_left_x_m,p_right_x_m,"
                    "integral_left,integral_right,play_left_m,play_right_m,foot_curvature_excess_per_m,"
                    "theta_cap_deg,theta_cap_interface_deg,theta_circle_deg\n")
            for r in rows:
                f.write(",".join(f"{v:.8g}" for v in (r["t"], *r["fit"], *r["arc"], *r["p_x"], *r["integral"],
                                                      *r["play"], r["foot_excess"], *r["shape"])) + "\n")


if __name__ == "__main__":
    sys.exit(main())
