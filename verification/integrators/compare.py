"""Integrators case: compare the JSON that `verification.integrators.integrators` wrote with the committed
reference: per case and integrator the status, the force evaluations per step (floor lump), the Laplace error and
the kinetic energy at the end relative to its peak.

    python -m verification.integrators.compare [logs/verification/integrators.json]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from verification import reference


def extract(path: Path) -> dict:
    rows = {}
    for r in json.loads(Path(path).read_text())["rows"]:
        row = dict(status=r["status"].split(":")[0], ke_end_over_peak=r["ke_end_over_peak"], steps=r["steps"])
        if "rel_error" in r:
            row["rel_error"] = r["rel_error"]
        if "evaluations" in r:
            row["evaluations_per_step"] = r["evaluations"] / r["steps"]
        rows[f"{r['case']} {r['integrator']}"] = row
    return rows


def main(argv=None) -> int:
    return reference.main("integrators", argv, extract=extract, default="logs/verification/integrators.json",
                          doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
