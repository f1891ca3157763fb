"""Sessile case: compare the shape rows that `verification.sessile.shape --json FILE` wrote with the committed
reference (RMS distance to the Young-Laplace drop, height and width errors in dx, liquid area).

    python -m verification.sessile.compare [logs/verification/shape/result.json]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
import sys

from verification import reference


def main(argv=None) -> int:
    return reference.main("sessile", argv, default="logs/verification/shape/result.json", doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
