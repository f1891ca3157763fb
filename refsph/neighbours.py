"""Neighbour pairs from scipy's cKDTree with a Verlet skin.

The half list (i < j) holds every pair closer than 3h + skin at build time; it stays valid (contains every
pair closer than 3h) until some particle has moved more than skin/2 since the build, so it is rebuilt only
then.  Periodic boxes use cKDTree's `boxsize`; the image shift of each pair is stored at build time so that
r_ij = r_i - r_j + shift_ij needs no minimum-image arithmetic per evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass
class PairList:
    i: np.ndarray          # (P,) intp, i < j
    j: np.ndarray          # (P,) intp
    shift: np.ndarray | None  # (P, 2) image shift added to r_i - r_j (periodic only)
    radius: float          # search radius used (3h + skin)


def find_pairs(positions: np.ndarray, radius: float, boxsize=None, exclude_from: int | None = None) -> PairList:
    """All pairs (i < j) with |r_ij| < radius, sorted by (i, j).

    boxsize: (Lx, Ly) for a periodic box (positions must lie in [0, L)); exclude_from: drop pairs whose
    both members have index >= exclude_from (fixed dummies do not interact with each other).
    """
    tree = cKDTree(positions, boxsize=boxsize)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    if exclude_from is not None and len(pairs):
        pairs = pairs[pairs[:, 0] < exclude_from]
    i = pairs[:, 0].astype(np.intp)
    j = pairs[:, 1].astype(np.intp)
    swap = i > j
    i[swap], j[swap] = j[swap], i[swap]
    order = np.lexsort((j, i))
    i, j = i[order], j[order]
    shift = None
    if boxsize is not None:
        L = np.asarray(boxsize, dtype=np.float64)
        d = positions[i] - positions[j]
        shift = -L * np.round(d / L)
    return PairList(i, j, shift, radius)


def spatial_order(positions: np.ndarray, cell: float) -> np.ndarray:
    """Permutation sorting particles by grid cell (row-major, rows of `cell`), for cache locality."""
    c = np.floor(positions / cell).astype(np.int64)
    c -= c.min(axis=0)
    return np.lexsort((positions[:, 0], c[:, 0], c[:, 1]))


class VerletList:
    """Pair list with a skin: `update(x)` rebuilds only when max displacement since the build > skin/2."""

    def __init__(self, cutoff: float, skin: float, boxsize=None, exclude_from: int | None = None):
        self.cutoff, self.skin = cutoff, skin
        self.boxsize = None if boxsize is None else np.asarray(boxsize, dtype=np.float64)
        self.exclude_from = exclude_from
        self.pairs: PairList | None = None
        self.x_build: np.ndarray | None = None
        self.builds = 0

    def needs_rebuild(self, positions: np.ndarray) -> bool:
        if self.pairs is None:
            return True
        d = positions - self.x_build
        return bool(np.max(np.einsum("ij,ij->i", d, d), initial=0.0) > (0.5 * self.skin) ** 2)

    def build(self, positions: np.ndarray) -> PairList:
        self.pairs = find_pairs(positions, self.cutoff + self.skin, self.boxsize, self.exclude_from)
        self.x_build = positions.copy()
        self.builds += 1
        return self.pairs
