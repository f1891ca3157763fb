"""Side-by-side step cost of this checkout against another git revision, measured in one run.

    python -m verification.bench_versions REV [--steps 100] [--warmup 20] [--repeat 3]

REV is checked out into a temporary git worktree; each case is timed in a fresh subprocess of each version,
the versions alternating case by case and round by round (a load on the machine then hits both alike).  The
cases use the same method in both versions: the periodic square droplet (80 x 80, density ratio 1, no walls)
and the sessile lump at 50x25 and 100x50 with Eq. 21, h = dx, three dummy layers (the method both versions
have).  Prints per case the best per-run median in microseconds per particle-step for each version and their
ratio (this checkout / REV).  Machines are shared and noisy: read the ratios, not the absolute figures.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HARNESS = r'''
import json, sys, time
import numpy as np
from refsph.simulation import Simulation
from refsph.scenes import builtin_scene
case, steps, warmup = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
import refsph.scene
if "method" in refsph.scene.Scene.__dataclass_fields__:      # this API: case + method
    from refsph.scene import apply_overrides
    if case == "droplet":
        s = builtin_scene("square-drop").replace(name="bench", box_x=1.0, box_y=1.0, nx=80, lump_x=0.3, lump_y=0.3,
                                                 rho_l=1.0, rho_g=1.0, mu_l=0.05, mu_g=0.05, sigma=1.0, gravity=0.0)
        s = apply_overrides(s, ["numerics.h_factor=1.0", "numerics.c_l=10.0"])
    else:
        s = apply_overrides(builtin_scene("sessile").replace(nx=int(case)),
                            ["numerics.h_factor=1.0", "wall.layers=3", "contact=virtual-interface", "contact.adjust=eq21"])
else:                                   # the flat scene of older revisions
    from refsph.scene import Scene
    if case == "droplet":
        s = Scene(kind="square-drop", name="bench", boundary="periodic", box_x=1.0, box_y=1.0, nx=80, lump_x=0.3,
                  lump_y=0.3, rho_l=1.0, rho_g=1.0, mu_l=0.05, mu_g=0.05, sigma=1.0, gravity=0.0, c_l=10.0)
    else:
        s = builtin_scene("sessile").replace(nx=int(case))
sim = Simulation(s)
for _ in range(warmup):
    sim.step()
ts = []
for _ in range(steps):
    t = time.perf_counter()
    sim.step()
    ts.append(time.perf_counter() - t)
print(json.dumps(dict(n=sim.n, us=float(np.median(ts)) / sim.n * 1e6, src=refsph.scene.__file__)))
'''


def time_case(tree: Path, case: str, steps: int, warmup: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    env["PYTHONNOUSERSITE"] = "1"
    r = subprocess.run([sys.executable, "-c", HARNESS, case, str(steps), str(warmup)], cwd=tree, env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"bench_versions: case {case} failed in {tree}:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("rev", help="git revision to compare against (e.g. main~3, a commit)")
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--warmup", type=int, default=20)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cases", default="droplet,50,100", help="comma list of: droplet, 50, 100, 200")
    a = p.parse_args(argv)
    here = Path(__file__).resolve().parents[1]
    cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "rev"
        subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", "-q", str(other), a.rev], check=True)
        try:
            res = {(v, c): [] for v in ("this", "rev") for c in cases}
            for k in range(a.repeat):
                for c in cases:
                    for v, tree in (("this", here), ("rev", other)) if k % 2 == 0 else (("rev", other), ("this", here)):
                        res[(v, c)].append(time_case(tree, c, a.steps, a.warmup))
                print(f"round {k + 1} of {a.repeat} done", flush=True)
        finally:
            subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(other)], check=False)
    print(f"\nmedian of {a.steps} steps after {a.warmup}, best of {a.repeat} interleaved runs, us per particle-step")
    print(f"| case | particles | this checkout | {a.rev} | ratio this / {a.rev} |")
    print("|---|---|---|---|---|")
    for c in cases:
        t = min(r["us"] for r in res[("this", c)])
        o = min(r["us"] for r in res[("rev", c)])
        name = "periodic square droplet 80x80" if c == "droplet" else f"sessile lump {c}x{int(c) // 2}, Eq. 21, h = dx"
        print(f"| {name} | {res[('this', c)][0]['n']} | {t:.3f} | {o:.3f} | {t / o:.3f} |")


if __name__ == "__main__":
    main()
