"""Markdown tables of Laplace runs:  python -m verification.laplace.table [FILE.jsonl ...] [--balance]
                                    [--balance-records FILE.json ...]

FILE defaults to logs/verification/laplace.jsonl.  With --balance, a second table joins each run that wrote a
final checkpoint (`laplace.py --checkpoint X.npz`) with the force balance `balance.py X.npz --json
X.balance.json` wrote: the surface-tension integral over the half interface (st_factor, 1 = exact) and the
part of the error the pressure term carries (dP_eos / dP_force - 1).
"""
import argparse
import json
import sys
from pathlib import Path


def load(paths):
    rows = []
    for p in paths:
        rows += [json.loads(line) for line in open(p) if line.strip()]
    return rows


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="*", default=["logs/verification/laplace.jsonl"],
                    help="run records written by laplace.py --out (default: %(default)s)")
    ap.add_argument("--balance", action="store_true", help="add the force-balance table")
    ap.add_argument("--balance-records", nargs="+", default=None, metavar="FILE",
                    help="committed balance results by checkpoint stem (implies --balance)")
    a = ap.parse_args(argv)
    for f in a.balance_records or []:
        if not Path(f).is_file():
            ap.error(f"no such file: {f}")
    a.stored = None                    # balance results by checkpoint stem, merged over the record files
    if a.balance_records is not None:
        a.stored = {}
        for f in a.balance_records:
            try:
                d = json.loads(Path(f).read_text())
            except json.JSONDecodeError:
                d = None
            if not isinstance(d, dict):
                ap.error(f"--balance-records {f}: not a balance-record file (one JSON object by checkpoint stem); "
                         "give the run files (.jsonl) before --balance-records")
            a.stored.update(d)
    for f in a.files:
        if not Path(f).is_file():
            ap.error(f"no such file: {f}")
    return a


def h_over_dx(r):
    """The run's h/dx: its record's h_factor, else a numerics.h_factor= (or older h_factor=) override, else the
    script's default 1."""
    if "h_factor" in r:
        return float(r["h_factor"])
    for o in r.get("overrides", []):
        if o.replace(" ", "").startswith(("numerics.h_factor=", "h_factor=")):
            return float(o.split("=", 1)[1])
    return 1.0


def curvature_label(r):
    if r["scheme"] == "renormalised" and r["correction"]:
        return "D8 + D9 (default)"
    if r["scheme"] in ("printed", "paper") and not r["correction"]:      # "paper": its name in older records
        return "Eq. 13 as printed"
    return f"{r['scheme']}, D8 {r['correction']}"


def main(argv):
    a = parse(argv)
    bal = a.balance or a.balance_records is not None
    stored = a.stored                  # --balance-records: balance results by checkpoint stem (committed)
    rows = sorted(load(a.files), key=lambda r: (r["scheme"] != "renormalised", r.get("c_l", 10.0) != 10.0,
                                              -r["ratio"], h_over_dx(r), -r.get("background_pressure", 0.1),
                                              r["R_over_dx"]))
    print("| density ratio | R/dx | h/dx | curvature | c_l (m/s) | mu_l (Pa s) | P_b (B_l) | sigma/R (Pa) | "
          "measured dP (Pa) | error | KE end/peak | steps | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['ratio']:g} | {r['R_over_dx']:.1f} | {h_over_dx(r):g} | {curvature_label(r)} | "
              f"{r.get('c_l', 10.0):g} | "
              f"{r.get('mu_l', float('nan')):g} | {r.get('background_pressure', 0.1):g} | {r['sigma_over_R']:.2f} | "
              f"{r['dP']:.2f} | "
              f"{100 * r['rel_error']:+.1f}% | {r['ke_end_over_peak']:.1e} | {r['steps']} | {r['wall_time']:.0f} |")
    if not bal:
        return 0
    print()
    print("| density ratio | R/dx | h/dx | mu_l (Pa s) | P_b (B_l) | surface-tension integral st_factor - 1 | "
          "pressure-term part dP_eos/dP_force - 1 | dP_eos error (final state) | dP_eos - dP_force (Pa) | "
          "balance residual / 2 sigma | "
          "outer liquid: nearest gas / nearest liquid (dx) | q_l - 1 | q_g - 1 | virial-predicted dP_eos error |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ck = r.get("checkpoint")
        if stored is not None:
            b = stored.get(Path(ck).stem) if ck else None
            if b is None:
                continue
        else:
            bj = Path(ck).with_suffix(".balance.json") if ck else None
            if not bj or not bj.exists():
                continue
            b = json.loads(bj.read_text())
        s = b["sigma_over_R"]
        print(f"| {r['ratio']:g} | {r['R_over_dx']:.1f} | {h_over_dx(r):g} | {r.get('mu_l', float('nan')):g} | "
              f"{r.get('background_pressure', 0.1):g} | {b['st_factor'] - 1:+.2%} | "
              f"{b['dP_eos'] / b['dP_force'] - 1:+.2%} | {b['dP_eos'] / s - 1:+.2%} | "
              f"{b['dP_eos'] - b['dP_force']:+.3f} | {b['residual_y'] / (2 * b['sigma']):+.2%} | "
              f"{b.get('cross_phase_nearest_dx', float('nan')):.3f} / "
              f"{b.get('same_phase_nearest_dx', float('nan')):.3f} | "
              f"{b['q_l'] - 1:+.2e} | {b['q_g'] - 1:+.2e} | {b['dP_predicted'] / s - 1:+.2%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
