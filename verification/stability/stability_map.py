"""Stability map (issue: stress-test numerical stability): which combinations of the time-step safety factors
(Eqs. 15-17), liquid sound speed and background pressure stay stable over a fixed horizon, for density ratios
1, 100 and 1000.

Case: the sessile lump (2.6 x 1.3 mm, theta_eq = 60 deg, gravity) at a coarse resolution (default 50x25) for
--t-end seconds. A case is 'stable' when it ends without an invariant violation (NaN, particle through a wall,
dt collapse) and its kinetic energy stays below 0.1 x the initial surface-energy scale sigma x lump perimeter
(the energy the drop can release; a relaxing drop peaks near 0.04 of it); 'noisy' when it ends but exceeds that;
'unstable' when the solver stops it. The method is the one the reference was measured with (`OLD_DEFAULT` of
verification/methods.py: h = dx, 3 dummy layers, Eq. 21), with the grid point's numerics on top. Results are
appended as JSON lines to --out (cases already there are skipped, so an interrupted map resumes); `--table`
prints the markdown table and writes the PNG.

    python -m verification.stability.stability_map --nx 50 --t-end 0.01
    python -m verification.stability.stability_map --table
"""
from __future__ import annotations

import argparse
import itertools
import json
import time
from pathlib import Path

import numpy as np

from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import InstabilityError, Simulation
from verification.methods import old_default

RATIOS = (1, 100, 1000)
CFL = (0.5, 1.0, 1.5, 2.0)           # CFL_c; CFL_s and CFL_mu scale with it (paper: 1, 0.5, 0.125)
C_L = (5.0, 10.0, 20.0)
P_B = (0.0, 0.02, 0.1, 0.3)          # background pressure as a fraction of B_l
DEFAULT = dict(cfl=1.0, c_l=10.0, p_b=0.1)


def case_scene(ratio, cfl, c_l, p_b, nx):
    sc = old_default(builtin_scene("sessile")).replace(nx=nx, rho_g=1000.0 / ratio, check_every=1)
    return apply_overrides(sc, [f"numerics.cfl_c={cfl!r}", f"numerics.cfl_s={0.5 * cfl!r}",
                                f"numerics.cfl_mu={0.125 * cfl!r}", f"numerics.c_l={c_l!r}",
                                f"numerics.background_pressure={p_b!r}"])


def run_case(scene, t_end):
    sim = Simulation(scene)
    e_s = scene.sigma * 2.0 * (scene.lump_x + scene.lump_y)
    ke_max, umax, status = 0.0, 0.0, "stable"
    t0 = time.perf_counter()
    try:
        while sim.time < t_end:
            sim.step()
            if sim.step_count % 20 == 0:
                ke = sim.kinetic_energy()
                ke_max = max(ke_max, ke["liquid"] + ke["gas"])
                umax = max(umax, float(np.sqrt((sim.u ** 2).sum(1)).max()))
    except InstabilityError as e:
        status = "unstable: " + str(e)[:120]
    if status == "stable" and ke_max > 0.1 * e_s:
        status = "noisy"
    return dict(status=status, steps=sim.step_count, sim_time=sim.time, ke_max=ke_max, ke_max_over_es=ke_max / e_s,
                u_max=umax, wall_time=time.perf_counter() - t0, dt_first=sim.dt0)


def grid():
    """Default point plus one-at-a-time sweeps of each factor, for each density ratio."""
    out = []
    for r in RATIOS:
        pts = {tuple(DEFAULT.values())}
        for k, vals in (("cfl", CFL), ("c_l", C_L), ("p_b", P_B)):
            for v in vals:
                d = dict(DEFAULT)
                d[k] = v
                pts.add(tuple(d.values()))
        out += [(r, *p) for p in sorted(pts)]
    return out


def table(path):
    rows = [json.loads(l) for l in Path(path).read_text().splitlines() if l.strip()]
    print("| density ratio | CFL_c | c_l (m/s) | P_b/B_l | status | KE max / E_s | max |u| (m/s) | steps | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["ratio"], r["cfl"], r["c_l"], r["p_b"])):
        st = r["status"].split(":")[0]
        print(f"| {r['ratio']} | {r['cfl']} | {r['c_l']} | {r['p_b']} | {st} | {r['ke_max_over_es']:.3f} | "
              f"{r['u_max']:.3f} | {r['steps']} | {r['wall_time']:.0f} |")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.6))
    col = {"stable": "tab:green", "noisy": "tab:orange", "unstable": "tab:red"}
    for ax, (k, vals, lab) in zip(axs, (("cfl", CFL, "CFL_c"), ("c_l", C_L, "c_l (m/s)"), ("p_b", P_B, "P_b / B_l"))):
        for r in rows:
            others = {kk: vv for kk, vv in DEFAULT.items() if kk != k}
            if all(abs(r[kk] - vv) < 1e-12 for kk, vv in others.items()):
                st = r["status"].split(":")[0]
                ax.scatter(r[k], r["ratio"], s=150, c=col[st], marker="s")
        ax.axvline(DEFAULT[k], color="k", lw=0.5, ls="--")
        ax.set_yscale("log")
        ax.set_xlabel(lab)
        ax.set_ylabel("density ratio")
        ax.set_yticks(RATIOS)
        ax.set_yticklabels([str(r) for r in RATIOS])
    fig.suptitle("stability map (green stable, orange noisy, red unstable; dashed: default)")
    fig.tight_layout()
    png = Path(__file__).with_name("stability_map.png")
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--nx", type=int, default=50)
    p.add_argument("--t-end", type=float, default=0.01)
    p.add_argument("--out", default="logs/verification/stability_map.jsonl")
    p.add_argument("--table", action="store_true")
    a = p.parse_args(argv)
    if a.table:
        table(a.out)
        return
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if Path(a.out).exists():
        for l in Path(a.out).read_text().splitlines():
            r = json.loads(l)
            done.add((r["ratio"], r["cfl"], r["c_l"], r["p_b"], r["nx"], r["t_end"]))
    for ratio, cfl, c_l, p_b in grid():
        if (ratio, cfl, c_l, p_b, a.nx, a.t_end) in done:
            continue
        r = run_case(case_scene(ratio, cfl, c_l, p_b, a.nx), a.t_end)
        r.update(ratio=ratio, cfl=cfl, c_l=c_l, p_b=p_b, nx=a.nx, t_end=a.t_end)
        with open(a.out, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(f"ratio {ratio} cfl {cfl} c_l {c_l} p_b {p_b}: {r['status'][:70]} KE/Es {r['ke_max_over_es']:.3f} "
              f"umax {r['u_max']:.3f} ({r['wall_time']:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
