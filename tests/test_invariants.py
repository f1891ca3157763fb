"""Invariant checks (Simulation.check_invariants and the dt floor): each violation, provoked on a tiny scene,
stops the run with the step, the stage, the particle ids and the offending values; check_every switches
them (0: off)."""
import re

import numpy as np
import pytest

from refsph.scenes import builtin_scene
from refsph.simulation import InstabilityError, Simulation


def periodic(**kw):
    return builtin_scene("square-drop").replace(nx=24, box_x=2.4e-3, box_y=2.4e-3, lump_x=1.2e-3, lump_y=1.2e-3, **kw)


def walled(**kw):
    return builtin_scene("sessile").replace(nx=40, box_x=4e-3, box_y=2e-3, lump_x=1.6e-3, lump_y=0.8e-3, **kw)


def ids_in(msg):
    m = re.search(r"particle\(s\) \[([0-9, ]+)\]", msg)
    assert m, msg
    return [int(v) for v in m.group(1).split(",")]


def stepped(scene, n=2):
    sim = Simulation(scene)
    for _ in range(n):
        sim.step()
    return sim


def row_of(sim, pid):
    return int(np.nonzero(sim.fluid_props["ids"] == pid)[0][0])


def _nan_position(sim, r):
    sim.x[r, 1] = np.nan


def _inf_velocity(sim, r):
    sim.u[r, 0] = np.inf


def _nan_density(sim, r):
    sim.last_eval.density[r] = np.nan


def _inf_pressure(sim, r):
    sim.last_eval.pressure[r] = -np.inf


def _below_floor(sim, r):
    sim.x[r, 1] = sim.walls.fluid_region[2] - 0.7 * sim.dx


def _through_right_wall(sim, r):
    sim.x[r, 0] = sim.walls.fluid_region[1] + 2.0 * sim.dx


def _above_ceiling(sim, r):
    sim.x[r, 1] = sim.walls.fluid_region[3] + 0.6 * sim.dx


def _out_of_periodic_box(sim, r):
    sim.x[r, 0] = -4.0 * sim.h


def _mass_changed(sim, r):
    sim.fluid_props["mass"][r] *= 1.5


CASES = [  # (scene, injection, stage word, text in the message, offending value in the message)
    ("periodic", _nan_position, "integrator", "non-finite positions", "nan"),
    ("periodic", _inf_velocity, "integrator", "non-finite velocities", "inf"),
    ("periodic", _nan_density, "density", "non-finite density", "nan"),
    ("walled", _inf_pressure, "pressure", "non-finite pressure", "-inf"),
    ("walled", _below_floor, "integrator", "crossed a wall", None),
    ("walled", _through_right_wall, "integrator", "crossed a wall", None),
    ("walled", _above_ceiling, "integrator", "crossed a wall", None),
    ("periodic", _out_of_periodic_box, "integrator", "left the periodic box", None),
    ("walled", _mass_changed, "mass", "total fluid mass changed", None),
]


@pytest.mark.parametrize("scene, inject, stage, text, value", CASES, ids=[c[1].__name__[1:] for c in CASES])
def test_violation_names_step_stage_particles_and_values(scene, inject, stage, text, value):
    sim = stepped(periodic() if scene == "periodic" else walled())
    pid = int(sim.fluid_props["ids"][37])     # a particle away from row 0 (its id differs from its row)
    r = row_of(sim, pid)
    inject(sim, r)
    with pytest.raises(InstabilityError) as e:
        sim.check_invariants()
    msg = str(e.value)
    assert msg.startswith("step 2:") and e.value.step == 2
    assert text in msg and stage in msg and e.value.stage == stage
    assert ids_in(msg) == [pid] and list(e.value.particles) == [pid]
    if value is not None:
        assert value in msg
    if "wall" in text or "box" in text:
        assert repr(float(sim.x[r, 0]))[:6] in msg         # the offending position
    if "mass" in text:
        assert repr(float(sim.fluid_props["mass"][r]))[:6] in msg


def test_violation_stops_step_at_that_step():
    """Inside step(): a particle pushed through the floor is reported at the end of that step."""
    sim = stepped(walled(), 3)
    pid = int(sim.fluid_props["ids"][5])
    sim.x[row_of(sim, pid), 1] = -3.0 * sim.dx
    with pytest.raises(InstabilityError, match="step 4: fluid particle") as e:
        sim.step()
    assert pid in e.value.particles


def test_dt_floor_names_step_criterion_and_fastest_particle():
    sim = stepped(periodic(dt_floor=0.9))            # a dt below 0.9 x the first one stops the run
    pid = int(sim.fluid_props["ids"][100])
    sim.u[row_of(sim, pid)] = [30.0, 40.0]            # |u| = 50 m/s: finite, but the acoustic dt (Eq. 15) drops
    with pytest.raises(InstabilityError) as e:
        sim.step()
    msg = str(e.value)
    assert msg.startswith("step 2: time step collapsed") and "acoustic (Eq. 15)" in msg and "stage time step" in msg
    assert ids_in(msg)[0] == pid and "|u| = [50.0" in msg
    assert e.value.stage == "time step"
    # the default floor (1e-3 dt_0) lets the same state through
    ok = stepped(periodic())
    ok.u[row_of(ok, pid)] = [30.0, 40.0]
    ok.step()


def test_check_every_switches_the_checks():
    """check_every = 0: no checks at the end of a step; check_every = 3: only on steps 3, 6, ..."""
    off = stepped(walled(check_every=0), 1)
    off.x[7, 1] = -3.0 * off.dx
    off.step()                                        # not reported
    every3 = stepped(walled(check_every=3), 1)
    every3.x[7, 1] = -3.0 * every3.dx
    every3.step()                                     # step 2: not a check step
    with pytest.raises(InstabilityError, match="step 3: fluid particle"):
        every3.step()


def test_non_finite_velocity_is_caught_by_the_time_step_even_with_checks_off():
    """A non-finite velocity reaches Eq. 15: never a NaN time step, whatever check_every says."""
    sim = stepped(periodic(check_every=0), 1)
    pid = int(sim.fluid_props["ids"][11])
    sim.u[row_of(sim, pid), 1] = np.nan
    with pytest.raises(InstabilityError, match="non-finite velocities") as e:
        sim.step()
    assert list(e.value.particles) == [pid]


def test_clean_runs_pass_every_check():
    for sc in (periodic(perturbation=0.1), walled()):
        sim = stepped(sc, 10)
        sim.check_invariants()


def test_fast_finite_check_overflow_is_no_violation():
    """The finite checks sum each array first (one pass); a sum that overflows to inf from finite values
    falls through to the per-particle test, which finds nothing: no error."""
    sim = stepped(periodic())
    sim.u[:3] = 1e308                       # finite, but their sum overflows
    sim.check_invariants()
    sim.u[5, 1] = np.nan                    # and a real violation is still named
    with pytest.raises(InstabilityError, match="non-finite velocities"):
        sim.check_invariants()
