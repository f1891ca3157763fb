"""A run that creates kinetic energy beyond what its initial state can release ends unstable (refsph.rest)."""
import numpy as np
import pytest

from refsph.rest import check_energy, releasable_energy
from refsph.scenes import builtin_scene
from refsph.simulation import InstabilityError, Simulation


def small():
    return builtin_scene("sessile", "paper").replace(box_x=4e-3, box_y=2e-3, nx=20, lump_x=1.6e-3, lump_y=0.8e-3,
                                                     mu_l=0.1)


def test_budget_is_the_surface_gravity_and_kinetic_energy_bound():
    sim = Simulation(small())
    s = sim.scene
    b = releasable_energy(sim, margin=1.0)
    L = 2 * s.lump_y + s.lump_x                      # the lump's free sides (the floor side is wetted)
    assert s.sigma * L <= b <= s.sigma * (L + 4 * sim.dx) + 1e-3 * s.sigma * L + \
        float((sim.fluid_props["mass"] * s.gravity * sim.x[:, 1]).sum())
    assert releasable_energy(sim, margin=2.0) == pytest.approx(2 * b, rel=1e-12)


def test_a_relaxing_drop_stays_within_it_and_injected_energy_is_caught():
    sim = Simulation(small())
    budget = releasable_energy(sim)
    for _ in range(100):
        sim.step()
        check_energy(sim, budget)                     # a relaxing drop releases less than the bound
    sim.u *= np.sqrt(2.0 * budget / max(sum(sim.kinetic_energy().values()), 1e-300))
    with pytest.raises(InstabilityError, match="exceeds what the initial state can release"):
        check_energy(sim, budget)
