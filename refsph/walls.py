"""Walls: surface points with normals and tangents, fixed dummy particles hung from them, and the Adami,
Hu & Adams (2012) wall boundary condition (pressure extrapolation with the body-force term, ghost
velocity for no-slip).

A wall is a set of *surface points* x_k (spacing dx along the surface) with unit normals n_k pointing into
the fluid and tangents tau_k (Eqs. 29-30 for a curve), and dummy particles at x_k - (l - 1/2) dx n_k,
l = 1..layers.  Each dummy remembers the surface point it hangs from (`anchor`) and its depth, so that a
contact-line stage can type dummies by the surface point and depth (curved walls), and each dummy carries a
colour type (`colour`: 0 gas, 1 liquid, -1 none) that the colour function (Eq. 10) reads.  A flat box is
the special case of four straight segments; corner dummies hang from the nearest end point.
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
    """Dummy layers around the closed box [0, box_x] x [0, box_y] (fluid inside), on a lattice continuing
    the fluid's (cell centres at (k + 1/2) dx), corners filled."""
    nx, ny = int(round(box_x / dx)), int(round(box_y / dx))
    # surface points: floor (left->right), right wall (bottom->top), ceiling (right->left), left (top->bottom)
    xs = (np.arange(nx) + 0.5) * dx
    ys = (np.arange(ny) + 0.5) * dx
    segs = [
        (np.stack([xs, np.zeros(nx)], 1), np.array([0.0, 1.0])),
        (np.stack([np.full(ny, box_x), ys], 1), np.array([-1.0, 0.0])),
        (np.stack([xs[::-1], np.full(nx, box_y)], 1), np.array([0.0, -1.0])),
        (np.stack([np.zeros(ny), ys[::-1]], 1), np.array([1.0, 0.0])),
    ]
    sp = np.concatenate([s for s, _ in segs])
    sn = np.concatenate([np.repeat(n[None], len(s), 0) for s, n in segs])
    st = np.stack([sn[:, 1], -sn[:, 0]], 1)   # tangent = normal rotated by -90 deg (left->right on the floor)
    # dummy lattice: every cell centre in the frame of `layers` cells outside the box
    gx = (np.arange(-layers, nx + layers) + 0.5) * dx
    gy = (np.arange(-layers, ny + layers) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy, indexing="xy")
    pos = np.stack([X.ravel(), Y.ravel()], 1)
    outside = (pos[:, 0] < 0) | (pos[:, 0] > box_x) | (pos[:, 1] < 0) | (pos[:, 1] > box_y)
    pos = pos[outside]
    # anchor: nearest surface point; depth: distance outside the box (Chebyshev at corners)
    from scipy.spatial import cKDTree
    _, anchor = cKDTree(sp).query(pos)
    depth = np.maximum.reduce([-pos[:, 0], pos[:, 0] - box_x, -pos[:, 1], pos[:, 1] - box_y])
    return Walls(sp, sn, st, pos, anchor.astype(np.intp), depth, np.full(len(pos), colour, np.int8),
                 (0.0, box_x, 0.0, box_y))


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
    """Adami 2012 extrapolation done separately for each fluid phase (deviation D14): a dummy has one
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
    """Dummy pressure of the summation wall (deviation D15): the dummies are fixed particles of the Hu-Adams
    system with their own number density n_w = sum_j W_wj (fluid and dummies) and a Tait law of the Eq. (5)
    form, P_w = B_w ((n_w/n0_w)^gamma_w - 1) + P_b, n0_w = n_w in the initial state (so P_w = P_b at t = 0).

    With V_w = 1/n_w the fluid-dummy terms of Eq. (7) then derive from the energy
    sum_k u(n_k), du/dn = P/n^2, over fluid and dummies: the walls do no net work and the inviscid system
    conserves energy exactly in time-continuous form.  The extrapolated Adami (2012) pressure does not; it was
    measured to pump energy into a liquid layer resting on the floor at density ratio 1000 (growth about
    350-650 /s, with or without gravity).  B_w, gamma_w: the gas's (the softest phase), so the wall is no
    stiffer than the gas the time step is set for."""
    return B_w * ((n_w / n0_w) ** gamma_w - 1.0) + p_b
