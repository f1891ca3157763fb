"""Both cores inside one run: per-pair work split into contiguous blocks on a thread pool.

The run's `threads` setting (not a physics field: `refsph run --threads N`) splits the pair arrays [0, P)
into N contiguous blocks with fixed boundaries a_k = k P // N.  Each block's per-pair arithmetic (pair
geometry, kernel values, the pair-force coefficients of Eqs. 7-8) runs as one task; NumPy releases the GIL
inside its array loops, so the blocks run on both cores.  Every per-pair value is computed by the same
elementwise operations whatever the split, so the results are bit-identical for every N (the scatters to
the particles stay serial: scipy's sparse products hold the GIL).
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np


class PairBlocks:
    """A fixed split of the pair range over `threads` threads (block 0 runs on the calling thread)."""

    def __init__(self, threads: int = 1):
        threads = int(threads)
        if threads < 1:
            raise ValueError(f"threads = {threads}: must be >= 1")
        self.threads = threads
        self._pool = ThreadPoolExecutor(threads - 1, thread_name_prefix="refsph-pairs") if threads > 1 else None

    def bounds(self, p: int) -> list[tuple[int, int]]:
        """The blocks [a_k, a_{k+1}) of range(p), a_k = k p // N (fixed by p and N)."""
        a = [k * p // self.threads for k in range(self.threads + 1)]
        return list(zip(a[:-1], a[1:]))

    def map(self, fn, p: int, n_out: int):
        """Per-pair float64 results of fn over the pairs [0, p): fn(a, b) returns n_out 1D arrays of length
        b - a (the pairs [a, b)); returns n_out arrays of length p.  One thread: fn(0, p) itself, nothing
        copied.  More: each block's results are copied into the full arrays by the block's own task."""
        if self._pool is None or p < 2 * self.threads:
            return fn(0, p)
        outs = [np.empty(p) for _ in range(n_out)]

        def task(a, b):
            for o, r in zip(outs, fn(a, b)):
                o[a:b] = r

        blocks = self.bounds(p)
        futures = [self._pool.submit(task, a, b) for a, b in blocks[1:]]
        task(*blocks[0])
        for f in futures:                     # fixed order; re-raises a block's exception
            f.result()
        return outs

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None


def default_threads() -> int:
    """The CPU count available to this process (the `--threads` default when asked for 'auto')."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1
