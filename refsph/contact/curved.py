"""The contact line on a curved floor (paper section 4.3 with sections 3.2-3.3): triple points, dummy typing
and the tangent of the adjusting force on a wall given by surface points (refsph.walls.CurvedSurface).

Everything of the flat floor carries over with two substitutions: the height above the floor becomes the
signed distance to the curve (nearest surface point, refined on its two adjacent segments:
`refsph.walls.project_on_curve`), and the along-wall coordinate x becomes the arc length s of that nearest
point.  Then

* l and g: `contact_points_curved`, the flat rule (`contact_points_flat`) in (s, distance): runs of
  first-layer liquid (distance < 1.5 dx) along s, the lowest liquid/gas interface particles per side;
  p = (x_l + x_g)/2, p' = the nearest point of the curve to p, tau_w = Eq. 30 at p' (interpolated along the
  segment) oriented from the liquid to the gas, n the normal into the fluid;
* dummy typing (`type_dummies_curved`): a curve dummy is placed by its foot (arc length s_f of the surface
  point it hangs from) and depth d into the flat wall-tangent frame of the contact point, u = p' + (s_f -
  s_p') t_c - d n_c (t_c the curve tangent at p', left -> right), and typed by the straight desired line
  through p' at theta'_eq to the local tangent (virtual_interface.liquid_side_of_line): the virtual
  interface continues straight into the wall in the unrolled frame, as on the flat floor.  The reach test
  measures the distance from (s_f, -d) to the wetted arc [s_left, s_right] (the chord between the contact
  points would miss the dummies under a groove bottom).  Side-wall and ceiling dummies keep the flat,
  position-based rule.  On a flat floor u = the dummy's position and this is the flat typing.
"""
from __future__ import annotations

import numpy as np

from .. import GAS, LIQUID
from ..walls import CurvedSurface, project_on_curve
from .boundary import CONTACT_DTYPE, LEFT, RIGHT, first_layer_runs, lowest_interface_particles
from .virtual_interface import (ContactPoint, contacts_by_drop, desired_line_direction, liquid_side_of_line,
                                type_dummies)

# contact points on a curve: the flat fields plus the arc length of p' and the wall frame there
CURVED_CONTACT_DTYPE = np.dtype(CONTACT_DTYPE.descr + [
    ("s_wall", np.float64),            # arc length of p' along the curve
    ("tangent", np.float64, (2,)),     # tau_w at p' (Eq. 30), from the liquid to the gas
    ("normal", np.float64, (2,)),      # wall normal at p', into the fluid
])


def contact_points_curved(positions, phase, is_interface, curve: CurvedSurface, dx, layer=1.5, widen=2.5,
                          gap=2.5):
    """Paper section 3.3 steps 2-3 on a curved floor, for any number of drops: `contact_points_flat` with the
    wall distance = signed distance to the curve and the along-wall coordinate = arc length of the nearest
    curve point (module docstring).  Returns a CURVED_CONTACT_DTYPE array ordered along the curve (left,
    right of the first drop, then the next ones); p = nan where no l was found."""
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    pr = project_on_curve(x, curve)
    wd, s = pr["distance"], pr["s"]
    first = np.nonzero((phase == LIQUID) & (wd < layer * dx))[0]
    if len(first) == 0:
        return np.zeros(0, dtype=CURVED_CONTACT_DTYPE)
    order, run = first_layer_runs(s[first], dx, gap)
    ss = s[first[order]]
    nrun = run[-1] + 1
    starts = np.searchsorted(run, np.arange(nrun))
    lo, hi = np.minimum.reduceat(ss, starts), np.maximum.reduceat(ss, starts)
    lo, hi = merge_bridged_runs(lo, hi, s[(phase == LIQUID) & (wd < widen * dx)], gap * dx)
    nrun = len(lo)
    out = np.zeros(2 * nrun, dtype=CURVED_CONTACT_DTYPE)
    is_gas = phase == GAS
    for r in range(nrun):
        in_run = (s >= lo[r] - 0.5 * gap * dx) & (s <= hi[r] + 0.5 * gap * dx)
        for k, side, end in ((2 * r, LEFT, lo[r]), (2 * r + 1, RIGHT, hi[r])):
            near_end = in_run & (side * (s - end) >= -gap * dx)
            l, g = lowest_interface_particles(x, phase, is_interface, wd, s, dx, side,
                                              candidates=near_end | is_gas, layer=layer, widen=widen)
            if l < 0:
                nan2 = np.full(2, np.nan)
                out[k] = (side, r, l, g, nan2, nan2, np.nan, nan2, nan2)
                continue
            p = x[l] if g < 0 else 0.5 * (x[l] + x[g])
            w = project_on_curve(p[None], curve)
            out[k] = (side, r, l, g, p, w["foot"][0], w["s"][0], side * w["tangent"][0], w["normal"][0])
    return out


def merge_bridged_runs(lo, hi, s_bridge, gap):
    """Merge consecutive first-layer runs [lo_r, hi_r] whose gap is bridged by liquid a little farther from
    the wall (arc positions `s_bridge`, liquid within `widen` dx): no step between hi_r, the bridging
    points and lo_{r+1} exceeds `gap`.  On a curved floor the lattice's distances to the wall are uneven,
    and a first-layer particle drifting just past 1.5 dx would otherwise split one drop into two."""
    lo, hi = list(lo), list(hi)
    r = 0
    while r < len(lo) - 1:
        b = s_bridge[(s_bridge > hi[r]) & (s_bridge < lo[r + 1])]
        steps = np.diff(np.concatenate([[hi[r]], np.sort(b), [lo[r + 1]]]))
        if steps.max() <= gap:
            hi[r] = hi[r + 1]
            del lo[r + 1], hi[r + 1]
        else:
            r += 1
    return np.array(lo), np.array(hi)


def anchor_through_p_curved(c: ContactPoint, theta_input_deg: float, curve: CurvedSurface) -> ContactPoint:
    """Deviation D14 on a curved floor: as `virtual_interface.anchor_through_p`, the point p' + tau_w |p - p'|
    cot(theta'_eq) projected back onto the curve, with the local tau_w (liquid -> gas) and n there."""
    from dataclasses import replace
    from .virtual_interface import anchor_through_p
    moved = anchor_through_p(c, theta_input_deg)
    pr = project_on_curve(moved.p_wall[None], curve)
    return replace(c, p_wall=pr["foot"][0], tangent=c.side * pr["tangent"][0], normal=pr["normal"][0])


def unrolled_positions(foot_s, depth, p_wall, s_wall, curve_tangent, normal):
    """Curve dummies (foot arc length s_f, depth d) placed in the flat wall-tangent frame of a contact point:
    u = p' + (s_f - s_p') t_c - d n (t_c: curve tangent at p', left -> right; n: normal into the fluid)."""
    return (p_wall[None, :] + (np.asarray(foot_s) - s_wall)[:, None] * curve_tangent[None, :]
            - np.asarray(depth)[:, None] * normal[None, :])


def type_dummies_curved(walls, contacts: list[ContactPoint], theta_input_deg: float, reach: float):
    """Virtual-interface typing on a curved floor (module docstring): curve dummies LIQUID iff, in each
    contact point's unrolled wall frame, they lie on the liquid side of its desired line, and (s_f, -d) lies
    within `reach` of the wetted arc [s_left, s_right] at depth 0; side-wall/ceiling dummies by the flat
    rule (`type_dummies` on their positions).  Returns an int8 colour array over all dummies."""
    curve = walls.curve
    if curve.straight:           # a straight floor's unrolled frame is the plane itself: the line test directly
        return type_dummies(walls.positions, contacts, theta_input_deg, reach)
    foot = curve.dummy_s
    on = np.isfinite(foot)
    colour = np.full(walls.n, GAS, np.int8)
    colour[~on] = type_dummies(walls.positions[~on], contacts, theta_input_deg, reach)
    fs, dep = foot[on], walls.depth[on]
    sub = np.full(len(fs), GAS, np.int8)
    for cs in contacts_by_drop(contacts):
        liquid = np.ones(len(fs), bool)
        arcs = []
        for c in cs:
            s_p = float(project_on_curve(c.p_wall[None], curve)["s"][0])
            arcs.append(s_p)
            t_curve = c.side * np.asarray(c.tangent)            # tau_w is liquid -> gas: side * (left -> right)
            u = unrolled_positions(fs, dep, c.p_wall, s_p, t_curve, c.normal)
            t = desired_line_direction(theta_input_deg, c.tangent, c.normal)
            liquid &= liquid_side_of_line(u, c.p_wall, t, c.tangent, c.normal)
        a, b = min(arcs), max(arcs)
        ds = np.maximum.reduce([a - fs, np.zeros_like(fs), fs - b])
        liquid &= np.hypot(ds, dep) < reach
        sub[liquid] = LIQUID
    colour[on] = np.where(sub == LIQUID, LIQUID, colour[on])
    return colour


def fluid_through_curve(x, curve: CurvedSurface, dx):
    """Fluid particles 'through the wall' of a curved floor: more than dx/2 on the solid side of the
    surface (signed distance to the nearest curve point < -dx/2).  Returns (bad mask, signed distance)."""
    d = project_on_curve(x, curve)["distance"]
    return d < -0.5 * dx, d
