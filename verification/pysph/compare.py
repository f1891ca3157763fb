"""refsph and PySPH side by side on PySPH's square-droplet case (`square_droplet --scheme adami`).

    python verification/pysph/compare.py                              # t = 0.1 and 0.5, one thread, then two
    python verification/pysph/compare.py --t-end 0.1 --threads 1      # one end time, one thread count
    python verification/pysph/compare.py --pysph-python VENV/bin/python   # PySPH installed in another environment
    python verification/pysph/compare.py --no-pysph                   # the refsph side only

The case (PySPH 1.0b2, examples/surface_tension/square_droplet.py): a 1 x 1 periodic box of 80 x 80 particles
(dx = 0.0125), the liquid the square 0.35 < x, y < 0.65 (24 x 24 particles), density ratio 1 (rho = 1), sigma = 1,
nu = 0.2, c0 = 20, Tait EOS with gamma = 1 and background pressure p0 = c0^2 rho0, quintic kernel with h = 1.3 dx,
no gravity.  refsph runs the same case as a Scene (square-drop, periodic, contact model none, c_l = c_g = 20,
gamma_l = gamma_g = 1, background_pressure = 1 B_l, mu = rho nu = 0.2, h_factor = 1.3) with its own time step;
PySPH with its fixed dt.

Each run is a whole process (`python -m refsph.cli run ...`, `python -m pysph.examples.surface_tension.square_droplet
--scheme adami ...`) timed from start to exit, with OMP_NUM_THREADS / OPENBLAS_NUM_THREADS = the thread count;
PySPH gets --openmp for more than one thread.  PySPH compiles its equations on the first run of a configuration:
an untimed warm-up run (two steps) comes first.  --repeat N keeps the fastest of N runs.

Laplace error: the pressure jump (mean pressure of the liquid particles closer than R - 3h to the drop centre
minus that of the other fluid farther than R + 3h, minimum image, at the end time) against sigma/R, R =
sqrt(area/pi) of the initial square (0.3 x 0.3), as (jump - sigma/R)/(sigma/R); both drops still oscillate at
t = 0.5, so the error at one time is a snapshot.  With --window W (default 0.1 s) an untimed accuracy pass of
each code also samples the jump every --sample-dt over [t_end - W, t_end] and reports the mean error over that
window (the oscillation's centre) and its range.  Writes one JSON line per run to --out.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]            # run as python -m verification.pysph.compare from here

# PySPH's square_droplet.py
DX, HDX, SIGMA, NU, C0, RHO0, SIDE = 0.0125, 1.3, 1.0, 0.2, 20.0, 1.0, 0.3
R = math.sqrt(SIDE * SIDE / math.pi)
EXPECTED = SIGMA / R
PYSPH_MODULE = "pysph.examples.surface_tension.square_droplet"


def refsph_scene():
    from refsph.scenes import builtin_scene
    return builtin_scene("square-drop").override({
        "name": "pysph-square-droplet", "box_x": 1.0, "box_y": 1.0, "nx": 80, "lump_x": SIDE, "lump_y": SIDE,
        "rho_l": RHO0, "rho_g": RHO0, "mu_l": RHO0 * NU, "mu_g": RHO0 * NU, "sigma": SIGMA, "gravity": 0.0,
        "t_end": 0.1, "contact": "none", "numerics.h_factor": HDX, "numerics.c_l": C0, "numerics.c_g": C0,
        "numerics.gamma_l": 1.0, "numerics.gamma_g": 1.0, "numerics.background_pressure": 1.0})


def laplace_error(x, p, liquid, h, box=1.0) -> dict:
    """The pressure jump across the drop (R -/+ 3h bands around the liquid centroid, minimum image) against
    sigma/R."""
    ang = 2 * np.pi * x[liquid] / box                     # the centroid on the periodic box (circular mean)
    c = np.mod(np.arctan2(np.sin(ang).mean(0), np.cos(ang).mean(0)), 2 * np.pi) * box / (2 * np.pi)
    d = x - c
    d -= box * np.round(d / box)
    r = np.hypot(d[:, 0], d[:, 1])
    inner = liquid & (r < R - 3 * h)
    outer = ~liquid & (r > R + 3 * h)
    jump = float(p[inner].mean() - p[outer].mean())
    return dict(jump=jump, expected=EXPECTED, laplace_error=(jump - EXPECTED) / EXPECTED,
                n_inner=int(inner.sum()), n_outer=int(outer.sum()))


def thread_env(threads: int) -> dict:
    env = dict(os.environ)
    for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        env[v] = str(threads)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def timed(cmd, env, log: Path) -> float:
    t0 = time.perf_counter()
    with open(log, "w") as f:
        r = subprocess.run(cmd, env=env, stdout=f, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        tail = log.read_text().strip().splitlines()[-3:]
        raise RuntimeError(f"{' '.join(map(str, cmd[:4]))} ... exited {r.returncode} (log {log}): " + " | ".join(tail))
    return wall


def run_refsph(t_end: float, threads: int, out: Path, repeat: int) -> dict:
    from refsph.scenes import dump_toml
    scene = refsph_scene()
    out.mkdir(parents=True, exist_ok=True)
    toml = out / "scene.toml"
    toml.write_text(dump_toml(scene))
    cmd = [sys.executable, "-m", "refsph.cli", "run", str(toml), "--t-end", repr(t_end), "--no-record", "--quiet",
           "--checkpoint-every", "0", "--out", str(out)]
    wall = min(timed(cmd, thread_env(threads), out / "run.log") for _ in range(repeat))
    s = np.load(out / "state.npz")
    summ = json.loads((out / "summary.json").read_text())
    nf = summ["n_fluid"]
    res = laplace_error(s["positions"][:nf], s["pressure"][:nf], s["phase"][:nf] == 1, HDX * DX)
    return dict(code="refsph", t_end=t_end, threads=threads, wall=wall, steps=summ["steps"],
                sim_time=summ["sim_time"], status=summ["status"], **res)


LOAD_PYSPH = """
import json, sys
import numpy as np
from pysph.solver.utils import get_files, load
f = get_files(sys.argv[1])[-1]
d = load(f)
a = d["arrays"]["fluid"]
np.savez(sys.argv[2], x=a.x, y=a.y, p=a.p, color=a.color, t=d["solver_data"]["t"],
         count=d["solver_data"]["count"])
"""


LOAD_PYSPH_SERIES = """
import sys
import numpy as np
from pysph.solver.utils import get_files, load
t0 = float(sys.argv[3])
rows = []
for f in get_files(sys.argv[1]):
    d = load(f)
    t = d["solver_data"]["t"]
    if t >= t0 - 1e-12:
        a = d["arrays"]["fluid"]
        rows.append((t, a.x.copy(), a.y.copy(), a.p.copy(), a.color.copy()))
np.savez(sys.argv[2], t=np.array([r[0] for r in rows]), x=np.array([r[1] for r in rows]),
         y=np.array([r[2] for r in rows]), p=np.array([r[3] for r in rows]), color=np.array([r[4] for r in rows]))
"""

PYSPH_DT = 0.9 * min(0.25 * HDX * DX / (1.1 * C0), 0.125 * (HDX * DX) ** 2 / NU)   # square_droplet.py's fixed dt


def window_summary(times, errors, t_end: float, window: float) -> dict:
    """Mean, min and max of the Laplace errors sampled at `times` within [t_end - window, t_end]."""
    t, e = np.asarray(times, dtype=np.float64), np.asarray(errors, dtype=np.float64)
    sel = t >= t_end - window - 1e-12
    if not sel.any():
        raise RuntimeError(f"no sample in the window [{t_end - window:g}, {t_end:g}] s")
    return dict(window=window, window_samples=int(sel.sum()), window_mean_error=float(e[sel].mean()),
                window_min_error=float(e[sel].min()), window_max_error=float(e[sel].max()))


def accuracy_refsph(t_end: float, window: float, sample_dt: float) -> dict:
    """Untimed: refsph in this process, the Laplace error sampled every `sample_dt` over the window."""
    from refsph.simulation import Simulation
    sim = Simulation(refsph_scene())
    nf = sim.nf
    times, errors, t_next = [], [], t_end - window
    while sim.time < t_end - 1e-12:
        sim.step()
        if sim.time >= t_next - 1e-12 or sim.time >= t_end - 1e-12:          # the final state always
            times.append(sim.time)
            liquid = sim.fluid_props["phase"] == 1          # per sample: a rebuild re-sorts the particles
            errors.append(laplace_error(sim.x[:nf], sim.last_eval.pressure[:nf], liquid, HDX * DX)["laplace_error"])
            t_next = sim.time + sample_dt
    return dict(code="refsph", t_end=t_end, **window_summary(times, errors, t_end, window),
                sample_times=times, sample_errors=errors)


def accuracy_pysph(python: str, t_end: float, window: float, sample_dt: float, out: Path) -> dict:
    """Untimed: PySPH writing its particles every ~`sample_dt` (--pfreq), the Laplace error of each output in the
    window."""
    out.mkdir(parents=True, exist_ok=True)
    pfreq = max(1, int(round(sample_dt / PYSPH_DT)))
    run = out / "series"
    shutil.rmtree(run, ignore_errors=True)
    cmd = [python, "-m", PYSPH_MODULE, "--scheme", "adami", "--pfreq", str(pfreq), "--tf", repr(t_end), "-d", str(run)]
    timed(cmd, thread_env(1), out / "series.log")
    subprocess.run([python, "-c", LOAD_PYSPH_SERIES, str(run), str(out / "series.npz"), repr(t_end - window)],
                   env=thread_env(1), check=True)
    shutil.rmtree(run, ignore_errors=True)
    f = np.load(out / "series.npz")
    errors = [laplace_error(np.stack([x, y], 1), p, c > 0.5, HDX * DX)["laplace_error"]
              for x, y, p, c in zip(f["x"], f["y"], f["p"], f["color"])]
    return dict(code="pysph", t_end=t_end, **window_summary(f["t"], errors, t_end, window),
                sample_times=[float(t) for t in f["t"]], sample_errors=[float(e) for e in errors])


def pysph_available(python: str) -> str | None:
    """None if `python` imports PySPH, else the reason."""
    r = subprocess.run([python, "-c", "import pysph, pysph.solver.application; print(pysph.__version__)"],
                       capture_output=True, text=True)
    return None if r.returncode == 0 else (r.stderr.strip().splitlines() or ["import failed"])[-1]


def run_pysph(python: str, t_end: float, threads: int, out: Path, repeat: int) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    env = thread_env(threads)
    base = [python, "-m", PYSPH_MODULE, "--scheme", "adami", "--pfreq", "100000000"]
    if threads > 1:
        base.append("--openmp")
    warm = out / "warmup"
    timed(base + ["--tf", "3e-4", "-d", str(warm)], env, out / "warmup.log")      # compiles the equations
    shutil.rmtree(warm, ignore_errors=True)
    cmd = base + ["--tf", repr(t_end), "-d", str(out / "run")]
    walls = []
    for _ in range(repeat):
        shutil.rmtree(out / "run", ignore_errors=True)
        walls.append(timed(cmd, env, out / "run.log"))
    subprocess.run([python, "-c", LOAD_PYSPH, str(out / "run"), str(out / "final.npz")], env=env, check=True)
    f = np.load(out / "final.npz")
    x = np.stack([f["x"], f["y"]], 1)
    res = laplace_error(x, f["p"], f["color"] > 0.5, HDX * DX)
    return dict(code="pysph", t_end=t_end, threads=threads, wall=min(walls), steps=int(f["count"]),
                sim_time=float(f["t"]), status="completed", **res)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-end", type=float, action="append", help="end time(s) in s (default: 0.1 and 0.5)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="thread counts (default: 1 2)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per case; the fastest is kept (default 1)")
    ap.add_argument("--pysph-python", default=sys.executable, help="the Python that has PySPH (default: this one)")
    ap.add_argument("--no-pysph", action="store_true", help="run the refsph side only")
    ap.add_argument("--work", default="logs/verification/pysph", help="run folders (default: %(default)s)")
    ap.add_argument("--out", default=None, help="JSON lines of the results (default: WORK/compare.jsonl)")
    ap.add_argument("--window", type=float, default=0.1,
                    help="untimed accuracy pass: mean Laplace error over [t_end - W, t_end] (default 0.1 s; 0: none)")
    ap.add_argument("--sample-dt", type=float, default=0.002, help="sampling interval of that pass (default 0.002 s)")
    a = ap.parse_args(argv)
    t_ends = a.t_end or [0.1, 0.5]
    for t in t_ends:
        if not 0 < t < math.inf:
            ap.error(f"--t-end {t}: must be > 0 s")
    if not 0 <= a.window < min(t_ends):
        ap.error(f"--window {a.window}: must be >= 0 s and below the smallest --t-end ({min(t_ends):g} s)")
    if a.window > 0 and not 0 < a.sample_dt <= a.window:
        ap.error(f"--sample-dt {a.sample_dt}: must be > 0 s and at most --window ({a.window:g} s)")
    if any(n < 1 for n in a.threads) or a.repeat < 1:
        ap.error("--threads and --repeat: must be >= 1")
    work = Path(a.work)
    out = Path(a.out) if a.out else work / "compare.jsonl"
    work.mkdir(parents=True, exist_ok=True)
    reason = None if not a.no_pysph else "--no-pysph"
    if reason is None:
        reason = pysph_available(a.pysph_python)
        if reason:
            print(f"PySPH is not importable by {a.pysph_python} ({reason}): running the refsph side only; install "
                  f"it (pip install pysph, which compiles with Cython) or pass --pysph-python", flush=True)
    print(f"square droplet 80 x 80, sigma/R = {EXPECTED:.4f} (R = {R:.5f})", flush=True)
    rows = []
    with open(out, "a") as log:
        for t in t_ends:
            for n in a.threads:
                pair = {}
                for code in ("refsph", "pysph"):
                    if code == "pysph" and reason:
                        continue
                    folder = work / f"{code}_t{t:g}_threads{n}"
                    try:
                        r = (run_refsph(t, n, folder, a.repeat) if code == "refsph"
                             else run_pysph(a.pysph_python, t, n, folder, a.repeat))
                    except (RuntimeError, subprocess.CalledProcessError, OSError) as e:
                        print(f"{code} t = {t:g} threads {n}: failed: {e}", flush=True)
                        continue
                    pair[code] = r
                    rows.append(r)
                    log.write(json.dumps(r) + "\n")
                    log.flush()
                    print(f"{code:<7} t = {t:<4g} threads {n}: wall {r['wall']:8.2f} s, {r['steps']:6d} steps, "
                          f"Laplace jump {r['jump']:.4f} (error {100 * r['laplace_error']:+.2f}%)", flush=True)
                if len(pair) == 2:
                    ratio = pair["refsph"]["wall"] / pair["pysph"]["wall"]
                    print(f"  t = {t:g}, {n} thread(s): refsph / PySPH wall time = {ratio:.3f} ({1 / ratio:.1f}x); "
                          f"Laplace error refsph {100 * pair['refsph']['laplace_error']:+.2f}% vs PySPH "
                          f"{100 * pair['pysph']['laplace_error']:+.2f}%", flush=True)
        if a.window > 0:
            for t in t_ends:
                acc = {}
                for code in ("refsph", "pysph"):
                    if code == "pysph" and reason:
                        continue
                    try:
                        r = (accuracy_refsph(t, a.window, a.sample_dt) if code == "refsph" else
                             accuracy_pysph(a.pysph_python, t, a.window, a.sample_dt, work / f"pysph_t{t:g}_window"))
                    except (RuntimeError, subprocess.CalledProcessError, OSError) as e:
                        print(f"{code} t = {t:g} accuracy pass: failed: {e}", flush=True)
                        continue
                    acc[code] = r
                    log.write(json.dumps(r) + "\n")
                    log.flush()
                    print(f"{code:<7} t = {t - a.window:g}..{t:g} s ({r['window_samples']} samples): mean Laplace "
                          f"error {100 * r['window_mean_error']:+.2f}% (range {100 * r['window_min_error']:+.2f}% to "
                          f"{100 * r['window_max_error']:+.2f}%)", flush=True)
                if len(acc) == 2:
                    print(f"  t = {t - a.window:g}..{t:g} s: mean Laplace error refsph "
                          f"{100 * acc['refsph']['window_mean_error']:+.2f}% vs PySPH "
                          f"{100 * acc['pysph']['window_mean_error']:+.2f}%", flush=True)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
