"""The at-rest rule (refsph.rest): offline on a history and online during a run (scene field stop_at_rest)."""
import json
from types import SimpleNamespace

import numpy as np
import pytest

from refsph.rest import RestMonitor, equilibrium_time


class FakeSim:
    """time, kinetic_energy() and contacts, as the monitor reads them from a Simulation."""

    def __init__(self):
        self.time, self.e, self.contacts = 0.0, 0.0, []

    def kinetic_energy(self):
        return {"liquid": self.e, "gas": 0.0}

    def set(self, t, e, xs):
        self.time, self.e = t, e
        self.contacts = [SimpleNamespace(drop=0, side=s, p_wall=np.array([x, 0.0])) for s, x in zip((-1, 1), xs)]


def drive(ke, xl, dt=1e-5, window=1e-3, tol=0.5e-4):
    """Feed the monitor a history sampled every dt; the time it reports first, or None."""
    m, s = RestMonitor(window, 1e-3, tol), FakeSim()
    for k in range(len(ke)):
        s.set(k * dt, ke[k], (xl[k], 3e-3 - xl[k]))
        r = m.update(s)
        if r is not None:
            return r, k * dt
    return None


def test_monitor_stops_one_window_after_the_energy_has_decayed_and_the_line_stopped():
    t = np.arange(1000) * 1e-5
    ke = 1e-5 * np.exp(-t / 5e-4) * (t > 2e-5) + 1e-12          # peak at 3e-5 s, below 1e-3 of it after 3.5 ms
    x = 1e-3 + 1e-4 * np.exp(-t / 3e-4)
    got = drive(ke, x)
    assert got is not None
    start, now = got
    assert now - start == pytest.approx(1e-3, abs=3e-5)            # the window
    assert 5e-4 * np.log(1e3) - 1e-4 < start < 5e-4 * np.log(1e3) + 3e-4
    # agrees with the offline rule on the same history (same window, same tolerance)
    tq = equilibrium_time(t, ke, (x, 3e-3 - x), (0.5e-4, 0.5e-4), window=1e-3)
    assert abs(tq - start) < 1e-4


def test_monitor_never_stops_a_creeping_contact_line_or_a_moving_drop():
    t = np.arange(1000) * 1e-5
    ke = 1e-5 * np.exp(-t / 5e-4) + 1e-12
    assert drive(ke, 1e-3 + 0.1 * t) is None                      # 1 dx per ms: creeping
    assert drive(1e-5 * (1 + np.sin(t / 1e-4) ** 2), np.full(1000, 1e-3)) is None   # energy never decays


def test_monitor_needs_the_same_contact_points_through_the_window():
    m, s = RestMonitor(1e-3, 1e-3, 1e-4), FakeSim()
    for k in range(300):
        s.set(k * 1e-5, 0.0, (1e-3, 2e-3))
        if k % 7 == 0:
            s.contacts = s.contacts[:1]                           # a contact point comes and goes
        assert m.update(s) is None


def test_run_with_stop_at_rest_stops_early_and_reports_it(tmp_path, monkeypatch):
    """The plumbing in refsph.run (the rule itself is tested above): a monitor that reports rest at step 5
    stops the run there, with the reason, t_rest in summary.json, status completed and a final checkpoint."""
    import refsph.rest
    from refsph.run import run
    from refsph.scenes import builtin_scene
    monkeypatch.setattr(refsph.rest.RestMonitor, "update",
                        lambda self, sim: sim.time - self.window if sim.step_count >= 5 else None)
    sc = builtin_scene("square-drop").replace(nx=12, box_x=1.2e-3, box_y=1.2e-3, lump_x=0.6e-3, lump_y=0.6e-3,
                                              stop_at_rest=True, rest_window=2e-6, t_end=1e-3)
    s = run(sc, tmp_path, record=False, progress=False)
    assert s["status"] == "completed" and "at rest" in s["reason"] and s["steps"] == 5
    assert s["t_rest"] == pytest.approx(s["sim_time"] - 2e-6)
    assert json.loads((tmp_path / "summary.json").read_text())["t_rest"] == s["t_rest"]
    assert (tmp_path / "checkpoint.npz").exists()
    s2 = run(sc.replace(stop_at_rest=False), tmp_path / "b", steps=8, record=False, progress=False)
    assert "t_rest" not in s2 and s2["steps"] == 8


def test_a_lattice_whose_energy_grows_from_round_off_is_not_at_rest(tmp_path):
    """The energy rule is relative to the peak: a uniform lattice whose kinetic energy only fluctuates at
    round-off level (1e-32 J/m here, without decaying) never counts as at rest."""
    from refsph.run import run
    from refsph.scenes import builtin_scene
    sc = builtin_scene("square-drop").replace(nx=12, box_x=1.2e-3, box_y=1.2e-3, lump_x=0.6e-3, lump_y=0.6e-3,
                                              sigma=0.0, rho_g=1000.0, stop_at_rest=True, rest_window=2e-5,
                                              t_end=2e-4)
    s = run(sc, tmp_path, record=False, progress=False)
    assert s["reason"] == "reached t_end" and s["t_rest"] is None


class AngleSim(FakeSim):
    """A FakeSim whose drop has a Young angle theta(t); counts the fits."""

    def __init__(self, theta):
        super().__init__()
        self.theta, self.fits = theta, 0

    def young(self, sim):
        self.fits += 1
        return self.theta(sim.time)


def drive_angle(theta, dt=1e-5, window=1e-3, tol=0.3, n=1000, ke=None):
    s = AngleSim(theta)
    m = RestMonitor(window, 1e-3, 0.5e-4, s.young, tol)
    for k in range(n):
        s.set(k * dt, (1e-5 if k == 0 else 1e-12) if ke is None else ke[k], (1e-3, 2e-3))   # peak at t = 0
        r = m.update(s)
        if r is not None:
            return r, k * dt, s.fits
    return None, None, s.fits


def test_the_young_angle_must_have_stopped_too():
    """Still contact points and no kinetic energy are not rest while the drop's angle drifts (a pinned line
    that creeps); a steady angle is, one window after the other conditions first held."""
    start, now, _ = drive_angle(lambda t: 60.0 + 1e3 * t)         # 1 deg per ms: drifting
    assert start is None
    start, now, fits = drive_angle(lambda t: 60.0 + 0.1 * np.sin(t / 1e-4))   # jitter within 0.2 deg
    assert start == pytest.approx(1e-3, abs=5e-5) and now == pytest.approx(start + 1e-3, abs=3e-5)
    assert 5 <= fits <= 7                                           # sampled every window/5
    start, *_ = drive_angle(lambda t: 60.0 if t < 1.5e-3 else 61.0)   # a slip restarts the window
    assert start == pytest.approx(1.5e-3, abs=1.5e-4)


def test_no_angle_is_no_rest_and_no_fit_while_the_drop_moves():
    start, _, _ = drive_angle(lambda t: None)                      # no drop to read: never at rest by the angle
    assert start is None
    t = np.arange(1000) * 1e-5
    ke = 1e-5 * (1 + np.sin(t / 1e-4) ** 2)                         # energy never decays
    start, _, fits = drive_angle(lambda t: 60.0, ke=ke)
    assert start is None and fits == 0                             # the costly fit is never called
