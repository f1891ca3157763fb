"""Hu & Adams (2006) multiphase equations: summation density (Eq. 6), equation of state (Eq. 5), pressure
term (Eq. 7) and viscous term (Eq. 8), as pure functions over half pair lists (i < j).

Conventions: r_ij = r_i - r_j = (rx, ry); grad_i W_ij = F_ij r_ij (F from `refsph.kernel`, F < 0).
Pair-force functions return the per-pair vector g_ij (the force on i from j, in N/m in 2D); the force on j
is -g_ij, so scatter with `scatter_pair_forces` conserves momentum to round-off.
Paper typos corrected here: Eq. 2 has "+grad P", it is -grad P; Eqs. 2-3 call f^V, f^B, f^S "per unit
mass", they are per unit volume (Eq. 7 has rho du/dt on its left).
"""
from __future__ import annotations

import numpy as np


def scatter_pair_forces(pairs, gx, gy):
    """Per-particle force from antisymmetric pair forces: F_i = sum_j g_ij, F_j -= g_ij. Returns (n, 2)."""
    out = np.empty((pairs.n, 2))
    out[:, 0] = pairs.sum_antisym(gx)
    out[:, 1] = pairs.sum_antisym(gy)
    return out


def number_density(pairs, W, w_self):
    """sum_j W_ij over all neighbours (both phases and wall dummies), self term W(0) included."""
    return pairs.sum_sym(W) + w_self


def summation_density(mass, number_dens):
    """Eq. (6): rho_i = m_i sum_j W_ij.  The particle volume is V_i = m_i/rho_i = 1/sum_j W_ij."""
    return mass * number_dens


def reference_density(rho_nominal, dx, lattice_sum):
    """Reference density rho_0 of Eq. (5) for a phase: m sum W on the initial lattice = rho_nom dx^2 lattice_sum.

    Deviation D5: the paper takes rho_0 = the nominal density; the kernel's lattice sum (1.00027/dx^2 at
    h = dx) then puts a spurious pressure jump of B_l(s^7 - 1) - B_g(s^1.4 - 1), s = dx^2 sum W (about 14-20 Pa
    for water/air at c_l = 10 m/s, i.e. 20% of sigma/R at R = 1.1 mm) across a flat interface at rest.
    """
    return rho_nominal * dx * dx * lattice_sum


def equation_of_state(rho, rho0, c, gamma, p_b):
    """Eq. (5): P = (c^2 rho_0/gamma) ((rho/rho_0)^gamma - 1) + P_b, applied per phase (array arguments)."""
    return (c * c * rho0 / gamma) * ((rho / rho0) ** gamma - 1.0) + p_b


def tait_internal_energy(n, n0, B, gamma, p_b):
    """Internal energy per particle (J/m in 2D) of the Eq. (5) law in number-density form,
    P = B ((n/n0)^gamma - 1) + P_b:   u(n) = int P/n^2 dn = B n0^-gamma n^(gamma-1)/(gamma - 1) + (B - P_b)/n.

    du/dn = P/n^2, so Eq. (7) with V = 1/n is -grad of sum_k u(n_k): with the summation wall (D12) the
    inviscid system conserves kinetic + internal (+ gravitational) energy; `tests/test_energy.py` checks it.
    """
    return B * n0 ** (-gamma) * n ** (gamma - 1.0) / (gamma - 1.0) + (B - p_b) / n


def density_from_pressure(P, rho0, c, gamma, p_b):
    """Inverse of Eq. (5): rho = rho_0 (1 + gamma (P - P_b)/(c^2 rho_0))^(1/gamma)."""
    return rho0 * (1.0 + gamma * (P - p_b) / (c * c * rho0)) ** (1.0 / gamma)


def pressure_pair_coefficient(pairs, F, PV2, override=None):
    """Eq. (7) pair coefficient s_ij = (P_i V_i^2 + P_j V_j^2) F_ij; the pressure force on i is -s_ij r_ij.

    override = (pair indices, values): P_j V_j^2 as seen by i on those pairs (a dummy's per-phase pressure).
    """
    s = pairs.gather_j(PV2)
    if override is not None:
        s[override[0]] = override[1]
    s += pairs.gather_i(PV2)
    s *= F
    return s


def pressure_pair_forces(pairs, F, rx, ry, PV2):
    """Eq. (7) pressure term as pair forces: m_i du_i/dt = -sum_j (P_i V_i^2 + P_j V_j^2) grad_i W_ij.

    PV2 = P V^2 per particle (N m in 2D).  Returns g_ij = -(P_i V_i^2 + P_j V_j^2) F_ij r_ij (force on i).
    Eq. (7) is written per volume; multiplying by V_i removes its 1/V_i.
    """
    s = pressure_pair_coefficient(pairs, F, PV2)
    return -s * rx, -s * ry


def viscous_pair_coefficient(pairs, F, r2, mu_ij, V2, eta2):
    """Eq. (8) pair coefficient v_ij = mu_ij (V_i^2 + V_j^2) F_ij r^2/(r^2 + eta^2); force on i is v_ij u_ij."""
    v = pairs.gather_i(V2)
    v += pairs.gather_j(V2)
    v *= mu_ij
    v *= F
    t = r2 + eta2
    np.divide(r2, t, out=t)
    v *= t
    return v


def viscous_pair_forces(pairs, F, r2, mu_ij, V2, ux, uy, eta2):
    """Eq. (8) viscous term as pair forces:

        m_i du_i/dt|_visc = sum_j mu_ij (V_i^2 + V_j^2) (r_ij . grad_i W_ij)/(|r_ij|^2 + eta^2) u_ij

    with mu_ij = 2 mu_i mu_j/(mu_i + mu_j) (per pair, given), V2 = V^2, u_ij = (ux, uy) = u_i - u_j and
    r_ij . grad_i W_ij = F r^2 < 0, so the force on i opposes u_ij (diffusive).
    Deviation D6: eta^2 = 0.01 h^2 (Morris 1997); the paper prints (0.01 h)^2.  In Eq. (8) the paper's
    "v_i^2 + v_j^2" are the volumes V_i^2 + V_j^2.
    """
    v = viscous_pair_coefficient(pairs, F, r2, mu_ij, V2, eta2)
    return v * ux, v * uy


def pair_velocity_difference(pairs, u, override=None):
    """u_ij = u_i - u_j per pair for a (n, 2) velocity array; returns (ux, uy).

    override = (pair indices, (k, 2) values): u_j as seen by i on those pairs (a dummy's ghost velocity)."""
    ux, uy = np.ascontiguousarray(u[:, 0]), np.ascontiguousarray(u[:, 1])
    ujx, ujy = pairs.gather_j(ux), pairs.gather_j(uy)
    if override is not None:
        ujx[override[0]] = override[1][:, 0]
        ujy[override[0]] = override[1][:, 1]
    np.subtract(pairs.gather_i(ux), ujx, out=ujx)
    np.subtract(pairs.gather_i(uy), ujy, out=ujy)
    return ujx, ujy


def harmonic_mean_viscosity(mu_i, mu_j):
    """mu_ij = 2 mu_i mu_j/(mu_i + mu_j) (Eq. 8); 0 when both are 0."""
    s = mu_i + mu_j
    return np.divide(2.0 * mu_i * mu_j, s, out=np.zeros_like(s, dtype=np.float64), where=s > 0)


def accelerations(f_pair, mass, f_surface=None, rho=None, gravity=None):
    """Eq. (7) solved for du_i/dt: a_i = F_i/m_i + f^S_i/rho_i + g.

    f_pair (n, 2): pressure + viscous pair force per particle (N/m, per unit depth); f_surface (n, 2): surface
    tension (+ adjusting) force per volume (N/m^3, deviation D2) or None; gravity (2,) m/s^2 or None.
    """
    acc = f_pair / mass[:, None]
    if f_surface is not None:
        acc += f_surface / rho[:, None]
    if gravity is not None:
        acc += gravity
    return acc
