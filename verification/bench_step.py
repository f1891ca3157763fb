"""Step benchmark: microseconds per particle-step (fluid + dummies), pairs per particle and neighbour
rebuilds per 100 steps, median over timed steps after a warm-up, for the floor-lump scene at about 1.5k,
6k and 24k particles and the periodic square droplet at 80 x 80 (density ratio 1, a 0.3 x 0.3 lump in a
1 x 1 box), with both integrators.  The floor lumps use the method of the earlier measurements (and of
`bench_versions.py`): h = dx, 3 dummy layers with Eq. 21 (`OLD_DEFAULT` of verification/methods.py); the
`default` rows are the default run itself (`refsph run`: the Fig. 9 scene with the `refsph` preset and its
measured-angle contact force) at 50x25 and 100x50, so the walled scene with the default contact model is
compared with the droplet in the same run.

    python -m verification.bench_step [--steps 100] [--warmup 20] [--quick] [--repeat 1] [--log-every 50]
                                      [--no-recording | --recording-only]

With --repeat R every case is measured R times, the repeats interleaved (each round runs every case once), and
the table gives each case's best per-run median (another job on the machine only ever adds time, so the best
run is the closest to the code's own cost), the median of the R per-run medians, and their range; the ratios
are taken from the best runs.

A second table measures the rerun recording: two identical simulations advanced in alternation, one with a
`Recorder` (every stage, particle fields every --log-every steps) and one without, mean step cost of each
and their ratio (means), the median cost of the logging call on plain and on field steps, how much the file grows per
field frame (with the K steps of per-step scalars sent with it) and the file size per step.  With
recording off `refsph run` makes no recording call at all (`record=False` creates no recorder).

Machines are shared and noisy: compare ratios measured in one run, not absolute figures across runs.
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from refsph.scene import Scene, apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation
from verification.methods import old_default


def square_droplet(integrator):
    s = Scene(kind="square-drop", name="square-droplet-80", boundary="periodic", box_x=1.0, box_y=1.0, nx=80,
              lump_x=0.3, lump_y=0.3, rho_l=1.0, rho_g=1.0, mu_l=0.05, mu_g=0.05, sigma=1.0, gravity=0.0)
    return apply_overrides(s, ["contact=none", "numerics.h_factor=1.0", "numerics.c_l=10.0",
                               f"numerics.integrator={integrator}"])


def floor_lump(nx, integrator):
    return apply_overrides(old_default(builtin_scene("sessile").replace(nx=nx)), [f"numerics.integrator={integrator}"])


def default_run(resolution, integrator):
    """The default run's scene (`refsph run`: Fig. 9, the `refsph` preset) at `resolution`."""
    return apply_overrides(builtin_scene("fig9"), [f"resolution={resolution}", f"numerics.integrator={integrator}"])


def bench(scene, steps, warmup):
    sim = Simulation(scene)
    for _ in range(warmup):
        sim.step()
    b0 = sim.verlet.builds
    ts = np.empty(steps)
    pairs = []
    for k in range(steps):
        t = time.perf_counter()
        sim.step()
        ts[k] = time.perf_counter() - t
        pairs.append(sim.pair_count)
    return dict(n=sim.n, us=float(np.median(ts)) / sim.n * 1e6, us_mean=float(ts.mean()) / sim.n * 1e6,
                pairs=float(np.mean(pairs)) / sim.n, rebuilds=100.0 * (sim.verlet.builds - b0) / steps,
                evals=sim.evaluations)


def bench_recording(scene, steps, warmup, log_every, folder):
    """Step cost with and without a Recorder, measured in alternation on two identical simulations."""
    from refsph.recording import Recorder
    off, on = Simulation(scene), Simulation(scene)
    path = os.path.join(folder, "bench.rrd")
    rec = Recorder(path, on, log_every)
    for _ in range(warmup):
        off.step()
        on.step()
        rec.log_step()
    t_off, t_on, t_log, field = np.empty(steps), np.empty(steps), np.empty(steps), np.zeros(steps, bool)
    for k in range(steps):
        t = time.perf_counter()
        off.step()
        t_off[k] = time.perf_counter() - t
        t = time.perf_counter()
        on.step()
        t1 = time.perf_counter()
        rec.log_step()
        t_on[k] = time.perf_counter() - t
        t_log[k] = time.perf_counter() - t1
        field[k] = on.step_count % log_every == 0
    # size: flush around field steps and note how much the file grew (one frame + K steps of scalars)
    grow = []
    for _ in range(3):
        while (on.step_count + 1) % log_every:
            on.step()
            rec.log_step()
        rec.rec.flush()
        s0 = os.path.getsize(path)
        on.step()
        rec.log_step()
        rec.rec.flush()
        grow.append(os.path.getsize(path) - s0)
    rec.close("completed: benchmark")
    n = on.n
    return dict(n=n, off=t_off.mean() / n * 1e6, on=t_on.mean() / n * 1e6, ratio=t_on.mean() / t_off.mean(),
                log_plain_ms=float(np.median(t_log[~field])) * 1e3 if (~field).any() else float("nan"),
                log_field_ms=float(np.median(t_log[field])) * 1e3 if field.any() else float("nan"),
                bytes_frame=float(np.mean(grow)), total=os.path.getsize(path), total_steps=on.step_count)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--warmup", type=int, default=20)
    p.add_argument("--quick", action="store_true", help="skip the 24k case")
    p.add_argument("--repeat", type=int, default=1,
                   help="measure every case R times, interleaved; report the best per-run median and the spread")
    p.add_argument("--log-every", type=int, default=50, help="recording table: particle fields every K steps")
    p.add_argument("--no-recording", action="store_true", help="skip the recording table")
    p.add_argument("--recording-only", action="store_true", help="only the recording table")
    p.add_argument("--profile", action="store_true",
                   help="only the profile table: where a plain force evaluation and a pair-list rebuild of the "
                        "periodic square droplet (kdk) spend their time")
    a = p.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}; median of {a.steps} steps after {a.warmup} warm-up steps")
    if a.recording_only:
        return bench_recording_table(a)
    if a.profile:
        return profile_table(a)
    cases = [("floor lump 50x25", lambda i: floor_lump(50, i)), ("floor lump 100x50", lambda i: floor_lump(100, i))]
    if not a.quick:
        cases.append(("floor lump 200x100", lambda i: floor_lump(200, i)))
    cases += [("default 50x25", lambda i: default_run("50x25", i)), ("default 100x50", lambda i: default_run("100x50", i)),
              ("periodic square droplet 80x80", square_droplet)]
    if a.repeat < 1:
        p.error(f"--repeat must be >= 1, got {a.repeat}")
    if a.repeat > 1:
        return repeat_table(a, cases)
    rows = []
    print("| case | integrator | particles | us/particle-step (median) | mean | pairs/particle | rebuilds/100 steps |")
    print("|---|---|---|---|---|---|---|")
    for name, mk in cases:
        for integ in ("kdk", "pc"):
            r = bench(mk(integ), a.steps, a.warmup)
            rows.append((name, integ, r))
            print(f"| {name} | {integ} | {r['n']} | {r['us']:.2f} | {r['us_mean']:.2f} | {r['pairs']:.1f} | "
                  f"{r['rebuilds']:.1f} |", flush=True)
    print_ratios(rows)
    if not a.no_recording:
        bench_recording_table(a)


def print_ratios(rows):
    """The issue's two ratio targets from (case, integrator, result) rows."""
    for integ in ("kdk", "pc"):
        fl = [r for n, i, r in rows if i == integ and n.startswith("floor")]
        print(f"{integ}: per-particle cost, largest / smallest floor lump = {fl[-1]['us'] / fl[0]['us']:.2f}")
        sq = [r for n, i, r in rows if i == integ and n.startswith("periodic")][0]
        print(f"{integ}: floor lump 100x50 / periodic square droplet = {fl[1]['us'] / sq['us']:.2f}")
        de = [r for n, i, r in rows if i == integ and n == "default 100x50"]
        if de:
            print(f"{integ}: default 100x50 (measured-angle contact force) / periodic square droplet = "
                  f"{de[0]['us'] / sq['us']:.2f}")


def best_of(runs):
    """Summary of repeated bench() results: the best run (least median) with the median and range of the
    per-run medians, and the per-run medians themselves."""
    us = np.array([r["us"] for r in runs])
    best = dict(runs[int(np.argmin(us))])
    best.update(us_median_of_runs=float(np.median(us)), us_min=float(us.min()), us_max=float(us.max()),
                us_runs=us.tolist())
    return best


def repeat_table(a, cases):
    """Every case measured a.repeat times, interleaved; the table of best runs, then the ratios from them."""
    keys = [(name, integ, mk) for name, mk in cases for integ in ("kdk", "pc")]
    runs = {(name, integ): [] for name, integ, _ in keys}
    for k in range(a.repeat):
        for name, integ, mk in keys:
            runs[(name, integ)].append(bench(mk(integ), a.steps, a.warmup))
        print(f"round {k + 1} of {a.repeat} done", flush=True)
    print(f"\n| case | integrator | particles | us/particle-step, best run's median | median of {a.repeat} runs | "
          "range of the runs | best run's mean | pairs/particle | rebuilds/100 steps |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for name, integ, _ in keys:
        r = best_of(runs[(name, integ)])
        rows.append((name, integ, r))
        print(f"| {name} | {integ} | {r['n']} | {r['us']:.2f} | {r['us_median_of_runs']:.2f} | "
              f"{r['us_min']:.2f}-{r['us_max']:.2f} | {r['us_mean']:.2f} | {r['pairs']:.1f} | {r['rebuilds']:.1f} |")
    print_ratios(rows)
    return rows


def profile_table(a, top=14):
    """cProfile self time per function over `a.steps` force evaluations at one fixed state (no rebuild: the
    median step), and over 10 pair-list rebuilds, of the periodic square droplet (kdk).  Shares are of the
    profiled total (the profiler adds its own overhead per call, so compare shares, not absolute times)."""
    import cProfile
    import pstats
    sim = Simulation(square_droplet("kdk"))
    for _ in range(a.warmup):
        sim.step()
    x, u, xall = sim.x.copy(), sim.u.copy(), sim.all_positions()
    sim.evaluate(x, u)
    t = time.perf_counter()
    for _ in range(a.steps):
        sim.evaluate(x, u)
    t_eval = (time.perf_counter() - t) / a.steps
    t = time.perf_counter()
    for _ in range(10):
        sim.build_pairs(xall)
    t_build = (time.perf_counter() - t) / 10
    print(f"periodic square droplet 80x80: {sim.n} particles, {sim.pair_count} pairs (half list, 3h + skin), "
          f"{len(sim.band_pairs)} surface-tension band pairs; one evaluation {t_eval * 1e3:.2f} ms "
          f"({t_eval / sim.n * 1e6:.2f} us/particle), one rebuild {t_build * 1e3:.2f} ms "
          f"({t_build / t_eval:.1f} evaluations)")
    for what, fn, reps in (("force evaluation (no rebuild)", lambda: sim.evaluate(x, u), a.steps),
                           ("pair-list rebuild", lambda: sim.build_pairs(xall), 10)):
        pr = cProfile.Profile()
        pr.enable()
        for _ in range(reps):
            fn()
        pr.disable()
        st = pstats.Stats(pr).stats
        rows = sorted(((v[2], v[0], k) for k, v in st.items()), reverse=True)
        total = sum(r[0] for r in rows)
        print(f"\n{what}, {reps} calls, self time by function (cProfile):")
        print("| function | calls per call | share of self time |")
        print("|---|---|---|")
        for tt, nc, (f, line, name) in rows[:top]:
            where = f"{os.path.basename(f)}:{name}" if f != "~" else name
            print(f"| `{where}` | {nc / reps:.0f} | {100 * tt / total:.1f}% |")


def bench_recording_table(a):
    import tempfile
    K = a.log_every
    print(f"\nrecording (every stage, fields every {K} steps; kdk; mean over {a.steps} alternated steps):")
    print("| case | particles | off us/particle-step | on | on/off | log call, plain step (ms, median) | log call, "
          "field step (ms, median) | kB per frame + K steps | file kB/step |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        rcases = [("floor lump 50x25", floor_lump(50, "kdk")), ("floor lump 100x50", floor_lump(100, "kdk"))]
        for name, sc in rcases:
            r = bench_recording(sc, a.steps, a.warmup, K, d)
            print(f"| {name} | {r['n']} | {r['off']:.2f} | {r['on']:.2f} | {r['ratio']:.3f} | {r['log_plain_ms']:.2f} | "
                  f"{r['log_field_ms']:.1f} | {r['bytes_frame'] / 1e3:.0f} | {r['total'] / r['total_steps'] / 1e3:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
