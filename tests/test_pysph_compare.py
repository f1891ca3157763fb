"""verification/pysph/compare.py: the refsph scene is PySPH's square droplet, and the Laplace error measure."""
import math

import numpy as np

from refsph import LIQUID
from refsph.scenes import build
from verification.pysph.compare import DX, EXPECTED, HDX, R, laplace_error, refsph_scene


def test_scene_is_pysphs_square_droplet():
    s = refsph_scene()
    assert s.dx == DX and s.nx == s.ny == 80 and s.h == HDX * DX and s.boundary == "periodic"
    assert s.method.contact is None and s.gravity == 0 and s.rho_l == s.rho_g == 1 and s.mu_l == s.mu_g == 0.2
    assert s.c_gas == s.c_l == 20 and s.p_b == 400.0              # PySPH's p0 = c0^2 rho0 with gamma = 1
    x, phase, walls = build(s)
    liq = phase == LIQUID
    # PySPH colours the lattice points with 0.35 < x, y < 0.65
    ref = (x[:, 0] > 0.35) & (x[:, 0] < 0.65) & (x[:, 1] > 0.35) & (x[:, 1] < 0.65)
    assert walls is None and liq.sum() == 576 and np.array_equal(liq, ref)


def test_laplace_error_of_a_step_pressure_field():
    g = (np.arange(80) + 0.5) * DX
    x = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    c = np.array([0.9, 0.5])                                       # a drop across the periodic edge
    d = x - c
    d -= np.round(d)
    r = np.hypot(d[:, 0], d[:, 1])
    liquid = r < R
    p = np.where(liquid, 400 + 1.1 * EXPECTED, 400.0)
    res = laplace_error(x, p, liquid, HDX * DX)
    assert math.isclose(res["laplace_error"], 0.1, rel_tol=1e-9)
    h = HDX * DX
    assert res["n_inner"] == (r < R - 3 * h).sum() and res["n_outer"] == (r > R + 3 * h).sum()
