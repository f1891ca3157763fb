"""Final liquid particles of sessile runs against the circular cap (g = 0) of the prescribed theta_eq with the
same area, one panel per run.

    python -m verification.notebook.sessile.plot_caps FILE.jsonl [FILE.jsonl ...] --out verification/sessile/caps.png [--nx 100]
"""
import argparse
import json

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def cap_outline(theta_deg, area, xc, n=200):
    """The circular cap on y = 0 with contact angle theta and this area: (x, y) points."""
    t = np.deg2rad(theta_deg)
    R = np.sqrt(area / (t - np.sin(t) * np.cos(t)))
    yc = -R * np.cos(t)
    a = np.linspace(np.pi / 2 - t, np.pi / 2 + t, n)
    return xc + R * np.cos(a), yc + R * np.sin(a)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("files", nargs="+")
    p.add_argument("--out", default="verification/sessile/caps.png")
    p.add_argument("--nx", type=int, default=None, help="only runs at this resolution")
    a = p.parse_args()
    rows = [json.loads(l) for f in a.files for l in open(f)]
    rows = [r for r in rows if (a.nx is None or r["nx"] == a.nx) and r["gravity"] == 0]
    ncol = min(3, len(rows))
    nrow = (len(rows) + ncol - 1) // ncol
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.5 * ncol, 2.4 * nrow), squeeze=False)
    for ax in axs.flat[len(rows):]:
        ax.axis("off")
    for ax, r in zip(axs.flat, rows):
        x = np.array(r["liquid_positions"]) * 1e3
        dx = 10.0 / r["nx"]                                     # mm (box 10 mm)
        ax.plot(x[:, 0], x[:, 1], ".", ms=1.5, color="tab:blue")
        cx, cy = cap_outline(r["theta_eq"], len(x) * dx * dx, x[:, 0].mean())
        ax.plot(cx, cy, "r-", lw=1, label=f"cap {r['theta_eq']:g} deg, same area")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_aspect("equal")
        ax.set_title(f"{r.get('variant', 'paper')} {r['theta_eq']:g} deg, nx {r['nx']}: cap "
                     f"{r.get('theta_cap_mean', float('nan')):.1f}", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=6, loc="upper right")
    fig.savefig(a.out, dpi=110, bbox_inches="tight")
    print("wrote", a.out)


if __name__ == "__main__":
    main()
