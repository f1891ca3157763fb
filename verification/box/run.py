"""The gas domain: the Fig. 9 drop (the default scene and method) run to rest in boxes of several sizes at the same
dx, and its Young angle against the largest box's.

Each box keeps the floor's dx (nx = box_x / dx) and the lump; only the gas around the drop changes.  One run
folder per box under --out (skipped when its summary.json says completed or at_rest, so an interrupted table
resumes), one JSON row per box and dx in --table (rows of other boxes and dx already there are kept), and the
table of this call printed as markdown.

    nice python -m verification.box.run                      # 6x3, 8x4, 10x5, 14x7 mm at 50x25 (tens of minutes)
    nice python -m verification.box.run --boxes 6x3,10x5 --dx 1e-4 --jobs 2   # 100x50 in the 10x5 box
    python -m verification.box.compare logs/box/table.json
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
DX = 2e-4          # the Fig. 9 case's dx at 50x25 (10 mm / 50)


def box_args(box_mm: str, dx: float = DX):
    """'6x3' -> the --set overrides of a box_x x box_y mm box at the given dx."""
    bx, by = (float(v) * 1e-3 for v in box_mm.split("x"))
    nx = round(bx / dx)
    if abs(nx * dx - bx) > 1e-9 * bx:
        raise SystemExit(f"--boxes {box_mm}: box_x must be a whole number of dx = {dx:g} m")
    return ["--set", f"box_x={bx!r}", "--set", f"box_y={by!r}", "--set", f"nx={nx}"]


def run_box(box_mm: str, out: Path, scene: str = "fig9", extra=(), dx: float = DX):
    """Run (or reuse) one box; returns its summary."""
    folder = out / f"box_{box_mm}_dx{dx:g}"
    summary = folder / "summary.json"
    if summary.exists():
        s = json.loads(summary.read_text())
        if s.get("status") in ("completed", "at_rest"):
            return s
    cmd = [sys.executable, "-m", "refsph.cli", "run", scene, *box_args(box_mm, dx), *extra, "--no-record", "--quiet",
           "--out", str(folder)]
    if (folder / "checkpoint.npz").exists():
        cmd.append("--resume")
    subprocess.run(cmd, cwd=ROOT, check=False)
    return json.loads(summary.read_text())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--boxes", default="6x3,8x4,10x5,14x7", help="box sizes in mm, WxH, comma-separated")
    p.add_argument("--scene", default="fig9")
    p.add_argument("--set", action="append", default=[], help="extra scene overrides FIELD=VALUE")
    p.add_argument("--dx", type=float, default=DX, help="particle spacing (m): 2e-4 is 50x25, 1e-4 is 100x50")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--out", default=str(ROOT / "logs" / "box"))
    p.add_argument("--table", default=None, help="JSON rows (default OUT/table.json)")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    boxes = a.boxes.split(",")
    extra = [x for kv in a.set for x in ("--set", kv)]
    with ThreadPoolExecutor(a.jobs) as pool:
        sums = list(pool.map(lambda b: run_box(b, out, a.scene, extra, a.dx), boxes))
    area = {b: float(b.split("x")[0]) * float(b.split("x")[1]) for b in boxes}
    largest = max(boxes, key=area.get)
    ref = sums[boxes.index(largest)]["contact_angle_deg"]
    rows = []
    for b, s in zip(boxes, sums):
        th = s["contact_angle_deg"]
        rows.append(dict(box_mm=b, dx=a.dx, nx=round(float(b.split("x")[0]) * 1e-3 / a.dx), n_fluid=s["n_fluid"],
                         n_dummy=s["n_dummy"], status=s["status"], t_rest=s.get("t_rest"), steps=s["steps"],
                         wall_time=s["wall_time"], young_deg=th,
                         minus_largest_deg=None if th is None or ref is None else th - ref))
    table = Path(a.table or out / "table.json")
    key = lambda r: (r["box_mm"], float(r["dx"]))                   # noqa: E731
    kept = [r for r in (json.loads(table.read_text()) if table.exists() else []) if key(r) not in map(key, rows)]
    table.write_text(json.dumps(kept + rows, indent=1))             # the rows of other boxes and dx are kept
    print("| box (mm) | nx | fluid + dummy particles | status | t_rest (s) | steps | wall (s) | Young angle (deg) | "
          f"minus {largest} (deg) |\n|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        d = "-" if r["minus_largest_deg"] is None else f"{r['minus_largest_deg']:+.2f}"
        y = "-" if r["young_deg"] is None else f"{r['young_deg']:.2f}"
        tr = "-" if r["t_rest"] is None else f"{r['t_rest']:.4f}"
        print(f"| {r['box_mm']} | {r['nx']} | {r['n_fluid']} + {r['n_dummy']} | {r['status']} | {tr} | {r['steps']} | "
              f"{r['wall_time']:.0f} | {y} | {d} |")


if __name__ == "__main__":
    main()
