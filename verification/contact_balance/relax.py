"""Relaxed caps: the lattice-sampled cap's particles rearranged so that the interface is the exact circle, with
the particle layers parallel to it and to the wall, as a run at rest arranges them; no contact model, no
dynamics, only geometry.

A lattice cap is a staircase: where the circle cuts the lattice its interface particles sit anywhere from 0 to
dx from it, and the colour sums see steps.  Measured (README): the half-disk force of a free lattice disk at
h = dx grows with the radius (1.03 to 1.32 sigma for R = 1 to 6 mm at 50x25), because long flat runs of the
staircase add curvature; so the free-interface part of a frozen lattice cap is uncertain by several percent of
sigma (1 - cos theta), several degrees' worth.  A relaxed cap removes that.

Algorithm (a particle packing with internal and wall constraints, in the spirit of the particle shifting of
Lind et al. 2012 and the level-set relaxation of SPHinXsys):

    repeat `iterations` times:
        n_i  = sum_j W_ij            over fluid particles of both phases and the fixed dummies
        x_i <- x_i - beta h^2 grad n_i / n_0        (|step| <= 0.1 dx; n_0 the lattice number density)
        liquid:  |x_i - C| <= R - dx/2;   gas: |x_i - C| >= R + dx/2     (projection onto the allowed side)
        fluid:   distance to the floor >= dx/2                            (projection along the floor normal)

so each phase packs against the circle as against a wall, dx/2 from it (a gap of dx between the phases'
particles, as at a relaxed interface), and against the floor.  The labels never change: the liquid keeps the
lattice cap's particles (its area is the lattice sample's).  The bulk lattice, already uniform, barely moves.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from refsph import LIQUID
from refsph.kernel import SUPPORT, kernel_pair_values, lattice_kernel_sum


def _project(x, liq, centre, R, dx, floor_y=None, curve=None, liquid_inside=True):
    d = x - centre
    r = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    r = np.maximum(r, 1e-300)
    inner, outer = R - 0.5 * dx, R + 0.5 * dx
    ins = liq if liquid_inside else ~liq              # the phase that must stay inside the circle
    out = x.copy()
    bad = ins & (r > inner)
    out[bad] = centre + d[bad] * (inner / r[bad])[:, None]
    bad = ~ins & (r < outer)
    out[bad] = centre + d[bad] * (outer / r[bad])[:, None]
    if floor_y is not None:
        out[:, 1] = np.maximum(out[:, 1], floor_y + 0.5 * dx)
    elif curve is not None:
        from refsph.walls import project_on_curve
        pr = project_on_curve(out, curve)
        low = pr["distance"] < 0.5 * dx
        if low.any():
            out[low] += (0.5 * dx - pr["distance"][low])[:, None] * pr["normal"][low]
    return out


def relax_positions(positions, phase, fixed, centre, radius, h, dx, floor_y=None, curve=None, boxsize=None,
                    iterations=300, beta=0.5, max_step=0.1, band=6.0, liquid_inside=True):
    """The packing of the module docstring.  positions (N, 2) fluid, phase (N,), fixed (M, 2) dummies (never
    move), the circle (centre, radius), the floor (flat y = floor_y, or a CurvedSurface, or None: no floor),
    boxsize (periodic box, no dummies) or None.  Only the fluid particles within `band` h of the circle move (the
    lattice farther away is uniform already); the others and the dummies enter the number density.  Returns
    (relaxed positions, max displacement of the last iteration in dx)."""
    x0 = np.array(positions, dtype=np.float64)
    liq_all = np.asarray(phase) == LIQUID
    fixed = np.zeros((0, 2)) if fixed is None else np.asarray(fixed, dtype=np.float64)
    L = None if boxsize is None else np.asarray(boxsize, dtype=np.float64)

    def dist_circle(p):
        d = p - centre
        if L is not None:
            d -= L * np.round(d / L)
        return np.abs(np.sqrt((d * d).sum(1)) - radius)

    mobile = dist_circle(x0) < band * h
    reach = band * h + SUPPORT * h + 2.0 * h
    ctx = ~mobile & (dist_circle(x0) < reach)
    fx_near = fixed[dist_circle(fixed) < reach] if len(fixed) else fixed
    mob_idx = np.nonzero(mobile)[0]
    x = x0[mob_idx].copy()
    liq = liq_all[mob_idx]
    still = np.concatenate([x0[ctx], fx_near])
    nm = len(x)
    n0 = lattice_kernel_sum(h, dx)
    skin = 0.5 * h
    pairs, x_build = None, None
    last = np.inf

    def proj(p):
        q = _project(p, liq, centre, radius, dx, floor_y, curve, liquid_inside)
        return q
    x = proj(x)
    for it in range(iterations):
        if pairs is None or np.max(np.abs(x - x_build)) > 0.5 * skin:
            allx = np.concatenate([x, still])
            if L is not None:
                allx = np.mod(allx, L)
                allx[allx >= L] = 0.0
            tree = cKDTree(allx, boxsize=L)
            p = tree.query_pairs(SUPPORT * h + skin, output_type="ndarray")
            p = p[(p[:, 0] < nm) | (p[:, 1] < nm)]
            pairs, x_build = p, x.copy()
        allx = np.concatenate([x, still])
        i, j = pairs[:, 0], pairs[:, 1]
        r = allx[i] - allx[j]
        if L is not None:
            r -= L * np.round(r / L)
        r2 = (r * r).sum(1)
        _, F = kernel_pair_values(r2, h)
        m = len(allx)
        fx, fy = F * r[:, 0], F * r[:, 1]
        g = np.stack([np.bincount(i, fx, m) - np.bincount(j, fx, m),
                      np.bincount(i, fy, m) - np.bincount(j, fy, m)], 1)
        step = -beta * h * h * g[:nm] / n0
        mag = np.sqrt((step ** 2).sum(1))
        lim = max_step * dx
        step = np.where((mag > lim)[:, None], step * (lim / np.maximum(mag, 1e-300))[:, None], step)
        xn = proj(x + step)
        last = float(np.max(np.sqrt(((xn - x) ** 2).sum(1)), initial=0.0)) / dx
        x = xn
    out = x0.copy()
    out[mob_idx] = x
    if L is not None:
        out = np.mod(out, L)
        out[out >= L] = 0.0
    return out, last


def relaxed_cap(scene, cap, iterations=300):
    """A copy of a states.CapState with relaxed positions (same labels, walls and geometry)."""
    from dataclasses import replace
    curve = cap.walls.curve
    x, _ = relax_positions(cap.positions, cap.phase, cap.walls.positions, cap.centre, cap.radius, scene.h,
                           scene.dx, floor_y=None if curve is not None else cap.walls.fluid_region[2],
                           curve=curve, iterations=iterations, liquid_inside=cap.liquid_inside)
    return replace(cap, positions=x)
