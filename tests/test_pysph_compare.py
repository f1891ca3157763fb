"""verification/pysph/compare.py: the refsph scene is PySPH's square droplet, and the Laplace error measure."""
import math

import numpy as np

from refsph import LIQUID
from refsph.scenes import build
import pytest

from refsph.simulation import Simulation
from verification.pysph.compare import (DX, EXPECTED, HDX, R, accuracy_refsph, laplace_error, refsph_scene,
                                        window_summary)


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


def test_window_summary_takes_the_samples_inside_the_window_only():
    t = np.array([0.30, 0.39, 0.40, 0.45, 0.50])
    e = np.array([9.0, 9.0, -0.02, 0.04, 0.01])
    w = window_summary(t, e, 0.5, 0.1)
    assert w["window_samples"] == 3 and math.isclose(w["window_mean_error"], 0.01, rel_tol=1e-12)
    assert w["window_min_error"] == -0.02 and w["window_max_error"] == 0.04
    with pytest.raises(RuntimeError, match="no sample"):
        window_summary(t[:2], e[:2], 0.5, 0.1)


def test_refsph_accuracy_pass_reads_the_final_state_like_the_end_of_a_run():
    """The window's last sample is the Laplace error of the state at t_end, with the liquid taken from that
    state (the particles are re-sorted at pair-list rebuilds: a phase mask kept from the start would be wrong)."""
    r = accuracy_refsph(0.012, 0.006, 0.002)
    sim = Simulation(refsph_scene())
    while sim.time < 0.012 - 1e-12:
        sim.step()
    assert sim.verlet.builds > 1                                   # the run re-sorted its particles
    nf = sim.nf
    ref = laplace_error(sim.x[:nf], sim.last_eval.pressure[:nf], sim.fluid_props["phase"] == LIQUID, HDX * DX)
    assert r["sample_times"][-1] == sim.time and r["sample_errors"][-1] == ref["laplace_error"]
    assert 3 <= r["window_samples"] <= 5 and r["sample_times"][0] >= 0.006 - 1e-12
