"""Energy conservation of the inviscid scheme with walls (deviation D12).

Eq. (7) with V = 1/n is minus the gradient of sum_k u(n_k) (`tait_internal_energy`); with the dummies as fixed
particles with their own Tait law (the 'summation' wall) the semi-discrete system conserves
kinetic + internal + gravitational energy, so the kick-drift-kick drift is the integrator's O(dt^2) error:
halving dt must cut it about four-fold.
"""
import numpy as np
import pytest

from refsph.fluid import equation_of_state, tait_internal_energy
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation


def _scene(**kw):
    base = dict(boundary="box", nx=16, box_x=1.6e-3, box_y=1.6e-3, lump_x=0.8e-3, lump_y=0.8e-3, sigma=0.0,
                mu_l=0.0, mu_g=0.0, rho_g=100.0, gravity=0.0, perturbation=0.1, seed=3, check_every=0)
    method = {"numerics.h_factor": 1.0, "wall.layers": 3}          # h = dx, three dummy layers
    method.update({k: kw.pop(k) for k in list(kw) if "." in k or k == "wall"})
    base.update(kw)
    return builtin_scene("square-drop").replace(**base).override(method)


def _drift(scene, t_end):
    sim = Simulation(scene)
    e0 = sim.energy()
    peak_ke, worst = 0.0, 0.0
    while sim.time < t_end:
        sim.step()
        e = sim.energy()
        peak_ke = max(peak_ke, e["kinetic"])
        worst = max(worst, abs(e["total"] - e0["total"]))
    return worst, peak_ke


def test_internal_energy_derivative_is_p_over_n2():
    n0, B, g, pb = 1.0e8, 1.4e4, 7.0, 1.4e3
    n = np.linspace(0.9, 1.1, 7) * n0
    d = 1e-6 * n0
    dudn = (tait_internal_energy(n + d, n0, B, g, pb) - tait_internal_energy(n - d, n0, B, g, pb)) / (2 * d)
    c = np.sqrt(B * g / n0)                     # Eq. 5 with rho0 = n0, c^2 rho0/gamma = B
    P = equation_of_state(n, n0, c, g, pb)
    np.testing.assert_allclose(dudn, P / n ** 2, rtol=1e-7)


def _half(s):
    n = s.numerics
    return s.override({"numerics.cfl_c": 0.5 * n.cfl_c, "numerics.cfl_s": 0.5 * n.cfl_s,
                       "numerics.cfl_mu": 0.5 * n.cfl_mu})


@pytest.mark.parametrize("gravity", [0.0, 9.81])
def test_summation_wall_conserves_energy_second_order(gravity):
    s1 = _scene(gravity=gravity)
    d1, ke = _drift(s1, 2.0e-4)
    d2, _ = _drift(_half(s1), 2.0e-4)
    assert ke > 0
    assert d1 < 0.3 * ke, (d1, ke)             # CFL 1 with a 10% lattice perturbation: the integrator's error
    assert 3.0 < d1 / d2 < 5.5, (d1, d2)       # falls as dt^2: no semi-discrete source of energy


def test_adami_wall_drift_does_not_converge():
    """The measured reason for D12: with the extrapolated wall pressure the energy error stays when dt is halved
    (a semi-discrete energy source), and it exceeds the summation wall's."""
    s1 = _scene(wall="adami")
    assert s1.method.wall.kind == "adami" and _scene().method.wall.kind == "summation"
    d1, ke = _drift(s1, 2.0e-4)
    d2, _ = _drift(_half(s1), 2.0e-4)
    ds, _ = _drift(_half(_scene()), 2.0e-4)
    assert d2 > 0.7 * d1, (d1, d2)
    assert d2 > 5 * ds, (d2, ds)
