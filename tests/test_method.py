"""The method tree and presets (refsph.method), the scene's case + method split, TOML and --set overrides."""
import subprocess
import sys

import pytest

from refsph.method import (PAPER_FIXES, PRESETS, AdamiWall, Eq21, MeasuredAngleForce, Method, Numerics,
                           SummationWall, VirtualInterface, method_from_dict, with_override)
from refsph.scene import Scene, SceneError, apply_overrides
from refsph.scenes import BUILTIN, builtin_scene, dump_toml, load_toml


def test_presets_resolve_to_what_they_promise():
    paper, rec = PRESETS["paper"], PRESETS["refsph"]
    assert paper.numerics.curvature == "printed" and not paper.numerics.interface_curvature
    assert paper.numerics.h_factor == 1.0 and paper.wall.layers == 3
    assert isinstance(paper.contact, VirtualInterface) and paper.contact.anchor == "p_wall"
    assert isinstance(paper.contact.adjust, Eq21) and paper.contact.adjust.delta == 1.0
    assert rec.numerics.h_factor == 1.5 and rec.wall.layers == 5
    assert isinstance(rec.contact.adjust, MeasuredAngleForce) and rec.contact.adjust.sensor == "arc"
    assert Scene().method == rec and builtin_scene("fig9").method == rec
    assert builtin_scene("sessile", "paper").method == paper
    assert len(PAPER_FIXES) >= 3 and all(f.startswith("D") for f in PAPER_FIXES)


@pytest.mark.parametrize("make, field", [
    (lambda: Numerics(h_factor=3.0), "numerics.h_factor"),
    (lambda: Numerics(integrator="euler"), "numerics.integrator"),
    (lambda: SummationWall(layers=2), "wall.layers"),
    (lambda: AdamiWall(slip="sticky"), "wall.slip"),
    (lambda: Eq21(radius=-1.0), "contact.adjust.radius"),
    (lambda: MeasuredAngleForce(sensor="arc", band=10.0, curvature_band=12.0), "contact.adjust.curvature_band"),
    (lambda: MeasuredAngleForce(integral_deadband=5.0, integral_window=2.0), "contact.adjust.integral_deadband"),
    (lambda: VirtualInterface(anchor="fit"), "contact.anchor"),
    (lambda: Method(wall=Eq21()), "method.wall"),
])
def test_models_validate_themselves(make, field):
    with pytest.raises(SceneError) as e:
        make()
    assert field in str(e.value)


def test_every_model_describes_itself_in_one_line():
    for m in PRESETS.values():
        for part in (m.numerics, m.wall, m.contact, m.contact.adjust):
            d = part.describe()
            assert d and "\n" not in d
        assert len(m.describe().split("\n")) == 3


def test_dotted_overrides_and_model_kinds():
    s = builtin_scene("sessile")
    t = apply_overrides(s, ["numerics.h_factor=1.0", "wall.layers=3", "wall=adami", "contact.adjust=eq21",
                            "contact.adjust.radius=2.5", "theta_eq_deg=90"])
    m = t.method
    assert isinstance(m.wall, AdamiWall) and m.wall.layers == 3           # layers kept across wall kinds
    assert isinstance(m.contact.adjust, Eq21) and m.contact.adjust.radius == 2.5
    assert m.numerics.h_factor == 1.0 and t.theta_eq_deg == 90.0 and t.h == pytest.approx(t.dx)
    assert apply_overrides(s, ["contact=none"]).method.contact is None
    assert apply_overrides(s, ["preset=paper"]).method == PRESETS["paper"]
    for bad, word in ((["contact.adjust=eq21", "contact.adjust.band=3"], "contact.adjust"),
                      (["numerics.nope=1"], "numerics.nope"), (["wall=glass"], "wall"),
                      (["numerics.h_factor=abc"], "numerics.h_factor"), (["h_factor=1.5"], "h_factor"),
                      (["preset=fast"], "preset")):
        with pytest.raises(SceneError, match=word.replace(".", r"\.")):
            apply_overrides(s, bad)
    with pytest.raises(SceneError, match="no contact model"):
        apply_overrides(s, ["contact=none", "contact.anchor=p"])


def test_wall_layers_must_cover_the_support():
    with pytest.raises(SceneError, match="wall.layers"):
        apply_overrides(builtin_scene("sessile"), ["wall.layers=3"])     # the refsph preset's h = 1.5 dx
    apply_overrides(builtin_scene("sessile"), ["wall.layers=3", "numerics.h_factor=1.0"])


@pytest.mark.parametrize("name", list(BUILTIN))
@pytest.mark.parametrize("preset_name", list(PRESETS))
def test_dict_and_toml_round_trip(tmp_path, name, preset_name):
    s = builtin_scene(name, preset_name)
    if name == "square-drop":
        assert s.method.contact is None
    assert Scene.from_dict(s.to_dict()) == s
    p = tmp_path / "s.toml"
    p.write_text(dump_toml(s))
    assert load_toml(p) == s


def test_toml_preset_and_method_tables(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('base = "sessile"\npreset = "paper"\ntheta_eq_deg = 120\n[method.numerics]\nh_factor = 1.2\n'
                 '[method.wall]\nkind = "adami"\nlayers = 4\n[method.contact.adjust]\nkind = "measured-angle"\n'
                 'sensor = "fit"\n')
    s = load_toml(p)
    assert s.theta_eq_deg == 120.0 and s.method.numerics.h_factor == 1.2
    assert s.method.numerics.curvature == "printed"                        # from the paper preset
    assert isinstance(s.method.wall, AdamiWall) and s.method.wall.layers == 4
    assert isinstance(s.method.contact.adjust, MeasuredAngleForce) and s.method.contact.adjust.sensor == "fit"
    p.write_text('[method.numerics]\nh_factor = "big"\n')
    with pytest.raises(SceneError, match="numerics.h_factor"):
        load_toml(p)
    p.write_text('[method.glue]\nx = 1\n')
    with pytest.raises(SceneError, match="glue"):
        load_toml(p)


def test_method_from_dict_keeps_base_values():
    m = method_from_dict({"numerics": {"cfl_c": 0.5}}, PRESETS["paper"])
    assert m.numerics.cfl_c == 0.5 and m.numerics.curvature == "printed"
    assert with_override(m, "contact.adjust", "none").contact.adjust is None


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "refsph.cli", *args], capture_output=True, text=True)


def test_cli_presets_show_and_help_of_the_chosen_scene():
    r = _cli("presets")
    assert r.returncode == 0 and "preset 'paper'" in r.stdout and "preset 'refsph'" in r.stdout
    assert "curvature printed" in r.stdout and "measured-angle" in r.stdout
    r = _cli("run", "sessile", "--preset", "paper", "--set", "theta_eq_deg=120", "--show")
    assert r.returncode == 0
    lines = dict(line.split(None, 1) for line in r.stdout.splitlines() if line and not line.startswith(" ")
                 and len(line.split(None, 1)) == 2)
    assert lines["theta_eq_deg"].strip() == "120.0" and lines["contact.anchor"].strip() == "'p_wall'"
    assert "adjusting_force" in r.stdout and "curvature_printed" in r.stdout
    h = _cli("run", "square-drop", "--help").stdout
    assert "scene 'square-drop'" in h and "contact                          'none'" in h
    h = _cli("run", "--help").stdout                                        # the default scene: fig9, refsph
    assert "scene 'fig9'" in h and "'measured-angle'" in h
