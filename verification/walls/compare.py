"""Walls case: compare the runs of `verification.walls.flat_layer` (JSON lines) with the committed reference: a
liquid layer at rest on the floor must stay at rest with the summation wall (largest speeds at the end) and
gains speed with the Adami wall.

    python -m verification.walls.compare [logs/verification/walls.jsonl]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from verification import reference


def row_id(r: dict) -> str:
    s = (f"{r['layout']} layer, {r['wall']} wall, ratio {r['ratio']:g}, nx {r['nx']}, h {r['h_factor']:g} dx, "
         f"g {r['gravity']:g}, t_end {r['t_end']:g} s")
    if r.get("perturbation"):
        s += f", perturbation {r['perturbation']:g} dx"
    return s


def extract(path: Path) -> dict:
    rows = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[row_id(r)] = {k: r[k] for k in ("status", "u_max_liquid", "u_max_gas", "steps")}
    return rows


def main(argv=None) -> int:
    return reference.main("walls", argv, extract=extract, default="logs/verification/walls.jsonl", doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
