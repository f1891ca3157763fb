"""Tried (D40, not kept): the virtual interface typed at the MEASURED angle (the previous evaluation's D20/D22/D36
sensor reading of the nearest contact point on the same side, theta_eq where it is nan) instead of theta_eq, so
that the typed dummies continue the interface into the wall and the measured-angle force alone sets the angle.
Flat floors only; a drop-in replacement of two stage functions, run through the CLI:

    python verification/contact_balance/tried/neutral_typing.py run --no-record --set theta_eq_deg=90 \
        --set lump_x=3.8e-3 --set lump_y=0.9e-3 --out logs/neutral/wide_90

Measured (50x25, gravity, run to rest), Young angle against the typed line at theta_eq: Fig. 9 lump 57.92
(59.11), narrow 60 58.00 (58.34), narrow 90 90.61 (87.46; its sensor reads nan at rest, so this is the
virtual interface alone), wide 90 81.74 (84.24), with the line held against -0.12 sigma of measured-angle force."""
import sys
import numpy as np
from refsph import pipeline, GAS, LIQUID
from refsph.contact import virtual_interface as vi
from refsph.contact.curved import anchor_through_p_curved
from refsph.neighbours import row_norm2

_orig_adjust = pipeline.run_adjusting_force_measured


def adjust(sim, ev):
    _orig_adjust(sim, ev)
    th = ev.out.get("adjusting_force", {}).get("theta_measured")
    if th is not None:
        sim._neutral_prev = (list(sim.contacts), np.array(th, float))


def typing(sim, ctx):
    s = sim.scene
    c = s.method.contact
    curve = sim.walls.curve
    assert curve.straight
    prev = getattr(sim, "_neutral_prev", None)
    thetas = []
    for k in sim.contacts:
        th = s.theta_eq_deg
        if prev is not None:
            m = vi.nearest_same_side(k, prev[0], 3.0 * sim.dx)
            if m is not None and np.isfinite(prev[1][m]):
                th = float(np.clip(prev[1][m], 1.0, 179.0))
        thetas.append(th)
    lines = [anchor_through_p_curved(k, th, curve) for k, th in zip(sim.contacts, thetas)]
    sim.contact_lines = lines
    x = sim.walls.positions
    colour = np.full(len(x), GAS, np.int8)
    reach = sim.typing_reach()
    by = {}
    for ln, th in zip(lines, thetas):
        by.setdefault(ln.drop, []).append((ln, th))
    for cs in by.values():
        liquid = np.ones(len(x), bool)
        for ln, th in cs:
            t = vi.desired_line_direction(th, ln.tangent, ln.normal)
            liquid &= vi.liquid_side_of_line(x, ln.p_wall, t, ln.tangent, ln.normal)
        if len(cs) == 2:
            a, b = cs[0][0].p_wall, cs[1][0].p_wall
            ab = b - a
            sp = np.clip(((x - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
            liquid &= row_norm2(x - (a + sp[:, None] * ab)) < reach * reach
        else:
            liquid &= row_norm2(x - cs[0][0].p_wall) < reach * reach
        colour[liquid] = LIQUID
    sim.set_wall_colour(colour)
    ctx.out["dummy_typing"] = dict(wall_colour=sim.wall_colour)


pipeline.run_adjusting_force_measured = adjust
pipeline.run_dummy_typing = typing

if __name__ == "__main__":
    from refsph.cli import main
    sys.exit(main(sys.argv[1:]))
