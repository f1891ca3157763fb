"""Process-level performance settings.

NumPy allocates a fresh buffer for every temporary; glibc serves buffers above its mmap threshold (128 kB
by default, about 16k float64) with mmap and returns them on free, so every pair-length temporary is
page-faulted in anew (measured: 35-40% of a force evaluation at 100k pairs).  Raising the mmap and trim
thresholds keeps such buffers in the heap and reuses them.  Set REFSPH_NO_MALLOPT=1 to leave malloc alone.
"""
from __future__ import annotations

import ctypes
import os
import sys

_done = False


def tune_malloc() -> bool:
    global _done
    if _done or os.environ.get("REFSPH_NO_MALLOPT") or not sys.platform.startswith("linux"):
        return _done
    try:
        libc = ctypes.CDLL("libc.so.6")
        M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
        ok = libc.mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024) and libc.mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024)
        _done = bool(ok)
    except (OSError, AttributeError):
        _done = False
    return _done
