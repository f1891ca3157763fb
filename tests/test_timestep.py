import math

import pytest

from refsph.scene import Scene
from refsph.simulation import Simulation
from refsph import timestep as ts


def test_criteria_hand_values():
    h = 1e-4
    assert math.isclose(ts.acoustic_time_step(h, 141.42, 0.3, 1.0), 1e-4 / 141.72)
    assert math.isclose(ts.capillary_time_step(h, 1.0, 0.072, 0.5), 0.5 * math.sqrt(1e-12 / (2 * math.pi * 0.072)))
    assert math.isclose(ts.viscous_time_step(h, 1.0 / 1e-4, 0.125), 0.125 * 1e4 * 1e-8)
    assert ts.capillary_time_step(h, 1.0, 0.0) == math.inf


def test_select_reports_limiting_criterion():
    c = ts.time_step_criteria(1e-4, 141.4, 0.0, 1.0, 0.072, 1e4, 1.0, 0.5, 0.125)
    dt, name = ts.select_time_step(c)
    assert name == ts.ACOUSTIC and dt == c[ts.ACOUSTIC]
    c = ts.time_step_criteria(1e-4, 10.0, 0.0, 1.0, 0.072, 1e4, 1.0, 0.5, 0.125)
    assert ts.select_time_step(c)[1] == ts.CAPILLARY


def test_simulation_uses_gas_density_in_eq16():
    sim = Simulation(Scene(kind="square-drop", boundary="periodic", box_x=4e-3, box_y=4e-3, nx=40, lump_x=2e-3,
                           lump_y=2e-3, gravity=0.0).override({"numerics.h_factor": 1.0, "numerics.c_g_rule": "equal-B"}))
    assert sim.h == 1e-4
    dt, name, crit = sim.time_step()
    assert math.isclose(crit[ts.CAPILLARY], 0.5 * math.sqrt(1.0 * 1e-12 / (2 * math.pi * 0.072)))
    assert math.isclose(crit[ts.VISCOUS], 0.125 * (1.0 / 1e-4) * 1e-8)      # gas rho/mu is the smaller
    assert math.isclose(crit[ts.ACOUSTIC], 1e-4 / (10 * math.sqrt(1000 * 1.4 / 7)))
    assert dt == min(crit.values())


def test_gas_sound_speed_rules_d37():
    """'equal-B' is c_l (rho_l gamma_g/(rho_g gamma_l))^(1/2); 'capillary' makes Eq. 15's step equal Eq. 16's
    (CFL_c h/c = dt_s), and is kept within [max(c_l, sqrt(0.3) equal B), equal B] (the gas's Tait stiffness at
    least 0.3 of the liquid's); without surface tension it is equal B."""
    args = dict(c_l=10.0, rho_l=1000.0, rho_g=1.0, gamma_l=7.0, gamma_g=1.4, sigma=0.072, cfl_c=1.0, cfl_s=0.5)
    c_eq = 10.0 * math.sqrt(1000.0 * 1.4 / 7.0)
    floor = math.sqrt(0.3) * c_eq
    assert ts.gas_sound_speed("equal-B", h=3e-4, **args) == c_eq
    for h in (1.5e-4, 2.9e-4):
        c = ts.gas_sound_speed("capillary", h=h, **args)
        assert floor < c < c_eq
        assert math.isclose(ts.acoustic_time_step(h, c, 0.0, 1.0), ts.capillary_time_step(h, 1.0, 0.072, 0.5),
                            rel_tol=1e-12)
    assert ts.gas_sound_speed("capillary", h=1e-6, **args) == c_eq            # fine h: Eq. 16's speed above equal B
    for h in (6e-4, 10.0):                                                    # coarse h: the stiffness floor
        c = ts.gas_sound_speed("capillary", h=h, **args)
        assert c == floor and math.isclose(1.0 * c * c / 1.4, 0.3 * 1000.0 * 10.0 ** 2 / 7.0, rel_tol=1e-12)
    assert ts.gas_sound_speed("capillary", h=10.0, **dict(args, rho_g=1000.0, gamma_g=7.0)) == 10.0   # c_eq = c_l
    assert ts.gas_sound_speed("capillary", h=3e-4, **dict(args, sigma=0.0)) == c_eq
    c1 = ts.gas_sound_speed("capillary", h=3e-4, **args)
    assert math.isclose(ts.gas_sound_speed("capillary", h=3e-4, **dict(args, cfl_c=1.5)), 1.5 * c1, rel_tol=1e-12)


@pytest.mark.parametrize("c_l", [12.0, 20.0])
def test_a_stiffer_liquid_stays_stable_with_the_capillary_gas_speed_d37(c_l):
    """D37's gas is never softer than 0.3 of the liquid's Tait stiffness: without that floor the Fig. 9 drop at
    50x25 with c_l = 12 or 20 m/s (B_l/B_g = 4.7 and 19) blew up within 10-33 steps (gas at 70-160 m/s); with it
    the kinetic energy stays a small fraction of the energy the initial state can release."""
    from refsph.rest import releasable_energy
    from refsph.scene import apply_overrides
    from refsph.scenes import builtin_scene
    from refsph.simulation import Simulation
    s = apply_overrides(builtin_scene("fig9"), [f"numerics.c_l={c_l}"])
    c_eq = c_l * math.sqrt(s.rho_l * s.method.numerics.gamma_g / (s.rho_g * s.method.numerics.gamma_l))
    assert s.c_gas >= math.sqrt(0.3) * c_eq * (1 - 1e-12)
    sim = Simulation(s)
    budget = releasable_energy(sim)
    peak = 0.0
    for _ in range(40):
        sim.step()
        ke = sim.kinetic_energy()
        peak = max(peak, ke["liquid"] + ke["gas"])
    assert peak < 0.05 * budget
