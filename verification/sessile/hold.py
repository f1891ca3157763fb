"""The hold of a drop at rest: the default run (Fig. 9, `refsph` preset) past its time to rest, with the Young
angle of the drop sampled along the way, and its drift over [t_rest, t_end].

    python -m verification.sessile.hold [--set box_x=10e-3 --set box_y=5e-3] [--set resolution=100x50] [--holds 10]
                                        [--every 1e-3] [--out DIR]
    python -m verification.sessile.hold --report DIR/hold.csv          # the table of a finished (or partial) run

The run is `refsph run` with `stop_at_rest = false` and t_end = holds x t_rest, t_rest the default run's own time
to rest under the current at-rest rule of `refsph run` (D17: kinetic energy, contact points and Young angle;
`--t-rest`, default the measured t_rest of the default run, `T_REST`: 0.0387 s at 100x50 and 0.0222 s at 50x25 in
the 6 x 3 mm default box; with the line updated every step (`--set contact.update_every=1`, before D42) 0.0401 and
0.0270 s in the 10 x 5 mm box, 0.0401 and 0.0219 s in the 6 x 3 mm box).  Every `--every` seconds of simulated
time the Young angle (`contact.measure.young_angle`, the headline `contact_angle_deg` of summary.json) and the
kinetic energy are appended to DIR/hold.csv, with the time at which the energy and contact-point conditions alone
first held (column t_rest_s, for reference).  A resumed run (`--resume DIR/checkpoint.npz`) appends.  The report,
over [t_rest, t_end]: t_end / t_rest, the Young angle's range (max - min), the change between the first and the
last 10% of the window (means), and the largest kinetic energy.  Target (issue): at 100x50 over 10 t_rest, drift
at most 0.3 deg.
"""
from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np


class YoungSampler:
    """Run observer: (t, Young angle, kinetic energy, rest time once known) every `every` s into `path`."""

    def __init__(self, path: Path, every: float, append: bool):
        from refsph.rest import RestMonitor
        self.path, self.every = path, every
        self.next_t = None
        new = not (append and path.exists())
        self.f = open(path, "a" if not new else "w", newline="")
        self.w = csv.writer(self.f)
        if new:
            self.w.writerow(["t_s", "step", "young_angle_deg", "kinetic_energy_J_per_m", "t_rest_s"])
        self.rest = None
        self.RestMonitor = RestMonitor
        self.t_rest = None

    def __call__(self, sim):
        from refsph.contact.measure import young_angle
        s = sim.scene
        if self.rest is None:
            self.rest = self.RestMonitor(s.rest_window, s.rest_ke_fraction, s.rest_contact_dx * s.dx)
            self.next_t = sim.time
        if self.t_rest is None:
            self.t_rest = self.rest.update(sim)
        if sim.time + 1e-15 < self.next_t:
            return
        self.next_t = sim.time + self.every
        ya = young_angle(sim.x, sim.fluid_props["phase"], sim.walls.fluid_region[2], sim.dx, s.sigma, s.rho_l,
                         s.gravity)
        ke = sim.kinetic_energy()
        self.w.writerow([f"{sim.time:.7e}", sim.step_count, "" if ya["theta_deg"] is None else f"{ya['theta_deg']:.5f}",
                         f"{ke['liquid'] + ke['gas']:.6e}", "" if self.t_rest is None else f"{self.t_rest:.6e}"])
        self.f.flush()


# the default run's t_rest (summary.json) by (box_x in mm, nx, contact.update_every): the 10 x 5 mm box and the 6 x 3 mm
# default box (D41), the contact line updated every step (before D42) and every 10 steps (the refsph preset, D42)
T_REST = {(10.0, 100, 1): 0.0401, (10.0, 50, 1): 0.0270, (6.0, 60, 1): 0.0401, (6.0, 30, 1): 0.0219,
          (6.0, 60, 10): 0.0387, (6.0, 30, 10): 0.0222}


def report(path: Path, t_rest: float | None = None) -> dict:
    """Drift of the Young angle over [t_rest, t_end] of a hold.csv."""
    rows = list(csv.DictReader(open(path)))
    t = np.array([float(r["t_s"]) for r in rows])
    th = np.array([float(r["young_angle_deg"]) if r["young_angle_deg"] else math.nan for r in rows])
    ke = np.array([float(r["kinetic_energy_J_per_m"]) for r in rows])
    if t_rest is None:
        known = [float(r["t_rest_s"]) for r in rows if r["t_rest_s"]]
        t_rest = known[0] if known else None
    if t_rest is None:
        return dict(t_rest=None, t_end=float(t[-1]), holds=None, samples=len(t))
    w = t >= t_rest
    tw, thw = t[w], th[w]
    n = max(1, len(tw) // 10)
    return dict(t_rest=t_rest, t_end=float(t[-1]), holds=float(t[-1] / t_rest), samples=int(w.sum()),
                angle_at_rest=float(thw[0]), angle_end=float(thw[-1]), range_deg=float(np.nanmax(thw) - np.nanmin(thw)),
                change_deg=float(np.nanmean(thw[-n:]) - np.nanmean(thw[:n])), ke_max_after_rest=float(ke[w].max()))


def print_report(r: dict):
    if r["t_rest"] is None:
        print(f"not at rest yet: t = {r['t_end']:.4f} s, {r['samples']} samples")
        return
    print("| t_rest (s) | t_end (s) | t_end / t_rest | Young angle at t_rest | at t_end | range over the hold (deg) | "
          "last 10% - first 10% (deg) | max KE after t_rest (J/m) |")
    print("|---|---|---|---|---|---|---|---|")
    print(f"| {r['t_rest']:.4f} | {r['t_end']:.4f} | {r['holds']:.1f} | {r['angle_at_rest']:.2f} | {r['angle_end']:.2f} | "
          f"{r['range_deg']:.2f} | {r['change_deg']:+.2f} | {r['ke_max_after_rest']:.2e} |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="scene / method fields")
    p.add_argument("--holds", type=float, default=10.0, help="t_end = HOLDS x t_rest")
    p.add_argument("--t-rest", type=float, default=None, help="the default run's time to rest (s); default: "
                   "0.0387 s at 100x50, 0.0222 s at 50x25 (summary.json t_rest of `refsph run`; T_REST)")
    p.add_argument("--every", type=float, default=1e-3, help="sampling interval of the Young angle (s)")
    p.add_argument("--out", default="logs/verification/hold")
    p.add_argument("--resume", default=None, help="DIR/checkpoint.npz of an interrupted hold")
    p.add_argument("--report", default=None, help="only print the report of this hold.csv (over [--t-rest, end]; "
                   "without --t-rest from the csv's t_rest_s column)")
    a = p.parse_args(argv)
    if a.report:
        print_report(report(Path(a.report), a.t_rest))
        return 0
    from refsph.run import run
    from refsph.scene import apply_overrides
    from refsph.scenes import builtin_scene
    scene = apply_overrides(builtin_scene("fig9"), list(a.set) + ["stop_at_rest=false"])
    every = scene.method.contact.update_every
    t_rest = a.t_rest or T_REST.get((round(scene.box_x * 1e3, 6), scene.nx, every))
    if t_rest is None:
        p.error(f"--t-rest is needed for box_x = {scene.box_x:g} m, nx = {scene.nx}, contact.update_every = {every} "
                f"(the default run's t_rest from its summary.json)")
    if not (a.holds > 0 and a.every > 0):
        p.error("--holds and --every must be > 0")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    sampler = YoungSampler(out / "hold.csv", a.every, append=bool(a.resume))
    res = run(None if a.resume else scene, out, t_end=a.holds * t_rest, record=False, progress=True,
              observers=(sampler,), resume=a.resume)
    sampler.f.close()
    print_report(report(out / "hold.csv", t_rest))
    return 0 if res["status"] == "completed" else 1


if __name__ == "__main__":
    raise SystemExit(main())
