"""Long-run hold of a sessile drop (stability issue: "the Fig. 9 case held for at least 10x its time to
equilibrium: no drift of the contact angle beyond 0.5 deg, no particle escape, spurious velocities reported").

Reads the history CSV that `verification/sessile/sessile.py --tag TAG` writes (TAG_history.csv) and prints:
  t_eq        the time to equilibrium of sessile.py (kinetic energy below 1e-3 of its peak from then on and the
              cap angle changing by less than 0.5 deg over the next 5 ms); with --ke-frac a looser KE criterion,
              with --dtheta / --window a stricter angle criterion (a drop that still settles at 0.4 deg per 20 ms
              passes the 0.5 deg / 5 ms rule, so its hold would count the settling as drift)
  hold        t_end / t_eq (target >= 10)
  drift       over [t_eq, t_end]: max - min of the cap angle and of the circle-fit angle, and the change of the
              local-fit angles L / R between the first and the last 10% of that window (means); in 20 ms blocks
              the same for the cap angle from the interface's apex (histories that have that column)
  spurious    max |u| of all fluid and of the liquid over the last 10% of the run (m/s)

    python -m verification.sessile.long_run logs/verification/long/long50_mu01_history.csv
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from verification.sessile.sessile import equilibrium_time  # noqa: E402


MEASURES = (("cap", "theta_cap_deg"), ("circle", "theta_circle_deg"), ("local L", "theta_left_deg"),
            ("local R", "theta_right_deg"), ("cap (interface apex)", "theta_cap_interface_deg"))
# the last: sessile.interface_cap_angle, (nan in histories without that column)


def block_drift(t, v, block):
    """Over consecutive blocks of `block` seconds: (range of the samples, range of the block means, last block
    mean - first block mean).  The block means separate a drift of the angle from the jitter of one sample (at
    50x25 the cap angle moves by about 1.4 deg per 0.1 dx of the top particle's height)."""
    k = np.floor((t - t[0]) / block).astype(int)
    means = np.array([np.nanmean(v[k == b]) for b in np.unique(k) if np.any(np.isfinite(v[k == b]))])
    return float(np.nanmax(v) - np.nanmin(v)), float(means.max() - means.min()), float(means[-1] - means[0])


def analyse(csv, ke_frac=1e-3, dtheta=0.5, window=5e-3, block=0.02):
    d = np.genfromtxt(csv, delimiter=",", names=True)
    t = d["t_s"]
    hist = np.stack([t, d["kinetic_energy_J_per_m"], d["theta_left_deg"], d["theta_right_deg"], d["theta_cap_deg"],
                     d["theta_circle_deg"]], 1)
    teq = equilibrium_time(hist, ke_frac=ke_frac, dtheta=dtheta, window=window)
    out = dict(file=str(csv), t_end=float(t[-1]), t_eq=teq, ke_peak=float(hist[:, 1].max()),
               ke_end=float(hist[-1, 1]))
    w = t >= (teq if teq is not None else 0.5 * t[-1])
    tw = t[w]
    first = w & (t <= tw[0] + 0.1 * (tw[-1] - tw[0]))
    last = w & (t >= tw[-1] - 0.1 * (tw[-1] - tw[0]))
    out.update(hold=(t[-1] / teq) if teq else None,
               window=(float(tw[0]), float(tw[-1])),
               cap_range=float(np.nanmax(d["theta_cap_deg"][w]) - np.nanmin(d["theta_cap_deg"][w])),
               circle_range=float(np.nanmax(d["theta_circle_deg"][w]) - np.nanmin(d["theta_circle_deg"][w])),
               cap_first_last=(float(np.nanmean(d["theta_cap_deg"][first])),
                               float(np.nanmean(d["theta_cap_deg"][last]))),
               local_change=(float(np.nanmean(d["theta_left_deg"][last]) - np.nanmean(d["theta_left_deg"][first])),
                             float(np.nanmean(d["theta_right_deg"][last]) - np.nanmean(d["theta_right_deg"][first]))))
    nan3 = (float("nan"),) * 3
    ci = d["theta_cap_interface_deg"][w] if "theta_cap_interface_deg" in d.dtype.names else np.full(w.sum(), np.nan)
    out["cap_interface_range"] = float(np.nanmax(ci) - np.nanmin(ci)) if np.isfinite(ci).any() else float("nan")
    out["blocks"] = {name: block_drift(tw, d[col][w], block) if col in d.dtype.names and np.isfinite(d[col][w]).any()
                     else nan3 for name, col in MEASURES}
    tail = t >= t[-1] - 0.1 * t[-1]
    if "umax_m_per_s" in d.dtype.names:
        out.update(umax_tail=float(d["umax_m_per_s"][tail].max()),
                   umax_liquid_tail=float(d["umax_liquid_m_per_s"][tail].max()))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("csv", nargs="+")
    p.add_argument("--ke-frac", type=float, default=1e-3)
    p.add_argument("--dtheta", type=float, default=0.5, help="rest rule: cap angle within this (deg) ...")
    p.add_argument("--window", type=float, default=5e-3, help="... over this long (s); defaults: sessile.py's rule")
    p.add_argument("--block", type=float, default=0.02, help="block length (s) of the drift table's means")
    p.add_argument("--png", help="plot the angle histories (20 ms block means over the samples, t_eq marked) and "
                   "the kinetic energy")
    a = p.parse_args(argv)
    print(f"rest rule: kinetic energy below {a.ke_frac:g} of its peak from then on, cap angle within {a.dtheta:g} deg "
          f"over {a.window * 1e3:g} ms")
    print("| run | t_end (s) | t_eq (s) | hold t_end/t_eq | window (s) | cap range (deg) | circle range (deg) | "
          "cap first / last 10% | local L / R change (deg) | KE peak / end (J/m) | "
          "max |u| last 10%: fluid / liquid (m/s) | cap (interface apex) range (deg) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for f in a.csv:
        r = analyse(f, a.ke_frac, a.dtheta, a.window, a.block)
        rows.append(r)
        teq = "not reached" if r["t_eq"] is None else f"{r['t_eq']:.4f}"
        hold = "-" if r["hold"] is None else f"{r['hold']:.1f}"
        u = f"{r.get('umax_tail', float('nan')):.2e} / {r.get('umax_liquid_tail', float('nan')):.2e}"
        print(f"| {Path(f).name} | {r['t_end']:.3f} | {teq} | {hold} | {r['window'][0]:.3f}-{r['window'][1]:.3f} | "
              f"{r['cap_range']:.2f} | {r['circle_range']:.2f} | "
              f"{r['cap_first_last'][0]:.2f} / {r['cap_first_last'][1]:.2f} | "
              f"{r['local_change'][0]:+.2f} / {r['local_change'][1]:+.2f} | "
              f"{r['ke_peak']:.1e} / {r['ke_end']:.1e} | {u} | {r['cap_interface_range']:.2f} |")

    print(f"\nOver [t_eq, t_end], blocks of {a.block * 1e3:g} ms: range of the samples / range of the block means / "
          "last - first block mean (deg)")
    print("| run | " + " | ".join(name for name, _ in MEASURES) + " |")
    print("|---|" + "---|" * len(MEASURES))
    for r in rows:
        print(f"| {Path(r['file']).name} | " + " | ".join(
            "{:.2f} / {:.2f} / {:+.2f}".format(*r["blocks"][name]) for name, _ in MEASURES) + " |")
    if a.png:
        plot(a.csv, rows, a.png, a.block)


def plot(csvs, rows, png, block):
    """Angles (samples light, block means bold) and kinetic energy against time, one column per run."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, len(csvs), figsize=(6.5 * len(csvs), 7), squeeze=False, sharex="col")
    for k, (f, r) in enumerate(zip(csvs, rows)):
        d = np.genfromtxt(f, delimiter=",", names=True)
        t = d["t_s"]
        cols = [(name, col) for name, col in MEASURES if col in d.dtype.names and np.isfinite(d[col]).any()]
        for (name, col), c in zip(cols, ("C0", "C1", "C2", "C3", "C4")):
            v = d[col]
            ax[0, k].plot(t, v, color=c, alpha=0.25, lw=0.6)
            b = np.floor(t / block).astype(int)
            ub = [i for i in np.unique(b) if np.isfinite(v[b == i]).any()]
            ax[0, k].plot([t[b == i].mean() for i in ub], [np.nanmean(v[b == i]) for i in ub], color=c, lw=1.6,
                          label=name)
        ax[1, k].semilogy(t, d["kinetic_energy_J_per_m"], color="k", lw=0.8)
        for a_ in ax[:, k]:
            if r["t_eq"] is not None:
                a_.axvline(r["t_eq"], color="grey", ls="--", lw=0.8)
        ax[0, k].set_title(Path(f).name, fontsize=9)
        ax[0, k].set_ylabel("contact angle (deg)")
        ax[1, k].set_ylabel("kinetic energy (J/m)")
        ax[1, k].set_xlabel("t (s)")
        lo = np.nanpercentile(np.concatenate([d[c] for _, c in cols]), 2)
        hi = np.nanpercentile(np.concatenate([d[c] for _, c in cols]), 98)
        ax[0, k].set_ylim(lo - 2, hi + 2)
        ax[0, k].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


if __name__ == "__main__":
    sys.exit(main())
