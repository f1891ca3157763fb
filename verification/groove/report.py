"""Groove runs (paper section 4.3, Figs. 19-22): the comparison table, the history plot and the drift against
the committed reference results.

Reads run folders written by `groove.py` (history.csv, state.npz, and scene.json or summary.json for the
scene), compares each final state with the analytic groove drop (`groove.compare`) and adds from the history:

  t_eq            first time from which the kinetic energy stays below 1e-3 of its peak and both contact
                  points stay within 0.5 dx over the next 5 ms ("-": not reached)
  theta L / R     mean of the local angles (against the local wall tangent) over the last 20% of the run
                  (single frames swing by several degrees: their min-max is given), and its error against
                  theta_eq
  contact err     distance of the final contact points from the analytic ones, in dx

Targets (issue): contact points within 1.5 dx, local angle within 3 deg, off-centre lump centred within 1 dx.
The first table judges the angle by the free local fit ("targets (fit)"); that reading's noise
(+-4.8 deg on the exact crest profile with 0.05 dx of noise) exceeds the 3 deg it should decide. The second table
("Near the line") judges it by the two well-conditioned readings, which must both be within 3 deg:

  theta model     the near-line model of the final state (the interface against the analytic profile rotated
                  by d and shifted by a, `groove.profile_relative`), on the profile's interface points (pairs
                  < 1.5 h) and on those of contact.measure (pairs < 1.5 dx); the second is judged
  arc (D22)       the fixed-curvature reading (contact.adjust.sensor = 'arc'; the drop's own curvature, no analytic
                  profile), averaged over the kept states of the last 20% (groove.py --keep-states), else the
                  final state's; its wall crossings give the contact errors and the centre judged there

    python -m verification.groove.report logs/verification/groove/x0_1p5 ... [--png FILE] [--json FILE]

Each row is followed by its drift from the committed result of the same case in reference.json (contact
error, angle, profile RMS, centre); --json writes these runs' rows in that file's form, the input of
`python -m verification.groove.compare`.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import WALL  # noqa: E402
from refsph.method import Eq21, MeasuredAngleForce  # noqa: E402
from refsph.scene import Scene  # noqa: E402
from refsph.rest import equilibrium_time as rest_time  # noqa: E402
from verification.methods import scene_from_dict  # noqa: E402
from verification.reference import write_rows  # noqa: E402
from verification.groove.groove import (TARGET_ANGLE_DEG, TARGET_CENTRE_DX, TARGET_CONTACT_DX, compare,  # noqa: E402
                                       curvature_band)

DRIFT_KEYS = ("contact_err_left_dx", "contact_err_right_dx", "theta_left_mean_deg", "theta_right_mean_deg",
              "profile_rms_dx", "centre_offset_dx", "theta_model_left_deg", "theta_model_right_deg",
              "theta_arc_left_mean_deg", "theta_arc_right_mean_deg", "theta_model_dx_left_deg",
              "theta_model_dx_right_deg", "contact_err_arc_left_dx", "contact_err_arc_right_dx", "centre_offset_arc_dx")


def load_scene(folder: Path) -> Scene:
    for name in ("scene.json", "summary.json"):
        f = folder / name
        if f.exists():
            d = json.loads(f.read_text())
            return scene_from_dict(d["scene"] if name == "summary.json" else d)     # either scene form
    raise FileNotFoundError(f"{folder}: no scene.json or summary.json")


def equilibrium_time(h, dx, ke_frac=1e-3, dmove=0.5, window=5e-3):
    """t_eq of the module docstring from history columns t, KE, x_left, x_right; None if not reached."""
    return rest_time(h[:, 0], h[:, 1], (h[:, 4], h[:, 5]), (dmove * dx, dmove * dx), ke_frac, window,
                     allow_nan=False)


def method_fields(scene: Scene) -> dict:
    """The contact-model settings of a run that its reference key and table row name: adjust ('eq21',
    'measured-angle' or 'none': no adjusting force, as Eq. 21 with delta = 0), delta (Eq. 21's, in sigma),
    integral_time, integral_deadband, sensor (measured-angle force), anchor, delta_theta_deg."""
    c = scene.method.contact
    a = c.adjust if c is not None else None
    d = dict(adjust="none" if a is None or (isinstance(a, Eq21) and a.delta == 0) else a.kind,
             delta=a.delta if isinstance(a, Eq21) else 1.0, anchor=c.anchor if c is not None else "p",
             delta_theta_deg=c.delta_theta_deg if c is not None else 0.0)
    if isinstance(a, MeasuredAngleForce):
        d.update(integral_time=a.integral_time, integral_deadband=a.integral_deadband, sensor=a.sensor)
    return d


def run_key(r) -> str:
    """The reference entry of a run: case, delta_theta, end time (a run extended with --resume is another) and
    the adjusting force when it is not the paper's Eq. 21 ("young": the measured-angle force; "no adjusting
    force"), the liquid viscosity when it is not 0.1 Pa s, the box when it is neither the 7.3 mm nor the 12 mm
    one (the settings of RESULTS' groove runs)."""
    v = r.get("adjust", "eq21")
    mu = r.get("mu_l", 0.1)
    tau = r.get("integral_time", 0.0)
    return (f"{r['case']} delta {r['delta_theta_deg']:g} t {r['time']:.3f}"
            + (" young" if v == "measured-angle" else "")
            + ("" if mu == 0.1 else f" mu_l {mu:g}")
            + ("" if not tau else f" integral {tau:g} s / {r.get('integral_deadband', 0.0):g} deg")
            + ("" if r.get("sensor", "fit") == "fit" else f" sensor {r['sensor']}")
            + ("" if r.get("anchor", "p") == "p" else f" anchor {r['anchor']}")
            + ("" if r.get("nx", 73) in (73, 120, 200) else f" nx {r['nx']}")
            + ("" if r.get("box_x", 7.3e-3) in (7.3e-3, 12e-3)
               else f" box {r['box_x'] * 1e3:g} x {r.get('box_y', 0.0) * 1e3:g} mm")
            + (" no adjusting force" if v == "none" else ""))


def analyse(folder: Path) -> dict:
    scene = load_scene(folder)
    st = np.load(folder / "state.npz")
    ph, pos = st["phase"], st["positions"]
    fl = ph != WALL
    r, _, _ = compare(scene, pos[fl], ph[fl])
    h = np.loadtxt(folder / "history.csv", delimiter=",", skiprows=1, ndmin=2)
    last = h[h[:, 0] >= 0.8 * h[-1, 0]]
    r.update(folder=str(folder), time=float(st["time"]), steps=int(h[-1, 7]), wall_s=float(h[-1, 8]),
             t_eq=equilibrium_time(h, scene.dx), ke_end=float(h[-1, 1]), ke_peak=float(np.nanmax(h[:, 1])),
             theta_left_mean_deg=float(np.nanmean(last[:, 2])), theta_right_mean_deg=float(np.nanmean(last[:, 3])),
             theta_min_deg=float(np.nanmin(last[:, 2:4])), theta_max_deg=float(np.nanmax(last[:, 2:4])),
             umax_liquid_end=float(last[-1, 6]), h_factor=scene.numerics.h_factor, **method_fields(scene),
             mu_l=scene.mu_l, nx=scene.nx, box_x=scene.box_x, box_y=scene.box_y, history=h)
    arc_readings(folder, scene, r, float(h[-1, 0]))
    if "x0_mm" in r:
        ok = (max(r["contact_err_left_dx"], r["contact_err_right_dx"]) <= TARGET_CONTACT_DX
              and max(abs(r["theta_left_mean_deg"] - scene.theta_eq_deg),
                      abs(r["theta_right_mean_deg"] - scene.theta_eq_deg)) <= TARGET_ANGLE_DEG)
        if scene.lump_offset_x != 0:
            ok = ok and abs(r["centre_offset_dx"]) <= TARGET_CENTRE_DX
        r["targets_met"] = bool(ok)
    return r


def arc_readings(folder: Path, scene, r, t_end):
    """The D22 reading (left, right) over the kept states of the last 20% of the run (or the final state): its
    mean, min and max into r (theta_arc_{left,right}_mean_deg, theta_arc_min/max_deg, arc_states), and the
    targets by the well-conditioned readings (targets_near_met)."""
    from refsph.contact.measure import measure_contact_angles_curved
    from refsph.scenes import groove_walls
    files = sorted((folder / "states").glob("state_*ms.npz")) if (folder / "states").is_dir() else []
    files = [f for f in files if float(f.name[6:-6]) * 1e-3 >= 0.8 * t_end - 1e-7]   # names: t to 1e-4 ms
    curve = groove_walls(scene).curve
    vals = []
    if files:
        for f in files:
            st = np.load(f)
            fl = st["phase"] != WALL
            m = measure_contact_angles_curved(st["positions"][fl], st["phase"][fl], curve, scene.h, scene.dx,
                                              curvature_band=curvature_band(scene))
            vals.append((m["left_deg"], m["right_deg"]))
    elif "theta_arc_left_deg" in r:
        vals.append((r["theta_arc_left_deg"], r["theta_arc_right_deg"]))
    v = np.array(vals, dtype=np.float64).reshape(-1, 2)
    fin = np.isfinite(v)
    r.update(arc_states=len(v),
             theta_arc_left_mean_deg=float(np.mean(v[fin[:, 0], 0])) if fin[:, 0].any() else float("nan"),
             theta_arc_right_mean_deg=float(np.mean(v[fin[:, 1], 1])) if fin[:, 1].any() else float("nan"),
             theta_arc_min_deg=float(np.min(v[fin])) if fin.any() else float("nan"),
             theta_arc_max_deg=float(np.max(v[fin])) if fin.any() else float("nan"))
    if "x0_mm" in r and "theta_model_dx_left_deg" in r:
        te = scene.theta_eq_deg
        errs = [r[k] - te for k in ("theta_model_dx_left_deg", "theta_model_dx_right_deg", "theta_arc_left_mean_deg",
                                    "theta_arc_right_mean_deg")]
        ok = (max(r["contact_err_arc_left_dx"], r["contact_err_arc_right_dx"]) <= TARGET_CONTACT_DX
              and all(np.isfinite(e) and abs(e) <= TARGET_ANGLE_DEG for e in errs))
        if scene.lump_offset_x != 0:
            ok = ok and abs(r["centre_offset_arc_dx"]) <= TARGET_CENTRE_DX
        r["targets_near_met"] = bool(ok)


def fmt(r, k, f="{:.2f}"):
    v = r.get(k)
    return f.format(v) if v is not None and np.isfinite(v) else "-"


HEADER = ("| case | delta_theta | t (s) | t_eq (s) | area mm^2 | analytic x0 mm | contact err L / R (dx) | "
          "theta L / R, last 20% mean (deg) | min-max L and R (deg) | angle err L / R | apex err (dx) | profile RMS (dx) | centre (dx) | "
          "KE end (J/m) | steps | wall s | targets (fit) |")


def row(r):
    te = r["theta_eq_deg"]
    dt = f"{r['delta_theta_deg']:g}"
    v = r.get("adjust", "eq21")
    if v == "none":
        dt += ", typing only"
    if v != "measured-angle" and r.get("anchor", "p") == "p_wall":
        dt += ", line at p'"
    if v == "measured-angle":
        dt = ("D20 + D21" if r.get("integral_time", 0.0) > 0 else "D20")
        dt += ((", arc sensor (D22)" if r.get("sensor", "fit") == "arc" else "")
               + (", line at p'" if r.get("anchor", "p") == "p_wall" else "") + " (none)")
    return (f"| {r['case']} | {dt} | {r['time']:.4f} | {fmt(r, 't_eq', '{:.4f}')} | "
            f"{fmt(r, 'area_mm2', '{:.3f}')} | {fmt(r, 'x0_mm', '{:.3f}')} | {fmt(r, 'contact_err_left_dx')} / "
            f"{fmt(r, 'contact_err_right_dx')} | {fmt(r, 'theta_left_mean_deg', '{:.1f}')} / "
            f"{fmt(r, 'theta_right_mean_deg', '{:.1f}')} | {r['theta_min_deg']:.0f}-{r['theta_max_deg']:.0f} | "
            f"{r['theta_left_mean_deg'] - te:+.1f} / "
            f"{r['theta_right_mean_deg'] - te:+.1f} | {fmt(r, 'apex_err_dx')} | {fmt(r, 'profile_rms_dx')} | "
            f"{fmt(r, 'centre_offset_dx')} | {r['ke_end']:.1e} | {r['steps']} | {r['wall_s']:.0f} | "
            f"{'yes' if r.get('targets_met') else 'no'} |")


NEAR_HEADER = ("| case | setting | t (s) | rotation d L / R (deg) | offset a L / R (dx) | wall turn (deg/dx) | "
               "theta model L / R (deg) | model err L / R | fit err L / R (final state) | model err, pairs < 1.5 dx | "
               "arc (D22) L / R, last 20% mean (deg) | min-max | arc err L / R | arc contact err L / R (dx) | "
               "arc centre (dx) | targets (arc and model < 1.5 dx) |")


def near_row(r):
    te = r["theta_eq_deg"]
    if "rotation_left_deg" not in r:
        return f"| {r['case']} | - | {r['time']:.4f} |" + " - |" * 14
    ml, mr = r["theta_model_left_deg"] - te, r["theta_model_right_deg"] - te
    al, ar = r.get("theta_arc_left_mean_deg", np.nan) - te, r.get("theta_arc_right_mean_deg", np.nan) - te
    setting = row(r).split(" | ")[1].replace(" (none)", "")
    return (f"| {r['case']} | {setting} | {r['time']:.4f} | {r['rotation_left_deg']:+.1f} / "
            f"{r['rotation_right_deg']:+.1f} | {r['line_offset_left_dx']:+.2f} / {r['line_offset_right_dx']:+.2f} | "
            f"{r['wall_turn_deg_per_dx']:.1f} | {r['theta_model_left_deg']:.1f} / {r['theta_model_right_deg']:.1f} | "
            f"{ml:+.1f} / {mr:+.1f} | {r['theta_left_deg'] - te:+.1f} / {r['theta_right_deg'] - te:+.1f} | "
            f"{r.get('theta_model_dx_left_deg', np.nan) - te:+.1f} / "
            f"{r.get('theta_model_dx_right_deg', np.nan) - te:+.1f} | "
            f"{al + te:.1f} / {ar + te:.1f} | {r.get('theta_arc_min_deg', np.nan):.0f}-"
            f"{r.get('theta_arc_max_deg', np.nan):.0f} | {al:+.1f} / {ar:+.1f} | {fmt(r, 'contact_err_arc_left_dx')} / "
            f"{fmt(r, 'contact_err_arc_right_dx')} | {fmt(r, 'centre_offset_arc_dx')} | "
            f"{'yes' if r.get('targets_near_met') else 'no'} |")


def plot_history(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    for r in rows:
        h = r["history"]
        ax[0].semilogy(h[:, 0], h[:, 1], lw=0.8, label=run_key(r))        # the reference key: case and settings
        ax[1].plot(h[:, 0], h[:, 2], lw=0.8, label=f"{r['case']} L")
        ax[2].plot(h[:, 0], (h[:, 5] - h[:, 4]) * 5e2, lw=0.8, label=r["case"])
        ax[1].axhline(r["theta_eq_deg"], color="k", lw=0.5, ls=":")
    ax[0].set(xlabel="t (s)", ylabel="kinetic energy (J/m)")
    th = [r["theta_eq_deg"] for r in rows]
    ax[1].set(xlabel="t (s)", ylabel="local angle, left (deg)", ylim=(max(0, min(th) - 25), min(180, max(th) + 25)))
    ax[2].set(xlabel="t (s)", ylabel="contact half-width (mm)")
    ax[0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def minus(r, entry, keys) -> str:
    """'key +d.dd, ...': the run's value minus the committed entry's for each key (nan where either lacks it)."""
    return ", ".join(f"{k} {r.get(k, float('nan')) - entry.get(k, float('nan')):+.2f}" for k in keys)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--png", help="history plot (kinetic energy, left angle, contact half-width)")
    ap.add_argument("--reference", default=str(ROOT / "verification" / "groove" / "reference.json"))
    ap.add_argument("--json", help="write these runs' rows here (input of verification.groove.compare)")
    ap.add_argument("--versus", nargs="+", metavar="KEY",
                    help="committed results to compare with, one per folder in order (e.g. the same case in "
                         "another box): prints each run's row minus that entry")
    a = ap.parse_args(argv)
    if a.versus and len(a.versus) != len(a.folders):
        ap.error(f"--versus: give one reference key per folder ({len(a.folders)}), got {len(a.versus)}")
    rows = [analyse(Path(f)) for f in a.folders]
    ref_path = Path(a.reference)
    ref = json.loads(ref_path.read_text())["rows"] if ref_path.exists() else {}
    print(HEADER)
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    for r in rows:
        print(row(r))
    print("\nNear the line, against the analytic profile (groove.py `near line`; the fit is the table above's):\n")
    print(NEAR_HEADER)
    print("|" + "---|" * NEAR_HEADER.count(" | ") + "---|")
    for r in rows:
        print(near_row(r))
    print()
    for r in rows:
        key = run_key(r)
        if key in ref:
            print(f"drift from the committed result, {key}: " + minus(r, ref[key], DRIFT_KEYS))
        else:
            print(f"drift: no committed result for {key}")
    for r, key in zip(rows, a.versus or ()):
        if key not in ref:
            print(f"versus: no committed result {key!r}")
            continue
        print(f"{run_key(r)} minus {key}: " + minus(r, ref[key], DRIFT_KEYS + ("area_mm2", "x0_mm")))
    if a.png:
        plot_history(a.png, rows)
        print(f"wrote {a.png}")
    if a.json:
        out = {run_key(r): {
            k: (round(r[k], 4) if isinstance(r.get(k), float) else r.get(k))
            for k in DRIFT_KEYS + ("time", "area_mm2", "x0_mm", "theta_eq_deg", "nx", "h_factor", "mu_l")}
            for r in rows}
        write_rows(Path(a.json), out, case="groove")
        print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
