"""The dynamic sweep's table: Young angle per theta_eq from the narrow and the wide lump, for each model and
resolution, read from the sweep folders' table.json (`refsph sweep`, verification/contact_balance/sweeps/).

    python -m verification.contact_balance.sweep_table logs/sweeps/default_narrow logs/sweeps/default_wide ...

Each folder is one model and lump (the rows are labelled by the folder name), or one model with both lumps (a row
per lump: 'narrow' where lump_x < lump_y); cells: Young angle (deg), CPU
seconds (wall seconds where a task has no CPU time recorded); 'null' where a finished run wrote no angle (its
reason in the sweep's table); '-' where the sweep has no finished row.  Also the largest |error| over 60-150 deg and the largest
difference between the two lumps of a model (folders named *_narrow / *_wide, or both lumps in one folder).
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


def label(folder, overrides) -> tuple[str, str, str | None]:
    """(row name, model, lump) of a task: a folder named *_narrow / *_wide is one lump of the model named by the rest;
    a folder holding both lumps (lump_x, lump_y overrides) gives one row per lump, 'narrow' where lump_x < lump_y."""
    name = Path(folder).name
    for lump in ("narrow", "wide"):
        if name.endswith("_" + lump):
            return name, name[: -len(lump) - 1], lump
    lx, ly = overrides.get("lump_x"), overrides.get("lump_y")
    if lx is None or ly is None:
        return name, name, None
    lump = "narrow" if lx < ly else "wide"
    return f"{name} ({lump})", name, lump


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+")
    a = p.parse_args(argv)
    cells, names, pairs = {}, [], {}
    for f in a.folders:
        rows = rows_of(f)
        for r in sorted(rows, key=lambda r: label(f, r["overrides"])[2] != "narrow"):
            name, model, lump = label(f, r["overrides"])
            if name not in names:
                names.append(name)
            if lump is not None:
                pairs.setdefault(model, {})[lump] = name
            if r["status"] != "completed":
                continue
            cells[(name, r["overrides"].get("resolution", "50x25"), int(r["overrides"]["theta_eq_deg"]))] = r
    res = sorted({k[1] for k in cells}, key=lambda s: int(s.split("x")[0]))
    for rs in res:
        print(f"\n{rs}:\n")
        print("| sweep | " + " | ".join(str(t) for t in THETAS) + " | max \\|error\\| 60-150 |")
        print("|---|" + "---|" * (len(THETAS) + 1))
        for name in names:
            out, errs = [], []
            for t in THETAS:
                r = cells.get((name, rs, t))
                out.append(cell(r))
                if r is not None and r["contact_angle_deg"] is not None and t >= 60:
                    errs.append(abs(r["error_deg"]))
            if not any(c != "-" for c in out):
                continue
            print(f"| {name} | " + " | ".join(out) + (f" | {max(errs):.2f} |" if errs else " | - |"))
        for model, d in pairs.items():
            if len(d) == 2:
                both = [(cells.get((d["narrow"], rs, t)) or {}, cells.get((d["wide"], rs, t)) or {}) for t in THETAS]
                diffs = [abs(n["contact_angle_deg"] - w["contact_angle_deg"]) for n, w in both
                         if n.get("contact_angle_deg") is not None and w.get("contact_angle_deg") is not None]
                if diffs:
                    print(f"\n{model}: narrow - wide differ by up to {max(diffs):.2f} deg ({len(diffs)} angles)")


if __name__ == "__main__":
    main()
