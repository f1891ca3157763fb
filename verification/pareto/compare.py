"""Pareto case: compare the runs of `verification.pareto.pareto` (its JSON lines) with the committed reference:
per grid point the steps, the angle error and the shape error (RMS distance to the Young-Laplace drop, um).
Costs depend on the machine and are not judged.

    python -m verification.pareto.compare [logs/verification/pareto/pareto.jsonl]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from verification import reference


def extract(path: Path) -> dict:
    rows = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[r["name"]] = {k: r.get(k) for k in ("status", "steps", "angle_err_deg", "rms_um", "n_particles")}
    return rows


def main(argv=None) -> int:
    return reference.main("pareto", argv, extract=extract, default="logs/verification/pareto/pareto.jsonl",
                          doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
