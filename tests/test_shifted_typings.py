"""Deviation D29 (scene field typing_samples): Eq. 9's force averaged over N dummy typings with shifted lines."""
import numpy as np
import pytest

from refsph.contact.virtual_interface import shifted_lines, type_dummies, typing_offsets
from refsph.scene import SceneError

DX = 1e-4


def test_typing_offsets_spread_evenly_over_one_dx_around_zero():
    assert np.array_equal(typing_offsets(1, DX), [0.0])
    for n in (2, 3, 5, 9):
        d = typing_offsets(n, DX)
        assert len(d) == n and abs(d.mean()) < 1e-20 and np.allclose(np.diff(d), DX / n, rtol=1e-12)
        assert d[-1] - d[0] == pytest.approx((n - 1) / n * DX, rel=1e-12)
    assert 0.0 in typing_offsets(3, DX) and 0.0 not in typing_offsets(4, DX)


def test_shifted_lines_move_the_wall_points_along_their_tangents_only():
    from tests.test_virtual_interface import floor_contacts
    cs = floor_contacts(20 * DX, 40 * DX)
    out = shifted_lines(cs, 0.3 * DX)
    assert [c.p_wall[0] for c in out] == pytest.approx([19.7 * DX, 40.3 * DX], rel=1e-12)     # both outwards
    for a, b in zip(cs, out):
        assert np.array_equal(a.tangent, b.tangent) and np.array_equal(a.normal, b.normal)
        assert np.array_equal(a.p, b.p) and a.side == b.side and b.p_wall[1] == a.p_wall[1]


def _small_sessile(**kw):
    from verification.sessile.sessile import sessile_scene
    return sessile_scene(60.0, 0.0, 50, 9.81).replace(box_x=4e-3, box_y=2e-3, nx=40, lump_x=2.0e-3, lump_y=1.0e-3,
                                                      h_factor=1.5, wall_layers=5, adjust_variant="young",
                                                      young_sensor="arc", **kw)


def _left_tension_x(sim, ev):
    """x-force (N/m) of Eq. 9 (`f_tension`) on the liquid left of the middle of the two contact points."""
    from refsph import LIQUID
    nf = sim.nf
    ft = ev.extra["f_tension"][:nf, 0] * ev.volume[:nf]
    xs = sorted(float(c.p_wall[0]) for c in sim.contacts)
    mid = 0.5 * (xs[0] + xs[-1]) if xs else 0.5 * sim.scene.box_x
    liq = sim.fluid_props["phase"] == LIQUID
    return float(ft[liq & (sim.x[:, 0] < mid)].sum())


def _left_tension_sweep(sim, shifts):
    """Eq. 9's x-force (N/m) on the liquid left of the drop's middle, at the present state, with the typed lines
    (and the dummies' types) moved by each shift along the wall."""
    s = sim.scene
    base = sim.contact_lines
    theta_in = s.theta_eq_deg + s.delta_theta_deg
    reach = sim.typing_reach()
    out = []
    for d in shifts:
        sim.contact_lines = shifted_lines(base, d)
        sim._set_wall_colour(type_dummies(sim.wall_x, sim.contact_lines, theta_in, reach=reach))
        out.append(_left_tension_x(sim, sim.evaluate(sim.x, sim.u)))
    return np.array(out)


def test_shifted_typings_cut_the_steps_of_the_tension_force_as_the_line_moves():
    """As the typed line is swept across the dummies, one typing's Eq. 9 force on the liquid jumps each time a
    dummy changes type; the mean over N = 5 shifted typings moves in steps about N times smaller (each step is one
    of the five typings changing), and follows the same course (its mean over the sweep within a tenth of one
    typing's jumps)."""
    from refsph.simulation import Simulation
    shifts = np.linspace(-1.0, 1.0, 41) * DX
    curves = {}
    for n in (1, 5):
        sim = Simulation(_small_sessile(typing_samples=n))
        for _ in range(20):
            sim.step()
        curves[n] = _left_tension_sweep(sim, shifts)
    j1, j5 = (np.abs(np.diff(curves[n])) for n in (1, 5))
    assert j1.max() > 1e-4                                     # one typing: the force jumps (N/m)
    assert j5.max() < 0.35 * j1.max()                          # five: steps about 5 times smaller
    assert np.count_nonzero(j5 > 0.05 * j1.max()) > np.count_nonzero(j1 > 0.05 * j1.max())    # and more of them
    assert abs(curves[5].mean() - curves[1].mean()) < 0.1 * np.abs(j1).sum()


@pytest.mark.parametrize("field, off, on", [("typing_samples", 1, 3), ("typing_play", 0.0, 0.5)])
def test_typing_options_off_are_the_paper_and_are_for_flat_floors(field, off, on):
    """typing_samples = 1 (D29) and typing_play = 0 (D30) run the single typing of the paper bit for bit; on,
    each needs the contact angle on a flat floor."""
    from refsph.scenes import builtin_scene
    from refsph.simulation import Simulation
    a, b = Simulation(_small_sessile()), Simulation(_small_sessile(**{field: off}))
    for _ in range(5):
        a.step()
        b.step()
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    with pytest.raises(SceneError, match=f"{field}.*flat floor"):
        _small_sessile(contact_angle=False, **{field: on})
    with pytest.raises(SceneError, match=f"{field}.*flat floor"):
        builtin_scene("groove").replace(**{field: on})
