"""Contact-angle measurement from a particle state on a flat floor (the observable of paper section 4,
method notes decision 12b), left and right.

Interface points (`interface_points`): the midpoints of the liquid-gas pairs closer than 1.5h.  On a
lattice these are the axis (d = dx) and diagonal (d = sqrt(2) dx) liquid-gas neighbours; each midpoint lies
within dx/sqrt(2) of the true interface and they are unbiased on average over the staircase (tested).
Chosen over a smoothed-colour C = 0.5 contour because it needs no kernel sums, does not depend on h/dx and
is not distorted near the wall, where a Shepard-normalised colour sees a one-sided support (a colour
contour gave no better local fits on lattice caps in a trial).

Angle (`contact_angle_local_fit`, the default): on each side, the points between ymin = 1.5 dx and ymax =
6 dx above the wall are fitted by a quadratic and the fit is extrapolated to the wall.  The interface of a
drop with theta > 90 degrees is not a graph y(x) near the wall; each side is a graph x(y), but x(y) curves
strongly away from 90 degrees (on exact circles of R = 25 dx the quadratic x(y) is off by up to 5 degrees
near 30 and 150).  So the quadratic is taken in the points' own frame: normal offset as a function of the
coordinate along their principal axis (frame="rotated"; frame="xy" is the literal x(y) fit).  theta is the
angle inside the liquid between the wall and the tangent at the wall crossing, theta = atan2(t_y, -side
t_x) with t the upward tangent (side +1 right, liquid on the left).  The band starts 1.5 dx above the wall
so that the wall-perturbed first layer is not used.

`interface_apex_height`: the drop's top from a quadratic of the interface points about its axis (for shape-based
angles from area and height; the highest particle alone jitters by ~0.1 dx at rest).

`contact_angle_circle_fit`: an algebraic (Kasa) circle fit of all interface points above ymin; theta =
arccos(-(yc - y_wall)/R) (centre below the wall -> theta < 90 degrees), the contact points are the circle's
intersections with the wall.  Exact for a gravity-free (circular) sessile drop, biased for a drop
flattened by gravity; the local fit does not assume a shape.

Measured on synthetic caps (tests/test_contact_measure.py; R = 25 dx, or larger so that the cap is 12 dx
high): circle fit within 1.2 degrees on lattice-cell caps and 0.02 on ring-sampled caps; local fit within
0.6 degree on ring-sampled caps but not usable on lattice-cell caps (errors up to 50 degrees near 90: the
staircase inside a 4.5 dx band does not determine the slope, e.g. the 90 and 99 degree caps have the same
cells there).  The local fit is noise-sensitive: 0.05 dx position noise gives up to 10 degrees with the
1.5-6 dx band and up to 4 with ymax = 12 dx; average over frames or widen the band for SPH output.
"""
from __future__ import annotations

import math

import numpy as np

from .. import GAS, LIQUID
from ..neighbours import find_pairs

RIGHT, LEFT = 1, -1
# samples of a fixed-curvature curve (D22, D36) from 3 band heights below the band to its top, where its crossing
# with the wall is searched (linear between samples)
CURVE_SAMPLES = 1000


def interface_points(positions, phase, pairs_i, pairs_j, h, shift=None, radius=1.5):
    """Points on the liquid-gas interface: midpoints (r_i + r_j)/2 of the liquid-gas pairs with |r_ij| <
    radius h (default 1.5h).  `shift` (P, 2) or None: periodic image shift added to r_i - r_j (the midpoint
    is then taken on i's side).  Returns (M, 2)."""
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    pi, pj = phase[pairs_i], phase[pairs_j]
    cross = ((pi == LIQUID) & (pj == GAS)) | ((pi == GAS) & (pj == LIQUID))
    i, j = np.asarray(pairs_i)[cross], np.asarray(pairs_j)[cross]
    r = x[i] - x[j]
    if shift is not None:
        r = r + np.asarray(shift, dtype=np.float64)[cross]
    close = np.einsum("ij,ij->i", r, r) < (radius * h) ** 2
    return x[i[close]] - 0.5 * r[close]


def state_interface_points(positions, phase, dx):
    """`interface_points` of a particle state: the midpoints of its liquid-gas pairs closer than 1.5 dx (the
    lattice's axis and diagonal neighbours, whatever h is); wall dummies are ignored.  Returns (M, 2)."""
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    fluid = np.nonzero((phase == LIQUID) | (phase == GAS))[0]
    pl = find_pairs(x[fluid], 1.5 * dx)
    return interface_points(x[fluid], phase[fluid], pl.i, pl.j, dx)


def angle_from_slope(slope_x_per_y, side):
    """Angle inside the liquid between the wall and the interface tangent (x'(y), 1) leaving the wall, in
    degrees in (0, 180): theta = atan2(1, -side x'), side +1 for a right contact point (liquid on -x)."""
    return np.degrees(np.arctan2(1.0, -side * np.asarray(slope_x_per_y, dtype=np.float64)))


def side_band(points, side, y_wall, x_split, ymin, ymax):
    """The interface points of one side (side (x - x_split) > 0) with heights in [ymin, ymax] above the
    wall."""
    p = np.asarray(points, dtype=np.float64)
    y = p[:, 1] - y_wall
    return p[(y >= ymin) & (y <= ymax) & (side * (p[:, 0] - x_split) > 0)]


def _polyfit(u, v, degree):
    """Least-squares polynomial coefficients c_0..c_degree of v(u) (no rank warnings)."""
    return np.linalg.lstsq(np.vander(u, degree + 1, increasing=True), v, rcond=None)[0]


def fixed_curvature_coefficient(curvature, side, dx):
    """Deviation D22: the coefficient c2 = k/2 (dx units) of the interface w(s) = c0 + c1 s + g(s) in its own
    frame (t along the interface away from the wall, n = t rotated +90 deg), k the signed curvature in that
    frame for a given interface curvature (1/m, > 0 where the liquid is convex, the sign of Eq. 13's liquid
    kappa): k = side kappa dx.  On the left side (side -1) n points out of the liquid and a convex interface
    bends away from it."""
    return 0.5 * side * float(curvature) * dx


def _circle_term(s, c2):
    """g(s) of D22: the circle of curvature k = 2 c2 through the frame's origin with its tangent along t,
    (1 - sqrt(1 - k^2 s^2)) / k (= c2 s^2 + O(s^4); nan where |k s| >= 1), and its slope g'(s)."""
    k = 2.0 * c2
    s = np.asarray(s, dtype=np.float64)
    if k == 0.0:
        return np.zeros_like(s), np.zeros_like(s)
    with np.errstate(invalid="ignore"):
        r = np.sqrt(1.0 - (k * s) ** 2)
    return (1.0 - r) / k, k * s / r


def _quadratic_in_frame(s, w, degree, c2=None, law=None):
    """(c0, c1, c2) of w(s): the least-squares polynomial of `degree`, or with c2 given (D22) the line of
    w - g(s), g the circle of curvature 2 c2 (`_circle_term`; two parameters, nothing curved left free), or with
    `law` (D36) the Young-Laplace curve of `young_laplace_term`."""
    c = np.zeros(3)
    if c2 is None:
        c[:degree + 1] = _polyfit(s, w, degree)
    else:
        g = _circle_term(s, c2)[0] if law is None else young_laplace_term(s, law)[0]
        if not np.all(np.isfinite(g)):              # points beyond the circle's reach: no fit (nan)
            return np.array([np.nan, np.nan, c2])
        c[:2] = _polyfit(s, w - g, 1)
        c[2] = c2
    return c


def young_laplace_curve(k0, kt, kn, grid):
    """Deviation D36: the curve through the frame's origin with its tangent along t whose signed curvature varies
    as the Young-Laplace law with gravity says, linearly in position, k(s, w) = k0 + kt s + kn w (dx units; kt,
    kn the curvature gradient along t and n), in place of D22's circle (k constant).  For a graph w(s),
    sin(psi) = K(s) = int_0^s k ds' exactly (psi the tangent's angle to t), so w' = K / sqrt(1 - K^2) and
    w = int_0^s w' ds'.  Computed on `grid` (ascending; 0 is inserted) by the trapezoidal rule outwards from
    s = 0, with k first from w = 0 and then once from that w (the w-term kn w is a small correction: a third pass moves
    the Fig. 9 drop's reading by at most 0.04 deg at 50x25);
    nan from the first |K| >= 1 outwards (beyond the curve's reach).  Returns the nodes (ascending) and g, g'
    there; `young_laplace_term` interpolates them."""
    z = np.asarray(grid, dtype=np.float64)
    i0 = int(np.searchsorted(z, 0.0))
    z = np.concatenate([z[:i0], [0.0], z[i0:]])
    # both directions from s = 0 in one (2, L) array (row 0 outwards up, row 1 outwards down), the shorter row
    # padded with its last node after its own nodes: the sums run outwards, so the padding changes nothing before it
    nu, nd = len(z) - i0, i0 + 1
    u = np.empty((2, max(nu, nd)))
    u[0, :nu], u[0, nu:] = z[i0:], z[-1]
    u[1, :nd], u[1, nd:] = z[i0::-1], z[0]
    du = np.diff(u, axis=1)

    def integrate(f):                                  # trapezoidal rule from s = 0, per row
        c = np.zeros_like(f)
        np.cumsum(0.5 * (f[:, 1:] + f[:, :-1]) * du, axis=1, out=c[:, 1:])
        return c
    w = np.zeros_like(u)
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(2):
            K = integrate(k0 + kt * u + kn * w)
            dw = K / np.sqrt(1.0 - K * K)
            dw[np.maximum.accumulate(~(np.abs(K) < 1.0), axis=1)] = np.nan     # from the first |K| >= 1 on: out of reach
            w = integrate(dw)
    return (np.concatenate([u[1, nd - 1::-1], u[0, 1:nu]]), np.concatenate([w[1, nd - 1::-1], w[0, 1:nu]]),
            np.concatenate([dw[1, nd - 1::-1], dw[0, 1:nu]]))


def young_laplace_term(s, curve):
    """g(s), g'(s) of D36's curve (`young_laplace_curve` nodes) by linear interpolation (nan where it is nan)."""
    z, g, dg = curve
    s = np.asarray(s, dtype=np.float64)
    return np.interp(s, z, g), np.interp(s, z, dg)


def _frame_curve(c, s, circle, law=None):
    """w(s) and w'(s) of the fitted curve: c0 + c1 s + c2 s^2, or with `circle` (D22) c0 + c1 s + g(s), g the
    circle of curvature 2 c2 or, with `law` (D36, `young_laplace_curve` nodes of k0 = 2 c2) that curve."""
    if not circle:
        return c[0] + c[1] * s + c[2] * s * s, c[1] + 2.0 * c[2] * s
    g, dg = _circle_term(s, c[2]) if law is None else young_laplace_term(s, law)
    return c[0] + c[1] * s + g, c[1] + dg


def _law_in_frame(side, dx, m, t, n, law):
    """Deviation D36: (c2, (kt, kn)) of the Young-Laplace curve in a fit frame (centre m, axes t, n; dx units) from
    `law` = (kappa, at, G): the curvature kappa (1/m) holds at the point `at` (same units as m) and varies as
    kappa + G . (x - at), G = (rho_l - rho_g) g / sigma (1/m^2); k = side kappa dx in the frame's sign."""
    kappa, at, G = law
    G = np.asarray(G, dtype=np.float64)
    k_m = float(kappa) + float(G @ (np.asarray(m) - np.asarray(at))) * dx
    return 0.5 * side * k_m * dx, (side * dx * dx * float(G @ t), side * dx * dx * float(G @ n))


def _wall_crossing_rotated(p, y_wall, degree, c2=None, law=None, side=1, dx=1.0):
    """Quadratic in the interface's own frame: principal axis t of the points (oriented upwards), normal n,
    w(s) = c0 + c1 s + c2 s^2 with s = (p - pbar) . t, w = (p - pbar) . n; the curve pbar + s t + w(s) n
    is intersected with y = y_wall (root nearest the linear extrapolation).  With c2 given (D22) the curve is
    c0 + c1 s + g(s), g the circle of curvature 2 c2, and the crossing is found on samples of it.  Returns
    (tangent, point)."""
    m = p.mean(axis=0)
    q = p - m
    t = np.linalg.eigh(q.T @ q)[1][:, 1]
    t = t if t[1] >= 0 else -t
    n = np.array([-t[1], t[0]])
    proj = q @ t
    ss = np.linspace(proj.min() - 3.0 * (proj.max() - proj.min()) - 3.0, proj.max(), CURVE_SAMPLES)
    kl = None
    if law is not None:                                                         # D36: curvature with gravity
        c2, (kt, kn) = _law_in_frame(side, dx, m, t, n, law)
        kl = young_laplace_curve(2.0 * c2, kt, kn, ss)
    c = _quadratic_in_frame(proj, q @ n, degree, c2, kl)
    A, B, C = c[2] * n[1], t[1] + c[1] * n[1], m[1] - y_wall + c[0] * n[1]   # y(s) = y_wall
    s0 = -C / B if B != 0 else 0.0
    if c2 is not None:                                                          # D22: the circle's crossing
        w, _ = _frame_curve(c, ss, True, kl)
        y = m[1] - y_wall + ss * t[1] + w * n[1]
        k = np.flatnonzero(np.isfinite(y[:-1]) & np.isfinite(y[1:]) & (np.sign(y[:-1]) != np.sign(y[1:])))
        if len(k) == 0:                                  # the circle bends away before it meets the wall
            return np.full(2, np.nan), np.full(2, np.nan)
        k = k[np.argmin(np.abs(ss[k] - s0))]
        s0 = ss[k] + y[k] / (y[k] - y[k + 1]) * (ss[k + 1] - ss[k])
        w0, dw0 = _frame_curve(c, s0, True, kl)
        return t + dw0 * n, m + s0 * t + w0 * n
    disc = B * B - 4.0 * A * C
    if A != 0 and disc >= 0:
        roots = (-B + np.array([1.0, -1.0]) * np.sqrt(disc)) / (2.0 * A)
        s0 = roots[np.argmin(np.abs(roots - s0))]
    tangent = t + (c[1] + 2.0 * c[2] * s0) * n
    return tangent, m + s0 * t + (c[0] + c[1] * s0 + c[2] * s0 * s0) * n


def contact_angle_local_fit(points, side, y_wall, x_contact_guess, dx, ymin=None, ymax=None, x_split=None,
                            window=None, degree=2, frame="rotated", curvature=None, curvature_at=None,
                            curvature_gradient=None):
    """Contact angle of one side by a local quadratic fit of the interface points between ymin and ymax
    above the wall (defaults 1.5 dx and 6 dx), extrapolated to the wall (module docstring).

    frame="rotated" (default): quadratic normal offset as a function of the arclength-like coordinate along
    the points' principal axis, so it is a graph for any angle (non-graph y(x) above 90 degrees included).
    frame="xy": the literal quadratic x(y); on exact circles (R = 25 dx) it is biased by up to 5 degrees
    near 30 and 150 degrees, where x(y) curves strongly, so it is kept for comparison only.
    `curvature` (1/m, deviation D22; frame "rotated" only): the quadratic is replaced by the circle of that
    curvature (the drop's own over a longer band, `interface_curvature_local`), of which only the offset and
    slope are fitted, so that the point noise is not extrapolated through a free curvature; nan where that
    circle does not reach the wall.  With `curvature_gradient` G (1/m^2, deviation D36: (rho_l - rho_g) g /
    sigma) the curvature is that at the point `curvature_at` (m) and varies as kappa + G . (x - curvature_at)
    (`young_laplace_term`), the Young-Laplace law with gravity, in place of the constant circle.
    Points used: heights in [ymin, ymax] and on the `side` of `x_split` if given (one drop: its middle;
    preferred), else within `window` (default 3 ymax, enough for theta >= 18 degrees) of `x_contact_guess`
    along x, which can catch the other side of a small or flat drop.  Returns (theta_deg, x_contact);
    (nan, nan) with fewer than degree + 2 points.
    """
    ymin = 1.5 * dx if ymin is None else ymin
    ymax = 6.0 * dx if ymax is None else ymax
    if x_split is None:
        window = 3.0 * ymax if window is None else window
        p = side_band(points, side, y_wall, x_contact_guess - side * window, ymin, ymax)
        p = p[np.abs(p[:, 0] - x_contact_guess) < window]
    else:
        p = side_band(points, side, y_wall, x_split, ymin, ymax)
    if len(p) < degree + 2:
        return np.nan, np.nan
    origin = np.array([x_contact_guess, y_wall])
    q = (p - origin) / dx                                   # dx units, origin at the guess: conditioning
    if frame == "xy":
        c = _polyfit(q[:, 1], q[:, 0], degree)
        return float(angle_from_slope(c[1], side)), float(x_contact_guess + c[0] * dx)
    if frame != "rotated":
        raise ValueError(f"unknown frame {frame!r}")
    c2 = None if curvature is None else fixed_curvature_coefficient(curvature, side, dx)
    law = None
    if curvature is not None and curvature_gradient is not None and np.any(curvature_gradient):   # D36
        law = (curvature, (np.asarray(curvature_at, dtype=np.float64) - origin) / dx, curvature_gradient)
    tangent, at_wall = _wall_crossing_rotated(q, 0.0, degree, c2, law, side, dx)
    theta = np.degrees(np.arctan2(tangent[1], -side * tangent[0]))
    return float(theta), float(x_contact_guess + at_wall[0] * dx)


def pratt_circle_curvature(q):
    """Pratt's (1987) algebraic circle fit of points q (M, 2) of order 1: the coefficients a of
    A (x^2 + y^2) + D x + E y + F = 0 minimising sum (a . z_k)^2 under D^2 + E^2 - 4 A F = 1, i.e. the smallest
    non-negative root eta of det(M - eta B) = 4 eta^4 + A2 eta^2 + A1 eta + A0 (the moments of the centred points),
    found by Newton from eta = 0 (Chernov's CircleFitByPratt; 20 iterations at most).  Unlike Kasa's fit it stays
    unbiased on short arcs and reaches a straight line continuously (the centre goes to infinity).  Returns
    (|kappa| = 1/R, centre (2,) in q's coordinates; 0 and nan for collinear points)."""
    q = np.asarray(q, dtype=np.float64)
    m = q.mean(axis=0)
    x, y = q[:, 0] - m[0], q[:, 1] - m[1]
    z = x * x + y * y
    n = len(q)
    Mxx, Myy, Mxy = float(x @ x) / n, float(y @ y) / n, float(x @ y) / n
    Mxz, Myz, Mzz = float(x @ z) / n, float(y @ z) / n, float(z @ z) / n
    Mz = Mxx + Myy
    cov = Mxx * Myy - Mxy * Mxy
    A2 = 4.0 * cov - 3.0 * Mz * Mz - Mzz
    A1 = Mzz * Mz + 4.0 * cov * Mz - Mxz * Mxz - Myz * Myz - Mz * Mz * Mz
    A0 = Mxz * Mxz * Myy + Myz * Myz * Mxx - Mzz * cov - 2.0 * Mxz * Myz * Mxy + Mz * Mz * cov
    eta, val = 0.0, math.inf
    for _ in range(20):
        old_val, val = val, A0 + eta * (A1 + eta * (A2 + 4.0 * eta * eta))
        if abs(val) > abs(old_val):                     # Newton went the wrong way: the root at 0
            eta = 0.0
            break
        d = A1 + eta * (2.0 * A2 + 16.0 * eta * eta)
        if d == 0.0:
            break
        old, eta = eta, eta - val / d
        if eta < 0.0:
            eta = 0.0
            break
        if abs(eta - old) <= 1e-15 * abs(eta):
            break
    det = eta * eta - eta * Mz + cov
    if det == 0.0:                                      # collinear: a straight line
        return 0.0, np.full(2, np.nan)
    cx = (Mxz * (Myy - eta) - Myz * Mxy) / (2.0 * det)
    cy = (Myz * (Mxx - eta) - Mxz * Mxy) / (2.0 * det)
    r2 = cx * cx + cy * cy + Mz + 2.0 * eta
    if not (r2 > 0.0):
        return float("nan"), np.full(2, np.nan)
    return 1.0 / math.sqrt(r2), np.array([cx + m[0], cy + m[1]])


def _side_curvature(q, side, up):
    """Signed curvature (1/length of q) of one side's points q (centred): Pratt's circle gives the magnitude; the
    sign is + where the circle's centre C lies on the liquid's side of the points (a convex liquid).  In the
    points' frame (t along `up`, n = t rotated +90 deg) n points into the liquid on the right side (side +1)
    and out of it on the left, so convex <=> side (C . n) > 0."""
    k, centre = pratt_circle_curvature(q)
    if not np.isfinite(k) or k == 0.0:
        return k
    t = np.linalg.eigh(q.T @ q)[1][:, 1]
    t = t if t @ up >= 0 else -t
    n = np.array([-t[1], t[0]])
    return float(k if side * (centre @ n) > 0 else -k)


def interface_curvature_local(points, side, y_wall, x_split, dx, ymin, ymax, min_points=5, with_centroid=False):
    """Deviation D22: the interface curvature (1/m, > 0 where the liquid is convex) of one side of a drop on a
    flat floor, from the side's points between ymin and ymax above the wall: Pratt's circle fit
    (`pratt_circle_curvature`; a quadratic in the points' frame over 1.5-12 dx overestimates the curvature
    of an arc that turns by 40 deg by a quarter).  Over a band of 1.5-12 dx the curvature is far better
    conditioned than that of the 4.5 dx angle band (its error falls as the band's length squared).  nan with
    fewer than `min_points` points.  `with_centroid`: returns (kappa, the points' centroid (2,), where a curvature
    varying linearly along the interface (D36) has this mean value)."""
    p = side_band(points, side, y_wall, x_split, ymin, ymax)
    if len(p) < min_points:
        return (float("nan"), np.full(2, np.nan)) if with_centroid else float("nan")
    c = p.mean(axis=0)
    k = _side_curvature((p - c) / dx, side, np.array([0.0, 1.0])) / dx
    return (k, c) if with_centroid else k


def kasa_circle(points):
    """Algebraic (Kasa) circle fit: least squares of x^2 + y^2 + D x + E y + F = 0.  Returns (xc, yc, R)."""
    p = np.asarray(points, dtype=np.float64)
    m = p.mean(axis=0)                                 # centred for conditioning
    q = p - m
    A = np.column_stack([q[:, 0], q[:, 1], np.ones(len(q))])
    D, E, F = np.linalg.lstsq(A, -(q[:, 0] ** 2 + q[:, 1] ** 2), rcond=None)[0]
    xc, yc = -0.5 * D, -0.5 * E
    return float(xc + m[0]), float(yc + m[1]), float(np.sqrt(xc * xc + yc * yc - F))


def contact_angle_circle_fit(points, y_wall, dx, ymin=None):
    """Contact angle from a Kasa circle fit of the interface points higher than ymin (default 1.5 dx) above
    the wall: theta = arccos(-(yc - y_wall)/R), the same on both sides; contact points x_c -+ sqrt(R^2 -
    (yc - y_wall)^2).  Returns dict(left_deg, right_deg, x_left, x_right, xc, yc, R) (nan if < 3 points)."""
    ymin = 1.5 * dx if ymin is None else ymin
    p = np.asarray(points, dtype=np.float64)
    p = p[p[:, 1] - y_wall >= ymin]
    if len(p) < 3:
        nan = float("nan")
        return dict(left_deg=nan, right_deg=nan, x_left=nan, x_right=nan, xc=nan, yc=nan, R=nan)
    xc, yc, R = kasa_circle(p)
    c = np.clip(-(yc - y_wall) / R, -1.0, 1.0)
    theta = float(np.degrees(np.arccos(c)))
    half = R * np.sqrt(1.0 - c * c)
    return dict(left_deg=theta, right_deg=theta, x_left=xc - half, x_right=xc + half, xc=xc, yc=yc, R=R)


def interface_apex_height(points, x_axis, y_wall, dx, half_width=5.0, min_points=5):
    """Height above the wall y = y_wall of a drop's top: the least-squares quadratic y(x) of the interface points
    within half_width dx of the axis x = x_axis and in the drop's upper half (above half the highest point's
    height), evaluated on the axis (its vertex, for a drop symmetric about it; defined for a flat top too).
    Averages over the ~4 half_width points of the top, where the highest particle alone moves by ~0.1 dx as
    surface particles slide past the axis (a 1-deg swing of a 338-particle cap's angle).  nan with fewer than
    min_points points."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) == 0:
        return float("nan")
    u, v = (p[:, 0] - x_axis) / dx, (p[:, 1] - y_wall) / dx
    sel = (np.abs(u) < half_width) & (v > 0.5 * v.max())
    if np.count_nonzero(sel) < min_points:
        return float("nan")
    return float(np.polyfit(u[sel], v[sel], 2)[2] * dx)


def contact_guesses(positions, phase, y_wall, dx, layer=1.5):
    """Outermost liquid particles of the first layer (wall distance < layer dx): (x_left, x_right) guesses
    of the contact points of a single drop (nan, nan if no liquid touches the wall)."""
    x = np.asarray(positions, dtype=np.float64)
    near = (np.asarray(phase) == LIQUID) & (x[:, 1] - y_wall < layer * dx)
    if not near.any():
        return np.nan, np.nan
    return float(x[near, 0].min() - 0.5 * dx), float(x[near, 0].max() + 0.5 * dx)


def measure_contact_angles(positions, phase, y_wall, h, dx, method="local", ymin=None, ymax=None):
    """Left and right contact angles (degrees, inside the liquid) of a single drop on a flat floor y = y_wall.

    Interface points: `interface_points` (liquid-gas midpoints, d < 1.5 dx).  method="local" (default):
    `contact_angle_local_fit` per side, sides split at the middle of the wetted first layer; method="circle":
    `contact_angle_circle_fit`.  Returns dict(left_deg, right_deg, x_left, x_right, method).
    The pairs are taken at 1.5 dx (the lattice's axis and diagonal neighbours) whatever h is; h stays in the
    signature for callers.
    """
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    pts = state_interface_points(x, phase, dx)
    if method == "circle":
        r = contact_angle_circle_fit(pts, y_wall, dx, ymin)
        return dict(left_deg=r["left_deg"], right_deg=r["right_deg"], x_left=r["x_left"],
                    x_right=r["x_right"], method="circle")
    if method != "local":
        raise ValueError(f"unknown method {method!r}")
    xl, xr = contact_guesses(x, phase, y_wall, dx)
    if not np.isfinite(xl):
        nan = float("nan")
        return dict(left_deg=nan, right_deg=nan, x_left=nan, x_right=nan, method="local")
    mid = 0.5 * (xl + xr)
    tl, cl = contact_angle_local_fit(pts, LEFT, y_wall, xl, dx, ymin, ymax, x_split=mid)
    tr, cr = contact_angle_local_fit(pts, RIGHT, y_wall, xr, dx, ymin, ymax, x_split=mid)
    return dict(left_deg=tl, right_deg=tr, x_left=cl, x_right=cr, method="local")


def distance_to_polyline(points, poly):
    """Unsigned distance (M,) of each point (M, 2) to the polyline poly (K, 2) (nearest segment)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    poly = np.asarray(poly, dtype=np.float64)
    if len(p) == 0:
        return np.zeros(0)
    a, ab = poly[:-1], poly[1:] - poly[:-1]
    out = np.empty(len(p))
    for k in range(0, len(p), 512):                         # (512, K) blocks: bounded memory
        q = p[k:k + 512, None, :] - a[None]
        t = np.clip((q * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300)[None], 0.0, 1.0)
        out[k:k + 512] = np.linalg.norm(q - t[..., None] * ab[None], axis=-1).min(axis=1)
    return out


def points_in_polygon(points, poly):
    """Even-odd ray test: (M,) bool, True for points inside the closed polygon poly (K, 2) (closed by its
    last-to-first edge)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a = np.asarray(poly, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    inside = np.zeros(len(p), bool)
    for k in range(0, len(p), 512):
        x, y = p[k:k + 512, :1], p[k:k + 512, 1:]
        straddle = (a[None, :, 1] > y) != (b[None, :, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
        inside[k:k + 512] = (straddle & (x < xc)).sum(axis=1) % 2 == 1
    return inside


def profile_distance(points, profile_x, profile_y, dx, y_wall=0.0, wall_gap=1.5):
    """Distance of interface points to a reference drop profile closed by the floor (issue: shape validation).

    points: interface points (e.g. `interface_points`); profile_x/y: the reference liquid-gas profile from
    the left contact over the apex to the right contact, on the floor y = y_wall (e.g. the Young-Laplace
    `sessile_drop`, already placed at the drop's x).  Points closer than wall_gap dx to the floor are left
    out (the wall-perturbed first layer; the contact region is judged by the angle).  Signed distance:
    positive outside the reference drop, negative inside.  Returns dict(n, rms_dx, max_dx, mean_signed_dx,
    rms_rel_half_width: RMS over the reference contact half-width, distances (n,) in m)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    pts = pts[pts[:, 1] - y_wall > wall_gap * dx]
    prof = np.stack([np.asarray(profile_x, float), np.asarray(profile_y, float)], 1)
    d = distance_to_polyline(pts, prof)
    inside = points_in_polygon(pts, prof)
    sd = np.where(inside, -d, d)
    half = 0.5 * abs(float(prof[-1, 0] - prof[0, 0]))
    nan = float("nan")
    return dict(n=int(len(pts)), rms_dx=float(np.sqrt(np.mean(d * d)) / dx) if len(d) else nan,
                max_dx=float(d.max() / dx) if len(d) else nan,
                mean_signed_dx=float(sd.mean() / dx) if len(d) else nan,
                rms_rel_half_width=float(np.sqrt(np.mean(d * d)) / half) if len(d) else nan, distances=sd)


# ------------------------------------------------------------------------------------------------------------
# curved floors (paper section 4.3): angles against the local wall tangent

def _fit_rotated(q, degree, up, c2=None, law=None, side=1, dx=1.0, reach=0.0):
    """Quadratic of the points in their own frame: principal axis t (oriented along `up`), normal n,
    w(s) = c0 + c1 s + c2 s^2 (c2 fixed if given, D22; with `law` the Young-Laplace curve of D36 on the grid
    from min(s) - reach to max(s), c2 then from the law).  Returns (mean, t, n, c, the curve's nodes or None)."""
    m = q.mean(axis=0)
    d = q - m
    t = np.linalg.eigh(d.T @ d)[1][:, 1]
    t = t if t @ up >= 0 else -t
    n = np.array([-t[1], t[0]])
    kl = None
    if law is not None:
        proj = d @ t
        c2, (kt, kn) = _law_in_frame(side, dx, m, t, n, law)
        kl = young_laplace_curve(2.0 * c2, kt, kn, np.linspace(proj.min() - reach, proj.max(), CURVE_SAMPLES))
    return m, t, n, _quadratic_in_frame(d @ t, d @ n, degree, c2, kl), kl


def contact_angle_local_fit_curved(points, side, curve, s_split, dx, dmin=None, dmax=None, degree=2,
                                   curvature=None, curvature_at=None, curvature_gradient=None):
    """Contact angle of one side of a drop on a curved floor (refsph.walls.CurvedSurface), measured inside the
    liquid against the LOCAL wall tangent at the contact point.

    Interface points with signed wall distance in [dmin, dmax] (defaults 1.5 dx, 6 dx) and arc position on
    the `side` of `s_split` (+1 right: s > s_split) are fitted by a quadratic in their own principal frame
    (as `contact_angle_local_fit`); the fitted curve is followed down to its crossing with the wall (sampled,
    the sign change of the signed distance nearest the band, refined linearly), and with t the fitted
    tangent there (pointing away from the wall) and (t_w, n_w) the wall's tangent (left -> right) and normal
    at the crossing, theta = atan2(t . n_w, -side t . t_w).  On a flat floor this is contact_angle_local_fit.
    `curvature` (1/m, D22): the circle of that curvature in place of the quadratic, as in
    `contact_angle_local_fit`; with `curvature_gradient` and `curvature_at` (D36) the Young-Laplace curve.
    Returns (theta_deg, crossing point (2,)); (nan, nan-point) with fewer than degree + 2 points or no
    crossing."""
    from ..walls import project_on_curve
    dmin = 1.5 * dx if dmin is None else dmin
    dmax = 6.0 * dx if dmax is None else dmax
    nan = (float("nan"), np.full(2, np.nan))
    p = np.asarray(points, dtype=np.float64)
    if len(p) == 0:
        return nan
    pr = project_on_curve(p, curve)
    sel = (pr["distance"] >= dmin) & (pr["distance"] <= dmax) & (side * (pr["s"] - s_split) > 0)
    p = p[sel]
    if len(p) < degree + 2:
        return nan
    origin = p.mean(axis=0)
    up = pr["normal"][sel].mean(axis=0)
    q = (p - origin) / dx
    c2 = None if curvature is None else fixed_curvature_coefficient(curvature, side, dx)
    law = None
    if curvature is not None and curvature_gradient is not None and np.any(curvature_gradient):   # D36
        law = (curvature, (np.asarray(curvature_at, dtype=np.float64) - origin) / dx, curvature_gradient)
    m, t, n, c, kl = _fit_rotated(q, degree, up, c2, law, side, dx, 3.0 * dmax / dx)
    proj = (q - m) @ t
    ss = np.linspace(proj.min() - 3.0 * dmax / dx, proj.max(), CURVE_SAMPLES)
    circle = c2 is not None                         # D22: c0 + c1 s + the circle of the given curvature
    w, _ = _frame_curve(c, ss, circle, kl)
    ok = np.isfinite(w)
    ss, w = ss[ok], w[ok]
    curve_pts = origin + dx * (m[None] + ss[:, None] * t[None] + w[:, None] * n[None])
    sd = project_on_curve(curve_pts, curve)["distance"] if len(ss) else np.zeros(0)
    cross = np.nonzero((sd[:-1] < 0) & (sd[1:] >= 0))[0]
    if len(cross) == 0:
        return nan
    k = cross[-1]                                   # the crossing nearest the band
    f = sd[k] / (sd[k] - sd[k + 1])
    s0 = ss[k] + f * (ss[k + 1] - ss[k])
    w0, dw0 = _frame_curve(c, s0, circle, kl)
    at = origin + dx * (m + s0 * t + w0 * n)
    tangent = t + dw0 * n
    wf = project_on_curve(at[None], curve)
    tw, nw = wf["tangent"][0], wf["normal"][0]
    if tangent @ nw < 0:
        tangent = -tangent
    theta = np.degrees(np.arctan2(tangent @ nw, -side * (tangent @ tw)))
    return float(theta), wf["foot"][0]


def interface_curvature_local_curved(points, side, curve, s_split, dx, dmin, dmax, min_points=5,
                                     with_centroid=False):
    """Deviation D22 on a curved floor: as `interface_curvature_local`, the side's points (arc position on
    the `side` of `s_split`) with signed wall distance in [dmin, dmax] (m)."""
    from ..walls import project_on_curve
    p = np.asarray(points, dtype=np.float64)
    nan = (float("nan"), np.full(2, np.nan)) if with_centroid else float("nan")
    if len(p) < min_points:
        return nan
    pr = project_on_curve(p, curve)
    sel = (pr["distance"] >= dmin) & (pr["distance"] <= dmax) & (side * (pr["s"] - s_split) > 0)
    if sel.sum() < min_points:
        return nan
    c = p[sel].mean(axis=0)
    k = _side_curvature((p[sel] - c) / dx, side, pr["normal"][sel].mean(axis=0)) / dx
    return (k, c) if with_centroid else k


def measure_contact_angles_curved(positions, phase, curve, h, dx, dmin=None, dmax=None, layer=1.5,
                                  curvature_band=None):
    """Left and right contact angles (degrees, inside the liquid, against the local wall tangent) of a single
    drop on a curved floor: interface points as `measure_contact_angles`, sides split at the middle (in arc
    length) of the wetted first layer (liquid within `layer` dx of the wall), `contact_angle_local_fit_curved`
    per side; with `curvature_band` (dx, D22) its curvature fixed to that of the side's points between dmin and
    curvature_band dx from the wall (`interface_curvature_local_curved`).  Returns dict(left_deg, right_deg,
    p_left, p_right (contact points on the wall), x_left, x_right, method)."""
    from ..walls import project_on_curve
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    fluid = np.nonzero((phase == LIQUID) | (phase == GAS))[0]
    pts = state_interface_points(x, phase, dx)
    pr = project_on_curve(x[fluid], curve)
    near = (phase[fluid] == LIQUID) & (pr["distance"] < layer * dx)
    nan = float("nan")
    if not near.any() or len(pts) == 0:
        return dict(left_deg=nan, right_deg=nan, p_left=[nan, nan], p_right=[nan, nan], x_left=nan, x_right=nan,
                    method="local-curved")
    s_mid = 0.5 * (pr["s"][near].min() + pr["s"][near].max())
    kap = {LEFT: None, RIGHT: None}
    if curvature_band is not None:                                                  # deviation D22
        lo = 1.5 * dx if dmin is None else dmin
        kap = {sd: interface_curvature_local_curved(pts, sd, curve, s_mid, dx, lo, curvature_band * dx)
               for sd in (LEFT, RIGHT)}
    res = {}
    for sd in (LEFT, RIGHT):
        if kap[sd] is not None and not np.isfinite(kap[sd]):
            res[sd] = (nan, np.full(2, np.nan))
        else:
            res[sd] = contact_angle_local_fit_curved(pts, sd, curve, s_mid, dx, dmin, dmax, curvature=kap[sd])
    (tl, pl_), (tr, pr_) = res[LEFT], res[RIGHT]
    return dict(left_deg=tl, right_deg=tr, p_left=pl_.tolist(), p_right=pr_.tolist(), x_left=float(pl_[0]),
                x_right=float(pr_[0]), method="local-curved" if curvature_band is None else "arc-curved")


# ------------------------------------------------------------------------------------------------------------
# the Young angle: the whole drop's angle (issue: a trustworthy angle)
def liquid_bodies(positions, phase, dx, link=1.5):
    """Connected bodies of liquid: components of the graph of liquid particles closer than `link` dx.
    Returns (n_bodies, label per liquid particle, indices of the liquid particles)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    liq = np.nonzero(np.asarray(phase) == LIQUID)[0]
    if len(liq) == 0:
        return 0, np.zeros(0, np.int64), liq
    pl = find_pairs(np.asarray(positions, dtype=np.float64)[liq], link * dx)
    g = coo_matrix((np.ones(len(pl.i)), (pl.i, pl.j)), shape=(len(liq), len(liq)))
    n, lab = connected_components(g, directed=False)
    return int(n), lab, liq


def young_angle(positions, phase, y_wall: float, dx: float, sigma: float, rho: float, g: float,
                bounds=(1.0, 179.0), area: float | None = None, guess: float | None = None, bracket: float = 3.0):
    """The Young angle of a sessile drop on the flat floor y = y_wall: the theta_eq of the Young-Laplace drop
    (`refsph.analytic.sessile_drop`) with the same liquid area (`area`, default N_liquid dx^2) and gravity, centred at the
    liquid's mean x, whose profile lies closest (RMS distance, `profile_distance`, points more than 1.5 dx
    above the floor) to the interface points (midpoints of liquid-gas pairs closer than 1.5 dx).

    Never a number for a state it does not describe: theta_deg is None, with `reason`, when the liquid is not
    one connected body touching the floor, or the best fit lies on a bound of (0, 180).  With `guess` (deg, e.g.
    the previous reading of the same drop) the search is first confined to guess +- `bracket` deg, and widened to
    `bounds` when its minimum lies on that bracket's edge (the same minimum, in fewer profile solves).  Returns
    dict(theta_deg, rms_dx (the shape's RMS distance to that drop, in dx), n_points, reason)."""
    from scipy.optimize import minimize_scalar
    from ..analytic import sessile_drop
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    n_bodies, _, liq = liquid_bodies(x, phase, dx)
    out = dict(theta_deg=None, rms_dx=None, n_points=0, reason=None)
    if n_bodies != 1:
        out["reason"] = f"the liquid is {n_bodies} bodies, not one drop"
        return out
    if float(x[liq, 1].min()) - y_wall > 1.5 * dx:
        out["reason"] = "the liquid does not touch the floor"
        return out
    pts = state_interface_points(x, phase, dx)
    pts = pts[pts[:, 1] - y_wall > 1.5 * dx]
    if len(pts) < 5:
        out["reason"] = f"{len(pts)} interface points above the floor: too few to fit"
        return out
    area = len(liq) * dx * dx if area is None else float(area)
    xc = float(x[liq, 0].mean())

    def rms(theta):
        d = sessile_drop(area, float(theta), sigma, rho, g, n=200)
        return profile_distance(pts, d["x"] + xc, d["y"] + y_wall, dx, y_wall)["rms_dx"]
    res = None
    if guess is not None and np.isfinite(guess):
        lo, hi = max(bounds[0], guess - bracket), min(bounds[1], guess + bracket)
        if lo < hi:
            res = minimize_scalar(rms, bounds=(lo, hi), method="bounded", options=dict(xatol=1e-3))
            if (lo > bounds[0] and res.x < lo + 0.01) or (hi < bounds[1] and res.x > hi - 0.01):
                res = None                             # on the bracket's edge: the minimum may lie outside
    if res is None:
        res = minimize_scalar(rms, bounds=bounds, method="bounded", options=dict(xatol=1e-3))
    th = float(res.x)
    out.update(n_points=int(len(pts)), rms_dx=float(res.fun))
    if not (bounds[0] + 0.01 < th < bounds[1] - 0.01):
        out["reason"] = f"the best Young-Laplace fit lies on the bound {th:.2f} deg: not a sessile drop"
        return out
    out["theta_deg"] = th
    return out
