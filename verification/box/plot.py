"""Plot box tables (`verification.box.run` JSON rows): the Young angle and the wall time against the box area,
one line per dx.

    python -m verification.box.plot logs/box/table.json --png verification/box/box.png
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("tables", nargs="+")
    p.add_argument("--png", required=True)
    a = p.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for t in a.tables for r in json.loads(Path(t).read_text())]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for dx in sorted({float(r["dx"]) for r in rows}, reverse=True):
        rr = sorted((r for r in rows if float(r["dx"]) == dx),
                    key=lambda r: float(r["box_mm"].split("x")[0]) * float(r["box_mm"].split("x")[1]))
        area = [float(r["box_mm"].split("x")[0]) * float(r["box_mm"].split("x")[1]) for r in rr]
        lab = f"dx = {dx * 1e3:g} mm"
        ax1.plot(area, [r["young_deg"] for r in rr], "o-", label=lab)
        ax2.plot(area, [r["wall_time"] for r in rr], "o-", label=lab)
        for x, r in zip(area, rr):
            ax1.annotate(r["box_mm"], (x, r["young_deg"]), textcoords="offset points", xytext=(3, 3), fontsize=7)
    ax1.axhline(60.0, color="k", lw=0.8, ls=":")
    ax1.set(xlabel="box area (mm^2)", ylabel="Young angle at rest (deg)", title="Fig. 9 drop, theta_eq = 60 deg")
    ax2.set(xlabel="box area (mm^2)", ylabel="wall time to rest (s)", title="two runs at a time, 2 cores")
    for ax in (ax1, ax2):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
