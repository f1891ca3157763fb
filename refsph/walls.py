"""Walls: surface points with normals and tangents, fixed dummy particles hung from them, and the Adami,
Hu & Adams (2012) wall boundary condition (pressure extrapolation with the body-force term, ghost
velocity for no-slip).

A wall is a set of *surface points* x_k (spacing dx along the surface) with unit normals n_k pointing into
the fluid and tangents tau_k (Eqs. 29-30 for a curve), and dummy particles at x_k - (l - 1/2) dx n_k,
l = 1..layers.  Each dummy remembers the surface point it hangs from (`anchor`) and its depth, so that a
contact-line stage can type dummies by the surface point and depth (curved walls), and each dummy carries a
colour type (`colour`: 0 gas, 1 liquid, -1 none) that the colour function (Eq. 10) reads.  A flat box is
the special case of four straight segments; corner dummies hang from the nearest end point.

Curved floors (paper section 4.3, Eqs. 28-30; `curved_floor_walls`): the floor is a curve y = f(x) (the
sinusoid of Eq. 28, any function, or a polyline), sampled by surface points uniformly spaced along the arc
(spacing S/round(S/dx), within dx/2N of dx), with normals and tangents by Eqs. 29-30, and dummy layers
laid along the inward normal -n at depths (l - 1/2) dx.  Each layer is the offset curve x(s) - d n(s),
itself resampled uniformly at about dx along its own arc: on a convex crest the offset curves are shorter
and carry fewer dummies, under a trough longer and carry more, so the dummy spacing stays about dx instead
of bunching up (crests) or opening gaps (troughs) as a dummy per surface point and layer would.  Where a
layer is deeper than a convex crest's radius of curvature its offset curve folds; the fold is cut so that the
layer is the set of points at distance d from the curve (deviation D15).  Every curved-floor
dummy keeps the arc length of its foot on the curve (`CurvedSurface.dummy_s`), so that the contact-line
stage can place it by (foot, depth) in a wall-tangent frame.  The flat floor (f = 0) gives box_walls'
dummies (same positions to rounding, same order).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Walls:
    surface_points: np.ndarray    # (Ns, 2) m
    surface_normals: np.ndarray   # (Ns, 2) unit, into the fluid (Eq. 29)
    surface_tangents: np.ndarray  # (Ns, 2) unit (Eq. 30)
    positions: np.ndarray         # (Nw, 2) dummy positions, m
    anchor: np.ndarray            # (Nw,) index of the surface point each dummy hangs from
    depth: np.ndarray             # (Nw,) depth below the surface, m
    colour: np.ndarray            # (Nw,) int8 colour type: 0 gas, 1 liquid, -1 none (not in Eqs. 10-14)
    fluid_region: tuple[float, float, float, float]  # (x0, x1, y0, y1): where fluid may be
    curve: "CurvedSurface | None" = None  # the floor when it is a curve (curved_floor_walls), else None

    @property
    def n(self) -> int:
        return len(self.positions)


def surface_normals_tangents(points: np.ndarray, closed: bool = False):
    """Eqs. (29)-(30): n_k = (-(y_{k+1}-y_{k-1}), x_{k+1}-x_{k-1})/|x_{k+1}-x_{k-1}|, tau_k likewise.

    One-sided differences at the ends of an open polyline.  n is tau rotated by +90 degrees, so for a
    surface traversed left to right the normal points up (into the fluid above it).
    """
    p = np.asarray(points, dtype=np.float64)
    if closed:
        d = np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)
    else:
        d = np.empty_like(p)
        d[1:-1] = p[2:] - p[:-2]
        d[0] = p[1] - p[0]
        d[-1] = p[-1] - p[-2]
    tau = d / np.linalg.norm(d, axis=1)[:, None]
    n = np.stack([-tau[:, 1], tau[:, 0]], axis=1)
    return n, tau


def box_walls(box_x: float, box_y: float, dx: float, layers: int, colour: int = -1) -> Walls:
    """Dummy layers around the closed box [0, box_x] x [0, box_y] (fluid inside), on a lattice continuing the
    fluid's (cell centres at (k + 1/2) dx), corners filled: the box whose floor is the straight curve y = 0
    (`curved_floor_walls`; a flat floor is the straight case of the curved floor, one implementation)."""
    return curved_floor_walls(box_x, box_y, dx, layers, flat_floor(), colour)


def flat_floor(y0: float = 0.0):
    """The flat floor y = y0 as a curve y = f(x)."""
    def f(x):
        return np.full(np.shape(x), y0, dtype=np.float64)
    f.straight = True
    return f


def wall_pressure(fluid_idx, wall_idx, W, rx, ry, P, rho, gravity_vec, n_wall, wall_offset):
    """Adami, Hu & Adams (2012) pressure of the dummies (includes the body-force term):

        P_w = [ sum_f P_f W_wf + (g - a_w) . sum_f rho_f r_wf W_wf ] / sum_f W_wf,   r_wf = r_w - r_f

    `fluid_idx`, `wall_idx`: per fluid-wall pair; (rx, ry) = r_f - r_w (pair order fluid, wall), so
    r_wf = -(rx, ry).  a_w = 0 (fixed walls).  Dummies with no fluid neighbour get P = 0 (they are outside
    every fluid particle's support, so their value never enters).  Returns (P_w, sum_f W_wf).
    For two phases call it once per phase (`wall_pressure_by_phase`).
    """
    k = wall_idx - wall_offset
    sw = np.bincount(k, W, n_wall)
    num = np.bincount(k, P[fluid_idx] * W, n_wall).astype(np.float64, copy=False)   # int64 if no pair (NumPy)
    if gravity_vec is not None:
        rw = rho[fluid_idx] * W
        num += gravity_vec[0] * np.bincount(k, -rx * rw, n_wall) + gravity_vec[1] * np.bincount(k, -ry * rw, n_wall)
    Pw = np.divide(num, sw, out=np.zeros(n_wall), where=sw > 0)
    return Pw, sw


def wall_pressure_by_phase(fluid_idx, wall_idx, W, rx, ry, P, rho, gravity_vec, n_wall, wall_offset, fluid_phase,
                           phases=(0, 1)):
    """Adami 2012 extrapolation done separately for each fluid phase (deviation D13): a dummy has one
    pressure per phase, extrapolated from that phase's particles only, and a fluid particle sees the value
    of its own phase.  With one average over both phases a dummy next to the contact line mixes the liquid's
    hydrostatic term rho_l g.r into what the gas sees; at 1000:1 a 1 Pa error accelerates the gas by
    10^4 m/s^2 and a liquid layer at rest under gravity was measured to blow up within 0.01 s.
    Returns {phase: (P_w, sum_f W_wf)}."""
    out = {}
    ph = fluid_phase[fluid_idx]
    for p_ in phases:
        m = ph == p_
        out[p_] = wall_pressure(fluid_idx[m], wall_idx[m], W[m], rx[m], ry[m], P, rho, gravity_vec, n_wall,
                                wall_offset)
    return out


def wall_ghost_velocity(fluid_idx, wall_idx, W, u, sum_w, n_wall, wall_offset, u_wall=0.0):
    """No-slip ghost velocity (Adami 2012): u_w = 2 u_wall - sum_f u_f W_wf / sum_f W_wf (viscous term only)."""
    k = wall_idx - wall_offset
    ux = np.bincount(k, u[fluid_idx, 0] * W, n_wall)
    uy = np.bincount(k, u[fluid_idx, 1] * W, n_wall)
    inv = np.divide(1.0, sum_w, out=np.zeros(n_wall), where=sum_w > 0)
    return np.stack([2.0 * u_wall - ux * inv, 2.0 * u_wall - uy * inv], axis=1)


def dummy_static_number_density(wall_positions, h):
    """sum_{w' != w} W_ww' over the other dummies (fixed, so computed once); the fluid part is added per step."""
    from scipy.spatial import cKDTree
    from .kernel import SUPPORT, kernel_pair_values
    pairs = cKDTree(wall_positions).query_pairs(SUPPORT * h, output_type="ndarray")
    out = np.zeros(len(wall_positions))
    if len(pairs):
        d = wall_positions[pairs[:, 0]] - wall_positions[pairs[:, 1]]
        W, _ = kernel_pair_values((d * d).sum(1), h)
        out += np.bincount(pairs[:, 0], W, len(out)) + np.bincount(pairs[:, 1], W, len(out))
    return out


def dummy_pressure(n_w, n0_w, B_w, gamma_w, p_b):
    """Dummy pressure of the summation wall (deviation D12): the dummies are fixed particles of the Hu-Adams
    system with their own number density n_w = sum_j W_wj (fluid and dummies) and a Tait law of the Eq. (5)
    form, P_w = B_w ((n_w/n0_w)^gamma_w - 1) + P_b, n0_w = n_w in the initial state (so P_w = P_b at t = 0).

    With V_w = 1/n_w the fluid-dummy terms of Eq. (7) then derive from the energy
    sum_k u(n_k), du/dn = P/n^2, over fluid and dummies: the walls do no net work and the inviscid system
    conserves energy exactly in time-continuous form.  The extrapolated Adami (2012) pressure does not; it was
    measured to pump energy into a liquid layer resting on the floor at density ratio 1000 (growth about
    350-650 /s, with or without gravity).  B_w, gamma_w: the gas's (the softest phase), so the wall is no
    stiffer than the gas the time step is set for."""
    return B_w * ((n_w / n0_w) ** gamma_w - 1.0) + p_b


# ------------------------------------------------------------------------------------------------------------
# curved floors (paper section 4.3)

@dataclass
class CurvedSurface:
    """The floor curve of a Walls: its surface points (a slice of Walls.surface_points), their arc lengths,
    Eq. 29-30 normals/tangents (tangent left -> right, normal into the fluid), and for every dummy the arc
    length of its foot on the curve (nan for dummies of the side walls and ceiling)."""
    points: np.ndarray        # (Nc, 2) m
    normals: np.ndarray       # (Nc, 2)
    tangents: np.ndarray      # (Nc, 2)
    arc: np.ndarray           # (Nc,) arc length of each surface point from the curve's start at x0, m
    length: float             # total arc length S of the curve over [x0, x1], m
    first: int                # index of points[0] in Walls.surface_points
    dummy_s: np.ndarray       # (Nw,) arc length of each dummy's foot, nan if not hung from the curve
    function: object = None   # y = f(x) if the curve was given as a function

    @property
    def straight(self) -> bool:
        """A straight horizontal floor (`flat_floor`): its projection is exact and cheap."""
        return bool(getattr(self.function, "straight", False))


def sinusoid(b: float, L: float, x_centre: float = 0.0, y_base: float = 0.0):
    """Eq. (28): y(x) = b [1 - cos(q (x - x_centre))] + y_base, q = 2 pi / L (a groove bottom at x_centre)."""
    q = 2.0 * np.pi / L

    def f(x):
        return y_base + b * (1.0 - np.cos(q * (np.asarray(x, dtype=np.float64) - x_centre)))
    return f


def _dense_curve(curve, x0: float, x1: float, dx: float, oversample: int = 64):
    """A fine polyline of the curve over [x0, x1] (a function: `oversample` points per dx; a polyline: each
    segment subdivided), with its cumulative arc length."""
    if callable(curve):
        m = int(np.ceil((x1 - x0) / dx)) * oversample + 1
        xs = np.linspace(x0, x1, m)
        d = np.stack([xs, np.asarray(curve(xs), dtype=np.float64)], 1)
    else:
        p = np.asarray(curve, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
            raise ValueError("a polyline curve must be an (K >= 2, 2) array of points")
        if np.any(np.diff(p[:, 0]) <= 0):
            raise ValueError("a polyline floor must have strictly increasing x")
        seg = []
        for a, b in zip(p[:-1], p[1:]):
            k = max(1, int(np.ceil(np.linalg.norm(b - a) / dx * oversample)))
            seg.append(a + (b - a) * (np.arange(k) / k)[:, None])
        seg.append(p[-1:])
        d = np.concatenate(seg)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(d, axis=0), axis=1))])
    return d, arc


def _interp_polyline(arc_targets, arc, pts):
    return np.stack([np.interp(arc_targets, arc, pts[:, 0]), np.interp(arc_targets, arc, pts[:, 1])], 1)


def sample_curve(curve, x0: float, x1: float, dx: float):
    """Surface points uniformly spaced along the arc of a floor curve between x = x0 and x = x1.

    `curve`: a function y = f(x) (vectorised) or a polyline (K, 2) with increasing x.  With S the arc length,
    N = round(S/dx) points sit at arc lengths (k + 1/2) S/N, k = 0..N-1 (a flat floor: the cell centres
    (k + 1/2) dx).  Normals and tangents by Eqs. 29-30 (tangent left -> right, normal into the fluid above);
    for a function the end points use ghost neighbours mirrored in x (x_{-1} = 2 x_0 - x_1), for a polyline
    one-sided differences.  Returns (points (N, 2), normals, tangents, arc (N,), S)."""
    dense, arc = _dense_curve(curve, x0, x1, dx)
    S = float(arc[-1])
    n = max(2, int(round(S / dx)))
    s = (np.arange(n) + 0.5) * (S / n)
    pts = _interp_polyline(s, arc, dense)
    if callable(curve):
        pts[:, 1] = curve(pts[:, 0])                # exactly on the curve
        gx = np.array([2 * pts[0, 0] - pts[1, 0], 2 * pts[-1, 0] - pts[-2, 0]])
        ghost = np.stack([gx, np.asarray(curve(gx), dtype=np.float64)], 1)
        ext = np.concatenate([ghost[:1], pts, ghost[1:]])
        nrm, tan = surface_normals_tangents(ext)
        nrm, tan = nrm[1:-1], tan[1:-1]
    else:
        nrm, tan = surface_normals_tangents(pts)
    return pts, nrm, tan, s, S


def curve_offset_layers(curve, x0: float, x1: float, dx: float, offsets):
    """Offset curves x(s) + d n(s) of a floor curve for each signed offset d in `offsets` (d < 0: into the
    solid, d > 0: into the fluid), each resampled at round(S_d/dx) points uniformly spaced along its own arc
    length S_d.  Where the curve bends tighter than |d| on that side (radius R < |d|) the offset curve folds
    into a swallowtail; its points there lie closer than |d| to some other part of the curve and are cut, so
    the layer is the level set {distance to the curve = |d|} (two branches meeting in a corner), each
    remaining piece resampled on its own (deviation D15).
    Returns (positions (M, 2), foot arc length s (M,), |d| (M,))."""
    from scipy.spatial import cKDTree
    dense, arc = _dense_curve(curve, x0, x1, dx)
    t = np.gradient(dense, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    nrm = np.stack([-t[:, 1], t[:, 0]], 1)
    tree = cKDTree(dense)
    pos, foot, depth = [], [], []
    for off in offsets:
        d = abs(off)
        o = dense + off * nrm
        # D15: cut the swallowtail, the offset points nearer than |d| to the curve (a fold of the layer)
        keep = tree.query(o)[0] >= d - 1e-6 * dx
        edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.view(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            oo = o[a:b]
            arc_o = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(oo, axis=0), axis=1))])
            whole = b - a == len(o)
            n = int(round(arc_o[-1] / dx))
            if n < 1:
                if whole or arc_o[-1] < 0.25 * dx:
                    continue
                n = 1
            n = max(n, 2) if whole else n
            so = (np.arange(n) + 0.5) * (arc_o[-1] / n)
            pos.append(_interp_polyline(so, arc_o, oo))
            foot.append(np.interp(so, arc_o, arc[a:b]))
            depth.append(np.full(n, d))
    if not pos:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    return np.concatenate(pos), np.concatenate(foot), np.concatenate(depth)


def curve_dummy_layers(curve, x0: float, x1: float, dx: float, layers: int):
    """Dummy layers under a floor curve (module docstring): layer l = 1..layers is the offset curve
    x(s) - (l - 1/2) dx n(s) (`curve_offset_layers`; folds under tight crests cut, D15).
    Returns (positions (M, 2), foot arc length s (M,), depth (M,))."""
    return curve_offset_layers(curve, x0, x1, dx, [-(l - 0.5) * dx for l in range(1, layers + 1)])


def curved_floor_walls(box_x: float, box_y: float, dx: float, layers: int, curve, colour: int = -1,
                       min_gap: float = 0.5) -> Walls:
    """Walls of the box [0, box_x] x [0, box_y] whose floor is the curve y = f(x) (function or polyline) over
    [0, box_x]: the curve's surface points and dummy layers (`sample_curve`, `curve_dummy_layers`), plus the
    side walls (lattice columns as in box_walls, from `layers` cells below the lowest point of the curve up
    through the top corners; their surface points only above the curve's end heights) and the ceiling.
    Curve dummies outside 0 <= x <= box_x are dropped (the side columns cover there), and of two dummies
    closer than `min_gap` dx the later one (side/ceiling first, then the curve layers from the surface
    down) is dropped.  Dummies are ordered by (y, x) like box_walls', so f = 0 reproduces box_walls.
    The curve must lie inside the box: 0 <= f < box_y."""
    from scipy.spatial import cKDTree
    cp, cn, ct, carc, S = sample_curve(curve, 0.0, box_x, dx)
    if np.any(cp[:, 1] < -1e-12 * box_y) or np.any(cp[:, 1] >= box_y):
        raise ValueError(f"the floor curve must lie in 0 <= y < box_y = {box_y:g} m "
                         f"(it spans [{cp[:, 1].min():g}, {cp[:, 1].max():g}] m)")
    dpos, dfoot, ddepth = curve_dummy_layers(curve, 0.0, box_x, dx, layers)
    keep = (dpos[:, 0] >= 0.0) & (dpos[:, 0] <= box_x)
    dpos, dfoot, ddepth = dpos[keep], dfoot[keep], ddepth[keep]
    nx, ny = int(round(box_x / dx)), int(round(box_y / dx))
    y_left, y_right = float(cp[0, 1]), float(cp[-1, 1])
    # side walls, ceiling: surface points and lattice dummies as in box_walls
    xs = (np.arange(nx) + 0.5) * dx
    ys = (np.arange(ny) + 0.5) * dx
    segs = [(np.stack([np.full(ny, box_x), ys], 1)[ys > y_right], np.array([-1.0, 0.0])),
            (np.stack([xs[::-1], np.full(nx, box_y)], 1), np.array([0.0, -1.0])),
            (np.stack([np.zeros(ny), ys[::-1]], 1)[ys[::-1] > y_left], np.array([1.0, 0.0]))]
    sp = np.concatenate([cp] + [s for s, _ in segs])
    sn = np.concatenate([cn] + [np.repeat(n[None], len(s), 0) for s, n in segs])
    st = np.concatenate([ct, np.stack([sn[len(cp):, 1], -sn[len(cp):, 0]], 1)])
    j_lo = int(np.floor(min(0.0, float(cp[:, 1].min())) / dx)) - layers
    gx = (np.arange(-layers, nx + layers) + 0.5) * dx
    gy = (np.arange(j_lo, ny + layers) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy, indexing="xy")
    lat = np.stack([X.ravel(), Y.ravel()], 1)
    lat = lat[(lat[:, 0] < 0) | (lat[:, 0] > box_x) | (lat[:, 1] > box_y)]
    pos = np.concatenate([lat, dpos])
    foot = np.concatenate([np.full(len(lat), np.nan), dfoot])
    depth = np.concatenate([np.zeros(len(lat)), ddepth])
    # thin out dummies closer than min_gap dx (side/ceiling first, then the curve layers, shallow first)
    pri = np.concatenate([np.zeros(len(lat)), ddepth / dx + 1.0])
    order = np.lexsort((np.arange(len(pos)), pri))
    pos, foot, depth = pos[order], foot[order], depth[order]
    drop = np.zeros(len(pos), bool)
    pairs = cKDTree(pos).query_pairs(min_gap * dx, output_type="ndarray")
    for a, b in pairs[np.lexsort((pairs.max(1), pairs.min(1)))] if len(pairs) else ():
        a, b = min(a, b), max(a, b)
        if not drop[a]:
            drop[b] = True
    pos, foot, depth = pos[~drop], foot[~drop], depth[~drop]
    o = np.lexsort((np.round(pos[:, 0] / dx, 6), np.round(pos[:, 1] / dx, 6)))
    pos, foot, depth = pos[o], foot[o], depth[o]
    on_curve = np.isfinite(foot)
    # lattice dummies: depth outside the box / below the curve's end (Chebyshev at corners, as box_walls)
    lat_m = ~on_curve
    yc_end = np.where(pos[lat_m, 0] < 0, y_left, y_right)
    depth[lat_m] = np.maximum.reduce([-pos[lat_m, 0], pos[lat_m, 0] - box_x, pos[lat_m, 1] - box_y,
                                      np.where(pos[lat_m, 1] > box_y, -np.inf, yc_end - pos[lat_m, 1])])
    anchor = np.empty(len(pos), np.intp)
    ds = S / len(cp)
    anchor[on_curve] = np.clip(np.floor(foot[on_curve] / ds).astype(np.intp), 0, len(cp) - 1)
    if lat_m.any():
        _, anchor[lat_m] = cKDTree(sp).query(pos[lat_m])
    curve_obj = CurvedSurface(cp, cn, ct, carc, S, 0, foot, curve if callable(curve) else None)
    return Walls(sp, sn, st, pos, anchor, depth, np.full(len(pos), colour, np.int8), (0.0, box_x, 0.0, box_y),
                 curve_obj)


def project_on_curve(points, curve: CurvedSurface):
    """Nearest point of the floor curve to each point: the nearest surface point, refined by projecting on
    its two adjacent segments (the end segments extended beyond the end points).

    Returns dict(foot (P, 2), s (P,) arc length of the foot, distance (P,) signed distance (> 0 on the
    fluid side), tangent (P, 2) and normal (P, 2): Eqs. 29-30 interpolated linearly along the segment and
    normalised (tangent left -> right, normal into the fluid))."""
    from scipy.spatial import cKDTree
    q = np.atleast_2d(np.asarray(points, dtype=np.float64))
    if curve.straight:                        # the flat floor y = y0: the foot is (x, y0)
        y0, x0 = float(curve.points[0, 1]), float(curve.points[0, 0])
        m = len(q)
        foot, tan, nrm = np.empty((m, 2)), np.zeros((m, 2)), np.zeros((m, 2))
        foot[:, 0], foot[:, 1] = q[:, 0], y0
        tan[:, 0] = nrm[:, 1] = 1.0
        return dict(foot=foot, s=curve.arc[0] + (q[:, 0] - x0), distance=q[:, 1] - y0, tangent=tan, normal=nrm)
    last = getattr(curve, "_last", None)      # a step projects the same fluid positions twice (invariant check,
    if last is not None and last[0].shape == q.shape and np.array_equal(last[0], q):   # then contact points)
        return dict(last[1])
    cp, n = curve.points, len(curve.points)
    tree = getattr(curve, "_tree", None)
    if tree is None:
        tree = cKDTree(cp)
        curve._tree = tree
    _, k = tree.query(q)
    best = None
    for a in (np.clip(k - 1, 0, n - 2), np.clip(k, 0, n - 2)):
        b = a + 1
        ab = cp[b] - cp[a]
        t = np.einsum("ij,ij->i", q - cp[a], ab) / np.einsum("ij,ij->i", ab, ab)
        lo = np.where(a == 0, -np.inf, 0.0)          # the end segments extend beyond the end points
        hi = np.where(b == n - 1, np.inf, 1.0)
        t = np.clip(t, lo, hi)
        foot = cp[a] + t[:, None] * ab
        dist = np.linalg.norm(q - foot, axis=1)
        cand = (a, t, foot, dist)
        if best is None:
            best = cand
        else:
            better = dist < best[3]
            best = tuple(np.where(better[:, None], c, o) if c.ndim == 2 else np.where(better, c, o)
                         for c, o in zip(cand, best))
    a, t, foot, dist = best
    b = a + 1
    s = curve.arc[a] + t * (curve.arc[b] - curve.arc[a])
    tan = curve.tangents[a] * (1 - t)[:, None] + curve.tangents[b] * t[:, None]
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    nrm = np.stack([-tan[:, 1], tan[:, 0]], 1)
    sign = np.where(np.einsum("ij,ij->i", q - foot, nrm) < 0, -1.0, 1.0)
    out = dict(foot=foot, s=s, distance=sign * dist, tangent=tan, normal=nrm)
    if len(q) >= 64:
        for v in out.values():
            v.flags.writeable = False            # shared with the cache: read-only
        curve._last = (q.copy(), out)
    return dict(out)
