"""Time-step criteria, paper Eqs. (15)-(17), returned separately so a run reports which one limits."""
from __future__ import annotations

import math

ACOUSTIC, CAPILLARY, VISCOUS = "acoustic (Eq. 15)", "surface tension (Eq. 16)", "viscous (Eq. 17)"


def acoustic_time_step(h, c_max, u_max, cfl_c=1.0):
    """Eq. (15): dt_c = CFL_c h/(c + u_max), with c the largest sound speed of the phases."""
    return cfl_c * h / (c_max + u_max)


def capillary_time_step(h, rho_min, sigma, cfl_s=0.5):
    """Eq. (16): dt_s = CFL_s (rho h^3/(2 pi beta))^(1/2), beta = sigma, rho = the smallest (gas) density.

    The gas density is required: a step from the mean density was measured unstable (method notes 11).
    Returns inf without surface tension.
    """
    if sigma <= 0:
        return math.inf
    return cfl_s * math.sqrt(rho_min * h ** 3 / (2.0 * math.pi * sigma))


def viscous_time_step(h, rho_over_mu_min, cfl_mu=0.125):
    """Eq. (17): dt_mu = CFL_mu rho h^2/mu, with the smallest rho/mu of the phases (inf if inviscid)."""
    return cfl_mu * rho_over_mu_min * h * h


def time_step_criteria(h, c_max, u_max, rho_min, sigma, rho_over_mu_min, cfl_c, cfl_s, cfl_mu) -> dict:
    """All three criteria {name: dt}."""
    return {ACOUSTIC: acoustic_time_step(h, c_max, u_max, cfl_c),
            CAPILLARY: capillary_time_step(h, rho_min, sigma, cfl_s),
            VISCOUS: viscous_time_step(h, rho_over_mu_min, cfl_mu)}


def select_time_step(criteria: dict):
    """dt = min(dt_c, dt_s, dt_mu) and the name of the limiting criterion."""
    name = min(criteria, key=criteria.get)
    return criteria[name], name
