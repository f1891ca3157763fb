"""Boundary particles and triple contact points (paper section 3.3, method notes section 6).

Section 3.3 of the paper: (1) find the boundary particles of the liquid and of the gas (Dilts 2000: a
particle is a boundary particle if its circle of radius r is not completely covered by its neighbours'
circles); (2) take the two "most downward" interface particles close to the wall, l (liquid) and g (gas);
(3) p = (x_g + x_l)/2 and its projection p' on the wall is the triple contact point.

Two ways to get the interface particles are provided, and the tests check that they select the same l and
g on lattice states:

* `dilts_boundary`: the exact 2D arc-union test, vectorised (method notes section 6).  The radius is a
  parameter: r = 1.5h reuses the 3h neighbour list (a pair list must hold every pair closer than 2r); the
  paper's r = 3h needs a 6h list.  The wall either covers through its dummies' whole circles (method
  notes) or as a half-plane (`wall_distance`): only the half-plane variant flags the first-layer particles
  in the contact-line corner, and only it agrees with the first-layer rule (tests/test_boundary.py).
* `first_layer_interface`: the cheaper rule, particles with an other-phase neighbour in the first fluid
  layer above the wall (wall distance < 1.5 dx).

Conventions: pair arrays are a half list (i < j, as `refsph.neighbours.find_pairs` returns), r_ij = r_i -
r_j + shift_ij; phases 0 gas, 1 liquid, 2 wall dummy; "along-wall" coordinates increase along the wall
tangent (+x on a floor traversed left to right); a RIGHT contact point (side +1) has the liquid on its -x
side, a LEFT one (side -1) on its +x side.
"""
from __future__ import annotations

import numpy as np

from .. import GAS, LIQUID

TWO_PI = 2.0 * np.pi
ARC_TOL = 1e-8          # rad: gaps narrower than this between arcs count as covered
RIGHT, LEFT = 1, -1

# one row per contact point (contact_points_flat)
CONTACT_DTYPE = np.dtype([
    ("side", np.int8),        # +1 right (liquid on the left), -1 left
    ("drop", np.intp),        # index of the run of first-layer liquid (drop) it belongs to, left to right
    ("l", np.intp),           # lowest liquid interface particle near the wall (-1 if none)
    ("g", np.intp),           # lowest gas interface particle near the wall (-1 if none)
    ("p", np.float64, (2,)),  # (x_g + x_l)/2
    ("p_wall", np.float64, (2,)),  # p' = projection of p on the wall
])


def _directed_pairs(pairs_i, pairs_j, src_mask, dst_mask):
    """Both directions of a half list: (a, b, sign) for every pair with a in src_mask and b in dst_mask;
    sign = +1 when (a, b) = (i, j), -1 when (a, b) = (j, i), so that r_ab = sign r_ij."""
    fwd = src_mask[pairs_i] & dst_mask[pairs_j]
    bwd = src_mask[pairs_j] & dst_mask[pairs_i]
    a = np.concatenate([pairs_i[fwd], pairs_j[bwd]])
    b = np.concatenate([pairs_j[fwd], pairs_i[bwd]])
    sign = np.concatenate([np.ones(fwd.sum()), -np.ones(bwd.sum())])
    return a, b, sign, np.concatenate([np.nonzero(fwd)[0], np.nonzero(bwd)[0]])


def coverage_arcs(positions, phase_of_interest_mask, cover_mask, radius, pairs_i, pairs_j, shift=None):
    """Dilts (2000) arcs: neighbour j of i at 0 < d < 2r covers the arc of i's circle (radius r) centred
    on phi_ij = atan2(y_j - y_i, x_j - x_i) with half-width alpha_ij = arccos(d/(2r)) (method notes
    section 6; equal radii).  Returns (owner, start, end) with 0 <= start < 2 pi and end = start + 2 alpha
    (end may exceed 2 pi: the caller splits wrapping arcs)."""
    x = np.asarray(positions, dtype=np.float64)
    pairs_i = np.asarray(pairs_i, dtype=np.intp)
    pairs_j = np.asarray(pairs_j, dtype=np.intp)
    a, b, sign, k = _directed_pairs(pairs_i, pairs_j, np.asarray(phase_of_interest_mask, bool),
                                    np.asarray(cover_mask, bool))
    rij = x[pairs_i[k]] - x[pairs_j[k]]
    if shift is not None:
        rij = rij + np.asarray(shift, dtype=np.float64)[k]
    d_ab = -sign[:, None] * rij                      # x_b - x_a (periodic image included)
    d = np.hypot(d_ab[:, 0], d_ab[:, 1])
    keep = (d > 0) & (d < 2.0 * radius)
    a, d_ab, d = a[keep], d_ab[keep], d[keep]
    phi = np.arctan2(d_ab[:, 1], d_ab[:, 0])
    alpha = np.arccos(d / (2.0 * radius))
    start = np.mod(phi - alpha, TWO_PI)
    start[start >= TWO_PI] = 0.0                     # mod can round up to 2 pi
    return a, start, start + 2.0 * alpha


def split_wrapping_arcs(owner, start, end):
    """Arcs [a, b] with b > 2 pi become [a, 2 pi) and [0, b - 2 pi] (method notes section 6, step 1)."""
    wrap = end > TWO_PI
    owner = np.concatenate([owner, owner[wrap]])
    new_start = np.concatenate([start, np.zeros(wrap.sum())])
    new_end = np.concatenate([np.where(wrap, TWO_PI, end), end[wrap] - TWO_PI])
    return owner, new_start, new_end


def uncovered(owner, start, end, n, tol=ARC_TOL):
    """True for particles whose arcs (already split, within [0, 2 pi]) leave a gap wider than `tol`, or
    that have no arc at all (method notes section 6, steps 2-4): lexsort by (owner, start), running max of
    the ends inside each owner group (np.maximum.accumulate with an offset 10 x group rank, larger than
    2 pi, so that the max never leaks from one group into the next; the offset's rounding, ~2e-16 x 10 x
    rank, stays below tol up to ~5e6 particles with arcs)."""
    gap = np.ones(n, dtype=bool)
    if len(owner) == 0:
        return gap
    order = np.lexsort((start, owner))
    o, s, e = owner[order], start[order], end[order]
    first = np.ones(len(o), dtype=bool)
    first[1:] = o[1:] != o[:-1]
    rank = np.cumsum(first) - 1                      # dense group index, keeps the offsets small
    off = 10.0 * rank
    runmax = np.maximum.accumulate(e + off) - off
    last = np.ones(len(o), dtype=bool)
    last[:-1] = first[1:]
    hole = np.zeros(len(o), dtype=bool)
    hole[first] = s[first] > tol                                 # nothing covers just above 0
    hole[1:] |= (~first[1:]) & (s[1:] > runmax[:-1] + tol)      # gap between consecutive arcs
    hole[last] |= runmax[last] < TWO_PI - tol                    # nothing covers just below 2 pi
    has_arc = np.zeros(n, dtype=bool)
    has_arc[o] = True
    gap[has_arc] = False
    gap[o[hole]] = True
    return gap


def wall_arcs(interest, radius, wall_distance, wall_normal=None):
    """The wall as a half-plane neighbour: for a particle at distance 0 <= delta < r from the wall surface,
    the part of its circle beyond the surface is the arc centred on -n (n: wall normal into the fluid) with
    half-width arccos(delta/r).  Returns (owner, start, end) like `coverage_arcs`."""
    delta = np.asarray(wall_distance, dtype=np.float64)
    own = np.nonzero(np.asarray(interest, bool) & (delta < radius))[0]
    n = np.array([0.0, 1.0]) if wall_normal is None else np.asarray(wall_normal, dtype=np.float64)
    n = n[own] if n.ndim == 2 else np.broadcast_to(n, (len(own), 2))
    phi = np.arctan2(-n[:, 1], -n[:, 0])
    alpha = np.arccos(np.clip(delta[own] / radius, 0.0, 1.0))
    start = np.mod(phi - alpha, TWO_PI)
    start[start >= TWO_PI] = 0.0
    return own, start, start + 2.0 * alpha


def dilts_boundary(positions, phase_of_interest_mask, cover_mask, radius, pairs_i, pairs_j, shift=None,
                   wall_distance=None, wall_normal=None):
    """Dilts (2000) boundary particles, the test of paper section 3.3 step 1 (method notes section 6).

    A particle i in `phase_of_interest_mask` is a boundary particle iff the union of the arcs covered on
    its circle of radius `radius` by the neighbours j in `cover_mask` at distance 0 < d < 2 radius leaves a
    gap wider than ARC_TOL, or if it has no such neighbour.  `pairs_i`, `pairs_j`: half pair list (i < j)
    holding every pair closer than 2 radius (both directions are used); `shift` (P, 2) or None: periodic
    image shift added to r_i - r_j.  Call once per phase.  Particles not of interest get False.

    Walls, two options:
    * method notes section 6 (default): cover = same phase | wall dummies, the dummies' whole circles cover.
      In a contact-line corner this over-covers: on lattice states the first-layer particle of the
      other-phase-facing corner (gas next to l below 90 degrees, liquid l under an overhang above 90) is
      then interior, because the dummy just below-outside and the same-phase particle diagonally above
      close its arc (tests/test_boundary.py).
    * `wall_distance` (N,) (and `wall_normal`, (N, 2) or (2,), into the fluid; default +y, a floor): the
      wall is a half-plane neighbour that covers only the part of i's circle beyond the wall surface
      (`wall_arcs`); pass cover = same phase only.  This marks those corner particles, and then l and g
      agree with the first-layer rule.
    Radius: 1.5h reuses the 3h list (+-19.5 degrees uncovered on a flat lattice surface); the paper's 3h
    needs a 6h list.  Returns an (N,) bool array.
    """
    interest = np.asarray(phase_of_interest_mask, dtype=bool)
    owner, s, e = coverage_arcs(positions, interest, cover_mask, radius, pairs_i, pairs_j, shift)
    if wall_distance is not None:
        ow, sw, ew = wall_arcs(interest, radius, wall_distance, wall_normal)
        owner, s, e = np.concatenate([owner, ow]), np.concatenate([s, sw]), np.concatenate([e, ew])
    owner, s, e = split_wrapping_arcs(owner, s, e)
    return uncovered(owner, s, e, len(interest)) & interest


def flat_wall_distance(positions, y_wall: float):
    """Distance above a flat floor y = y_wall (the wall surface, not the dummies)."""
    return np.asarray(positions, dtype=np.float64)[:, 1] - y_wall


def has_other_phase_neighbour(phase, pairs_i, pairs_j, positions=None, radius=None, shift=None):
    """Liquid or gas particles with at least one fluid neighbour of the other fluid phase (the colour band,
    Eq. 9 wording).  With `radius` (and positions), only pairs closer than `radius` count."""
    phase = np.asarray(phase)
    pi, pj = phase[pairs_i], phase[pairs_j]
    cross = ((pi == LIQUID) & (pj == GAS)) | ((pi == GAS) & (pj == LIQUID))
    if radius is not None:
        x = np.asarray(positions, dtype=np.float64)
        r = x[pairs_i] - x[pairs_j]
        if shift is not None:
            r = r + shift
        cross &= np.einsum("ij,ij->i", r, r) < radius * radius
    n = len(phase)
    return (np.bincount(pairs_i[cross], minlength=n) + np.bincount(pairs_j[cross], minlength=n)) > 0


def first_layer_interface(positions, phase, pairs_i, pairs_j, dx, y_wall=None, wall_distance=None,
                          layer=1.5, radius=None, shift=None):
    """The cheap substitute for Dilts near a wall (method notes section 6): liquid (resp. gas) particles
    that have a gas (resp. liquid) neighbour and lie in the first fluid layer, wall distance < layer dx.

    Give either `y_wall` (flat floor) or `wall_distance` (N,) (any wall).  `radius`: only other-phase
    neighbours closer than this count (default: every pair of the list).  Returns an (N,) bool array
    (the particle's own phase tells liquid from gas).
    """
    if wall_distance is None:
        if y_wall is None:
            raise ValueError("give y_wall or wall_distance")
        wall_distance = flat_wall_distance(positions, y_wall)
    band = has_other_phase_neighbour(phase, pairs_i, pairs_j, positions, radius, shift)
    return band & (np.asarray(wall_distance) < layer * dx)


def lowest_interface_particles(positions, phase, is_interface, wall_distance, along_wall, dx, contact_side,
                               candidates=None, layer=1.5, widen=2.5, lookback=2.0):
    """Paper section 3.3 step 2: the two lowest interface particles near the wall, l and g, of one contact
    point.

    Among interface particles with wall distance < layer dx (if a phase has none there: < widen dx), for a
    RIGHT contact point (contact_side = +1, liquid on the low along-wall side) l is the liquid one with the
    largest along-wall coordinate s, and g the gas one with the smallest s >= s_l - lookback dx (the gas
    particle just outside the liquid); mirrored for LEFT (-1): l has the smallest s, g the largest
    s <= s_l + lookback dx.  `candidates` (N,) bool restricts the search (one drop's neighbourhood);
    `positions` is accepted for signature symmetry with the other stages.  Returns (l, g), -1 when not found.
    """
    phase = np.asarray(phase)
    s = np.asarray(along_wall, dtype=np.float64) * contact_side     # "outward" coordinate
    wd = np.asarray(wall_distance, dtype=np.float64)
    base = np.asarray(is_interface, dtype=bool)
    if candidates is not None:
        base = base & np.asarray(candidates, dtype=bool)

    def pick(mask, largest, bound=None):
        for depth in (layer, widen):
            m = mask & (wd < depth * dx)
            if bound is not None:
                m &= s >= bound
            idx = np.nonzero(m)[0]
            if len(idx):
                return int(idx[np.argmax(s[idx])] if largest else idx[np.argmin(s[idx])])
        return -1

    l = pick(base & (phase == LIQUID), largest=True)
    if l < 0:
        return -1, -1
    g = pick(base & (phase == GAS), largest=False, bound=s[l] - lookback * dx)
    return l, g


def first_layer_runs(x_first, dx, gap=2.5):
    """Runs of first-layer liquid along x: sorted x values separated by more than gap dx start a new run
    (a new drop).  Returns (order, run_id) with run_id[k] the run of the k-th particle in x order."""
    order = np.argsort(x_first, kind="stable")
    xs = x_first[order]
    new = np.ones(len(xs), dtype=bool)
    new[1:] = np.diff(xs) > gap * dx
    return order, np.cumsum(new) - 1


def contact_points_flat(positions, phase, is_interface, y_wall, dx, layer=1.5, widen=2.5, gap=2.5):
    """Paper section 3.3 steps 2-3 on a flat floor y = y_wall, for any number of drops.

    The liquid particles of the first layer (wall distance < layer dx) are split into contiguous runs along
    x (a gap > gap dx separates drops); each run is one wetted patch with a left and a right contact point.
    For each, l and g come from `lowest_interface_particles` with the liquid candidates restricted to the
    run's x range (widened by gap/2 dx, so that neighbouring runs never share particles) and to within
    gap dx of the run's end on that side (so that a side without an interface particle near the wall
    never borrows the other side's); gas candidates are not restricted.  Then
    p = (x_g + x_l)/2 and p' = (p_x, y_wall).  Returns a CONTACT_DTYPE array ordered left to right (left,
    right of the first drop, then the next ones); a contact point without g keeps p = x_l, one without l
    has p = nan.  The loop runs
    over drops, not particles.
    """
    x = np.asarray(positions, dtype=np.float64)
    phase = np.asarray(phase)
    wd = flat_wall_distance(x, y_wall)
    first = np.nonzero((phase == LIQUID) & (wd < layer * dx))[0]
    if len(first) == 0:
        return np.zeros(0, dtype=CONTACT_DTYPE)
    order, run = first_layer_runs(x[first, 0], dx, gap)
    xs = x[first[order], 0]
    nrun = run[-1] + 1
    lo = np.minimum.reduceat(xs, np.searchsorted(run, np.arange(nrun)))
    hi = np.maximum.reduceat(xs, np.searchsorted(run, np.arange(nrun)))
    out = np.zeros(2 * nrun, dtype=CONTACT_DTYPE)
    is_gas = phase == GAS
    for r in range(nrun):
        in_run = (x[:, 0] >= lo[r] - 0.5 * gap * dx) & (x[:, 0] <= hi[r] + 0.5 * gap * dx)
        for k, side, end in ((2 * r, LEFT, lo[r]), (2 * r + 1, RIGHT, hi[r])):
            near_end = in_run & (side * (x[:, 0] - end) >= -gap * dx)
            l, g = lowest_interface_particles(x, phase, is_interface, wd, x[:, 0], dx, side,
                                              candidates=near_end | is_gas, layer=layer, widen=widen)
            if l < 0:
                p = np.full(2, np.nan)
            else:
                p = x[l] if g < 0 else 0.5 * (x[l] + x[g])
            out[k] = (side, r, l, g, p, (p[0], y_wall))
    return out
