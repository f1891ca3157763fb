import math
import pytest

from refsph.scene import Scene, SceneError, apply_overrides, nx_for_resolution, resolution_name
from refsph.scenes import builtin_scene, dump_toml, load_toml


@pytest.mark.parametrize("changes, field", [
    (dict(nx=-5), "nx"), (dict(nx=3), "nx"), (dict(box_x=-1.0), "box_x"), (dict(rho_g=0.0), "rho_g"),
    (dict(rho_l=-1.0), "rho_l"), (dict(sigma=-0.1), "sigma"), (dict(lump_x=1e-4), "lump_x"),
    (dict(lump_offset_x=5e-3), "lump_offset_x"), (dict(lump_y=6e-3), "lump_y"),
    ({"numerics.cfl_c": 0.0}, "numerics.cfl_c"), ({"numerics.integrator": "euler"}, "numerics.integrator"),
    ({"wall.layers": 2}, "wall.layers"), (dict(box_y=5.05e-3), "box_y"),
    ({"numerics.gamma_l": 0.5}, "numerics.gamma_l"), (dict(mu_l=float("nan")), "mu_l"), (dict(nx=50.5), "nx"),
    (dict(boundary="periodic"), "boundary"), ({"numerics.interface_curvature": 1}, "numerics.interface_curvature"),
    ({"numerics.interface_curvature": "maybe"}, "numerics.interface_curvature"),
    # h = 1.5 dx needs five dummy layers to cover 3h
    ({"wall.layers": 4}, "wall.layers"), ({"contact.adjust.sensor": "x"}, "contact.adjust.sensor"),
])
def test_validation_names_field(changes, field):
    with pytest.raises(SceneError) as e:
        builtin_scene("sessile").override(changes)
    assert field in str(e.value)


def test_replace_rejects_method_fields():
    with pytest.raises(SceneError, match="h_factor"):
        builtin_scene("sessile").replace(h_factor=1.5)


def test_defaults_are_paper_values():
    s = Scene()
    assert (s.rho_l, s.rho_g, s.mu_l, s.mu_g, s.sigma, s.gravity, s.numerics.gamma_l, s.numerics.gamma_g) == \
        (1000.0, 1.0, 1e-3, 1e-4, 0.072, 9.81, 7.0, 1.4)
    c_eq = 10 * (1000 * 1.4 / 7) ** 0.5                       # equal B (the paper preset's gas)
    assert abs(apply_overrides(s, ["preset=paper"]).c_gas - c_eq) < 1e-12
    # the refsph preset's gas (D37): Eq. 15's step at c_gas equals Eq. 16's, h = 1.5 dx = 0.3 mm, rho_g = 1
    dt_s = 0.5 * math.sqrt(1.0 * 3e-4 ** 3 / (2 * math.pi * 0.072))
    assert s.c_gas == pytest.approx(3e-4 / dt_s, rel=1e-12) and 10 < s.c_gas < c_eq
    assert abs(s.p_b - 0.1 * 1000 * 100 / 7) < 1e-9


def test_overrides_and_resolution():
    s = apply_overrides(builtin_scene("sessile"), ["resolution=100x50", "sigma=0.05", "numerics.integrator=pc"])
    assert s.nx == 100 and s.ny == 50 and s.dx == pytest.approx(1e-4) and s.sigma == 0.05
    assert s.numerics.integrator == "pc"
    with pytest.raises(SceneError, match="resolution"):
        apply_overrides(builtin_scene("sessile"), ["resolution=100x40"])
    # the paper's names are spacings (dx = 10 mm / NX) in any box: the default run's 6 x 3 mm box at 100x50 is 60 x 30
    f = apply_overrides(builtin_scene("fig9"), ["resolution=100x50"])
    assert (f.nx, f.ny) == (60, 30) and f.dx == pytest.approx(s.dx)
    assert resolution_name(f.dx) == "100x50" and resolution_name(1.5e-4) == "dx = 0.00015 m"
    for order in (["resolution=100x50", "box_x=10e-3", "box_y=5e-3"], ["box_x=10e-3", "box_y=5e-3", "resolution=100x50"]):
        assert apply_overrides(builtin_scene("fig9"), order).nx == 100      # in the final box, whatever the order
    for box, nx in ((10e-3, 100), (6e-3, 60), (20e-3, 200), (4.4e-3, 44)):
        assert nx_for_resolution("100x50", box, 3e-3) == nx
    with pytest.raises(SceneError, match="does not divide"):
        nx_for_resolution("100x50", 7.35e-3, 3e-3)
    with pytest.raises(SceneError, match="unknown scene field 'sigmaa'"):
        apply_overrides(builtin_scene("sessile"), ["sigmaa=1"])
    with pytest.raises(SceneError, match="sigma"):
        apply_overrides(builtin_scene("sessile"), ["sigma=abc"])


def test_toml(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('base = "sessile"\nnx = 100\nsigma = 0.05\n')
    s = load_toml(p)
    assert s.nx == 100 and s.sigma == 0.05 and s.kind == "sessile"
    p.write_text('nx = "many"\n')
    with pytest.raises(SceneError, match="nx"):
        load_toml(p)
    p.write_text('colour = 3\n')
    with pytest.raises(SceneError, match="unknown field"):
        load_toml(p)
    p.write_text('nx = [\n')
    with pytest.raises(SceneError, match="not valid TOML"):
        load_toml(p)
    with pytest.raises(SceneError, match="cannot be read"):
        load_toml(tmp_path / "missing.toml")


def test_default_preset_and_old_method_by_overrides():
    s = Scene()
    assert s.h == pytest.approx(1.5 * s.dx) and s.method.wall.layers == 5
    assert s.method.contact.adjust.kind == "measured-angle" and s.method.contact.adjust.sensor == "arc"
    old = apply_overrides(builtin_scene("sessile"), ["numerics.h_factor=1.0", "wall.layers=3",
                                                     "contact=virtual-interface", "contact.adjust=eq21"])
    assert old.h == pytest.approx(old.dx) and old.method.wall.layers == 3
    assert old.method.contact.adjust.kind == "eq21" and old.method.contact.anchor == "p"
    assert builtin_scene("square-drop").method.contact is None and not builtin_scene("square-drop").contact_on
    paper = builtin_scene("sessile", "paper")
    assert paper.numerics.curvature == "printed" and not paper.numerics.interface_curvature
    assert paper.method.contact.anchor == "p_wall"


def test_dict_and_toml_round_trip(tmp_path):
    s = builtin_scene("sessile").override({"numerics.h_factor": 1.0, "wall.layers": 3, "contact": "virtual-interface", "contact.adjust": "eq21",
                                          "contact.adjust.radius": 2.5, "sigma": 0.05})
    assert Scene.from_dict(s.to_dict()) == s
    p = tmp_path / "s.toml"
    p.write_text(dump_toml(s))
    assert load_toml(p) == s
    p.write_text(dump_toml(builtin_scene("square-drop")))
    assert load_toml(p) == builtin_scene("square-drop")
    p.write_text('base = "sessile"\npreset = "paper"\n[method.contact.adjust]\nkind = "eq21"\nradius = 2.0\n')
    t = load_toml(p)
    assert t.method.contact.anchor == "p_wall" and t.method.contact.adjust.radius == 2.0


def test_lump_of_exactly_the_kernel_support_is_allowed():
    """lump_y = 3h in decimal (0.9 mm at dx = 0.2 mm, h = 1.5 dx: 3h is 9.000000000000001e-4 in floats) is a valid
    lump; a hair below it is refused with the field named."""
    from refsph.scene import SceneError
    from refsph.scenes import builtin_scene
    s = builtin_scene("fig9")
    assert s.replace(lump_x=3.8e-3, lump_y=0.9e-3).lump_y == 0.9e-3
    with pytest.raises(SceneError, match="lump_y"):
        s.replace(lump_x=3.8e-3, lump_y=0.89e-3)


def test_a_drop_without_room_to_rest_is_refused_and_the_box_it_names_is_enough():
    """preflight.check_rest_drop_fits: the Young-Laplace drop of the lump at theta_eq must leave 2h of gas beside it;
    the default box passes at 60 deg, a 30 deg drop (6.4 mm wide) is refused with the box_x it needs, and that box
    passes (at the same dx, nx scaled)."""
    from refsph.preflight import PreflightError, check_scene
    f = builtin_scene("fig9")
    check_scene(f)
    for theta in (30.0, 45.0):
        s = f.replace(theta_eq_deg=theta)
        with pytest.raises(PreflightError, match="box_x") as e:
            check_scene(s)
        need = float(str(e.value).split("box_x >= ")[1].split(" m")[0])
        nx = math.ceil(need / s.dx - 1e-9)
        check_scene(s.replace(box_x=nx * s.dx, nx=nx))          # the box it names (rounded up to whole dx) passes
        with pytest.raises(PreflightError, match="box_x"):
            check_scene(s.replace(box_x=(nx - 2) * s.dx, nx=nx - 2))
    with pytest.raises(PreflightError, match="box_y"):
        check_scene(f.replace(theta_eq_deg=150.0, box_y=2e-3, lump_y=1.3e-3))
