"""Built-in scenes (paper cases), kept apart from the solver: particles and walls from a Scene.

  square-drop : a square liquid lump relaxing in gas, g = 0, in a periodic box (or a closed box)
  sessile     : the paper's 2.6 x 1.3 mm lump resting on the floor of a 10 x 5 mm box (section 4), with the
                contact angle theta_eq = 60 deg (Fig. 9), resolution 50x25 for 0.05 s (the paper's 100x50:
                --set resolution=100x50, or 200x100)
  fig9        : the sessile case with mu_l = 0.1 Pa s in a 6 x 3 mm box at the same spacing (nx = 30), run until at
                rest (the default of `refsph run`; --set resolution=100x50 is nx = 60)
  groove      : paper section 4.3 (Fig. 19): a 5.2 mm wide lump resting in the groove of the sinusoidal floor
                y = b (1 - cos(2 pi (x - box_x/2)/L)) (Eq. 28), b = 1 mm, L = 8 mm, theta_eq = 80 deg, in a
                20 x 5 mm box at dx = 1e-4 m (nx = 200); liquid = lattice points above the floor (clearance
                dx/2) and below the lump top lump_y, within the lump width
"""
from __future__ import annotations

import numpy as np

from . import GAS, LIQUID
import tomllib
from pathlib import Path

from .method import PRESETS, method_from_dict, preset
from .scene import FIELD_TYPES, Scene, SceneError
from .walls import box_walls, curved_floor_walls, curve_offset_layers, project_on_curve, sinusoid

# Built-in scenes: case fields, plus `preset` (default "refsph") and `method` overrides (dotted paths)
BUILTIN = {
    "square-drop": dict(kind="square-drop", name="square-drop", boundary="periodic", box_x=4e-3, box_y=4e-3,
                        nx=40, lump_x=2e-3, lump_y=2e-3, gravity=0.0, t_end=0.02, method={"contact": "none"}),
    # paper Fig. 9 case at 50x25 (the paper's 100x50 is --set resolution=100x50)
    "sessile": dict(kind="sessile", name="sessile", boundary="box", box_x=10e-3, box_y=5e-3, nx=50,
                    lump_x=2.6e-3, lump_y=1.3e-3, t_end=0.05, theta_eq_deg=60.0),
    # the default `refsph run`: the Fig. 9 case run to rest (mu_l = 0.1 Pa s, so that it comes to rest by about
    # 0.03 s; with water's 1e-3 it still oscillates at 0.15 s; the shape at rest does not depend on viscosity),
    # stopped by the at-rest rule of refsph.rest, t_end only a cap
    "fig9": None,        # filled in below from "sessile"
    "groove": dict(kind="groove", name="groove", boundary="box", box_x=20e-3, box_y=5e-3, nx=200,
                   lump_x=5.2e-3, lump_y=2.6e-3, t_end=0.01, theta_eq_deg=80.0,
                   groove_amplitude=1e-3, groove_wavelength=8e-3),
}
# its box is 6 x 3 mm (nx = 30: the spacing of the paper's 50x25): the smallest measured box whose Young angle is that
# of the largest (14 x 7 mm) within 0.11 deg at dx = 0.2 and 0.1 mm (verification/box/); a drop that would rest
# nearer than 2h to its walls (theta_eq below 49 deg at 50x25, 41 at 100x50) is refused by preflight.check_scene
BUILTIN["fig9"] = dict(BUILTIN["sessile"], name="fig9", t_end=0.1, mu_l=0.1, stop_at_rest=True, box_x=6e-3,
                       box_y=3e-3, nx=30)


def builtin_scene(name: str, preset_name: str | None = None) -> Scene:
    """A built-in scene with the method of `preset_name` (default: the scene's own, else the `refsph` preset)."""
    if name not in BUILTIN:
        raise SceneError(f"unknown scene {name!r}; built-in scenes: {', '.join(BUILTIN)} (or a .toml file)")
    d = dict(BUILTIN[name])
    m = preset(preset_name or d.pop("preset", "refsph"))
    d.pop("preset", None)
    m = method_from_dict(d.pop("method", None), m)
    return Scene(method=m, **d)


FLUID_LAYERS = 2            # body-fitted fluid rows over a curved floor (curved_floor_fluid, D16)

COLOUR = {"none": -1, "gas": GAS, "liquid": LIQUID}


def build(scene: Scene):
    """Fluid lattice (cell centres), liquid lump, optional seeded perturbation, and walls.

    Returns (positions (Nf,2), phase (Nf,), walls or None)."""
    dx = scene.dx
    nx, ny = scene.nx, scene.ny
    gx = (np.arange(nx) + 0.5) * dx
    gy = (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy, indexing="xy")
    pos = np.stack([X.ravel(), Y.ravel()], 1)
    walls = None
    if scene.kind == "groove":
        walls = groove_walls(scene)
        pos = curved_floor_fluid(pos, walls.curve, scene.box_x, dx)
    cx = 0.5 * scene.box_x + scene.lump_offset_x
    if scene.kind in ("sessile", "groove"):
        y0, y1 = 0.0, scene.lump_y                      # resting on the floor
    else:
        cy = 0.5 * scene.box_y
        y0, y1 = cy - 0.5 * scene.lump_y, cy + 0.5 * scene.lump_y
    x0, x1 = cx - 0.5 * scene.lump_x, cx + 0.5 * scene.lump_x
    eps = 1e-9 * dx
    liquid = (pos[:, 0] > x0 - eps) & (pos[:, 0] < x1 + eps) & (pos[:, 1] > y0 - eps) & (pos[:, 1] < y1 + eps)
    phase = np.where(liquid, LIQUID, GAS).astype(np.int8)
    if liquid.sum() == 0 or liquid.all():
        raise SceneError(f"lump_x x lump_y = {scene.lump_x:g} x {scene.lump_y:g} m: gives "
                         f"{int(liquid.sum())} liquid particles of {len(pos)}; need both phases")
    if scene.perturbation > 0:
        rng = np.random.default_rng(scene.seed)
        pos = pos + rng.uniform(-1, 1, pos.shape) * scene.perturbation * dx
    if scene.boundary == "box" and walls is None:
        walls = box_walls(scene.box_x, scene.box_y, dx, scene.method.wall.layers, COLOUR[scene.method.wall.colour])
    return pos, phase, walls


def curved_floor_fluid(lattice, curve, box_x: float, dx: float, layers: int = FLUID_LAYERS):
    """Initial fluid over a curved floor (deviation D16): `layers` body-fitted rows on the offset curves at
    (k - 1/2) dx above the floor (`walls.curve_offset_layers`, spacing about dx along each), then the lattice
    points at least `layers` dx from the floor, sorted by (y, x) rows.  A lattice cut at a clearance c from a
    curve holds (A - c S)/dx^2 particles on average, so a plain cut leaves the fluid short of c dx per unit of
    floor (measured: c = 0.4 dx left the fluid 0.8% under-dense and standing 1 dx off the floor at h = 1.5 dx);
    the rows hold the right number.  A flat floor gives the lattice itself."""
    lat = lattice[project_on_curve(lattice, curve)["distance"] >= layers * dx * (1 - 1e-9)]
    rows, _, _ = curve_offset_layers(curve.function if curve.function is not None else curve.points, 0.0, box_x,
                                     dx, [(k + 0.5) * dx for k in range(layers)])
    tol = 1e-6 * dx
    rows = rows[(rows[:, 0] >= 0.5 * dx - tol) & (rows[:, 0] <= box_x - 0.5 * dx + tol)]
    pos = np.concatenate([rows, lat])
    return pos[np.lexsort((np.round(pos[:, 0] / dx, 6), np.round(pos[:, 1] / dx, 6)))]


def groove_curve(scene: Scene):
    """The floor of the 'groove' scene, Eq. 28 with the groove bottom at the box centre."""
    return sinusoid(scene.groove_amplitude, scene.groove_wavelength, 0.5 * scene.box_x)


def groove_walls(scene: Scene):
    """Curved-floor walls of the 'groove' scene (refsph.walls.curved_floor_walls)."""
    try:
        return curved_floor_walls(scene.box_x, scene.box_y, scene.dx, scene.method.wall.layers, groove_curve(scene),
                                  COLOUR[scene.method.wall.colour])
    except ValueError as e:
        raise SceneError(f"groove_amplitude = {scene.groove_amplitude!r} m: {e}") from None


def load_toml(path: str | Path, base: Scene | None = None) -> Scene:
    """Read a scene from TOML: case fields at the top level, optional `base = "sessile"` (a built-in scene),
    `preset = "paper" | "refsph"`, and `[method.numerics]` / `[method.wall]` / `[method.contact]` /
    `[method.contact.adjust]` tables (a table's `kind` chooses the model)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as e:
        raise SceneError(f"scene file {str(path)!r}: cannot be read ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"scene file {str(path)!r}: not valid TOML ({e})") from None
    except UnicodeDecodeError as e:
        raise SceneError(f"scene file {str(path)!r}: not UTF-8 text, so not TOML ({e.reason} at byte {e.start})") from None
    try:
        if "base" in data:
            b = data.pop("base")
            if not isinstance(b, str) or b not in BUILTIN:
                raise SceneError(f"base = {b!r}: allowed values {', '.join(map(repr, BUILTIN))}")
            base = builtin_scene(b)
        base = base or Scene()
        m = base.method
        if "preset" in data:
            p = data.pop("preset")
            if not isinstance(p, str):
                raise SceneError(f"preset = {p!r}: allowed values {', '.join(map(repr, PRESETS))}")
            m = preset(p)
        if "method" in data:
            m = method_from_dict(data.pop("method"), m)
        unknown = [k for k in data if k not in FIELD_TYPES]
        if unknown:
            raise SceneError(f"unknown field(s) {', '.join(map(repr, unknown))}")
        for k, v in data.items():
            if FIELD_TYPES[k] is float and isinstance(v, int) and not isinstance(v, bool):
                data[k] = float(v)
        return base.replace(method=m, **data)
    except SceneError as e:
        raise SceneError(f"scene file {str(path)!r}: {e}") from None


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


def dump_toml(scene: Scene) -> str:
    """The scene as TOML that `load_toml` reads back to an equal Scene."""
    d = scene.to_dict()
    method = d.pop("method")
    out = [f"{k} = {_toml_value(v)}" for k, v in d.items()]
    for slot in ("numerics", "wall", "contact"):
        sub = method[slot]
        if sub == "none":
            out.append(f'\n[method]\n{slot} = "none"') if slot == "contact" else None
            continue
        adjust = sub.pop("adjust", None) if isinstance(sub, dict) else None
        out.append(f"\n[method.{slot}]")
        out += [f"{k} = {_toml_value(v)}" for k, v in sub.items()]
        if adjust is not None:
            if adjust == "none":
                out.append('adjust = "none"')
            else:
                out.append("\n[method.contact.adjust]")
                out += [f"{k} = {_toml_value(v)}" for k, v in adjust.items()]
    return "\n".join(out) + "\n"
