"""Run time against error for the sessile drop (shape-validation issue, item 4; paper Fig. 13 case).

The 60 deg drop with gravity (2.6 x 1.3 mm lump, capillary length 2.7 mm) as a static run (mu_l = 0.1 Pa s,
h = 1.5 dx, 5 layers, delta_theta = -13 and the paper's Eq. 21, the method of `verification.sessile.sessile`:
the Fig. 13(b) settings), varied one choice at a time from a base point: resolution, time-step factors
(CFL_c, CFL_s, CFL_mu of Eqs. 15-17 scaled together), liquid sound speed, background pressure, integrator,
the size of the gas region (the box around the drop).  Per run:

  cost     steps x median wall time per step, the median over `--repeats` timed blocks of 50 steps taken
           from the final state (runs share the machine; a median of repeated blocks is steadier than one
           run's wall clock, which is reported too)
  angle    |local fit - theta_eq|, mean of left and right over the last 20% of the run (deg)
  shape    RMS distance of the interface to the Young-Laplace drop of the same area (`shape.compare_state`),
           in micrometres (comparable across resolutions) and in dx

Usage (runs append to a JSON-lines file; --only splits the grid over processes):

    python -m verification.pareto.pareto run [--only NAME,NAME] [--out logs/verification/pareto/pareto.jsonl] [--resume]
    python -m verification.pareto.pareto time logs/verification/pareto/pareto.jsonl [--repeats 5]
    python -m verification.pareto.pareto table logs/verification/pareto/pareto.jsonl [--png FILE]

`adopt NAME RECORDS.jsonl` adds a finished sessile.py run with the same settings (e.g. the Fig. 13(b) run at
100x50) as a grid point instead of running it again.  `time` re-times every run from its saved final state round-robin (each round one 50-step block of every run),
so that all runs see the same machine load; the table then uses those medians.

The table marks the Pareto front (no other run is both cheaper and more accurate) for the shape error and for
the angle error.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph.scene import apply_overrides  # noqa: E402
from verification.sessile.sessile import run_case, sessile_scene  # noqa: E402
from verification.sessile.shape import compare_state  # noqa: E402
from verification.methods import new_assignments  # noqa: E402

THETA, DELTA, T_END = 60.0, -13.0, 0.06
BASE = ["mu_l=0.1", "numerics.h_factor=1.5", "wall.layers=5"]
CFL = {"numerics.cfl_c": 1.0, "numerics.cfl_s": 0.5, "numerics.cfl_mu": 0.125}


def cfl(f):
    return [f"{k}={v * f:g}" for k, v in CFL.items()]


# name: (nx across the 10 mm box (dx = 10 mm / nx), overrides on top of BASE)
GRID = {
    "base 50x25": (50, []),
    "cfl x0.5": (50, cfl(0.5)),
    "cfl x1.5": (50, cfl(1.5)),
    "c_l 5": (50, ["numerics.c_l=5"]),
    "c_l 20": (50, ["numerics.c_l=20"]),
    "P_b 0.02": (50, ["numerics.background_pressure=0.02"]),
    "P_b 0.3": (50, ["numerics.background_pressure=0.3"]),
    "pc integrator": (50, ["numerics.integrator=pc"]),
    "gas box 6x3 mm": (50, ["box_x=6e-3", "box_y=3e-3"]),
    "gas box 6x3 mm + cfl x1.5": (50, ["box_x=6e-3", "box_y=3e-3"] + cfl(1.5)),
    "base 100x50": (100, []),
    "base 200x100": (200, []),
    "gas box 6x3 mm 100x50": (100, ["box_x=6e-3", "box_y=3e-3"]),
    "gas box 6x3 mm 200x100": (200, ["box_x=6e-3", "box_y=3e-3"]),
    "c_l 5 100x50": (100, ["numerics.c_l=5"]),
}


def scene_for(name):
    nx, extra = GRID[name]
    sc = sessile_scene(THETA, DELTA, nx, 9.81)
    dx = sc.dx
    ov = BASE + extra
    box = [o for o in extra if o.startswith("box_x=")]
    if box:                                   # keep dx: nx across the smaller box
        bx = float(box[0].split("=")[1])
        ov = ov + [f"nx={int(round(bx / dx))}"]
    return apply_overrides(sc, ov), ov


def grid_record(name, sc, ov, r, shape, n_particles, checkpoint, step_median_s, step_blocks_s, **extra):
    """One JSON line of the grid: a sessile.py result `r`, its shape comparison and its step timing."""
    return dict(name=name, checkpoint=checkpoint, nx=sc.nx, dx=sc.dx, overrides=ov, n_particles=n_particles,
                steps=r["steps"], sim_time=r["sim_time"], status=r["status"], wall_run_s=r["wall_time"],
                step_median_s=step_median_s, step_blocks_s=step_blocks_s, cost_s=step_median_s * r["steps"],
                theta_left=r["theta_left"], theta_right=r["theta_right"],
                angle_err_deg=0.5 * (abs(r["err_left"]) + abs(r["err_right"])), theta_cap=r["theta_cap_mean"],
                t_equilibrium=r["t_equilibrium"], rms_um=shape["rms_dx"] * sc.dx * 1e6, rms_dx=shape["rms_dx"],
                max_dx=shape["max_dx"], height_err_dx=shape["height_err_dx"], width_err_dx=shape["width_err_dx"],
                machine=dict(cores=os.cpu_count(), python=platform.python_version(), processor=platform.machine()),
                **extra)


def median_step_seconds(sim, repeats, block=50):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(block):
            sim.step()
        ts.append((time.perf_counter() - t) / block)
    return float(np.median(ts)), ts


def run(names, out, repeats, t_end=T_END, resume=False):
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for name in names:
        sc, ov = scene_for(name)
        print(f"{name}: dx {sc.dx:g} m, {ov}", flush=True)
        stem = out.parent / name.replace(" ", "_").replace(",", "")
        # the running checkpoint (every 5000 steps) lets `run --resume` continue a stopped run
        r, sim = run_case(sc, t_end, history_csv=f"{stem}_history.csv", checkpoint=f"{stem}_running.npz",
                          resume=resume and Path(f"{stem}_running.npz").exists())
        st = sim.state_arrays()
        np.savez(f"{stem}_state.npz", **st)
        from refsph.checkpoint import save_checkpoint
        save_checkpoint(f"{stem}_checkpoint.npz", sim)
        shape, _, _ = compare_state(sc, st["positions"], st["phase"])
        med, ts = median_step_seconds(sim, repeats)
        ck = Path(f"{stem}_checkpoint.npz").resolve()
        ck = ck.relative_to(ROOT) if ck.is_relative_to(ROOT) else ck      # records carry no machine path
        rec = grid_record(name, sc, ov, r, shape, n_particles=sim.n, checkpoint=str(ck),
                          step_median_s=med, step_blocks_s=ts)
        with open(out, "a") as f:
            f.write(json.dumps(rec) + "\n")
        print(f"  {name}: steps {rec['steps']}, cost {rec['cost_s']:.0f} s (run wall {rec['wall_run_s']:.0f} s), "
              f"angle err {rec['angle_err_deg']:.2f} deg, RMS {rec['rms_um']:.1f} um ({rec['rms_dx']:.2f} dx), "
              f"{rec['status'][:40]}", flush=True)


def time_pass(path, repeats, block=50):
    """Round-robin timing from the saved final states: `repeats` rounds, each a `block`-step block of every run
    in turn, so every run sees the same machine load; writes <path stem>_time.json {name: median s/step}."""
    from refsph.checkpoint import load_checkpoint
    recs = {}
    for line in open(path):
        r = json.loads(line)
        recs[r["name"]] = r
    sims = {}
    for n, r in recs.items():
        ck = Path(r["checkpoint"]) if r.get("checkpoint") else None
        if ck is not None and not ck.is_absolute():
            ck = ROOT / ck                       # recorded relative to the repository
        if ck is not None and ck.exists():
            sims[n] = load_checkpoint(ck)[0]
        elif n in GRID:                          # an adopted record: time from the initial state after warm-up
            from refsph.simulation import Simulation
            sims[n] = Simulation(scene_for(n)[0])
            for _ in range(20):
                sims[n].step()
    ts = {n: [] for n in sims}
    for k in range(repeats):
        for n, sim in sims.items():
            t = time.perf_counter()
            for _ in range(block):
                sim.step()
            ts[n].append((time.perf_counter() - t) / block)
        print(f"round {k + 1}/{repeats}: " + ", ".join(f"{n} {ts[n][-1] * 1e3:.1f} ms" for n in sims), flush=True)
    out = Path(path).with_name(Path(path).stem + "_time.json")
    out.write_text(json.dumps({n: dict(median_s=float(np.median(v)), blocks_s=v, block=block,
                                       cores=os.cpu_count()) for n, v in ts.items()}, indent=1))
    print(f"wrote {out}")


def adopt(name, record_jsonl, out):
    """Add a finished verification/sessile/sessile.py run (with --tag, so its final state was saved) as the
    grid point `name`, if its settings are that point's: theta, delta, nx, gravity and the overrides."""
    sc, ov = scene_for(name)
    for line in open(record_jsonl):
        r = json.loads(line)
        if (r["theta_eq"], r["delta"], r["nx"], r["gravity"]) == (THETA, DELTA, sc.nx, 9.81) \
                and sorted(new_assignments(r["overrides"])) == sorted(ov) \
                and abs(r["sim_time"] - T_END) < 1e-3 and "state" in r:
            break
    else:
        raise SystemExit(f"{record_jsonl}: no run with the settings of {name!r} ({ov}, t_end {T_END})")
    st = np.load(r["state"])
    shape, _, _ = compare_state(sc, st["positions"], st["phase"])
    rec = grid_record(name, sc, ov, r, shape, n_particles=int(len(st["positions"])), checkpoint=None,
                      step_median_s=r["wall_time"] / r["steps"], step_blocks_s=[],
                      adopted_from=f"{record_jsonl}: {r['state']}")
    with open(out, "a") as f:
        f.write(json.dumps(rec) + "\n")
    print(f"adopted {name}: {rec['adopted_from']}, RMS {rec['rms_dx']:.2f} dx, angle err {rec['angle_err_deg']:.2f}")


def pareto_front(cost, err):
    """Indices on the front: no other point has cost <= and err <= with one strictly smaller."""
    idx = []
    for k in range(len(cost)):
        dominated = any((cost[m] <= cost[k] and err[m] <= err[k]) and (cost[m] < cost[k] or err[m] < err[k])
                        for m in range(len(cost)) if m != k)
        if not dominated:
            idx.append(k)
    return idx


def table(path, png=None):
    recs = {}
    for line in open(path):
        r = json.loads(line)
        recs[r["name"]] = r                      # the last record of a name wins
    rs = [recs[n] for n in GRID if n in recs] + [r for n, r in recs.items() if n not in GRID]
    tfile = Path(path).with_name(Path(path).stem + "_time.json")
    timed = json.loads(tfile.read_text()) if tfile.exists() else {}
    for r in rs:                                 # the round-robin timing pass, where made, replaces the run's own
        if r["name"] in timed:
            r["step_median_s"] = timed[r["name"]]["median_s"]
            r["cost_s"] = r["step_median_s"] * r["steps"]
    cost = [r["cost_s"] for r in rs]
    fs = set(pareto_front(cost, [r["rms_um"] for r in rs]))
    fa = set(pareto_front(cost, [r["angle_err_deg"] for r in rs]))
    m = rs[0]["machine"] if rs else {}
    how = ("the round-robin timing pass (`time`)" if timed else "each run's own blocks after it ended")
    print(f"machine: {m.get('cores')} cores, Python {m.get('python')}; cost = steps x median of the timed "
          f"50-step blocks, from {how}")
    print("| run | dx (mm) | particles | steps | cost (s) | run wall (s) | local L / R (deg) | angle err (deg) | "
          "cap (deg) | t_eq (s) | RMS (um) | RMS (dx) | height err (dx) | width err (dx) | front: shape / angle | status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k, r in enumerate(rs):
        te = f"{r['t_equilibrium']:.3f}" if r["t_equilibrium"] is not None else "-"
        print(f"| {r['name']} | {r['dx'] * 1e3:g} | {r['n_particles']} | {r['steps']} | {r['cost_s']:.0f} | "
              f"{r['wall_run_s']:.0f} | {r['theta_left']:.1f} / {r['theta_right']:.1f} | {r['angle_err_deg']:.2f} | "
              f"{r['theta_cap']:.1f} | {te} | {r['rms_um']:.1f} | {r['rms_dx']:.2f} | {r['height_err_dx']:+.2f} | "
              f"{r['width_err_dx']:+.2f} | {'*' if k in fs else ''} / {'*' if k in fa else ''} | "
              f"{r['status'][:20]} |")
    # convergence (issue item 5): the same settings at 50x25, 100x50 (and 200x100 where run), observed order
    # p = log2(e_coarse / e_fine) of the shape RMS in micrometres and of the contact-angle error
    series = (("base", ("base 50x25", "base 100x50", "base 200x100")),
              ("c_l 5", ("c_l 5", "c_l 5 100x50")),
              ("gas box 6x3 mm", ("gas box 6x3 mm", "gas box 6x3 mm 100x50", "gas box 6x3 mm 200x100")))
    print()
    print("| series | resolutions | RMS (um) | observed order (RMS) | angle err (deg) | observed order (angle) |")
    print("|---|---|---|---|---|---|")
    for label, names in series:
        got = [recs[n] for n in names if n in recs]
        if len(got) < 2:
            continue
        res = " / ".join(f"{int(round(1e-2 / r['dx']))}x{int(round(0.5e-2 / r['dx']))}" for r in got)
        rms = [r["rms_um"] for r in got]
        ang = [r["angle_err_deg"] for r in got]
        order = lambda e: " / ".join(f"{np.log2(a / b):+.2f}" if a > 0 and b > 0 else "-" for a, b in zip(e, e[1:]))
        print(f"| {label} | {res} | {' / '.join(f'{v:.1f}' for v in rms)} | {order(rms)} | "
              f"{' / '.join(f'{v:.2f}' for v in ang)} | {order(ang)} |")
    if png and rs:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axs = plt.subplots(1, 2, figsize=(11, 4))
        for ax, key, front, lab in ((axs[0], "rms_um", fs, "shape RMS (um)"),
                                    (axs[1], "angle_err_deg", fa, "contact-angle error (deg)")):
            for k, r in enumerate(rs):
                ax.plot(r["cost_s"], r[key], "o", color="tab:red" if k in front else "tab:blue", ms=5)
                ax.annotate(r["name"], (r["cost_s"], r[key]), fontsize=6, xytext=(3, 3), textcoords="offset points")
            fr = sorted(front, key=lambda k: cost[k])
            ax.plot([cost[k] for k in fr], [rs[k][key] for k in fr], "r-", lw=0.8, label="Pareto front")
            ax.set_xscale("log")
            ax.set(xlabel="cost (s, steps x median step time)", ylabel=lab)
            ax.legend(fontsize=7)
        fig.suptitle(f"sessile 60 deg, gravity, Fig. 13(b) settings, {T_END} s", fontsize=9)
        fig.tight_layout()
        fig.savefig(png, dpi=120)
        print(f"wrote {png}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--only", help="comma-separated run names (default: the whole grid)")
    r.add_argument("--out", default=str(ROOT / "logs" / "verification" / "pareto" / "pareto.jsonl"))
    r.add_argument("--repeats", type=int, default=5)
    r.add_argument("--t-end", type=float, default=T_END, help="physical time per run (s; default %(default)s)")
    r.add_argument("--resume", action="store_true",
                   help="continue each named run from its running checkpoint (written every 5000 steps) and history")
    ad = sub.add_parser("adopt", help="add a finished sessile.py run (saved state) as a grid point")
    ad.add_argument("name")
    ad.add_argument("record_jsonl")
    ad.add_argument("--out", default=str(ROOT / "logs" / "verification" / "pareto" / "pareto.jsonl"))
    tp = sub.add_parser("time", help="round-robin timing pass over the saved final states")
    tp.add_argument("jsonl")
    tp.add_argument("--repeats", type=int, default=5)
    t = sub.add_parser("table")
    t.add_argument("jsonl")
    t.add_argument("--png")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        names = list(GRID) if not a.only else [n.strip() for n in a.only.split(",")]
        bad = [n for n in names if n not in GRID]
        if bad:
            ap.error(f"unknown run names {bad}; known: {list(GRID)}")
        run(names, a.out, a.repeats, a.t_end, resume=a.resume)
    elif a.cmd == "adopt":
        if a.name not in GRID:
            ap.error(f"unknown run name {a.name!r}; known: {list(GRID)}")
        adopt(a.name, a.record_jsonl, a.out)
    elif a.cmd == "time":
        time_pass(a.jsonl, a.repeats)
    else:
        table(a.jsonl, a.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
