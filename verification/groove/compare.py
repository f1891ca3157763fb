"""Groove case: compare the rows that `verification.groove.report --json FILE` wrote with the committed reference
(contact-point errors in dx, angles of the measured-angle reading, profile RMS, centring, liquid area).

    python -m verification.groove.compare [logs/verification/groove/result.json]

Exits 1 beyond the tolerance (see verification/reference.py).
"""
import sys

from verification import reference


def main(argv=None) -> int:
    return reference.main("groove", argv, default="logs/verification/groove/result.json", doc=__doc__)


if __name__ == "__main__":
    sys.exit(main())
