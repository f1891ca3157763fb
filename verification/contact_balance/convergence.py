"""Convergence of the default method's Young angle with resolution: run folders of the Fig. 9 case (`refsph run
--set resolution=... [--set theta_eq_deg=...]`, or sweep task folders) grouped by theta_eq, ordered by dx, with
the error (of runs that completed), its observed order between successive resolutions, p = log(|e_coarse| /
|e_fine|) / log(dx_coarse / dx_fine), and the issue's check that the finest error is no larger than the one
before it.

    python -m verification.contact_balance.convergence DIR [DIR ...]
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from refsph.scene import resolution_name


def read(folder: Path) -> dict | None:
    p = folder / "summary.json"
    if not p.exists():
        return None
    s = json.loads(p.read_text())
    sc = s["scene"]
    return dict(folder=str(folder), theta_eq=float(sc["theta_eq_deg"]), nx=int(sc["nx"]),
                dx=float(sc["box_x"]) / int(sc["nx"]), status=s["status"], angle=s.get("contact_angle_deg"),
                t_rest=s.get("t_rest"), steps=s["steps"], wall=s.get("wall_time"))


def observed_order(e_coarse: float, e_fine: float, ratio: float = 2.0) -> float | None:
    """p of |e| ~ dx^p from two errors at dx and dx / ratio (None if either is 0 or missing)."""
    if e_coarse is None or e_fine is None or e_coarse == 0 or e_fine == 0:
        return None
    return math.log(abs(e_coarse) / abs(e_fine)) / math.log(ratio)


def table(rows) -> str:
    out = ["| theta_eq | resolution | status | Young angle (deg) | error (deg) | order p | t_rest (s) | steps | wall (s) |",
           "|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for th in sorted({r["theta_eq"] for r in rows}):
        rs = sorted((r for r in rows if r["theta_eq"] == th), key=lambda r: -r["dx"])
        prev = None
        for r in rs:
            e = None if r["angle"] is None or r["status"] != "completed" else r["angle"] - th
            p = None if prev is None else observed_order(prev[0], e, prev[1] / r["dx"])
            f = (lambda v, fmt: "-" if v is None else fmt.format(v))
            out.append(f"| {th:g} | {resolution_name(r['dx'])} | {r['status']} | {f(r['angle'], '{:.2f}')} | "
                       f"{f(e, '{:+.2f}')} | {f(p, '{:.2f}')} | {f(r['t_rest'], '{:.4f}')} | {r['steps']} | "
                       f"{f(r['wall'], '{:.0f}')} |")
            prev = (e, r["dx"])
        errs = [None if r["angle"] is None or r["status"] != "completed" else abs(r["angle"] - th) for r in rs]
        if len(errs) >= 2 and errs[-1] is not None and errs[-2] is not None:
            ok = errs[-1] <= errs[-2]
            verdicts.append(f"theta_eq {th:g}: finest |error| {errs[-1]:.2f} {'<=' if ok else '>'} {errs[-2]:.2f} "
                            f"({'met' if ok else 'missed'})")
    return "\n".join(out + [""] + verdicts)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+")
    a = p.parse_args(argv)
    rows = [r for r in (read(Path(f)) for f in a.folders) if r is not None]
    if not rows:
        p.error("no run folder with a summary.json among the arguments")
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
