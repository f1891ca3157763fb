"""Run time against error of the default method: the table and plot of a `refsph sweep` of the Fig. 9 case
(verification/pareto/sweeps/default.toml), with the Pareto fronts marked.

    refsph sweep verification/pareto/sweeps/default.toml
    python -m verification.pareto.front logs/sweeps/pareto_default [--png verification/pareto/pareto_default.png]
                                        [--extra DIR ...]

Each task folder's summary.json and result.json give a row: the lever (its overrides), particles, steps,
time to rest, CPU seconds (of the task's process) and wall seconds (the run's own clock, over resumes), the Young
angle's |error| and the Young-Laplace fit's RMS (dx).  `--extra DIR` adds a plain run folder (`refsph run
--out DIR`, e.g. the 200x100 run) as a row; it has no CPU time (its wall time stands for it, marked).  A row is on
the front of a cost if no other row is both cheaper and more accurate (`pareto_front`).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

BASE_CFL_C = 1.0          # the refsph preset's CFL_c: a lever's 'CFL xF' is its cfl_c over this


def pareto_front(cost, error) -> list[bool]:
    """True where no other point has cost <= and error <= with one of them strictly smaller (None: never)."""
    pts = list(zip(cost, error))
    out = []
    for k, (c, e) in enumerate(pts):
        if c is None or e is None:
            out.append(False)
            continue
        out.append(not any(c2 is not None and e2 is not None and c2 <= c and e2 <= e and (c2 < c or e2 < e)
                           for j, (c2, e2) in enumerate(pts) if j != k))
    return out


def lever(overrides: dict) -> str:
    """A row's name: the resolution and what differs from the 50x25 base point."""
    ov = dict(overrides)
    res = ov.pop("resolution", None)
    if "nx" in ov and "box_x" in ov:
        box = f"box {ov.pop('box_x') * 1e3:g} x {ov.pop('box_y') * 1e3:g} mm"
        nx = ov.pop("nx")
        return f"{box}, nx {nx}" + "".join(f", {k.split('.')[-1]} {v}" for k, v in ov.items())
    cfl = [k for k in ov if k.startswith("numerics.cfl_")]
    name = res or "50x25"
    if cfl:
        name += f", CFL x{ov['numerics.cfl_c'] / BASE_CFL_C:g}"
        for k in cfl:
            ov.pop(k)
    for k, v in ov.items():
        name += f", {k.split('.')[-1]} {v}"
    return name


def read_row(folder: Path, overrides: dict | None = None) -> dict | None:
    s = folder / "summary.json"
    if not s.exists():
        return None
    s = json.loads(s.read_text())
    r = json.loads((folder / "result.json").read_text()) if (folder / "result.json").exists() else {}
    if overrides is None:
        t = folder / "task.json"
        overrides = json.loads(t.read_text()).get("overrides", {}) if t.exists() else {}
    th = s["scene"]["theta_eq_deg"]
    ang = s.get("contact_angle_deg")
    rms = s.get("young_fit_rms_dx")
    if s["status"] != "completed":           # no point on the front: an unstable run has no angle to weigh
        ang = rms = None
    return dict(name=lever(overrides) if overrides else folder.name, status=s["status"],
                particles=s["n_fluid"] + s["n_dummy"], steps=s["steps"], t_rest=s.get("t_rest"),
                cpu=r.get("cpu_time"), wall=s.get("wall_time"), angle=ang,
                error=None if ang is None else abs(ang - th), rms=rms)


def rows_of(sweep: Path | None, extra=()) -> list[dict]:
    rows = []
    if sweep is not None:
        for d in sorted(p for p in sweep.iterdir() if p.is_dir()):
            r = read_row(d)
            if r is not None:
                rows.append(r)
    for d in extra:
        r = read_row(Path(d), {})
        if r is not None:
            r["cpu_from_wall"] = r["cpu"] is None
            rows.append(r)
    rows.sort(key=lambda r: (r["wall"] or 0.0))
    return rows


def table(rows) -> str:
    def f(v, fmt):
        return "-" if v is None else fmt.format(v)
    cpu = [r["cpu"] if r["cpu"] is not None else r["wall"] for r in rows]
    err = [r["error"] for r in rows]
    on_cpu, on_wall = pareto_front(cpu, err), pareto_front([r["wall"] for r in rows], err)
    out = ["| run | status | particles | steps | t_rest (s) | CPU (s) | wall (s) | Young angle (deg) | \\|error\\| (deg) | "
           "fit RMS (dx) | front (CPU, wall) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r, c, a, b in zip(rows, cpu, on_cpu, on_wall):
        mark = ", ".join(k for k, v in (("CPU", a), ("wall", b)) if v) or "-"
        out.append(f"| {r['name']} | {r['status']} | {r['particles']} | {r['steps']} | {f(r['t_rest'], '{:.4f}')} | "
                   f"{f(c, '{:.0f}')}{'*' if r.get('cpu_from_wall') else ''} | {f(r['wall'], '{:.0f}')} | "
                   f"{f(r['angle'], '{:.2f}')} | {f(r['error'], '{:.2f}')} | {f(r['rms'], '{:.2f}')} | {mark} |")
    if any(r.get("cpu_from_wall") for r in rows):
        out.append("\n\\* a plain run's wall time (one process on one core) in place of its CPU time")
    return "\n".join(out)


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for k, key in enumerate(("cpu", "wall")):
        pts = [((r[key] if r[key] is not None else r["wall"]), r["error"], r["name"]) for r in rows
               if r["error"] is not None]
        front = pareto_front([p[0] for p in pts], [p[1] for p in pts])
        for (c, e, n), on in zip(pts, front):
            ax[k].plot(c, e, "o", color="C3" if on else "C0")
            ax[k].annotate(n, (c, e), fontsize=6, xytext=(3, 3), textcoords="offset points")
        fr = sorted((p[0], p[1]) for p, on in zip(pts, front) if on)
        if fr:
            ax[k].step([p[0] for p in fr], [p[1] for p in fr], where="post", color="C3", lw=0.8)
        ax[k].set_xscale("log")
        ax[k].set_xlabel(f"{'CPU' if key == 'cpu' else 'wall'} time (s)")
    ax[0].set_ylabel("|Young angle - 60| (deg)")
    fig.suptitle("Fig. 9 drop, default method: run time against error (red: Pareto front)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("sweep", nargs="?", help="the sweep's output folder (logs/sweeps/pareto_default)")
    p.add_argument("--extra", nargs="*", default=[], help="plain run folders to add as rows")
    p.add_argument("--png", help="write the plot here")
    a = p.parse_args(argv)
    sweep = Path(a.sweep) if a.sweep else None
    if sweep is not None and not sweep.is_dir():
        p.error(f"sweep folder {sweep} does not exist (run: refsph sweep verification/pareto/sweeps/default.toml)")
    rows = rows_of(sweep, a.extra)
    if not rows:
        p.error("no finished run in the given folders")
    print(table(rows))
    if a.png:
        plot(rows, a.png)
        print(f"wrote {a.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
