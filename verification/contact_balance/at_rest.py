"""What holds a drop at rest off theta_eq: the measured-angle force (D20) each contact line still carries in a run's
final state, read from its checkpoint in seconds.

    python -m verification.contact_balance.at_rest logs/sweeps/default_narrow/theta_eq_deg-*  [--json OUT]

For each run folder (its `checkpoint.npz` is the final state of a finished run) one force evaluation at that state
gives, per contact point, the sensor's angle theta_s (D20, D22, D36) and the force the method puts on the line,
F = sigma (cos theta_eq - cos theta_s) (Eq. 19).  A drop at rest carries no net force, so whatever holds it there
balances F: its pinning force.  Two numbers split a run's error (Young angle - theta_eq) into its parts:

    pinning (deg)     = (theta_s - theta_eq), the angle the line is held off by F; F / (sigma sin theta_eq) in rad
                        to first order (the line's static friction in degrees at the ideal stiffness)
    sensor bias (deg) = theta_s - Young angle, what the sensor reads other than the drop as a whole

A nan sensor reading (too few interface points in its band) means F = 0: the line sits where the virtual interface
alone puts it.  A run of a model without the measured-angle force gets a row with a note and no contact points.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from refsph.scene import resolution_name


def _strict(v):
    """`v` with every non-finite float as None, so the JSON is strict (no NaN)."""
    if isinstance(v, dict):
        return {k: _strict(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_strict(x) for x in v]
    return None if isinstance(v, float) and not math.isfinite(v) else v


def at_rest(folder) -> dict:
    """The final state's contact lines of the run in `folder`: theta_eq, the Young angle of its summary, and per
    contact point (left first) the side, the sensor angle, F / sigma and the pinning and sensor bias in degrees."""
    from refsph.checkpoint import load_checkpoint
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    sim, _ = load_checkpoint(folder / "checkpoint.npz")
    s = sim.scene
    row = dict(run=str(folder), theta_eq_deg=float(s.theta_eq_deg), young_deg=summary.get("contact_angle_deg"),
               resolution=resolution_name(s.dx), time_s=float(sim.time), status=summary.get("status"), contacts=[])
    ev = sim.current_evaluation()
    out = ev.out.get("adjusting_force", {})
    if "theta_measured" not in out:
        row["note"] = "no measured-angle force in this method"
        return row
    th, force = np.asarray(out["theta_measured"], float), np.asarray(out["young_force"], float)
    order = np.argsort([c.side for c in sim.contacts], kind="stable")
    for k in order:
        c = sim.contacts[k]
        ya = row["young_deg"]
        row["contacts"].append(dict(
            side="left" if c.side < 0 else "right", sensor_deg=float(th[k]), force_per_sigma=float(force[k] / s.sigma),
            pinning_deg=float(th[k] - s.theta_eq_deg),
            sensor_bias_deg=None if ya is None or not np.isfinite(th[k]) else float(th[k] - ya)))
    return row


def fmt(v, spec="+.2f"):
    return "nan" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", help="run folders with summary.json and checkpoint.npz")
    p.add_argument("--json", default=None, help="also write the rows to this JSON file")
    a = p.parse_args(argv)
    rows = []
    print("| runs, resolution | theta_eq | Young angle | sensor left / right | F / sigma left / right | "
          "pinning (deg) | sensor bias (deg) |")
    print("|---|---|---|---|---|---|---|")
    for f in a.folders:
        if not ((Path(f) / "checkpoint.npz").exists() and (Path(f) / "summary.json").exists()):
            print(f"| {f} | not finished (no checkpoint.npz and summary.json): skipped |")
            continue
        r = at_rest(f)
        rows.append(r)
        name = f"{Path(f).parent.name}, {r['resolution']}"
        cs = r["contacts"]
        if not cs:
            print(f"| {name} | {r['theta_eq_deg']:g} | {fmt(r['young_deg'], '.2f')} | {r.get('note', 'no contact point')} |")
            continue

        def both(key, spec):
            return " / ".join(fmt(c[key], spec) for c in cs)
        print(f"| {name} | {r['theta_eq_deg']:g} | {fmt(r['young_deg'], '.2f')} | {both('sensor_deg', '.2f')} | "
              f"{both('force_per_sigma', '+.3f')} | {both('pinning_deg', '+.2f')} | {both('sensor_bias_deg', '+.2f')} |")
    if a.json:
        Path(a.json).write_text(json.dumps(_strict(rows), indent=1, allow_nan=False))   # a nan reading as null
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
