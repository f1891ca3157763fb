"""Dong's virtual interface (paper section 3.2, Fig. 4, Eqs. 21 and 27) on a wall given by surface points.

At each contact point p' (the projection on the wall of p, the midpoint of the lowest liquid and gas
interface particles l and g, section 3.3) the desired contact line leaves the wall at the input angle
theta'_eq = theta_eq + delta_theta (Eq. 27), measured inside the liquid from the wall.  With tau the wall
tangent at p' pointing from the liquid to the gas and n the wall normal into the fluid,

    t_up = cos(theta') (-tau) + sin(theta') n          (direction of the desired interface above p')

and the same straight line continued into the wall divides the dummies: a dummy at x is liquid-typed iff it
lies on the liquid side of the line, i.e. cross(t_up, x - p') cross(tau, n) > 0, for the contact points on
both sides of its drop.  Liquid-typed dummies get the liquid colour density, the others the gas one
(Fig. 4).  The adjusting force (Eq. 21) f^a_i = -delta kappa_i |gradC_i| tau_w acts on the liquid particles
with normals within r_v = 3h of p'; with theta > theta_eq the liquid has a re-entrant kink at p' (kappa < 0)
and f^a points along +tau_w (spreading), with theta < theta_eq it points back (method notes section 7).
Deviation D14 (default): the typing line passes through p itself, not p' (`anchor_through_p`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import GAS, LIQUID
from ..neighbours import row_norm2


@dataclass
class ContactPoint:
    side: int                 # +1: right contact point (liquid on the -x side of a floor), -1: left
    drop: int                 # index of the drop (pair of contact points) it belongs to
    l: int                    # index of the lowest liquid interface particle near the wall
    g: int                    # index of the lowest gas interface particle near the wall
    p: np.ndarray             # (2,) midpoint of l and g
    p_wall: np.ndarray        # (2,) p', projection of p on the wall
    tangent: np.ndarray       # (2,) tau_w at p', from liquid to gas
    normal: np.ndarray        # (2,) wall normal at p', into the fluid


def desired_line_direction(theta_deg: float, tangent, normal):
    """t_up = cos(theta) (-tau) + sin(theta) n: the desired interface leaving the wall at p' (Fig. 4)."""
    th = np.deg2rad(theta_deg)
    return np.cos(th) * (-np.asarray(tangent)) + np.sin(th) * np.asarray(normal)


def liquid_side_of_line(points, p_wall, t_up, tangent, normal):
    """Boolean: points on the liquid side of the straight line through p' along t_up (Fig. 4)."""
    d = np.asarray(points) - p_wall
    s = t_up[0] * d[:, 1] - t_up[1] * d[:, 0]
    ref = tangent[0] * normal[1] - tangent[1] * normal[0]        # cross(tau, n) (= +1 on a floor)
    return s * ref > 0


def anchor_through_p(c: ContactPoint, theta_input_deg: float) -> ContactPoint:
    """Deviation D14: the desired line of the dummy typing passes through p (an interface point, midway between
    l and g, |p - p'| above the wall), not through its projection p'.  It meets a flat wall at
    p' + tau_w |p - p'| cot(theta'_eq); returns a copy of c with that point as p_wall (the adjusting-force
    region stays centred on the paper's p').  Through p' (as printed) the line is offset from the interface
    by |p - p'| cos(theta'), which pulls the angle towards 90 deg (verification/RESULTS.md)."""
    from dataclasses import replace
    height = float(np.dot(np.asarray(c.p) - c.p_wall, c.normal))
    shift = height / np.tan(np.deg2rad(theta_input_deg))
    return replace(c, p_wall=np.asarray(c.p_wall) + shift * np.asarray(c.tangent))


def contacts_by_drop(contacts: list[ContactPoint]) -> list[list[ContactPoint]]:
    """The contact points grouped by drop (in order of first appearance): one list per drop."""
    drops: dict[int, list[ContactPoint]] = {}
    for c in contacts:
        drops.setdefault(c.drop, []).append(c)
    return list(drops.values())


def type_dummies(dummy_positions, contacts: list[ContactPoint], theta_input_deg: float, reach: float):
    """Virtual-interface typing of the dummies (section 3.2): colour LIQUID for dummies on the liquid side
    of the desired lines of both contact points of a drop and within `reach` of the wetted wall segment
    [p'_left, p'_right]; GAS otherwise.  Returns an int8 colour array."""
    x = np.asarray(dummy_positions)
    colour = np.full(len(x), GAS, np.int8)
    for cs in contacts_by_drop(contacts):
        liquid = np.ones(len(x), bool)
        for c in cs:
            t = desired_line_direction(theta_input_deg, c.tangent, c.normal)
            liquid &= liquid_side_of_line(x, c.p_wall, t, c.tangent, c.normal)
        if len(cs) == 2:
            a, b = cs[0].p_wall, cs[1].p_wall
            ab = b - a
            s = np.clip(((x - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
            liquid &= row_norm2(x - (a + s[:, None] * ab)) < reach * reach
        else:
            liquid &= row_norm2(x - cs[0].p_wall) < reach * reach
        colour[liquid] = LIQUID
    return colour


def adjusting_force(positions, is_liquid, has_normal, kappa, grad_c_mag, contacts: list[ContactPoint],
                    r_v: float, delta: float):
    """Eq. (21): f^a_i = -delta kappa_i |gradC_i| tau_w on liquid particles with normals within r_v of p'.

    Force per volume (N/m^3), shape (n, 2); also returns, per contact point, the indices it acts on.
    A particle within r_v of two contact points receives both contributions.
    """
    f = np.zeros((len(positions), 2))
    members = []
    for c in contacts:
        near = is_liquid & has_normal & (row_norm2(positions - c.p_wall) < r_v * r_v)
        idx = np.nonzero(near)[0]
        kap = kappa[idx]
        f[idx] += (-delta * kap * grad_c_mag[idx])[:, None] * c.tangent[None, :]
        members.append(idx)
    return f, members


def young_force_eq19(sigma: float, theta_eq_deg: float, theta_deg: float) -> float:
    """Eq. (19): F^a = sigma (cos theta_eq - cos theta), per unit contact-line length (N/m); a diagnostic with
    the paper's Eq. 21, the acting force with variant 'young' (D20, `young_adjusting_force`)."""
    return sigma * (np.cos(np.deg2rad(theta_eq_deg)) - np.cos(np.deg2rad(theta_deg)))


def contact_angles_at(points, contacts: list[ContactPoint], y_wall: float, dx: float, margin: float = 12.0,
                      band=(1.5, 6.0), curvature_band=None, curvature_gradient=None):
    """Variant 'young' (D20): the current contact angle at each contact point of a flat floor, by the local
    interface fit of `contact.measure` (quadratic in the points' own frame, `band` = (1.5, 6) dx above the
    wall by default, extrapolated to the wall), using the interface points of that contact point's drop (x
    within `margin` dx of its wetted segment) on its side of the drop's middle.  nan where the drop has one
    contact point or too few points.  `curvature_band` (dx, deviation D22): the fit's curvature is fixed to that
    of a quadratic through the side's points between band[0] and curvature_band above the wall
    (`contact.measure.interface_curvature_local`); only the offset and slope are fitted in `band`.
    `curvature_gradient` (1/m^2, D36: (rho_l - rho_g) g / sigma): that curvature holds at the curvature band's
    centroid and varies along the interface as the Young-Laplace law with gravity says."""
    from .measure import contact_angle_local_fit, interface_curvature_local
    pts = np.asarray(points, dtype=np.float64)
    out = {}
    for cs in contacts_by_drop(contacts):
        if len(cs) != 2:
            for c in cs:
                out[id(c)] = np.nan
            continue
        xs = sorted(float(c.p_wall[0]) for c in cs)
        mid = 0.5 * (xs[0] + xs[1])
        own = pts[(pts[:, 0] > xs[0] - margin * dx) & (pts[:, 0] < xs[1] + margin * dx)]
        for c in cs:
            kc = None
            if curvature_band is not None:                                          # deviation D22
                kc, at = interface_curvature_local(own, c.side, y_wall, mid, dx, band[0] * dx, curvature_band * dx,
                                                   with_centroid=True)
                if not np.isfinite(kc):
                    out[id(c)] = np.nan
                    continue
            out[id(c)] = contact_angle_local_fit(own, c.side, y_wall, float(c.p_wall[0]), dx, band[0] * dx,
                                                 band[1] * dx, x_split=mid, curvature=kc,
                                                 curvature_at=None if kc is None else at,
                                                 curvature_gradient=curvature_gradient)[0]
    return [float(out[id(c)]) for c in contacts]


def contact_angles_at_curved(points, contacts: list[ContactPoint], curve, dx: float, margin: float = 12.0,
                             band=(1.5, 6.0), crossings: bool = False, curvature_band=None,
                             curvature_gradient=None):
    """Variant 'young' (D20) on a curved floor (`refsph.walls.CurvedSurface`): the current contact angle at
    each contact point against the LOCAL wall tangent, by `contact.measure.contact_angle_local_fit_curved`
    (quadratic in the points' own frame, signed wall distance in `band` dx, followed down to its crossing
    with the wall), using the interface points of that contact point's drop (arc position within `margin`
    dx of its wetted arc) on its side of the wetted arc's middle.  On a flat floor it is `contact_angles_at`.
    nan where the drop has one contact point or too few points.  With `crossings`, returns (angles, (K, 2) the
    fits' crossings with the wall, nan rows where there is none).  `curvature_band`, `curvature_gradient`: as
    in `contact_angles_at` (D22, D36, `contact.measure.interface_curvature_local_curved`)."""
    from ..walls import project_on_curve
    from .measure import contact_angle_local_fit_curved, interface_curvature_local_curved
    pts = np.asarray(points, dtype=np.float64)
    out, at = {}, {}
    s_pts = project_on_curve(pts, curve)["s"] if len(pts) else np.zeros(0)
    for cs in contacts_by_drop(contacts):
        if len(cs) != 2:
            for c in cs:
                out[id(c)], at[id(c)] = np.nan, np.full(2, np.nan)
            continue
        ss = sorted(float(v) for v in project_on_curve(np.array([c.p_wall for c in cs]), curve)["s"])
        mid = 0.5 * (ss[0] + ss[1])
        own = pts[(s_pts > ss[0] - margin * dx) & (s_pts < ss[1] + margin * dx)]
        for c in cs:
            kc = None
            if curvature_band is not None:                                          # deviation D22
                kc, ka = interface_curvature_local_curved(own, c.side, curve, mid, dx, band[0] * dx,
                                                          curvature_band * dx, with_centroid=True)
                if not np.isfinite(kc):
                    out[id(c)], at[id(c)] = np.nan, np.full(2, np.nan)
                    continue
            out[id(c)], at[id(c)] = contact_angle_local_fit_curved(
                own, c.side, curve, mid, dx, band[0] * dx, band[1] * dx, curvature=kc,
                curvature_at=None if kc is None else ka, curvature_gradient=curvature_gradient)
    angles = [float(out[id(c)]) for c in contacts]
    if crossings:
        return angles, np.array([at[id(c)] for c in contacts], dtype=np.float64).reshape(len(contacts), 2)
    return angles


def young_adjusting_force(positions, is_liquid, has_normal, grad_c_mag, volume, contacts: list[ContactPoint],
                          r_v: float, sigma: float, theta_eq_deg: float, theta_deg, integral=None):
    """Variant 'young' (deviation D20): Eq. (19) made the force that acts.  Per contact point the unbalanced
    Young force F = sigma (cos theta_eq - cos theta) (N/m, theta the measured angle) is spread along tau_w over
    the liquid particles with normals within r_v of p', weighted by |gradC_i|:

        f_i = F |gradC_i| / (sum_k |gradC_k| V_k) tau_w,   so that  sum_i f_i V_i = F tau_w.

    F > 0 (theta > theta_eq) spreads the drop, F < 0 retracts it; the Eq. 19 part is 0 where theta is nan.  It
    needs no correction angle: the force vanishes when the measured angle equals theta_eq.  `integral` (per
    contact point, in units of sigma; deviation D21, `young_integral_step`) adds sigma I to F, nan theta or not.
    Returns (force per volume (n, 2), member indices per contact point, F per contact point)."""
    f = np.zeros((len(positions), 2))
    members, forces = [], []
    for k, (c, th) in enumerate(zip(contacts, theta_deg)):
        near = is_liquid & has_normal & (row_norm2(positions - c.p_wall) < r_v * r_v)
        idx = np.nonzero(near)[0]
        F = young_force_eq19(sigma, theta_eq_deg, th) if np.isfinite(th) else 0.0
        if integral is not None:
            F += sigma * float(integral[k])
        w = grad_c_mag[idx]
        norm = float(np.sum(w * volume[idx]))
        if len(idx) and norm > 0 and F != 0.0:
            f[idx] += (F * w / norm)[:, None] * c.tangent[None, :]
        members.append(idx)
        forces.append(float(F))
    return f, members, forces


def young_integral_step(integral, theta_eq_deg: float, theta_deg, dt: float, tau: float, window_deg: float,
                        deadband_deg: float = 0.0):
    """Deviation D21: integral action on the measured-angle force (D20), one step of

        dI/dt = (cos theta_eq - cos theta) / tau_I      (dimensionless, F = sigma (cos theta_eq - cos theta + I)),

    so that a drop at rest has its measured angle at theta_eq even where the line's pinning (or any bias of
    the discretisation) holds a force: the integral grows until it carries that force.  I changes only while
    `deadband_deg` <= |theta - theta_eq| < `window_deg` (conditional integration: no wind-up while the drop
    spreads, and the fit's sample noise near theta_eq is not integrated) and where theta is finite; |I| <= 1
    (a force of sigma at most).  Returns the new I (a new array)."""
    th = np.asarray(theta_deg, dtype=np.float64)
    out = np.array(integral, dtype=np.float64, copy=True)
    err = np.abs(th - theta_eq_deg)
    ok = np.isfinite(th) & (err < window_deg) & (err >= deadband_deg)
    e = np.cos(np.deg2rad(theta_eq_deg)) - np.cos(np.deg2rad(th[ok]))
    out[ok] = np.clip(out[ok] + e * (dt / tau), -1.0, 1.0)
    return out


def carry_young_integral(old_contacts: list[ContactPoint], old_integral, new_contacts: list[ContactPoint],
                         reach: float):
    """D21: the integral of each newly found contact point is that of the previous step's contact point on the
    same side nearest to it, if nearer than `reach` (m); otherwise 0 (a new contact line starts without
    integral)."""
    out = np.zeros(len(new_contacts))
    for k, c in enumerate(new_contacts):
        best = nearest_same_side(c, old_contacts, reach)
        if best is not None:
            out[k] = old_integral[best]
    return out


def nearest_same_side(c: ContactPoint, candidates: list[ContactPoint], reach: float, usable=None):
    """Index of the contact point in `candidates` on c's side whose p' is nearest to c's, if nearer than
    `reach` (m) and `usable[m]` (all usable by default); else None (D21's carried integral)."""
    best, d_best = None, reach
    for m, o in enumerate(candidates):
        if o.side != c.side or (usable is not None and not usable[m]):
            continue
        d = float(np.hypot(*(np.asarray(o.p_wall) - np.asarray(c.p_wall))))
        if d < d_best:
            best, d_best = m, d
    return best
