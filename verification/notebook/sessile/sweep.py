"""Theta sweep (paper Fig. 12): run sessile.py cases two at a time.

    python -m verification.notebook.sessile.sweep --nx 100 --g 0 --delta 0 --t-end 0.04 [--thetas 30 60 90 120 150]
"""
import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--thetas", type=float, nargs="+", default=[30, 60, 90, 120, 150])
    p.add_argument("--delta", type=float, default=0.0)
    p.add_argument("--nx", type=int, default=100)
    p.add_argument("--g", type=float, default=0.0)
    p.add_argument("--t-end", type=float, default=0.04)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--out", default="logs/verification/sweep.jsonl")
    a = p.parse_args()

    def one(th):
        cmd = [sys.executable, str(HERE / "sessile.py"), "--theta", str(th), "--delta", str(a.delta), "--nx", str(a.nx),
               "--g", str(a.g), "--t-end", str(a.t_end), "--out", a.out] + sum((["--set", s] for s in a.set), [])
        return subprocess.run(cmd, capture_output=True, text=True).stdout.strip()

    with ThreadPoolExecutor(a.jobs) as ex:
        for line in ex.map(one, a.thetas):
            print(line, flush=True)


if __name__ == "__main__":
    main()
