"""Time to an answer, side by side: the default run (`refsph run`, the Fig. 9 case to rest) of this checkout
against another git revision, both started at once, one per core, so that both see the same machine.

    python -m verification.bench_time_to_rest REV [--resolution 100x50] [--out logs/bench_time_to_rest]

REV is checked out into a temporary git worktree and run with its own code (`python -m refsph.cli run ...
--no-record`, PYTHONPATH set to each tree, one thread each).  Prints per version the wall time, the steps,
the time to rest and the Young angle (`summary.json`), and the ratio of the wall times (REV / this checkout).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def start(tree: Path, out: Path, resolution: str):
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               MKL_NUM_THREADS="1")
    out.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-c", "import sys; from refsph.cli import main; sys.exit(main(sys.argv[1:]))", "run",
           "fig9", "--set", f"resolution={resolution}", "--no-record", "--out", str(out / "run")]
    log = open(out / "log.txt", "w")
    return subprocess.Popen(cmd, cwd=tree, env=env, stdout=log, stderr=subprocess.STDOUT), time.perf_counter()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("rev")
    p.add_argument("--resolution", default="100x50")
    p.add_argument("--out", default="logs/bench_time_to_rest")
    a = p.parse_args(argv)
    out = Path(a.out).resolve()
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "rev"
        subprocess.run(["git", "worktree", "add", "--detach", str(wt), a.rev], cwd=ROOT, check=True,
                       capture_output=True)
        try:
            runs = {"this checkout": start(ROOT, out / "this", a.resolution),
                    a.rev: start(wt, out / "rev", a.resolution)}
            rows = {}
            for name, (proc, t0) in runs.items():
                code = proc.wait()
                wall = time.perf_counter() - t0
                sub = out / ("this" if name == "this checkout" else "rev") / "run" / "summary.json"
                s = json.loads(sub.read_text()) if sub.exists() else {}
                rows[name] = dict(exit=code, wall=wall, steps=s.get("steps"), t_rest=s.get("t_rest"),
                                  angle=s.get("contact_angle_deg"), status=s.get("status"))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(wt)], cwd=ROOT, capture_output=True)
    print(f"Fig. 9 case at {a.resolution} to rest, both runs at once (one per core):")
    print("| version | status | wall (s) | steps | t_rest (s) | Young angle (deg) |")
    print("|---|---|---|---|---|---|")
    for name, r in rows.items():
        ang = "-" if r["angle"] is None else f"{r['angle']:.2f}"
        tr = "-" if r["t_rest"] is None else f"{r['t_rest']:.4f}"
        print(f"| {name} | {r['status']} (exit {r['exit']}) | {r['wall']:.0f} | {r['steps']} | {tr} | {ang} |")
    this, rev = rows["this checkout"], rows[a.rev]
    print(f"wall-time ratio {a.rev} / this checkout: {rev['wall'] / this['wall']:.2f}")
    (out / "table.json").write_text(json.dumps(rows, indent=1))
    return 0 if this["exit"] == 0 and rev["exit"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
