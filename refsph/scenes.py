"""Built-in scenes (paper cases), kept apart from the solver: particles and walls from a Scene.

  square-drop : a square liquid lump relaxing in gas, g = 0, in a periodic box (or a closed box)
  sessile     : the paper's 2.6 x 1.3 mm lump resting on the floor of a 10 x 5 mm box (section 4), with the
                virtual-interface contact angle (theta_eq = 60 deg, Fig. 9), resolution 50x25 for 0.05 s (a
                first run of about three minutes, 175 s of CPU measured; the paper's 100x50:
                --set resolution=100x50, or 200x100);
                static angles: --set h_factor=1.5 --set wall_layers=5 --set mu_l=0.1 (D18)
  groove      : paper section 4.3 (Fig. 19): a 5.2 mm wide lump resting in the groove of the sinusoidal floor
                y = b (1 - cos(2 pi (x - box_x/2)/L)) (Eq. 28), b = 1 mm, L = 8 mm, theta_eq = 80 deg, in a
                20 x 5 mm box at dx = 1e-4 m (nx = 200); liquid = lattice points above the floor (clearance
                dx/2) and below the lump top lump_y, within the lump width
"""
from __future__ import annotations

import numpy as np

from . import GAS, LIQUID
from .scene import Scene, SceneError
from .walls import box_walls, curved_floor_walls, curve_offset_layers, project_on_curve, sinusoid

BUILTIN = {
    "square-drop": dict(kind="square-drop", name="square-drop", boundary="periodic", box_x=4e-3, box_y=4e-3,
                        nx=40, lump_x=2e-3, lump_y=2e-3, gravity=0.0, t_end=0.02),
    # paper Fig. 9 case at 50x25 (the first run; the paper's 100x50 is --set resolution=100x50).  Before
    # the summation wall (D15) and D17, 50x25 tore the drop apart within 0.03 s; with them it stays coherent
    # to 0.15 s (verification/RESULTS.md, "Kinetic-energy history")
    "sessile": dict(kind="sessile", name="sessile", boundary="box", box_x=10e-3, box_y=5e-3, nx=50,
                    lump_x=2.6e-3, lump_y=1.3e-3, t_end=0.05, contact_angle=True, theta_eq_deg=60.0),
    # the default `refsph run`: the Fig. 9 case run to rest (deviation D22: mu_l = 0.1 Pa s, so that it comes to
    # rest by about 0.03 s; with water's 1e-3 it still oscillates at 0.15 s; the shape at rest does not depend
    # on viscosity), stopped by the at-rest rule of refsph.rest, t_end only a cap
    "fig9": None,        # filled in below from "sessile"
    "groove": dict(kind="groove", name="groove", boundary="box", box_x=20e-3, box_y=5e-3, nx=200,
                   lump_x=5.2e-3, lump_y=2.6e-3, t_end=0.01, contact_angle=True, theta_eq_deg=80.0,
                   groove_amplitude=1e-3, groove_wavelength=8e-3),
}
BUILTIN["fig9"] = dict(BUILTIN["sessile"], name="fig9", t_end=0.1, mu_l=0.1, stop_at_rest=True)


def builtin_scene(name: str) -> Scene:
    if name not in BUILTIN:
        raise SceneError(f"unknown scene {name!r}; built-in scenes: {', '.join(BUILTIN)} (or a .toml file)")
    return Scene(**BUILTIN[name])


FLUID_LAYERS = 2            # body-fitted fluid rows over a curved floor (curved_floor_fluid, D21)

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
        walls = box_walls(scene.box_x, scene.box_y, dx, scene.wall_layers, COLOUR[scene.wall_colour])
    return pos, phase, walls


def curved_floor_fluid(lattice, curve, box_x: float, dx: float, layers: int = FLUID_LAYERS):
    """Initial fluid over a curved floor (deviation D21): `layers` body-fitted rows on the offset curves at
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
        return curved_floor_walls(scene.box_x, scene.box_y, scene.dx, scene.wall_layers, groove_curve(scene),
                                  COLOUR[scene.wall_colour])
    except ValueError as e:
        raise SceneError(f"groove_amplitude = {scene.groove_amplitude!r} m: {e}") from None
