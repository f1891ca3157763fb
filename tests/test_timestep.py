import math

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
    (CFL_c h/c = dt_s), and is kept within [c_l, equal B]; without surface tension it is equal B."""
    args = dict(c_l=10.0, rho_l=1000.0, rho_g=1.0, gamma_l=7.0, gamma_g=1.4, sigma=0.072, cfl_c=1.0, cfl_s=0.5)
    c_eq = 10.0 * math.sqrt(1000.0 * 1.4 / 7.0)
    assert ts.gas_sound_speed("equal-B", h=3e-4, **args) == c_eq
    for h in (1.5e-4, 3e-4, 6e-4):
        c = ts.gas_sound_speed("capillary", h=h, **args)
        assert 10.0 < c < c_eq
        assert math.isclose(ts.acoustic_time_step(h, c, 0.0, 1.0), ts.capillary_time_step(h, 1.0, 0.072, 0.5),
                            rel_tol=1e-12)
    assert ts.gas_sound_speed("capillary", h=1e-6, **args) == c_eq            # fine h: Eq. 16's speed above equal B
    assert ts.gas_sound_speed("capillary", h=10.0, **args) == 10.0            # coarse h: not slower than the liquid
    assert ts.gas_sound_speed("capillary", h=3e-4, **dict(args, sigma=0.0)) == c_eq
    c1 = ts.gas_sound_speed("capillary", h=3e-4, **args)
    assert math.isclose(ts.gas_sound_speed("capillary", h=3e-4, **dict(args, cfl_c=1.5)), 1.5 * c1, rel_tol=1e-12)
