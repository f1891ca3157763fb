"""`refsph plot RUN_DIR`: a picture of a run (PNG and SVG, matplotlib with the Agg backend).

Top: the final particles (state.npz) in the recording's three colours (gas, liquid, wall dummies) over the
Young-Laplace drop (`refsph.analytic`) of the run's liquid area (N_liquid dx^2, the scene's rho_l, sigma
and g, as the Young angle of `refsph.contact.measure.young_angle`) at theta_eq and at the measured angle
(summary.json's contact_angle_deg, the Young angle; else the mean of the local fits), placed at the liquid's
mean x on the floor (the groove scene: in the groove), with the run's contact points and those of both
reference drops.  Bottom: kinetic energy and the measured contact angles
against time from the run's recording (run.rrd and, after --resume, run-from-step-*.rrd; without a
recording the panels say so).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import GAS, LIQUID, WALL


class PlotError(ValueError):
    """A run folder that cannot be plotted (one-line message)."""


def _colour(cls):
    from .recording import CLASSES
    return tuple(c / 255 for c in dict((k, rgb) for k, _, rgb in CLASSES)[cls])


def load_run(run_dir) -> dict:
    """summary.json, state.npz and the recording(s) of a run folder; PlotError if they are missing."""
    d = Path(run_dir)
    if not d.exists():
        raise PlotError(f"{run_dir}: no such directory")
    if not d.is_dir():
        raise PlotError(f"{run_dir}: not a directory (give the folder refsph run wrote)")
    for name in ("summary.json", "state.npz"):
        if not (d / name).is_file():
            raise PlotError(f"{run_dir}: no {name} (not a folder written by refsph run, or the run did not finish)")
    try:
        summary = json.loads((d / "summary.json").read_text())
        scene = summary["scene"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise PlotError(f"{d / 'summary.json'}: unreadable ({type(e).__name__}: {e})") from None
    try:
        with np.load(d / "state.npz") as z:
            state = {k: z[k] for k in z.files}
        state["positions"], state["phase"]
    except (OSError, ValueError, KeyError) as e:
        raise PlotError(f"{d / 'state.npz'}: unreadable ({type(e).__name__}: {e})") from None
    rrds = sorted(d.glob("run-from-step-*.rrd"), key=lambda p: int(p.stem.rsplit("-", 1)[1]))
    if (d / "run.rrd").is_file():
        rrds.insert(0, d / "run.rrd")
    return dict(dir=d, summary=summary, scene=scene, state=state, recordings=rrds)


def history(recordings) -> dict:
    """Per-step scalars of the recordings: {entity: (sim times, values)} for /scalars/**, later files
    overriding earlier ones at the same step; {} if none is readable."""
    from .replay import RecordingError, _rows, open_reader
    by = {}
    for path in recordings:
        try:
            reader = open_reader(path)
            chunks = reader.store().stream().filter(content="/scalars/**", is_static=False).to_chunks()
        except (RecordingError, RuntimeError, ValueError, OSError):
            continue
        for c in chunks:
            rb = c.to_record_batch()
            if "Scalars:scalars" not in rb.schema.names or "step" not in rb.schema.names:
                continue
            steps = rb.column("step").to_numpy(zero_copy_only=False)
            vals = _rows(rb.column("Scalars:scalars"))
            tgt = by.setdefault(str(c.entity_path), {})
            for k, v in zip(steps, vals):
                if v is not None and len(v):
                    tgt[int(k)] = float(v[0])
    times = by.get("/scalars/time", {})
    out = {}
    for ent, rows in by.items():
        ks = sorted(k for k in rows if k in times)
        if ks:
            out[ent] = (np.array([times[k] for k in ks]), np.array([rows[k] for k in ks]))
    return out


def _finite(v):
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v) and 0.0 < v < 180.0


def local_angles(summary: dict):
    """(left, right) local-fit angles of a summary (None where absent)."""
    out = []
    for side in ("left", "right"):
        v = summary.get(f"contact_angle_local_{side}_deg", summary.get(f"contact_angle_{side}_deg"))
        out.append(float(v) if _finite(v) else None)
    return tuple(out)


def measured_angle(summary: dict):
    """(angle in deg, what it is) of a run: the Young angle, else the mean of the local fits; (None, '')."""
    if _finite(summary.get("contact_angle_deg")):
        return float(summary["contact_angle_deg"]), "Young angle"
    loc = [v for v in local_angles(summary) if v is not None]
    if loc:
        return float(np.mean(loc)), "local fits"
    return None, ""


def reference_drops(run: dict) -> dict:
    """Young-Laplace drops of the run's liquid area at theta_eq and at the measured angle, in the run's
    coordinates: {label: dict(x, y, contacts=[(x, y), (x, y)])}; {} for scenes without a floor."""
    from . import analytic
    sc, st, sm = run["scene"], run["state"], run["summary"]
    if sc.get("kind") not in ("sessile", "groove") or not sc.get("box_x"):
        return {}
    dx = sc["box_x"] / sc["nx"]
    ph, x = st["phase"], st["positions"]
    liq = ph == LIQUID
    if not liq.any():
        return {}
    area = float(liq.sum()) * dx * dx
    rho, g, sigma = sc["rho_l"], sc["gravity"], sc["sigma"]
    angles = {f"Young-Laplace, theta_eq = {sc['theta_eq_deg']:g} deg": sc["theta_eq_deg"]}
    th, how = measured_angle(sm)
    if th is not None:
        angles[f"Young-Laplace, measured {th:.1f} deg ({how})"] = th
    out = {}
    for label, th in angles.items():
        try:
            if sc["kind"] == "groove":
                b, L = sc["groove_amplitude"], sc["groove_wavelength"]
                ref = analytic.groove_drop(area, th, sigma, rho, g, b, L)
                xc, y0 = 0.5 * sc["box_x"], 0.0
            else:
                ref = analytic.sessile_drop(area, th, sigma, rho, g) if g > 0 else analytic.circular_cap(area, th)
                xc, y0 = float(x[liq, 0].mean()), 0.0
        except (ValueError, RuntimeError):                 # the area does not fit (groove) or no solution
            continue
        rx, ry = np.asarray(ref["x"]) + xc, np.asarray(ref["y"]) + y0
        out[label] = dict(x=rx, y=ry, contacts=[(rx[0], ry[0]), (rx[-1], ry[-1])], theta=th)
    return out


def plot_run(run_dir, out=None) -> list[Path]:
    """Write OUT.png and OUT.svg (default RUN_DIR/plot); returns the paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    run = load_run(run_dir)
    sc, st, sm = run["scene"], run["state"], run["summary"]
    x, ph = st["positions"], st["phase"]
    dx = sc["box_x"] / sc["nx"] if sc.get("box_x") and sc.get("nx") else None
    hist = history(run["recordings"])
    refs = reference_drops(run)

    fig = plt.figure(figsize=(10, 6.8))
    gs = fig.add_gridspec(2, 2, height_ratios=[1.3, 1.0], hspace=0.35, wspace=0.27)
    ax = fig.add_subplot(gs[0, :])
    mm = 1e3
    from matplotlib.collections import EllipseCollection
    from matplotlib.lines import Line2D
    d = 0.8 * (dx if dx is not None else float(np.ptp(x[:, 0])) / 100) * mm       # disks 0.8 dx across
    handles = []
    for cls, name in ((WALL, "wall dummy"), (GAS, "gas"), (LIQUID, "liquid")):
        m = ph == cls
        if m.any():
            ax.add_collection(EllipseCollection(d, d, 0.0, units="xy", offsets=x[m] * mm, offset_transform=ax.transData,
                                                facecolors=_colour(cls), edgecolors="none", zorder=1))
            handles.append(Line2D([], [], ls="none", marker="o", ms=7, mfc=_colour(cls), mec="none", label=name))
    lo, hi = x.min(axis=0) * mm - d, x.max(axis=0) * mm + d
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    styles = [dict(color="black", ls="-"), dict(color="#d62728", ls="--")]
    for (label, r), sty in zip(refs.items(), styles):
        ax.plot(r["x"] * mm, r["y"] * mm, lw=1.6, label=label, zorder=3, **sty)
        cx, cy = np.array(r["contacts"]).T
        ax.plot(cx * mm, cy * mm, "o", mfc="none", mec=sty["color"], ms=8, mew=1.4, zorder=4)
    cps = [c["p_wall"] for c in sm.get("contact_points", []) or []]
    if cps:
        P = np.array(cps, float)
        ax.plot(P[:, 0] * mm, P[:, 1] * mm, "x", color="#2ca02c", ms=9, mew=2.2, zorder=5,
                label="contact points of the run")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    th, how = measured_angle(sm)
    loc = ", ".join("-" if v is None else f"{v:.1f}" for v in local_angles(sm))
    ax.set_title(f"{sc.get('name', '?')}: {sm.get('status', '?')} at t = {float(st['time']):.4f} s "
                 f"(step {int(st['step'])}); theta_eq {sc.get('theta_eq_deg', math.nan):g} deg, "
                 + (f"{how} {th:.1f} deg, " if th is not None else "") + f"local fits left, right {loc} deg",
                 fontsize=9)
    h2, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + h2, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9)

    ke_ax, th_ax = fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[1, 1])
    kl, kg = hist.get("/scalars/kinetic_energy/liquid"), hist.get("/scalars/kinetic_energy/gas")
    if kl is not None:
        ke_ax.plot(kl[0], kl[1] + (kg[1] if kg is not None and len(kg[1]) == len(kl[1]) else 0.0), lw=1,
                   color="black", label="total")
        ke_ax.plot(kl[0], kl[1], lw=0.8, color=_colour(LIQUID), label="liquid")
        if kg is not None:
            ke_ax.plot(kg[0], kg[1], lw=0.8, color=_colour(GAS), label="gas")
        ke_ax.set_yscale("log")
        ke_ax.legend(fontsize=7)
    else:
        _no_history(ke_ax, run)
    ke_ax.set_xlabel("t (s)")
    ke_ax.set_ylabel("kinetic energy (J/m)")
    any_angle = False
    for side, sty in (("left", "-"), ("right", "--")):
        h = hist.get(f"/scalars/contact_angle/{side}")
        if h is not None and np.isfinite(h[1]).any():
            th_ax.plot(h[0], h[1], sty, lw=1, label=f"local fit, {side} (recorded)")
            any_angle = True
    if any_angle:
        th_ax.axhline(sc.get("theta_eq_deg", math.nan), color="black", lw=0.8, ls=":", label="theta_eq")
        th_ax.legend(fontsize=7)
    elif kl is None:
        _no_history(th_ax, run)
    else:
        th_ax.text(0.5, 0.5, "no contact angles in the recording", ha="center", va="center",
                   transform=th_ax.transAxes, fontsize=8)
    th_ax.set_xlabel("t (s)")
    th_ax.set_ylabel("contact angle (deg)")
    base = Path(out) if out is not None else run["dir"] / "plot"
    base.parent.mkdir(parents=True, exist_ok=True)
    paths = [base.with_suffix(".png"), base.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=110, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def _no_history(ax, run):
    ax.text(0.5, 0.5, f"no recording in {run['dir'].name}/ (run with a recording for the history)",
            ha="center", va="center", transform=ax.transAxes, fontsize=8)


def command(a) -> int:
    """CLI entry (argparse namespace from refsph.cli: run_dir, out)."""
    import sys
    try:
        paths = plot_run(a.run_dir, a.out)
    except PlotError as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(map(str, paths)))
    return 0
