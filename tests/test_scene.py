import pytest

from refsph.scene import Scene, SceneError, apply_overrides, load_toml
from refsph.scenes import builtin_scene


@pytest.mark.parametrize("changes, field", [
    (dict(nx=-5), "nx"), (dict(nx=3), "nx"), (dict(box_x=-1.0), "box_x"), (dict(rho_g=0.0), "rho_g"),
    (dict(rho_l=-1.0), "rho_l"), (dict(sigma=-0.1), "sigma"), (dict(lump_x=1e-4), "lump_x"),
    (dict(lump_offset_x=5e-3), "lump_offset_x"), (dict(lump_y=6e-3), "lump_y"), (dict(cfl_c=0.0), "cfl_c"),
    (dict(integrator="euler"), "integrator"), (dict(wall_layers=2), "wall_layers"), (dict(box_y=5.05e-3), "box_y"),
    (dict(gamma_l=0.5), "gamma_l"), (dict(mu_l=float("nan")), "mu_l"), (dict(nx=50.5), "nx"),
    (dict(boundary="periodic"), "boundary"), (dict(curvature_correction="yes"), "curvature_correction"),
])
def test_validation_names_field(changes, field):
    with pytest.raises(SceneError) as e:
        builtin_scene("sessile").replace(**changes)
    assert field in str(e.value)


def test_defaults_are_paper_values():
    s = Scene()
    assert (s.rho_l, s.rho_g, s.mu_l, s.mu_g, s.sigma, s.gravity, s.gamma_l, s.gamma_g) == \
        (1000.0, 1.0, 1e-3, 1e-4, 0.072, 9.81, 7.0, 1.4)
    assert abs(s.c_gas - 10 * (1000 * 1.4 / 7) ** 0.5) < 1e-12
    assert abs(s.p_b - 0.1 * 1000 * 100 / 7) < 1e-9


def test_overrides_and_resolution():
    s = apply_overrides(builtin_scene("sessile"), ["resolution=100x50", "sigma=0.05", "integrator=pc"])
    assert s.nx == 100 and s.ny == 50 and s.dx == pytest.approx(1e-4) and s.sigma == 0.05
    with pytest.raises(SceneError, match="resolution"):
        apply_overrides(builtin_scene("sessile"), ["resolution=100x40"])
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
