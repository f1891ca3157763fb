"""Box case: compare a `verification.box.run` table (JSON rows) with the committed reference: the Fig. 9 drop's
Young angle, run state and step count per gas box.

    python -m verification.box.compare [logs/box/table.json]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from verification import reference


def row_id(r: dict) -> str:
    return f"{r['box_mm']} mm box, dx {float(r['dx']) * 1e3:g} mm"


def extract(path: Path) -> dict:
    rows = json.loads(Path(path).read_text())
    if isinstance(rows, dict):                  # the reference's own shape
        return rows["rows"]
    return {row_id(r): {k: r[k] for k in ("status", "young_deg", "steps", "t_rest")} for r in rows}


def main(argv=None) -> int:
    return reference.main("box", argv, extract=extract, default="logs/box/table.json", doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
