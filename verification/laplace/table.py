"""Markdown table of logs/verification/laplace.jsonl:  python verification/laplace/table.py [FILE]"""
import json
import sys

path = sys.argv[1] if len(sys.argv) > 1 else "logs/verification/laplace.jsonl"
rows = [json.loads(line) for line in open(path)]
print("| density ratio | R/dx | curvature | c_l (m/s) | sigma/R (Pa) | measured dP (Pa) | error | KE end/peak | steps | wall s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in sorted(rows, key=lambda r: (r["scheme"] != "renormalised", r.get("c_l", 10.0) != 10.0, -r["ratio"], r["R_over_dx"])):
    cur = "D7 + D8 (default)" if r["scheme"] == "renormalised" and r["correction"] else \
        ("Eq. 13 as printed" if r["scheme"] == "paper" and not r["correction"] else f"{r['scheme']}, D7 {r['correction']}")
    print(f"| {r['ratio']:g} | {r['R_over_dx']:.1f} | {cur} | {r.get('c_l', 10.0):g} | {r['sigma_over_R']:.2f} | {r['dP']:.2f} | "
          f"{100 * r['rel_error']:+.1f}% | {r['ke_end_over_peak']:.1e} | {r['steps']} | {r['wall_time']:.0f} |")
