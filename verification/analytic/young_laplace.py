"""The reference drop shapes live in `refsph.analytic` (the solver's own measurements use them); this name is
kept so that verification scripts can import them from here."""
import sys

from refsph import analytic as _analytic

sys.modules[__name__] = _analytic
