"""Plot a state.npz (particles by phase, dummies by colour type):
    python -m verification.sessile.plot_state STATE OUT.png [--zoom X0 X1 Y0 Y1]   (zoom in mm)"""
import argparse
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main(path, out, zoom=None):
    s = np.load(path)
    x, ph, col = s["positions"], s["phase"], s["colour"]
    fig, ax = plt.subplots(figsize=(10, 5))
    c = np.where(ph == 1, "tab:blue", np.where(ph == 0, "lightgray", np.where(col == 1, "navy", "dimgray")))
    ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, s=4, c=c)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"t = {float(s['time']):.4f} s, step {int(s['step'])}")
    if zoom:
        ax.set_xlim(zoom[0], zoom[1])
        ax.set_ylim(zoom[2], zoom[3])
    fig.savefig(out, dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("state", help="a state.npz written by refsph run (or a verification script)")
    ap.add_argument("out", help="the PNG to write")
    ap.add_argument("--zoom", nargs=4, type=float, metavar=("X0", "X1", "Y0", "Y1"), help="axis limits in mm")
    a = ap.parse_args()
    if not Path(a.state).is_file():
        ap.error(f"no such file: {a.state}")
    sys.exit(main(a.state, a.out, a.zoom))
