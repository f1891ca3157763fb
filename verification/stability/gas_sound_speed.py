"""The gas sound speed of the `refsph` preset (deviation D37) on the stability map's terms: the Fig. 9 lump
(2.6 x 1.3 mm, theta_eq = 60 deg, gravity, 1000:1, mu_l = 0.1 Pa s: the `fig9` scene the preset is for; with
water's viscosity h = 1.5 dx gains energy, docs/limitations.md) with the refsph preset, for --t-end seconds at
50x25 (and `--nx 100`), at gas sound speeds from the equal-B value (141 m/s) down past the Eq. 16-matched
value of D37 (78 m/s at 50x25, 110 at 100x50), and at the matched value with all CFL factors 1.5x.  Status,
KE max / E_s and max |u| as in `stability_map.py`; also the largest gas Mach number max |u| / c_g and the steps.

    python -m verification.stability.gas_sound_speed            # 50x25, about 3 minutes
    python -m verification.stability.gas_sound_speed --table
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from refsph.scene import apply_overrides
from refsph.scenes import builtin_scene
from verification.stability.stability_map import run_case

# (label, c_g (m/s; 0 = the preset's D37 rule), CFL scale)
POINTS = (("equal B", 141.42, 1.0), ("D37 rule", 0.0, 1.0), ("", 55.0, 1.0), ("", 40.0, 1.0), ("", 28.0, 1.0),
          ("D37 rule, CFL x1.5", 0.0, 1.5))


def case_scene(c_g, cfl, nx):
    sc = builtin_scene("fig9").replace(box_x=10e-3, box_y=5e-3, nx=nx, check_every=1, stop_at_rest=False)   # measured at 10 x 5 mm
    return apply_overrides(sc, [f"numerics.c_g={c_g!r}", f"numerics.cfl_c={cfl!r}", f"numerics.cfl_s={0.5 * cfl!r}",
                                f"numerics.cfl_mu={0.125 * cfl!r}", "contact.update_every=1"])   # measured before D42


def table(path):
    rows = [json.loads(l) for l in Path(path).read_text().splitlines() if l.strip()]
    print("| nx | point | c_g (m/s) | CFL scale | status | KE max / E_s | max \\|u\\| (m/s) | max \\|u\\| / c_g | steps |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["nx"], r["cfl"], -r["c_gas"])):
        st = r["status"].split(":")[0]
        print(f"| {r['nx']} | {r['label']} | {r['c_gas']:.1f} | {r['cfl']:g} | {st} | {r['ke_max_over_es']:.3f} | "
              f"{r['u_max']:.2f} | {r['u_max'] / r['c_gas']:.3f} | {r['steps']} |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--nx", type=int, default=50)
    p.add_argument("--t-end", type=float, default=0.01)
    p.add_argument("--out", default="logs/verification/gas_sound_speed.jsonl")
    p.add_argument("--table", action="store_true")
    a = p.parse_args(argv)
    if a.table:
        table(a.out)
        return
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if Path(a.out).exists():
        done = {(r["nx"], r["c_g"], r["cfl"], r["t_end"]) for r in map(json.loads, Path(a.out).read_text().split())}
    for label, c_g, cfl in POINTS:
        if (a.nx, c_g, cfl, a.t_end) in done:
            continue
        sc = case_scene(c_g, cfl, a.nx)
        r = run_case(sc, a.t_end)
        r.update(label=label, c_g=c_g, c_gas=sc.c_gas, cfl=cfl, nx=a.nx, t_end=a.t_end)
        with open(a.out, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(f"nx {a.nx} c_g {sc.c_gas:.1f} cfl x{cfl:g}: {r['status'][:70]} KE/Es {r['ke_max_over_es']:.3f} "
              f"umax {r['u_max']:.3f} steps {r['steps']} ({r['wall_time']:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
