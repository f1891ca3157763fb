"""What feeds the flow of a drop at rest: the power each force delivers to the fluid, continued from a checkpoint.

At rest a sessile drop keeps a slow flow (the spurious currents), which moves its particles and with them its
measured shape.  Continuing a run from a copy of its checkpoint (bit for bit as the run itself went on), this
script sums, at every force evaluation, the power P_k = sum_i F_k,i . u_i (W/m, per unit depth) of each force on
the liquid and on the gas:

- pressure (Eq. 7) and viscous (Eq. 8) pair forces, walls included (the viscous part is the pair force minus the
  pressure part);
- surface tension (Eq. 9) and the adjusting force (Eq. 21 or D20), force per volume times the particle volume;
- gravity, m g.

Over a window at rest the forces that feed the flow give positive mean power and the viscous force takes it
out; their sum is the rate of change of the kinetic energy (printed as a check).  The script also prints the
liquid's mean displacement in height bands between the first and last state (the circulation: which layers
move outwards, which inwards).  With --where it also prints the powers by band of height above the wall, with
the liquid interface's mean curvature in each band (where along the interface the tension feeds the flow).

    python -m verification.notebook.sessile.power CKPT.npz --steps N [--skip M] [--every K] [--where]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


FORCES = ("pressure", "viscous", "tension", "adjust", "gravity")


def force_parts(sim, ev):
    """dict name -> (nf, 2) force per particle (N/m) on the fluid at evaluation ev, for the names in FORCES."""
    from refsph.fluid import scatter_pair_forces
    nf, pg = sim.nf, ev.pairs
    sp = ev.extra["pressure_coefficient"]
    fp = scatter_pair_forces(pg.index, -sp * pg.rx, -sp * pg.ry)[:nf]
    V = ev.volume[:nf, None]
    m = sim.fluid_props["mass"][:, None]
    zero = np.zeros((nf, 2))
    g = np.zeros((nf, 2)) if sim.gravity_vec is None else m * np.asarray(sim.gravity_vec)[None, :]
    return dict(pressure=fp, viscous=ev.f_pair[:nf] - fp,
                tension=ev.extra["f_tension"][:nf] * V if "f_tension" in ev.extra else zero,
                adjust=ev.f_adjust[:nf] * V if getattr(ev, "f_adjust", None) is not None else zero,
                gravity=g)


def power(sim, ev):
    """dict (force, phase) -> P (W/m) at evaluation ev, phase 'liquid' / 'gas'; with the evaluation's own u."""
    from refsph import LIQUID
    u = ev.extra["u"]
    liq = sim.fluid_props["phase"] == LIQUID
    out = {}
    for k, f in force_parts(sim, ev).items():
        p = np.einsum("ij,ij->i", f, u)
        out[(k, "liquid")] = float(p[liq].sum())
        out[(k, "gas")] = float(p[~liq].sum())
    return out


WHERE_BANDS = (0.0, 1.5, 3.0, 4.5, 6.0, 9.0, 12.0, 18.0, 24.0, 1e9)


def where(sim, ev, acc, bands=WHERE_BANDS):
    """Add to `acc` (dict) this evaluation's power of Eq. 9 and of the pressure force on the liquid and the gas, by
    band of height above the wall (dx), and the |gradC|-weighted sums of the curvature (Eq. 13 with D8) of the
    liquid particles that carry a normal: where along the interface the surface tension feeds the flow."""
    from refsph import LIQUID
    from verification.notebook.sessile.readings import liquid_interface
    u = ev.extra["u"]
    y, s, g, kappa = liquid_interface(sim, ev)
    band = np.clip(np.searchsorted(bands, y / sim.dx, side="right") - 1, 0, len(bands) - 2)
    liq = sim.fluid_props["phase"] == LIQUID
    parts = force_parts(sim, ev)
    nb = len(bands) - 1
    for name in ("tension", "pressure", "viscous"):
        pw = np.einsum("ij,ij->i", parts[name], u)
        for ph, sel in (("liquid", liq), ("gas", ~liq)):
            acc[(name, ph)] = acc.get((name, ph), 0.0) + np.bincount(band[sel], pw[sel], nb)
    acc["k_w"] = acc.get("k_w", 0.0) + np.bincount(band[s], kappa[s] * g[s], nb)
    acc["w"] = acc.get("w", 0.0) + np.bincount(band[s], g[s], nb)
    acc["n"] = acc.get("n", 0.0) + np.bincount(band[s], None, nb)
    acc["evals"] = acc.get("evals", 0) + 1


def print_where(acc, bands=WHERE_BANDS):
    n = acc["evals"]
    print("\nwhere the power goes, by height above the wall (mean power W/m; curvature of the liquid's interface "
          "particles, |gradC|-weighted, 1/m):")
    print("| height (dx) | tension, liquid | tension, gas | pressure, liquid | viscous, liquid | interface particles "
          "(liquid) | mean curvature |")
    print("|---|---|---|---|---|---|---|")
    for b, (lo, hi) in enumerate(zip(bands[:-1], bands[1:])):
        k = acc["k_w"][b] / acc["w"][b] if acc["w"][b] > 0 else float("nan")
        print(f"| {lo:g}-{hi:g} | {acc[('tension', 'liquid')][b] / n:+.2e} | {acc[('tension', 'gas')][b] / n:+.2e} | "
              f"{acc[('pressure', 'liquid')][b] / n:+.2e} | {acc[('viscous', 'liquid')][b] / n:+.2e} | "
              f"{acc['n'][b] / n:.1f} | {k:.2f} |".replace("-1e+09", "+"))


def circulation(sim0_x, sim1_x, ids0, ids1, phase0, y_wall, dx, x_mid, bands=(0.0, 1.5, 3.0, 4.5, 6.0, 1e9)):
    """Mean displacement (dx) of the liquid by band of height above the wall (from the first state): rows
    (lo, hi, n, mean outward displacement (x away from x_mid), mean dy)."""
    from refsph import LIQUID
    o0, o1 = np.argsort(ids0), np.argsort(ids1)
    x0, x1, ph = sim0_x[o0], sim1_x[o1], phase0[o0]
    liq = ph == LIQUID
    d = (x1[liq] - x0[liq]) / dx
    y = (x0[liq, 1] - y_wall) / dx
    out_dir = np.sign(x0[liq, 0] - x_mid)
    rows = []
    for lo, hi in zip(bands[:-1], bands[1:]):
        s = (y >= lo) & (y < hi)
        if s.any():
            rows.append((lo, hi, int(s.sum()), float(np.mean(d[s, 0] * out_dir[s])), float(np.mean(d[s, 1]))))
    return rows


def main(argv=None):
    from refsph.checkpoint import load_checkpoint
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoint")
    p.add_argument("--steps", type=int, required=True, help="steps to continue (the window)")
    p.add_argument("--skip", type=int, default=0, help="steps to continue before the window (default 0)")
    p.add_argument("--every", type=int, default=1, help="sum the power every K-th evaluation (default 1)")
    p.add_argument("--where", action="store_true", help="also the power by height above the wall, with the "
                   "interface curvature there")
    a = p.parse_args(argv)
    sim, _ = load_checkpoint(a.checkpoint)
    for _ in range(a.skip):
        sim.step()
    x0, ids0, ph0 = sim.x.copy(), sim.fluid_props["ids"].copy(), sim.fluid_props["phase"].copy()
    t0, ke0 = sim.time, sum(sim.kinetic_energy().values())
    acc, n, dt_sum, wacc = {}, 0, 0.0, {}
    for k in range(a.steps):
        sim.step()
        if k % a.every == 0:
            for key, v in power(sim, sim.last_eval).items():
                acc[key] = acc.get(key, 0.0) + v
            if a.where:
                where(sim, sim.last_eval, wacc)
            n += 1
    t1, ke1 = sim.time, sum(sim.kinetic_energy().values())
    print(f"window {t0:.6f}-{t1:.6f} s ({a.steps} steps, power summed at {n} evaluations); kinetic energy "
          f"{ke0:.3e} -> {ke1:.3e} J/m")
    print("| force | mean power on the liquid (W/m) | on the gas (W/m) |")
    print("|---|---|---|")
    total = 0.0
    for f in FORCES:
        pl, pg = acc[(f, "liquid")] / n, acc[(f, "gas")] / n
        total += pl + pg
        print(f"| {f} | {pl:+.3e} | {pg:+.3e} |")
    print(f"sum of the mean powers {total:+.3e} W/m; (KE end - KE start) / window {(ke1 - ke0) / (t1 - t0):+.3e} W/m")
    xs = sorted(float(c.p_wall[0]) for c in sim.contacts)
    x_mid = 0.5 * (xs[0] + xs[-1]) if xs else 0.5 * sim.scene.box_x
    print("\nliquid displacement over the window by height above the wall (from the first state):")
    print("| height (dx) | particles | mean outward (dx) | mean up (dx) |")
    print("|---|---|---|---|")
    for lo, hi, cnt, dout, dy in circulation(x0, sim.x, ids0, sim.fluid_props["ids"], ph0,
                                             sim.walls.fluid_region[2], sim.dx, x_mid):
        print(f"| {lo:g}-{hi:g} | {cnt} | {dout:+.4f} | {dy:+.4f} |".replace("-1e+09", "+"))
    if a.where:
        print_where(wacc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
