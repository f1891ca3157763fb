"""Plot a state.npz (particles by phase, dummies by colour type):  python verification/sessile/plot_state.py STATE OUT.png"""
import sys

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
    main(sys.argv[1], sys.argv[2], [float(v) for v in sys.argv[3:7]] if len(sys.argv) > 6 else None)
