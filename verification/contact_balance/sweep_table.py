"""The dynamic sweep's table: Young angle per theta_eq from the narrow and the wide lump, for each model and
resolution, read from the sweep folders' table.json (`refsph sweep`, verification/contact_balance/sweeps/).

    python -m verification.contact_balance.sweep_table logs/sweeps/default_narrow logs/sweeps/default_wide ...

Each folder is one model and lump (the rows are labelled by the folder name); cells: Young angle (deg), CPU
seconds (wall seconds where a task has no CPU time recorded); 'null' where a finished run wrote no angle (its
reason in the sweep's table); '-' where the sweep has no finished row.  Also the largest |error| over 60-150 deg and the largest
difference between the two lumps of a model (folders named *_narrow / *_wide).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

THETAS = (30, 60, 90, 120, 150)


def rows_of(folder):
    p = Path(folder) / "table.json"
    return json.loads(p.read_text()) if p.exists() else []


def cell(r) -> str:
    """'angle, CPU s' of a completed row ('wall s' where the task has no CPU time recorded); 'null' where the
    run wrote no angle (its reason in the table's contact_angle_reason); '-' without a row."""
    if r is None:
        return "-"
    cost = f"{r['cpu_time']:.0f} s" if r.get("cpu_time") is not None else (
        f"{r['wall_time']:.0f} s wall" if r.get("wall_time") is not None else "-")
    angle = "null" if r["contact_angle_deg"] is None else f"{r['contact_angle_deg']:.2f}"
    return f"{angle}, {cost}"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+")
    a = p.parse_args(argv)
    cells = {}
    for f in a.folders:
        for r in rows_of(f):
            ov = r["overrides"]
            if r["status"] != "completed":
                continue
            cells[(Path(f).name, ov.get("resolution", "50x25"), int(ov["theta_eq_deg"]))] = r
    res = sorted({k[1] for k in cells}, key=lambda s: int(s.split("x")[0]))
    for rs in res:
        print(f"\n{rs}:\n")
        print("| sweep | " + " | ".join(str(t) for t in THETAS) + " | max \\|error\\| 60-150 |")
        print("|---|" + "---|" * (len(THETAS) + 1))
        for f in a.folders:
            name = Path(f).name
            out, errs = [], []
            for t in THETAS:
                r = cells.get((name, rs, t))
                out.append(cell(r))
                if r is not None and r["contact_angle_deg"] is not None and t >= 60:
                    errs.append(abs(r["error_deg"]))
            print(f"| {name} | " + " | ".join(out) + f" | {max(errs):.2f} |" if errs else f"| {name} | " + " | ".join(out) + " | - |")
        pairs = {}
        for f in a.folders:
            name = Path(f).name
            for lump in ("_narrow", "_wide"):
                if name.endswith(lump):
                    pairs.setdefault(name[: -len(lump)], {})[lump] = name
        for model, d in pairs.items():
            if len(d) == 2:
                both = [(cells.get((d["_narrow"], rs, t)) or {}, cells.get((d["_wide"], rs, t)) or {}) for t in THETAS]
                diffs = [abs(n["contact_angle_deg"] - w["contact_angle_deg"]) for n, w in both
                         if n.get("contact_angle_deg") is not None and w.get("contact_angle_deg") is not None]
                if diffs:
                    print(f"\n{model}: narrow - wide differ by up to {max(diffs):.2f} deg ({len(diffs)} angles)")


if __name__ == "__main__":
    main()
