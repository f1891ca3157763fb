"""Both cores inside one run: step cost of the Fig. 9 case with the pair work on 1 and on 2 threads
(`Simulation(threads=N)`, `refsph run --threads N`), side by side, and whether the results depend on it.

For each resolution three simulations of the same scene are advanced in alternation (one step each per round,
so that another job on the machine slows all of them alike): A with N = 1, B and C with N = 2.  The table gives
the median step cost of A and B, their ratio, the pair count, and the state comparisons after the timed
steps: B against C (N = 2 twice) and B against A (N = 2 against N = 1), bit for bit over every array of
state.npz (`Simulation.state_arrays`), and the largest relative difference if not.

    python -m verification.bench_threads [--steps 200] [--warmup 20] [--resolutions 50x25,100x50]

Machines are shared and noisy: compare the ratios measured in one run, not absolute figures across runs.
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation


def compare(a: dict, b: dict):
    """(bit-identical, largest relative difference over the float arrays) of two state_arrays dicts."""
    same, rel = True, 0.0
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.shape != y.shape or x.tobytes() != y.tobytes():
            same = False
            if x.shape == y.shape and x.dtype.kind == "f":
                rel = max(rel, float(np.max(np.abs(x - y)) / max(float(np.max(np.abs(x))), 1e-300)))
            else:
                rel = float("inf")
    return same, rel


def bench(resolution: str, steps: int, warmup: int):
    scene = apply_overrides(builtin_scene("fig9"), [f"resolution={resolution}"])
    sims = [Simulation(scene, threads=t) for t in (1, 2, 2)]
    for _ in range(warmup):
        for s in sims:
            s.step()
    ts = np.empty((3, steps))
    pairs = []
    for k in range(steps):
        for m, s in enumerate(sims):
            t = time.perf_counter()
            s.step()
            ts[m, k] = time.perf_counter() - t
        pairs.append(sims[0].pair_count)
    states = [s.state_arrays() for s in sims]
    for s in sims:
        s.blocks.close()
    ms1, ms2 = 1e3 * np.median(ts[0]), 1e3 * np.median(ts[1])
    twice = compare(states[1], states[2])
    vs1 = compare(states[0], states[1])
    return dict(resolution=resolution, n=sims[0].n, pairs=float(np.mean(pairs)), ms1=ms1, ms2=ms2, ratio=ms1 / ms2,
                twice=twice, vs1=vs1)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--warmup", type=int, default=20)
    p.add_argument("--resolutions", default="50x25,100x50")
    a = p.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"NumPy {np.__version__}; load average at start {load:.2f}; {a.steps} timed steps after {a.warmup}")
    print(f"{'case':<12} {'particles':>9} {'pairs':>8} {'N=1 ms':>8} {'N=2 ms':>8} {'ratio':>6}  "
          f"{'N=2 twice':<18} {'N=2 vs N=1':<18}")
    for res in a.resolutions.split(","):
        r = bench(res.strip(), a.steps, a.warmup)

        def cmp(c):
            return "bit-identical" if c[0] else f"differ, rel {c[1]:.1e}"
        print(f"fig9 {r['resolution']:<7} {r['n']:>9} {r['pairs']:>8.0f} {r['ms1']:>8.2f} {r['ms2']:>8.2f} "
              f"{r['ratio']:>6.3f}  {cmp(r['twice']):<18} {cmp(r['vs1']):<18}", flush=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average at end {load:.2f}")


if __name__ == "__main__":
    main()
