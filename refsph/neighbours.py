"""Neighbour pairs from scipy's cKDTree with a Verlet skin.

The half list (i < j) holds every pair closer than 3h + skin at build time; it stays valid (contains every
pair closer than 3h) until some particle has moved more than skin/2 since the build, so it is rebuilt only
then (`Simulation.step` rebuilds, sorted, at the start of the step whose drift would cross that limit, so
that the evaluation inside the step does not have to).  Periodic boxes use cKDTree's `boxsize`; the image
shift of each pair is stored at build time so that r_ij = r_i - r_j + shift_ij needs no minimum-image
arithmetic per evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


def row_norm2(v: np.ndarray) -> np.ndarray:
    """|v_k|^2 per row of an (n, 2) array (two column products: 3x faster than einsum "ij,ij->i" here)."""
    return v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1]


@dataclass
class PairList:
    i: np.ndarray          # (P,) intp, i < j
    j: np.ndarray          # (P,) intp
    shift: np.ndarray | None  # (S, 2) image shift added to r_i - r_j for the pairs `shifted` (periodic only)
    shifted: np.ndarray | None  # (S,) indices of the pairs that cross a periodic boundary
    radius: float          # search radius used (3h + skin)


def find_pairs(positions: np.ndarray, radius: float, boxsize=None, exclude_from: int | None = None) -> PairList:
    """All pairs (i < j) with |r_ij| < radius, sorted by (i, j).

    boxsize: (Lx, Ly) for a periodic box (positions may lie outside [0, L): they are wrapped); exclude_from: drop pairs whose
    both members have index >= exclude_from (fixed dummies do not interact with each other).
    """
    if boxsize is not None:     # the tree needs [0, L); pair shifts below use the unwrapped positions
        L = np.asarray(boxsize, dtype=np.float64)
        xt = np.mod(positions, L)
        xt[xt >= L] = 0.0
    else:
        xt = positions
    tree = cKDTree(xt, boxsize=boxsize, balanced_tree=False, compact_nodes=False)   # 2.5x faster to build, same pairs
    pairs = tree.query_pairs(radius, output_type="ndarray")
    if exclude_from is not None and len(pairs):
        pairs = pairs[pairs[:, 0] < exclude_from]
    a = pairs[:, 0].astype(np.int64)
    b = pairs[:, 1].astype(np.int64)
    key = np.minimum(a, b) * len(positions) + np.maximum(a, b)   # (i, j) order = order of i n + j
    key.sort()
    i, j = np.divmod(key, len(positions))
    i, j = i.astype(np.intp, copy=False), j.astype(np.intp, copy=False)
    shift = shifted = None
    if boxsize is not None:
        # image shift -L round(d / L) of the pairs that cross the box (|d| > L/2 in x or y; the others: 0),
        # from 1D gathers (a (P, 2) row gather and rounding every pair cost 4x more)
        L = np.asarray(boxsize, dtype=np.float64)
        far = np.zeros(len(i), dtype=bool)
        for k in range(2):
            c = np.ascontiguousarray(positions[:, k])
            far |= np.abs(np.take(c, i) - np.take(c, j)) > 0.5 * L[k]
        shifted = np.nonzero(far)[0]
        d = positions[i[shifted]] - positions[j[shifted]]
        shift = -L * np.round(d / L)
    return PairList(i, j, shift, shifted, radius)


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
        return bool(np.max(row_norm2(d), initial=0.0) > (0.5 * self.skin) ** 2)

    def build(self, positions: np.ndarray) -> PairList:
        self.pairs = find_pairs(positions, self.cutoff + self.skin, self.boxsize, self.exclude_from)
        self.x_build = positions.copy()
        self.builds += 1
        return self.pairs


class PairIndex:
    """Gather/scatter operators of a half pair list (i < j, sorted by i), shared by every stage.

    gather_i(v) = v[i], gather_j(v) = v[j]; sum_sym(w)_k = sum over pairs touching k of w (density-like);
    sum_antisym(g)_k = sum_{pairs (k, j)} g - sum_{pairs (i, k)} g (pair forces: action = -reaction).
    With `fast=True` (lists kept for many evaluations) the scatters are sparse +-1 matrix products built once
    per rebuild (about 2.5x faster than np.bincount pairs); otherwise np.bincount.
    """

    def __init__(self, i, j, n: int, fast: bool = False):
        self.i, self.j, self.n = i, j, n
        self.counts = np.bincount(i, minlength=n)
        self.sorted_i = bool(np.all(i[1:] >= i[:-1])) if len(i) > 1 else True
        self._Ds = self._Da = None
        if fast and len(i):
            from scipy.sparse import csr_matrix
            p = len(i)
            # CSR of the +-1 scatter matrices built directly, columns sorted in each row: row k holds the pairs
            # (i', k) with i' < k, then the pairs (k, j') (pairs sorted by (i, j); a stable sort of [j, i])
            rows = np.concatenate([j, i])
            # stable sort: NumPy radix-sorts 16-bit keys (2x faster here), the same order
            order = np.argsort(rows.astype(np.uint16) if n <= 65536 else rows, kind="stable")
            cols = np.concatenate([np.arange(p), np.arange(p)])[order]
            indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))])
            sign = np.concatenate([-np.ones(p), np.ones(p)])[order]
            self._Ds = csr_matrix((np.ones(2 * p), cols, indptr), shape=(n, p))
            self._Da = csr_matrix((sign, cols, indptr), shape=(n, p))

    def __len__(self):
        return len(self.i)

    def gather_i(self, v):
        return np.repeat(v, self.counts) if self.sorted_i else np.take(v, self.i)

    def gather_j(self, v):
        return np.take(v, self.j)

    def sum_sym(self, w):
        if self._Ds is not None:
            return self._Ds @ w
        return np.bincount(self.i, w, self.n) + np.bincount(self.j, w, self.n)

    def sum_antisym(self, g):
        if self._Da is not None:
            return self._Da @ g
        return np.bincount(self.i, g, self.n) - np.bincount(self.j, g, self.n)

    def sum_i(self, w):
        return np.bincount(self.i, w, self.n)

    def sum_j(self, w):
        return np.bincount(self.j, w, self.n)

    def subset(self, mask_or_index, fast: bool = False) -> "PairIndex":
        return PairIndex(self.i[mask_or_index], self.j[mask_or_index], self.n, fast)
