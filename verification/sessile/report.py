"""Tables and plots from logs/verification/sweep.jsonl (theta sweep, Fig. 12) and sessile.jsonl (Fig. 11 KE).

    python verification/sessile/report.py [--sweep FILE] [--png-dir verification/sessile]
"""
import argparse
import json
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--sweep", default="logs/verification/sweep.jsonl")
    p.add_argument("--png-dir", default="verification/sessile")
    a = p.parse_args()
    rows = [json.loads(l) for l in open(a.sweep)]
    print("| theta_eq | delta_theta | g | nx | theta left | theta right | error L / R | L - R | t_eq (s) | steps | wall s | status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["delta"], r["gravity"], r["nx"], r["theta_eq"])):
        teq = "not reached" if r["t_equilibrium"] is None else f"{r['t_equilibrium']:.3f}"
        print(f"| {r['theta_eq']:g} | {r['delta']:g} | {r['gravity']:g} | {r['nx']} | {r['theta_left']:.1f} | "
              f"{r['theta_right']:.1f} | {r['err_left']:+.1f} / {r['err_right']:+.1f} | {r['asym']:+.1f} | {teq} | "
              f"{r['steps']} | {r['wall_time']:.0f} | {r['status'][:30]} |")
    fig, axs = plt.subplots(1, 2, figsize=(12, 4))
    for r in rows:
        h = np.array(r["history"])
        lab = f"theta_eq {r['theta_eq']:g}, delta {r['delta']:g}, nx {r['nx']}"
        axs[0].semilogy(h[:, 0], h[:, 1], label=lab)
        axs[1].plot(h[:, 0], 0.5 * (h[:, 2] + h[:, 3]) - r["theta_eq"], label=lab)
    axs[0].set_xlabel("t (s)"); axs[0].set_ylabel("kinetic energy (J/m)")
    axs[1].set_xlabel("t (s)"); axs[1].set_ylabel("mean measured theta - theta_eq (deg)")
    axs[1].legend(fontsize=6)
    Path(a.png_dir).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(a.png_dir) / "sweep_history.png", dpi=100, bbox_inches="tight")
    fig, ax = plt.subplots(figsize=(10, 4))
    for r in rows:
        x = np.array(r["liquid_positions"])
        ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, s=2, label=f"{r['theta_eq']:g}")
    ax.set_aspect("equal"); ax.set_xlabel("x (mm)"); ax.set_ylabel("y (mm)"); ax.legend(fontsize=6)
    fig.savefig(Path(a.png_dir) / "sweep_shapes.png", dpi=100, bbox_inches="tight")


if __name__ == "__main__":
    main()
