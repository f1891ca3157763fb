"""Wall-normal contact-angle condition (beyond the paper): the colour-gradient normals near the wall are blended
towards the normal an interface at theta_eq would have there, and the curvature (Eq. 13 / D8) and Eq. 9 are
computed from the blended normals.  No dummy typing, no triple points, no Eq. 21.

This is the wall adhesion condition of the CSF model (Brackbill, Kothe & Zemach 1992, J. Comput. Phys. 100,
335, Eq. 49: n_wall = n_w cos theta_eq + t_w sin theta_eq), in the form SPH codes use it (SPHinXsys
`SurfaceNormWithWall`, 4C's triple-point normal): for a fluid particle i with unit normal n_i (Eq. 11, out of
its own phase) and n_w the unit wall normal into the fluid at i's foot point,

    t_i  = (n_i - (n_i . n_w) n_w) / |n_i - (n_i . n_w) n_w|         the in-plane wall tangent n_i leans to
    n*_i = sin(theta_i) t_i + cos(theta_i) n_w,   theta_i = theta_eq (liquid), pi - theta_eq (gas)
    n_i <- (f_i n_i + (1 - f_i) g_i n*_i) / |...|,   f_i = blend_weight(d_i),  g_i = clip(|t-part| / s_min, 0, 1)

d_i the distance from i to the wall.  Signs: for a flat floor and the right contact point of a drop with angle
theta, the liquid's outward normal is (sin theta, cos theta) and the gas's (-sin theta, -cos theta); both are
exactly n*_i at theta = theta_eq, so the correction vanishes on an interface already at theta_eq (tested).  The
curvature of the blended field integrates (in the continuum) to the turn from the interface above the band to
n* at the wall, so the net force of Eq. 9 on a drop's half is the free arc's part plus sigma (cos theta_eq -
cos theta): zero at theta_eq and a continuous function of the positions.

Where n_i is (nearly) parallel to n_w (a film at 0 or 180 deg, the top of a thin drop) t_i is undefined; the
factor g_i fades the correction out as |n_i - (n_i . n_w) n_w| falls below s_min (default sin 10 deg), so that
the blended field stays continuous there instead of flipping between two mirror targets.

Curved floors: n_w (Eq. 29 interpolated) and d_i at i's foot point on the curve (`refsph.walls.project_on_curve`,
`wall_frame`).  All functions take plain arrays.
"""
from __future__ import annotations

import numpy as np

S_MIN = float(np.sin(np.deg2rad(10.0)))


def wall_frame(positions, y_wall=None, curve=None):
    """Distance to the floor (> 0 in the fluid) and the unit floor normal into the fluid at each point's foot:
    a flat floor y = y_wall (normal +y) or a `refsph.walls.CurvedSurface`.  Returns (distance (N,), normal
    (N, 2))."""
    x = np.asarray(positions, dtype=np.float64)
    if curve is not None:
        from ..walls import project_on_curve
        pr = project_on_curve(x, curve)
        return np.array(pr["distance"]), np.array(pr["normal"])
    n = np.zeros_like(x)
    n[:, 1] = 1.0
    return x[:, 1] - float(y_wall), n


def blend_weight(d, inner, outer, shape: str = "linear"):
    """f(d): 0 for d <= inner (the normal is replaced by n*), 1 for d >= outer (the colour-gradient normal is kept),
    in between 'linear' ((d - inner)/(outer - inner)) or 'smooth' (the C1 step 3 s^2 - 2 s^3 of that s)."""
    d = np.asarray(d, dtype=np.float64)
    if outer <= inner:
        return (d > inner).astype(np.float64)
    s = np.clip((d - inner) / (outer - inner), 0.0, 1.0)
    if shape == "smooth":
        return s * s * (3.0 - 2.0 * s)
    if shape != "linear":
        raise ValueError(f"blend shape {shape!r}: 'linear' or 'smooth'")
    return s


def target_normals(normals, is_liquid, wall_normal, theta_eq_deg: float, s_min: float = S_MIN):
    """n*_i = sin(theta_i) t_i + cos(theta_i) n_w (module docstring) and the fade factor g_i in [0, 1] (0 where
    n_i is parallel to n_w or zero, so t_i is undefined).  Returns (n* (N, 2), g (N,))."""
    n = np.asarray(normals, dtype=np.float64)
    nw = np.asarray(wall_normal, dtype=np.float64)
    dot = n[:, 0] * nw[:, 0] + n[:, 1] * nw[:, 1]
    tp = n - dot[:, None] * nw
    tn = np.sqrt(tp[:, 0] ** 2 + tp[:, 1] ** 2)
    t = np.divide(tp, tn[:, None], out=np.zeros_like(tp), where=tn[:, None] > 1e-12)
    th = np.deg2rad(theta_eq_deg)
    theta = np.where(np.asarray(is_liquid, bool), th, np.pi - th)
    nstar = np.sin(theta)[:, None] * t + np.cos(theta)[:, None] * nw
    g = np.clip(tn / s_min, 0.0, 1.0) if s_min > 0 else (tn > 1e-12).astype(np.float64)
    return nstar, g


def blend_normals(normals, has_normal, is_liquid, wall_distance, wall_normal, theta_eq_deg: float, inner: float,
                  outer: float, shape: str = "linear", s_min: float = S_MIN):
    """The blended unit normals n_i <- normalize(f n_i + (1 - f) g n*_i) on the particles with normals (others: 0,
    unchanged), f = blend_weight(wall_distance, inner, outer, shape).  inner/outer in metres.
    Returns (normals (N, 2), weight of n* (1 - f) g (N,))."""
    n = np.asarray(normals, dtype=np.float64)
    has = np.asarray(has_normal, bool)
    f = blend_weight(wall_distance, inner, outer, shape)
    nstar, g = target_normals(n, is_liquid, wall_normal, theta_eq_deg, s_min)
    w = np.where(has, (1.0 - f) * g, 0.0)
    m = (1.0 - w)[:, None] * n + w[:, None] * nstar
    mag = np.sqrt(m[:, 0] ** 2 + m[:, 1] ** 2)
    ok = has & (mag > 1e-12)
    out = np.where(has[:, None], n, 0.0)
    out[ok] = m[ok] / mag[ok, None]
    return out, w


def blended_surface_tension_force(kappa, grad_c, normals, sigma: float, has_normal):
    """Eq. (9) with the blended normals: f_i = -sigma kappa_i |gradC_i| n_i (force per volume, N/m^3).  The
    magnitude of the colour gradient is Eq. 12's; its direction is the blended normal's, the field whose
    divergence kappa is (so that the force of a band telescopes to sigma times the turn of n)."""
    mag = np.sqrt(grad_c[:, 0] ** 2 + grad_c[:, 1] ** 2)
    f = (-sigma * kappa * mag)[:, None] * normals
    f[~np.asarray(has_normal, bool)] = 0.0
    return f
