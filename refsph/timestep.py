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


GAS_STIFFNESS_FLOOR = 0.3       # D37: B_g >= 0.3 B_l (see gas_sound_speed)


def gas_sound_speed(rule, c_l, rho_l, rho_g, gamma_l, gamma_g, h, sigma, cfl_c=1.0, cfl_s=0.5):
    """The gas's artificial sound speed when the scene gives none (method notes, section 8).

    'equal-B': c_eq = c_l (rho_l gamma_g / (rho_g gamma_l))^(1/2), the gas's Tait stiffness B = rho c^2/gamma equal
    to the liquid's.  'capillary' (deviation D37): the speed at which the acoustic step of Eq. 15 equals the
    capillary step of Eq. 16, c = CFL_c h / dt_s, kept within [c_l, c_eq] (and above the floor below): a faster
    gas shortens the step below what Eq. 16 allows anyway, a slower one gains no step and is only more
    compressible.  At 1000:1 water/air with h = 1.5 dx: 78 m/s at dx = 0.2 mm, 110 at 0.1 mm, 141 (= c_eq) at
    0.05 mm.  Without surface tension (dt_s infinite) it is c_eq.  It is never below
    sqrt(GAS_STIFFNESS_FLOOR) c_eq (the gas's Tait stiffness rho_g c^2/gamma_g at least 0.3 of the liquid's), so
    that at CFL_c = 1 the step stays below about 1.83 h/c_eq (larger CFL factors scale it; x1.25 is unstable):
    the light gas next to the liquid is pushed by the liquid's stiffness, and a step beyond about 2 h/c_eq blows
    up at the start whatever the gas's own speed (measured on the Fig. 9 drop at 50x25: c_eq dt/h = 2.18
    unstable within 15-33 steps at c_l = 12 and 20 m/s, 2.0 stable with a kinetic-energy peak 6 times the
    default's, 1.7-1.9 quiet; the default, 1.82 at c_l = 10, is above the floor and unchanged)."""
    c_eq = c_l * math.sqrt(rho_l * gamma_g / (rho_g * gamma_l))
    if rule == "equal-B":
        return c_eq
    if rule != "capillary":
        raise ValueError(f"c_g_rule = {rule!r}: allowed 'equal-B', 'capillary'")
    if not sigma > 0:
        return c_eq
    c_cap = cfl_c / cfl_s * math.sqrt(2.0 * math.pi * sigma / (min(rho_l, rho_g) * h))    # = CFL_c h / dt_s
    return min(c_eq, max(c_l, c_cap, math.sqrt(GAS_STIFFNESS_FLOOR) * c_eq))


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
