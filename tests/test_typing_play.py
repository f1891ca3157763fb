"""Deviation D30 (scene field typing_play): a play (backlash) on the typed lines' wall points."""
import numpy as np
import pytest

from refsph.contact.virtual_interface import anchor_through_p, play_lines, type_dummies
from refsph.scene import SceneError
from tests.test_shifted_typings import _small_sessile
from tests.test_virtual_interface import floor_contacts

DX = 1e-4


def test_play_holds_within_its_width_and_drags_beyond_it():
    w = 0.3 * DX
    anchors = floor_contacts(20 * DX, 40 * DX)
    for move, want_l, want_r in ((0.25, 20.0, 40.0),          # inside the play: both held exactly
                                 (-0.25, 20.0, 40.0),
                                 (0.5, 20.2, 40.2),           # beyond: dragged, w behind the line
                                 (-0.5, 19.8, 39.8)):
        lines = floor_contacts((20 + move) * DX, (40 + move) * DX)
        out = play_lines(lines, anchors, w, 3 * DX)
        assert [c.p_wall[0] for c in out] == pytest.approx([want_l * DX, want_r * DX], rel=1e-12, abs=1e-18)
        for c, o in zip(lines, out):
            assert o.side == c.side and np.array_equal(o.p, c.p) and o.p_wall[1] == c.p_wall[1]
            assert abs(o.p_wall[0] - c.p_wall[0]) <= w * (1 + 1e-12)
    held = play_lines(floor_contacts(20.1 * DX, 40.1 * DX), anchors, w, 3 * DX)
    assert all(np.array_equal(h.p_wall, a.p_wall) for h, a in zip(held, anchors))   # bit for bit: no rounding


def test_play_needs_an_anchor_of_the_same_side_nearby():
    w = 0.3 * DX
    lines = floor_contacts(20.2 * DX, 40.2 * DX)
    assert [c.p_wall[0] for c in play_lines(lines, [], w, 3 * DX)] == [20.2 * DX, 40.2 * DX]
    far = floor_contacts(10 * DX, 50 * DX)                                   # more than 3 dx away: fresh
    assert [c.p_wall[0] for c in play_lines(lines, far, w, 3 * DX)] == [20.2 * DX, 40.2 * DX]
    swapped = [far[0].__class__(-c.side, *list(c.__dict__.values())[1:]) for c in floor_contacts(20 * DX, 40 * DX)]
    assert [c.p_wall[0] for c in play_lines(lines, swapped, w, 3 * DX)] == [20.2 * DX, 40.2 * DX]


def test_play_in_a_run_keeps_the_typed_lines_within_its_width_and_the_typing_still_until_it_is_passed():
    """Each step the typed line lies within the play's width of the paper's line through p (D14), it moves only
    when that line has left the play, and the dummies' types then change only with the typed line."""
    from refsph.simulation import Simulation
    sim = Simulation(_small_sessile(typing_play=0.05))      # small: the spreading lump passes it within the test
    s, w = sim.scene, 0.05 * sim.dx
    theta_in = s.theta_eq_deg + s.delta_theta_deg
    prev, held, moved, colour = None, 0, 0, None
    for _ in range(200):
        sim.step()
        raw = [anchor_through_p(c, theta_in) for c in sim.contacts]
        lines = sim.contact_lines
        assert len(raw) == len(lines) == 2
        for r, c in zip(raw, lines):
            assert abs(c.p_wall[0] - r.p_wall[0]) <= w * (1 + 1e-9) and c.p_wall[1] == r.p_wall[1]
        if prev is not None:
            for r, c, o in zip(raw, lines, prev):
                if np.array_equal(c.p_wall, o.p_wall):
                    held += 1
                    assert abs(r.p_wall[0] - o.p_wall[0]) <= w * (1 + 1e-9)
                else:
                    moved += 1
                    assert abs(abs(c.p_wall[0] - r.p_wall[0]) - w) < 1e-9 * w     # dragged at the play's edge
            if all(np.array_equal(c.p_wall, o.p_wall) for c, o in zip(lines, prev)):
                assert np.array_equal(sim.wall_colour, colour)                        # typing unchanged
        assert np.array_equal(sim.wall_colour, type_dummies(sim.wall_x, lines, theta_in, sim.typing_reach()))
        prev, colour = lines, sim.wall_colour.copy()
    assert held > 20 and moved > 20                 # the lump spreads (lines dragged) and also pauses (held)


def test_play_width_is_checked():
    for bad in (-0.1, 2.5):
        with pytest.raises(SceneError, match=r"typing_play = .*allowed range \[0\.0, 2\.0\] dx"):
            _small_sessile(typing_play=bad)
