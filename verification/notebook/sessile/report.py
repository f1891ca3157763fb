"""Tables and plots from logs/verification/sweep.jsonl (theta sweep, Fig. 12) and sessile.jsonl (Fig. 11 KE).

    python -m verification.notebook.sessile.report [--sweep FILE ...] [--png-dir verification/sessile] [--tag NAME]

Writes NAME_history.png (kinetic energy and cap angle against time), NAME_history.csv and NAME_shapes.png.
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
    p.add_argument("--sweep", nargs="+", default=["logs/verification/sweep.jsonl"])
    p.add_argument("--png-dir", default="verification/sessile")
    p.add_argument("--tag", default="sweep", help="prefix of the PNG and CSV files written")
    p.add_argument("--partial", nargs="*", default=[], metavar="NX:THETA:FILE",
                   help="history CSV of a run that did not finish (sessile.py --tag writes it as it goes): "
                        "added to the history plot and CSV, not to the table")
    a = p.parse_args()
    rows = [json.loads(l) for f in a.sweep for l in open(f)]
    partial = []
    for spec in a.partial:
        nx, theta, path = spec.split(":", 2)
        d = np.genfromtxt(path, delimiter=",", names=True)
        hist = np.stack([d[k] for k in ("t_s", "kinetic_energy_J_per_m", "theta_left_deg", "theta_right_deg",
                                        "theta_cap_deg", "theta_circle_deg")], 1)
        partial.append(dict(nx=int(nx), theta_eq=float(theta), delta=0.0, gravity=float("nan"),
                            variant="paper (partial)", history=hist.tolist()))
    common = {"mu_l=0.1", "h_factor=1.5", "wall_layers=5"}

    def other(r):      # the overrides beyond the variant and the common static-run settings
        o = [x for x in r.get("overrides", []) if x not in common and not x.startswith("adjust_variant=")]
        return ", ".join(o) if o else "-"
    print("| theta_eq | variant | other settings | delta_theta | g | nx | local fit L / R | L - R | cap | circle | cap - theta_eq | "
          "t_eq (s) | KE end (J/m) | steps | wall s | status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["nx"], r.get("variant", "paper"), other(r), r["delta"], r["gravity"],
                                         r["theta_eq"])):
        teq = "not reached" if r["t_equilibrium"] is None else f"{r['t_equilibrium']:.3f}"
        cap = r.get("theta_cap_mean", float("nan"))
        circ = r.get("theta_circle_mean", float("nan"))
        ke = r["history"][-1][1]
        print(f"| {r['theta_eq']:g} | {r.get('variant', 'paper')} | {other(r)} | {r['delta']:g} | {r['gravity']:g} | {r['nx']} | "
              f"{r['theta_left']:.1f} / {r['theta_right']:.1f} | {r['asym']:+.1f} | {cap:.1f} | {circ:.1f} | "
              f"{cap - r['theta_eq']:+.1f} | {teq} | {ke:.1e} | {r['steps']} | {r['wall_time']:.0f} | "
              f"{r['status'][:30]} |")
    Path(a.png_dir).mkdir(parents=True, exist_ok=True)
    with open(Path(a.png_dir) / f"{a.tag}_history.csv", "w") as f:
        f.write("case,t_s,kinetic_energy_J_per_m,theta_left_deg,theta_right_deg,theta_cap_deg,theta_circle_deg\n")
        for r in rows + partial:
            name = f"{r.get('variant', 'paper')}_theta{r['theta_eq']:g}_delta{r['delta']:g}_nx{r['nx']}_g{r['gravity']:g}"
            for h in r["history"]:
                f.write(name + "," + ",".join(f"{v:.6g}" for v in (list(h) + [float("nan")] * 6)[:6]) + "\n")
    fig, axs = plt.subplots(1, 2, figsize=(12, 4))
    for r in rows + partial:
        h = np.array(r["history"])
        lab = f"{r.get('variant', 'paper')} theta_eq {r['theta_eq']:g}, delta {r['delta']:g}, nx {r['nx']}"
        axs[0].semilogy(h[:, 0], h[:, 1], label=lab)
        th = h[:, 4] if h.shape[1] > 4 else 0.5 * (h[:, 2] + h[:, 3])
        axs[1].plot(h[:, 0], th - r["theta_eq"], label=lab)
    axs[0].set_xlabel("t (s)"); axs[0].set_ylabel("kinetic energy (J/m)")
    axs[1].set_xlabel("t (s)"); axs[1].set_ylabel("cap angle - theta_eq (deg)")
    axs[1].legend(fontsize=6)
    Path(a.png_dir).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(a.png_dir) / f"{a.tag}_history.png", dpi=100, bbox_inches="tight")
    fig, ax = plt.subplots(figsize=(10, 4))
    for r in rows:
        x = np.array(r["liquid_positions"])
        ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, s=2, label=f"{r.get('variant', 'paper')} {r['theta_eq']:g}")
    ax.set_aspect("equal"); ax.set_xlabel("x (mm)"); ax.set_ylabel("y (mm)"); ax.legend(fontsize=6)
    fig.savefig(Path(a.png_dir) / f"{a.tag}_shapes.png", dpi=100, bbox_inches="tight")


if __name__ == "__main__":
    main()
