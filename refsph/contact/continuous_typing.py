"""Continuous virtual interface (beyond the paper): Dong's dummy typing (section 3.2, Fig. 4) with a fractional
dummy colour, so that no dummy changes type in one step.

Colour.  Each dummy j carries a liquid fraction c_j in [0, 1] from its signed distance s_j to the desired
line(s) of its drop (> 0 on the liquid side; `signed_line_distance`), through a compact C1 step of half-width w:

    c_j = prod_k S(s_jk / w),   S(q) = 0 (q <= -1), 1 (q >= 1), 1/2 + 3q/4 - q^3/4 in between

(k: the drop's contact points; within the paper's typing reach of the wetted segment, 0 outside; the largest
value over drops).  As w -> 0 this is the paper's typing (c = 1 liquid, 0 gas).  Fluid particles keep c = 1
(liquid) or 0 (gas).

Colour gradient (Eqs. 10-12 with fractional colour, `fractional_colour_gradient`).  A dummy of fraction c_j is
read as c_j parts liquid and 1 - c_j parts gas.  For a fluid particle i the other-phase content of neighbour j
is o_ij = 1 - c_j (i liquid) or c_j (i gas), and, with rho*_j the density of the colour i sees at j (the
fluid's summation density; for a dummy the colour density of the phase other than i's),

    gradC_i = (1/V_i) sum_j (V_i^2 + V_j^2) o_ij rho_i / (rho_i + rho*_j) grad_i W_ij

which is Eq. 12 exactly for c_j in {0, 1} and linear in each c_j in between.  A dummy carries no force; it only
lends its normal to the curvature sums.  It is read as c_j parts liquid-typed and 1 - c_j parts gas-typed: its
gradient is c_j G^L_j - (1 - c_j) G^G_j, the two typed Eq. 12 gradients both oriented liquid -> gas
(`fractional_colour_gradient`), and it is typed LIQUID (normal +m) where c_j >= 1/2, GAS (normal -m) otherwise.
Eq. 13 only ever uses phi_ij n_j, which is the same either way (phi = +1 within a phase, -1 across), so the
rounding of the type never changes a curvature; c_j in {0, 1} gives the typed dummy's normal exactly.

Curvature.  Eq. 13 in the renormalised form (D9) over neighbours with normals, each neighbour j weighted by a
carrier weight w_j in its V_j (`curvature_renormalised_weighted`): w = 1 for fluid particles (the paper's rule:
at least one other-colour neighbour), and for dummies w_j = min(1, q_j / q_ref), q_j = sum_k |c_k - c_j| W_jk V_k
(its share of differently coloured kernel), so that a dummy's normal enters the sums continuously as the line
moves.  Eq. 9 is unchanged; Eq. 21 may be added on top (the model 'with Eq. 21').

Anchor (`smooth_anchor`).  The paper's line starts at p' of p, the midpoint of the lowest liquid and gas interface
particles (D14: through p): it jumps by up to dx/2 whenever those particles change, and the Young force is very
stiff in the line's position (measured on lattice caps, 50x25 to 100x50 at h = 1.5 dx: about 1.2-1.5e-2 N/m per
dx of offset between the line and the interface, i.e. 10-14 deg worth of sigma sin(theta) per dx), so a
fractional colour alone removes the flips but not those kicks.  `smooth_anchor` puts the line through the point
where the Shepard-smoothed colour crosses 1/2 at a fixed height above the wall, at the fluid's kernel-weighted
mean height there: continuous in the positions, and exact for a vertical interface between two columns.

All functions take plain arrays (pairs as `refsph.neighbours.PairIndex`, r_ij = r_i - r_j, grad_i W_ij = F r_ij).
"""
from __future__ import annotations

import numpy as np

from .virtual_interface import ContactPoint, contacts_by_drop, desired_line_direction

Q_REF = 1e-3          # dummy carrier weight saturates at this kernel share of other colour (erfc(2.2)/2)


def smooth_step(q):
    """S(q): 0 for q <= -1, 1 for q >= 1, 1/2 + 3q/4 - q^3/4 in between (C1, S(0) = 1/2, S(-q) = 1 - S(q))."""
    q = np.clip(np.asarray(q, dtype=np.float64), -1.0, 1.0)
    return 0.5 + 0.75 * q - 0.25 * q ** 3


def signed_line_distance(points, p_wall, t_up, tangent, normal):
    """Signed distance (m) of points from the straight line through p' along the unit t_up, > 0 on the liquid
    side (the side `virtual_interface.liquid_side_of_line` calls liquid): cross(t_up, x - p') sign(cross(tau, n))."""
    d = np.asarray(points, dtype=np.float64) - np.asarray(p_wall)
    t = np.asarray(t_up, dtype=np.float64) / np.hypot(*t_up)
    ref = np.sign(tangent[0] * normal[1] - tangent[1] * normal[0])
    return (t[0] * d[:, 1] - t[1] * d[:, 0]) * ref


def fractional_dummy_colour(dummy_positions, contacts: list[ContactPoint], theta_input_deg: float, reach: float,
                            width: float, unrolled=None):
    """Liquid fraction c_j of every dummy (module docstring): prod over the drop's contact points of
    S(s / width), within `reach` of the wetted segment [p'_left, p'_right] (the paper's reach), max over drops.
    `unrolled` (optional): callable (contact point) -> (positions of the dummies in that contact point's flat
    wall frame, mask of dummies that are reach-eligible) for curved floors; default: the positions themselves
    and the straight-segment reach.  Returns (Nw,) float64 in [0, 1]."""
    x = np.asarray(dummy_positions, dtype=np.float64)
    out = np.zeros(len(x))
    for cs in contacts_by_drop(contacts):
        c = np.ones(len(x))
        near = np.ones(len(x), bool)
        for cp in cs:
            u, ok = (x, None) if unrolled is None else unrolled(cp)
            t = desired_line_direction(theta_input_deg, cp.tangent, cp.normal)
            c *= smooth_step(signed_line_distance(u, cp.p_wall, t, cp.tangent, cp.normal) / width)
            if ok is not None:
                near &= ok
        if unrolled is None:
            if len(cs) == 2:
                a, b = np.asarray(cs[0].p_wall), np.asarray(cs[1].p_wall)
                ab = b - a
                s = np.clip(((x - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
                r = x - (a + s[:, None] * ab)
            else:
                r = x - np.asarray(cs[0].p_wall)
            near &= (r[:, 0] ** 2 + r[:, 1] ** 2) < reach * reach
        out = np.maximum(out, np.where(near, c, 0.0))
    return out


def other_content(pairs, c, is_fluid):
    """Per pair, the other-colour content of the partner seen from i (o_ij) and from j (o_ji): for a fluid member,
    1 - c of the partner if the member is liquid, c if it is gas; for a dummy member |c_i - c_j| (its carrier
    measure, `other_colour_share`)."""
    ci, cj = pairs.gather_i(c), pairs.gather_j(c)
    fi, fj = pairs.gather_i(is_fluid), pairs.gather_j(is_fluid)
    d = np.abs(ci - cj)
    o_i = np.where(fi, np.where(ci > 0.5, 1.0 - cj, cj), d)
    o_j = np.where(fj, np.where(cj > 0.5, 1.0 - ci, ci), d)
    return o_i, o_j


def _view_sums(pairs, F, rx, ry, c, is_fluid, rho_row, V, view_liquid: bool, rho_l: float, rho_g: float):
    """sum_j (V_i^2 + V_j^2)/V_i o_ij rho_i/(rho_i + rho*_j) F_ij r_ij for every row particle i read as liquid
    (view_liquid: o_ij = 1 - c_j, rho*_j = rho_j for fluid j, rho_g for a dummy j) or as gas (o_ij = c_j, rho*_j =
    rho_j or rho_l), rho_i = rho_row.  Returns (n, 2)."""
    cj_i, cj_j = pairs.gather_j(c), pairs.gather_i(c)            # partner colour seen from i, from j
    fj_i, fj_j = pairs.gather_j(is_fluid), pairs.gather_i(is_fluid)
    rho_j_i, rho_j_j = pairs.gather_j(rho_row), pairs.gather_i(rho_row)
    other = rho_g if view_liquid else rho_l
    o_i = 1.0 - cj_i if view_liquid else cj_i
    o_j = 1.0 - cj_j if view_liquid else cj_j
    ri, rj = pairs.gather_i(rho_row), pairs.gather_j(rho_row)
    seen_i = np.where(fj_i, rho_j_i, other)
    seen_j = np.where(fj_j, rho_j_j, other)
    Vi, Vj = pairs.gather_i(V), pairs.gather_j(V)
    vv = (Vi * Vi + Vj * Vj) * F
    wi = vv * o_i * ri / (ri + seen_i) / Vi
    wj = vv * o_j * rj / (rj + seen_j) / Vj
    g = np.empty((pairs.n, 2))
    g[:, 0] = pairs.sum_i(wi * rx) - pairs.sum_j(wj * rx)
    g[:, 1] = pairs.sum_i(wi * ry) - pairs.sum_j(wj * ry)
    return g


def fractional_colour_gradient(pairs, F, rx, ry, c, is_fluid, crho, V, rho_l: float, rho_g: float):
    """Eq. 12 with fractional colour (module docstring).  A particle of liquid fraction c is read as c parts
    liquid-typed and 1 - c parts gas-typed; each reading is Eq. 12 with the partners' contents o_ij (1 - c_j seen
    as liquid, c_j seen as gas) and the densities of the colours seen:

        G^L_i = (1/V_i) sum_j (V_i^2 + V_j^2) (1 - c_j) rho_i^L/(rho_i^L + rho*_j) grad_i W_ij   (liquid -> gas)
        G^G_i = (1/V_i) sum_j (V_i^2 + V_j^2) c_j rho_i^G/(rho_i^G + rho*_j) grad_i W_ij           (gas -> liquid)

    rho^L, rho^G = the fluid's summation density (fluid rows), rho_l and rho_g (dummies); rho*_j = the fluid
    partner's density, or for a dummy partner the colour density of the phase read (rho_g in G^L, rho_l in G^G).
    Fluid rows: gradC = G^L (liquid) or G^G (gas), Eq. 12 exactly (c_j in {0, 1}: the typed dummies).  Dummy
    rows: gradC = c G^L - (1 - c) G^G, both oriented liquid -> gas, so the direction never cancels; c in {0, 1}
    gives +-(the typed dummy's Eq. 12 gradient).  c (n,) liquid fraction; is_fluid (n,); crho (n,) colour density
    of the fluid rows (dummy rows ignored); V (n,).  Returns (n, 2) (1/m)."""
    c = np.asarray(c, dtype=np.float64)
    fl = np.asarray(is_fluid, bool)
    crho = np.asarray(crho, dtype=np.float64)
    rho_L = np.where(fl, crho, rho_l)
    rho_G = np.where(fl, crho, rho_g)
    GL = _view_sums(pairs, F, rx, ry, c, fl, rho_L, V, True, rho_l, rho_g)
    GG = _view_sums(pairs, F, rx, ry, c, fl, rho_G, V, False, rho_l, rho_g)
    liquid = c > 0.5
    fluid_g = np.where(liquid[:, None], GL, GG)
    dummy_g = c[:, None] * GL - (1.0 - c)[:, None] * GG
    return np.where(fl[:, None], fluid_g, dummy_g)


def other_colour_share(pairs, W, c, is_fluid, V):
    """q_i = sum_j o_ij W_ij V_j (`other_content`): for a fluid particle the D8 other-phase fraction with
    fractional partners (1/2 on a flat interface; Eq. 9 carriers: q > 0); for a dummy its kernel share of
    differently coloured partners (its carrier measure)."""
    o_i, o_j = other_content(pairs, np.asarray(c, dtype=np.float64), np.asarray(is_fluid, bool))
    return pairs.sum_i(o_i * W * pairs.gather_j(V)) + pairs.sum_j(o_j * W * pairs.gather_i(V))


def fractional_normals(gradC, c, is_fluid, q, q_ref: float = Q_REF):
    """Eq. 11 with fractional colour: unit normals, the colour types the curvature's phi reads, the carriers and
    their weights.  Fluid rows: n = gradC/|gradC|, type = phase, carrier iff q > 0 (an other-colour partner),
    weight 1.  Dummy rows: m = gradC/|gradC| (liquid -> gas), type LIQUID (n = m) if c >= 1/2 else GAS (n = -m),
    carrier iff q > 0, weight min(1, q / q_ref).  Returns (normals, cphase, has, weight)."""
    fl = np.asarray(is_fluid, bool)
    c = np.asarray(c, dtype=np.float64)
    mag = np.sqrt(gradC[:, 0] ** 2 + gradC[:, 1] ** 2)
    has = (q > 0) & (mag > 0)
    n = np.divide(gradC, mag[:, None], out=np.zeros_like(gradC), where=has[:, None])
    liquid = c >= 0.5
    cphase = liquid.astype(np.int8)
    n[~fl & ~liquid] *= -1.0
    weight = np.where(fl, 1.0, np.minimum(1.0, q / q_ref) if q_ref > 0 else 1.0)
    weight = np.where(has, weight, 0.0)
    return n, cphase, has, weight


def curvature_renormalised_weighted(pairs, F, rx, ry, normals, has_normal, cphase, V, weight):
    """Eq. 13, renormalised (D9), with carrier weights: V_j -> w_j V_j in the sum and in M_i,

        kappa_i = sum_j w_j V_j (phi_ij n_j - n_i) . (M_i^-1 grad_i W_ij),  M_i = sum_j w_j V_j r_ji (x) grad_i W_ij

    over the pairs given (both members carriers).  w = 1 is `surface_tension.curvature_renormalised`."""
    from ..surface_tension import curvature_renormalised
    return curvature_renormalised(pairs, F, rx, ry, normals, has_normal, cphase, np.asarray(V) * np.asarray(weight))


def fractional_surface_tension(pairs, W, F, rx, ry, c, is_fluid, crho, V, sigma: float, h: float, rho_l: float,
                               rho_g: float, curvature_correction: bool = True, q_ref: float = Q_REF):
    """Eqs. 10-14 and 9 with fractional dummy colour (module docstring) over pairs of fluid particles and
    dummies (dummy-dummy pairs included).  c (n,) liquid fraction (fluid 0/1, dummies from `fractional_colour`);
    is_fluid (n,); crho (n,) colour density of the fluid (kg/m^3); V (n,) (m^2); sigma (N/m); h (m);
    rho_l, rho_g the dummies' colour densities (kg/m^3).  With c in {0, 1} and q_ref = 0 this is the paper's
    typed computation (`refsph.simulation.Simulation._surface_tension` with D9 and D8).
    Returns dict(grad_c (n, 2) 1/m, has_normal, normals (n, 2), cphase (n,), weight (n,), curvature (n,) 1/m
    (D8-corrected if curvature_correction), curvature_raw, share q (n,), f_surface (n, 2) N/m^3, 0 on dummies)."""
    from ..surface_tension import curvature_at_interface, interface_distance, surface_tension_force
    gradC = fractional_colour_gradient(pairs, F, rx, ry, c, is_fluid, crho, V, rho_l, rho_g)
    q = other_colour_share(pairs, W, c, is_fluid, V)
    n, cphase, has, w = fractional_normals(gradC, c, is_fluid, q, q_ref)
    use = pairs.gather_i(has) & pairs.gather_j(has) & (W > 0)
    raw = curvature_renormalised_weighted(pairs.subset(use), F[use], rx[use], ry[use], n, has, cphase, V, w)
    kappa = curvature_at_interface(raw, interface_distance(q, h)) if curvature_correction else raw
    fl = np.asarray(is_fluid, bool)
    f = surface_tension_force(kappa, gradC, sigma, has)
    f[~fl] = 0.0
    return dict(grad_c=gradC, has_normal=has, normals=n, cphase=cphase, weight=w, curvature=kappa,
                curvature_raw=raw, share=q, f_surface=f)


def fractional_colour(walls, lines: list[ContactPoint], theta_input_deg: float, reach: float, width: float):
    """Liquid fraction of every dummy of `walls` (refsph.walls.Walls) for the desired lines `lines`
    (`fractional_dummy_colour`): a flat floor by the dummies' positions; a curved floor (walls.curve) with each
    curve dummy placed by its foot and depth in the contact point's unrolled wall frame and the reach measured
    from (s_f, -d) to the wetted arc (as `contact.curved.type_dummies_curved`); side-wall and ceiling dummies by
    their positions.  width (m): half-width of the step.  Returns (Nw,) float64 in [0, 1]."""
    curve = getattr(walls, "curve", None)
    if curve is None:
        return fractional_dummy_colour(walls.positions, lines, theta_input_deg, reach, width)
    from ..walls import project_on_curve
    from .curved import unrolled_positions
    foot = curve.dummy_s
    on = np.isfinite(foot)
    out = np.zeros(walls.n)
    out[~on] = fractional_dummy_colour(walls.positions[~on], lines, theta_input_deg, reach, width)
    fs, dep = foot[on], walls.depth[on]
    sub = np.zeros(len(fs))
    for cs in contacts_by_drop(lines):
        arcs = [float(project_on_curve(np.asarray(c.p_wall)[None], curve)["s"][0]) for c in cs]
        a, b = min(arcs), max(arcs)
        ds = np.maximum.reduce([a - fs, np.zeros_like(fs), fs - b])
        near = np.hypot(ds, dep) < reach

        def unrolled(cp, _cs=cs, _arcs=arcs):
            k = [id(x) for x in _cs].index(id(cp))
            t_curve = cp.side * np.asarray(cp.tangent)
            return unrolled_positions(fs, dep, np.asarray(cp.p_wall), _arcs[k], t_curve, np.asarray(cp.normal)), near

        sub = np.maximum(sub, fractional_dummy_colour(np.zeros((len(fs), 2)), cs, theta_input_deg, reach, width,
                                                      unrolled=unrolled))
    out[on] = np.maximum(out[on], sub)
    return out


def smoothed_colour(points, positions, is_liquid, V, h: float):
    """Shepard-smoothed liquid colour and kernel-weighted fluid height frame at sample points:

        phi(x) = sum_j C_j W(x - x_j) V_j / sum_j W(x - x_j) V_j     (C_j = 1 liquid, 0 gas; fluid j only)

    a continuous function of the fluid positions (dummies excluded: the sum is normalised over the fluid the
    kernel sees).  Returns (phi (K,), the kernel weights' neighbour lists as (idx list, W list))."""
    from scipy.spatial import cKDTree
    from ..kernel import kernel
    tree = cKDTree(positions)
    idx = tree.query_ball_point(points, 3.0 * h)
    phi = np.full(len(points), np.nan)
    wl = []
    for k, nb in enumerate(idx):
        nb = np.asarray(nb, dtype=np.intp)
        w = kernel(np.linalg.norm(positions[nb] - points[k], axis=1), h) * V[nb]
        s = w.sum()
        if s > 0:
            phi[k] = float((w * is_liquid[nb]).sum() / s)
        wl.append((nb, w))
    return phi, wl


def smooth_anchor(positions, is_liquid, V, wall_distance, contact: ContactPoint, theta_input_deg: float, h: float,
                  dx: float, height: float = 0.5, window: float = 3.0, step: float = 0.125, curve=None):
    """A wall point for the desired line that is continuous in the fluid positions (the D14 anchor through p, the
    midpoint of two particles, jumps by up to dx/2 whenever the lowest interface particles change).

    Along the wall tangent tau at the height `height` dx above p' (samples every `step` dx within +-`window` dx
    of p'), the smoothed colour phi (`smoothed_colour`) falls through 1/2 at x* (linear interpolation between
    samples, the crossing nearest p').  The kernel there sees the fluid at its weighted mean wall distance
    y_eff = sum_j W V_j d_j / sum_j W V_j (above `height`: the wall cuts the kernel off below), and for a
    straight interface the 1/2 level at x* belongs to the interface at height y_eff.  The desired line passes
    through that interface point at theta': its wall point is x* + tau y_eff cot(theta') (as
    `virtual_interface.anchor_through_p`).  positions (N, 2) fluid; is_liquid (N,); V (N,) m^2; wall_distance
    (N,) m; the contact point's p', tau, n.  On a curved floor (`curve`, a refsph.walls.CurvedSurface) the
    samples follow the curve (arc length from p' along tau, `height` dx along the local normal) and the anchor
    is the curve point at arc s* + y_eff cot(theta') with the local tau (liquid -> gas) and n there (as
    `contact.curved.anchor_through_p_curved`).  Returns a copy of `contact` with the new p_wall (and, curved,
    tangent and normal), or `contact` unchanged where phi has no crossing in the window."""
    from dataclasses import replace
    tau, nrm, pw = np.asarray(contact.tangent), np.asarray(contact.normal), np.asarray(contact.p_wall)
    s = np.arange(-window, window + 1e-9, step) * dx
    if curve is None:
        pts = pw[None, :] + s[:, None] * tau[None, :] + height * dx * nrm[None, :]
    else:
        from ..walls import project_on_curve
        s0 = float(project_on_curve(pw[None], curve)["s"][0])
        sign = float(contact.side)                       # tau is liquid -> gas = side * (along the arc)
        foot, nn, _ = _curve_frame(curve, s0 + sign * s)
        pts = foot + height * dx * nn
    phi, wl = smoothed_colour(pts, positions, np.asarray(is_liquid, float), np.asarray(V, float), h)
    ok = np.isfinite(phi)
    # liquid -> gas along tau: phi falls through 1/2
    cross = np.nonzero(ok[:-1] & ok[1:] & (phi[:-1] >= 0.5) & (phi[1:] < 0.5))[0]
    if len(cross) == 0:
        return contact
    k = cross[np.argmin(np.abs(s[cross]))]
    f = (phi[k] - 0.5) / (phi[k] - phi[k + 1])
    s_star = s[k] + f * (s[k + 1] - s[k])
    y = []
    for m in (k, k + 1):
        nb, w = wl[m]
        y.append(float((w * wall_distance[nb]).sum() / w.sum()))
    y_eff = y[0] + f * (y[1] - y[0])
    shift = s_star + y_eff / np.tan(np.deg2rad(theta_input_deg))
    if curve is None:
        return replace(contact, p_wall=pw + shift * tau)
    foot, nn, tt = _curve_frame(curve, np.array([s0 + sign * shift]))
    return replace(contact, p_wall=foot[0], tangent=sign * tt[0], normal=nn[0])


def _curve_frame(curve, arc):
    """Points, unit normals (into the fluid) and tangents (left -> right) of a CurvedSurface at arc lengths `arc`
    (linear along the surface points' polyline, Eqs. 29-30 interpolated)."""
    a = np.asarray(arc, dtype=np.float64)
    pts = np.stack([np.interp(a, curve.arc, curve.points[:, k]) for k in (0, 1)], 1)
    t = np.stack([np.interp(a, curve.arc, curve.tangents[:, k]) for k in (0, 1)], 1)
    t /= np.linalg.norm(t, axis=1)[:, None]
    return pts, np.stack([-t[:, 1], t[:, 0]], 1), t
