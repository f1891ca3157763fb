"""Laplace case: compare laplace.py run records (JSON lines) with the committed reference.

    python -m verification.laplace.compare [logs/verification/laplace.jsonl]

Each record becomes the row `row_id(record)`; judged: rel_error = dP / (sigma/R) - 1 (absolute tolerance in
reference.json).  Exits 1 beyond the tolerance (see verification/reference.py).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from verification import reference

DEFAULT = "logs/verification/laplace.jsonl"


def row_id(r: dict) -> str:
    s = (f"ratio {r['ratio']:g} R/dx {round(r['R_over_dx'])} h {r.get('h_factor', 1.0):g} dx "
         f"P_b {r.get('background_pressure', 0.1):.3g} B_l c_l {r.get('c_l', 10.0):g} mu_l {r['mu_l']:g}")
    if r.get("scheme", "renormalised") != "renormalised" or not r.get("correction", True):
        s += " Eq. 13 as printed"
    return s


def extract(path: Path) -> dict:
    rows = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[row_id(r)] = {k: r[k] for k in ("rel_error", "ke_end_over_peak", "R_over_dx", "steps") if k in r}
    return rows


def main(argv=None) -> int:
    return reference.main("laplace", argv, extract=extract, default=DEFAULT, doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
