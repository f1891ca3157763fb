"""Committed reference results and their comparison, shared by the case folders of verification/.

Each case folder holds `reference.json`:

    {
      "case": "laplace",
      "what": "one line: what is measured",
      "command": "the command that writes a result file this compare reads",
      "tolerance": {"metric": {"abs": 0.01, "rel": 0.0} | "exact", ...},
      "rows": {"row id": {"metric": value, ...}, ...}
    }

A result is a set of rows of the same shape (`{"rows": {...}}`, or whatever the case's own `extract` turns its
run output into).  The comparison passes when every reference row is present in the result and every metric
that has a tolerance is within it: numbers |result - reference| <= abs + rel |reference|, strings and booleans
equal ("exact").  Metrics without a tolerance are shown but not judged; extra result rows are ignored.

`main` is the body of every `python -m verification.<case>.compare [RESULT]`: it prints one line per judged
value and exits 0 when all are within tolerance, 1 when one is not (or a row or metric is missing), 2 when the
result cannot be read.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def load_reference(case: str) -> dict:
    return json.loads((HERE / case / "reference.json").read_text())


def within(value, ref, tol) -> bool:
    if tol == "exact" or isinstance(ref, (str, bool)) or ref is None:
        return value == ref
    if value is None or isinstance(value, (str, bool)):
        return False
    value, ref = float(value), float(ref)
    if math.isnan(ref):
        return math.isnan(value)
    if math.isnan(value):
        return False
    return abs(value - ref) <= float(tol.get("abs", 0.0)) + float(tol.get("rel", 0.0)) * abs(ref)


def compare_rows(rows: dict, reference: dict) -> tuple[list[str], int]:
    """Lines describing each judged value and the number of failures."""
    tol = reference.get("tolerance", {})
    lines, failures = [], 0
    for rid, ref_row in reference["rows"].items():
        got = rows.get(rid)
        if got is None:
            lines.append(f"FAIL  {rid}: missing from the result")
            failures += 1
            continue
        for metric, ref in ref_row.items():
            if metric not in tol:
                continue
            if metric not in got:
                lines.append(f"FAIL  {rid}: {metric} missing")
                failures += 1
                continue
            ok = within(got[metric], ref, tol[metric])
            failures += not ok
            t = tol[metric]
            tol_s = "exact" if t == "exact" else " + ".join(
                f"{k} {v:g}" for k, v in t.items() if v)
            lines.append(f"{'ok  ' if ok else 'FAIL'}  {rid}: {metric} = {fmt(got[metric])} "
                         f"(reference {fmt(ref)}, tolerance {tol_s})")
    return lines, failures


def fmt(v) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def read_rows(path: Path, extract=None) -> dict:
    """The rows of a result file: a JSON object with "rows", else the case's `extract(path)`."""
    if path.suffix == ".json":
        d = json.loads(path.read_text())
        if isinstance(d, dict) and isinstance(d.get("rows"), dict):
            return d["rows"]
    if extract is None:
        raise ValueError(f"{path}: no \"rows\" in it")
    return extract(path)


def main(case: str, argv=None, extract=None, default: str | None = None, doc: str = "") -> int:
    p = argparse.ArgumentParser(prog=f"python -m verification.{case}.compare",
                                description=(doc or __doc__).split("\n")[0])
    p.add_argument("result", nargs="?", default=default,
                   help="result file of the case's run script" + (f" (default: {default})" if default else ""))
    p.add_argument("--reference", default=str(HERE / case / "reference.json"), help="(default: %(default)s)")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the failures and the verdict")
    p.add_argument("--png", help="also plot the result against the reference (one panel per judged metric)")
    a = p.parse_args(argv)
    if a.result is None:
        p.error("give a result file")
    path = Path(a.result)
    try:
        reference = json.loads(Path(a.reference).read_text())
        rows = read_rows(path, extract)
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"{case}: cannot read {path}: {e}", file=sys.stderr)
        return 2
    lines, failures = compare_rows(rows, reference)
    for line in lines:
        if not a.quiet or line.startswith("FAIL"):
            print(line)
    n = len(lines)
    print(f"{case}: {n - failures} of {n} values within tolerance" + ("" if failures else " (pass)"))
    if a.png:
        plot_rows(rows, reference, a.png)
        print(f"wrote {a.png}")
    return 1 if failures else 0


def write_rows(path: Path, rows: dict, **meta) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(dict(meta, rows=rows), indent=1, sort_keys=True, default=float) + "\n")


def plot_rows(rows: dict, reference: dict, png) -> None:
    """Horizontal bars: each reference row's numeric judged metrics, the result's value against the reference's
    tolerance band (grey), one panel per metric."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tol = reference.get("tolerance", {})
    metrics = [m for m in tol if tol[m] != "exact" and any(
        isinstance(r.get(m), (int, float)) and not isinstance(r.get(m), bool) for r in reference["rows"].values())]
    ids = list(reference["rows"])
    fig, axs = plt.subplots(1, len(metrics), figsize=(4.5 * len(metrics) + 3, 0.32 * len(ids) + 1.2),
                            squeeze=False, sharey=True)
    for ax, m in zip(axs[0], metrics):
        for k, rid in enumerate(ids):
            ref = reference["rows"][rid].get(m)
            if not isinstance(ref, (int, float)):
                continue
            w = float(tol[m].get("abs", 0.0)) + float(tol[m].get("rel", 0.0)) * abs(ref)
            ax.barh(k, 2 * w, left=ref - w, color="0.85", height=0.8)
            ax.plot([ref, ref], [k - 0.4, k + 0.4], "k-", lw=1)
            got = rows.get(rid, {}).get(m)
            if isinstance(got, (int, float)):
                ax.plot(got, k, "o", color="tab:blue" if within(got, ref, tol[m]) else "tab:red", ms=4)
        vals = [abs(float(r[m])) for r in reference["rows"].values() if isinstance(r.get(m), (int, float))]
        if vals and min(vals) > 0 and max(vals) > 30 * min(vals):
            ax.set_xscale("log")
        ax.set_title(m, fontsize=9)
        ax.grid(axis="x", lw=0.3)
    axs[0, 0].set_yticks(range(len(ids)))
    axs[0, 0].set_yticklabels(ids, fontsize=6)
    axs[0, 0].invert_yaxis()
    fig.suptitle(f"{reference['case']}: result (dots) against the reference (line) and its tolerance (grey)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=100)
