import numpy as np
from hypothesis import given, settings, strategies as hs
from scipy.integrate import quad

from refsph.kernel import kernel, kernel_gradient_factor, kernel_pair_values, lattice_kernel_sum


def test_kernel_integrates_to_one():
    h = 1e-4
    val, _ = quad(lambda r: kernel(r, h) * 2 * np.pi * r, 0, 3 * h, epsabs=0, epsrel=1e-13)
    assert abs(val - 1.0) < 1e-10


def test_kernel_vanishes_at_and_beyond_cutoff():
    h = 2.0
    assert abs(kernel(3 * h, h)) < 1e-15
    assert kernel(3.01 * h, h) == 0.0 and kernel_gradient_factor(3.01 * h, h) == 0.0
    # pairs at exactly 3h are dropped whatever the round-off (lattice symmetry)
    for d in (3 * h * (1 - 1e-15), 3 * h, 3 * h * (1 + 1e-15)):
        assert kernel_gradient_factor(d, h) == 0.0


def test_lattice_sum_close_to_one():
    dx = 1e-4
    s = lattice_kernel_sum(dx, dx) * dx * dx
    assert abs(s - 1.0) < 5e-4          # 1.00027 at h = dx with the D3 kernel (1.00018 with the paper's)
    assert s != 1.0


def test_gradient_factor_is_derivative():
    h = 1.3
    d = np.linspace(0.05, 2.95, 50) * h
    eps = 1e-6 * h
    dWdr = (kernel(d + eps, h) - kernel(d - eps, h)) / (2 * eps)
    assert np.allclose(kernel_gradient_factor(d, h) * d, dWdr, rtol=1e-6, atol=1e-12)


def test_pair_values_match_scalar_functions():
    h = 1e-4
    d = np.linspace(0, 3.4, 200) * h
    W, F = kernel_pair_values(d * d, h)
    assert np.allclose(W, kernel(d, h), rtol=1e-12, atol=0)
    assert np.allclose(F, kernel_gradient_factor(d, h), rtol=1e-12, atol=0)


@settings(max_examples=50, deadline=None)
@given(hs.floats(-3, 3), hs.floats(-3, 3), hs.floats(-3, 3), hs.floats(-3, 3))
def test_gradient_antisymmetric(xi, yi, xj, yj):
    """grad_i W_ij = -grad_j W_ij, each taken by central differences of W(|r_i - r_j|) with respect to that
    particle's own position, and the solver's form F(d) r_ij equals the first of them."""
    h = 1.0
    ri, rj = np.array([xi, yi]), np.array([xj, yj])
    eps = 1e-6

    def num_grad(move_i):
        g = np.zeros(2)
        for k in range(2):
            e = np.zeros(2)
            e[k] = eps
            a, b = (ri + e, rj) if move_i else (ri, rj + e)
            c, d = (ri - e, rj) if move_i else (ri, rj - e)
            g[k] = (kernel(np.hypot(*(a - b)), h) - kernel(np.hypot(*(c - d)), h)) / (2 * eps)
        return g

    gi, gj = num_grad(True), num_grad(False)
    assert np.allclose(gi, -gj, rtol=0, atol=1e-8)
    rij = ri - rj
    d = np.hypot(*rij)
    assert np.allclose(kernel_gradient_factor(d, h) * rij, gi, rtol=0, atol=1e-7)
    # points from i towards j (W decreases with distance)
    if 1e-3 < d < 2.999 * h:
        assert np.dot(gi, rij) < 0
