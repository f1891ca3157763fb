"""Dummy-typing changes of a flat-floor run, step by step, and the kick each one gives the fluid.

The virtual interface types each dummy liquid or gas by which side of the desired line it lies on (section 3.2,
`contact.virtual_interface.type_dummies`), so the typing changes in jumps: one dummy at a time, when the line,
carried by the contact point, crosses it.  A long run's history samples the drop every 1.5 ms and a checkpoint
every 20 ms; neither shows when a dummy changed type.  This script continues a run from one of its checkpoints,
exactly as the run itself would (the checkpoint restores the state bit for bit), and prints every change of the
typing with the step, the dummies, their new types, the contact points p' and the kinetic energy, plus a sample
line every N steps.  With --kick it also gives each change's kick: the x-force of Eq. 9 and of the adjusting force
on the liquid and the gas of each side of the drop, evaluated on a copy of the state after that step with the
changed dummies at their old and at their new type (new - old, N/m), next to the Young force scale
sigma |cos theta_eq - cos theta| at the drop's angle.  The copy leaves the run itself untouched.

    python -m verification.notebook.sessile.flips CKPT.npz --t-end T [--every N] [--kick] [--csv OUT.csv]
"""
from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import numpy as np



def side_forces(sim, ev):
    """x-force (N/m) of Eq. 9 (`f_tension`) and of the adjusting force on the liquid and the gas of each side of
    the drop (x below / above the middle of its two contact points): dict (name, side) -> value, side 'L' / 'R'."""
    from refsph import LIQUID
    nf = sim.nf
    V = ev.volume[:nf]
    ft = ev.extra["f_tension"][:nf, 0] * V
    fa = ev.f_adjust[:nf, 0] * V if ev.f_adjust is not None else np.zeros(nf)
    xs = sorted(float(c.p_wall[0]) for c in sim.contacts)
    mid = 0.5 * (xs[0] + xs[-1]) if xs else 0.5 * sim.scene.box_x
    liq = sim.fluid_props["phase"] == LIQUID
    left = sim.x[:, 0] < mid
    out = {}
    for side, m in (("L", left), ("R", ~left)):
        out[("tension liquid", side)] = float(ft[liq & m].sum())
        out[("tension gas", side)] = float(ft[~liq & m].sum())
        out[("adjust liquid", side)] = float(fa[liq & m].sum())
    return out


def typing_kick(sim, dummies, old_colours):
    """The kick of one typing change: `side_forces` with `dummies` at their present type minus with them at
    `old_colours`, both evaluated at the present positions and velocities on a deep copy of `sim` (which is left
    as it was).  Returns the dict of differences (N/m)."""
    twin = copy.deepcopy(sim)
    new = twin.wall_colour.copy()
    before = new.copy()
    before[dummies] = old_colours
    f = {}
    for key, colour in (("old", before), ("new", new)):
        twin.set_wall_colour(colour)
        f[key] = side_forces(twin, twin.evaluate(twin.x, twin.u))
    return {k: f["new"][k] - f["old"][k] for k in f["new"]}


def follow(sim, t_end, every=500, kick=False, out=print):
    """Step `sim` to t_end; call out(line) for each typing change and every `every` steps; return the list of
    change events: dict(t, step, dummies, colours, old, p_x (by side), ke, kick)."""
    prev = sim.wall_colour.copy()
    events, k = [], 0
    while sim.time < t_end:
        sim.step()
        k += 1
        wc = sim.wall_colour
        ke = sim.kinetic_energy()
        ke = ke["liquid"] + ke["gas"]
        px = {("L" if c.side < 0 else "R"): float(c.p_wall[0]) for c in sim.contacts}
        pdx = " / ".join(f"{px[s] / sim.dx:.4f}" for s in sorted(px))
        if np.any(wc != prev):
            ch = np.nonzero(wc != prev)[0]
            e = dict(t=float(sim.time), step=sim.step_count, dummies=ch.tolist(), colours=wc[ch].tolist(),
                     old=prev[ch].tolist(), p_x=px, ke=ke, kick=None)
            line = (f"CHANGE t = {sim.time:.6f} s  step {sim.step_count}  dummies {e['dummies']} "
                    f"{e['old']} -> {e['colours']}  p' L / R {pdx} dx  KE {ke:.3e} J/m")
            if kick:
                e["kick"] = typing_kick(sim, ch, prev[ch])
                line += "  kick x (N/m): " + ", ".join(f"{n} {s} {v:+.3e}" for (n, s), v in e["kick"].items()
                                                       if v != 0.0)
            out(line)
            events.append(e)
        elif every and k % every == 0:
            th = sim.last_eval.extra.get("adjust_theta_measured")
            out(f"       t = {sim.time:.6f} s  step {sim.step_count}  p' L / R {pdx} dx  KE {ke:.3e} J/m" +
                ("" if th is None else f"  force's angles {np.round(th, 2).tolist()} deg"))
        prev = wc.copy()
    return events


def main(argv=None):
    from refsph.checkpoint import load_checkpoint
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoint")
    p.add_argument("--t-end", type=float, required=True, help="continue to this time (s)")
    p.add_argument("--every", type=int, default=500, help="a sample line every N steps (0: none)")
    p.add_argument("--kick", action="store_true", help="each change's kick (two extra evaluations per change)")
    p.add_argument("--csv", help="also write the changes to this CSV")
    a = p.parse_args(argv)
    sim, _ = load_checkpoint(a.checkpoint)
    if a.t_end <= sim.time:
        p.error(f"--t-end must be after the checkpoint's time {sim.time:.6f} s, got {a.t_end:g}")
    if a.kick and sim.scene.typing_samples > 1:
        p.error(f"--kick: the run averages Eq. 9 over typing_samples = {sim.scene.typing_samples} shifted typings "
                f"(D29), whose changes this script does not follow; allowed with typing_samples = 1")
    if a.kick and sim.scene.sigma > 0:
        from verification.sessile.sessile import shape_angles
        th = shape_angles(sim)[1]
        scale = sim.scene.sigma * abs(np.cos(np.radians(sim.scene.theta_eq_deg)) - np.cos(np.radians(th)))
        print(f"Young force scale sigma |cos theta_eq - cos theta| at the circle fit's {th:.2f} deg: {scale:.3e} N/m; "
              f"sigma = {sim.scene.sigma:g} N/m")
    ev = follow(sim, a.t_end, a.every, a.kick)
    print(f"{len(ev)} typing changes in {sim.step_count} steps to t = {sim.time:.6f} s")
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("t_s,step,dummies,old,new,p_left_x_m,p_right_x_m,kinetic_energy_J_per_m" +
                    (",kick_tension_liquid_L,kick_tension_liquid_R,kick_adjust_liquid_L,kick_adjust_liquid_R"
                     if a.kick else "") + "\n")
            for e in ev:
                row = [f"{e['t']:.8g}", str(e["step"]), " ".join(map(str, e["dummies"])),
                       " ".join(map(str, e["old"])), " ".join(map(str, e["colours"])),
                       f"{e['p_x'].get('L', np.nan):.8g}", f"{e['p_x'].get('R', np.nan):.8g}", f"{e['ke']:.6g}"]
                if a.kick:
                    row += [f"{e['kick'][(n, s)]:.6g}" for n in ("tension liquid", "adjust liquid") for s in "LR"]
                f.write(",".join(row) + "\n")


if __name__ == "__main__":
    main()
