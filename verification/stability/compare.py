"""Stability case: compare a stability map (the JSON lines of `verification.stability.stability_map`) with the
committed reference: each grid point's status (stable / noisy / unstable, exact) and its largest kinetic energy
over E_s (relative tolerance).

    python -m verification.stability.compare [logs/verification/stability_map.jsonl]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from verification import reference


def row_id(r: dict) -> str:
    return f"ratio {r['ratio']:g} CFL_c {r['cfl']:g} c_l {r['c_l']:g} P_b {r['p_b']:g} B_l"


def extract(path: Path) -> dict:
    rows = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[row_id(r)] = dict(status=r["status"].split(":")[0], ke_max_over_es=r["ke_max_over_es"],
                                   u_max=r["u_max"], steps=r["steps"])
    return rows


def main(argv=None) -> int:
    return reference.main("stability", argv, extract=extract, default="logs/verification/stability_map.jsonl",
                          doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
