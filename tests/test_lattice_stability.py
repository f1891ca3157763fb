"""Linear stability of a uniform particle lattice at rest (deviation D12).

The stiffness matrix K = -da/dx of a periodic lattice at P = P_b is computed by finite differences; an
eigenvalue < 0 is a mode growing as exp(sqrt(-lambda) t).  With the Gaussian kernel at h = dx (the paper's
choice) the background pressure makes the lattice unstable (growth ~ sqrt(P_b/rho)/h); at h = 1.5 dx it is
stable."""
import numpy as np

from refsph.scene import Scene
from refsph.simulation import Simulation


def max_growth_rate(h_factor, **kw):
    base = dict(kind="square-drop", name="j", boundary="periodic", box_x=1.2e-3, box_y=1.2e-3, nx=12,
                lump_x=0.6e-3, lump_y=0.6e-3, gravity=0.0, sigma=0.0, mu_l=0.0, mu_g=0.0, rho_l=1.0)
    method = {"numerics.gamma_l": 1.4, "numerics.c_l": 141.42, "numerics.h_factor": h_factor}
    method.update(kw)
    sim = Simulation(Scene(**base).override(method))
    assert sim.h == h_factor * sim.dx
    x0, u0 = sim.x.copy(), np.zeros_like(sim.x)
    a0 = sim.evaluate(x0, u0).acceleration.ravel()
    eps = 1e-6 * sim.dx
    K = np.empty((a0.size, a0.size))
    for k in range(a0.size):
        x = x0.copy().ravel()
        x[k] += eps
        K[:, k] = (sim.evaluate(x.reshape(-1, 2), u0).acceleration.ravel() - a0) / eps
    lam = np.linalg.eigvals(-K).real.min()
    return np.sqrt(max(-lam, 0.0)), sim


def test_gas_lattice_unstable_at_h_equal_dx():
    rate, sim = max_growth_rate(1.0)
    assert rate > 1e4                     # per second: e-folds within 0.1 ms at 1000:1 gas density


def test_gas_lattice_stable_at_h_1p5_dx():
    rate, sim = max_growth_rate(1.5)
    scale = np.sqrt(sim.scene.p_b / sim.scene.rho_g) / sim.h     # the h = dx growth scale
    assert rate < 1e-3 * scale


def test_without_background_pressure_marginal():
    rate, sim = max_growth_rate(1.0, **{"numerics.background_pressure": 0.0})
    assert sim.scene.p_b == 0.0
    assert rate < 10.0
