"""Frozen states for the contact-angle force balance: lattice-sampled circular caps on the flat floor and in the
sinusoidal groove, the free disk that calibrates sigma_eff, and the free-circle reference of a cap.

Geometry (g = 0, so the drop at rest is a circular arc).  A cap of liquid area A meeting a flat floor at the
angle theta (inside the liquid) has radius R = sqrt(A / (theta - sin theta cos theta)), its centre R cos theta
below the floor (above for theta > 90) and half-width a = R sin theta.  In the groove y = b (1 - cos(q x)),
q = 2 pi / L, a symmetric cap with contact points at x = +-a meets the floor, whose slope angle there is
phi = atan(b q sin(q a)), at theta to the LOCAL tangent; its arc then makes the apparent angle alpha = theta -
phi with the chord between the contact points, R = a / sin alpha (alpha < 0, R < 0: a concave meniscus, the
liquid outside the circle, below its centre; at theta_eq = 30 in this groove), and its area is the circular
segment above the chord plus the strip between the chord and the floor:

    A(a) = R^2 (alpha - sin alpha cos alpha) + 2 b (sin(q a)/q - a cos(q a))

solved for a by bisection.  A state is the scene's lattice (flat floor) or its body-fitted rows plus lattice
(groove, `refsph.scenes.curved_floor_fluid`), liquid inside the circle; the sub-dx shift moves the drop
(flat floor) or the whole groove with its drop (curved floor) along x relative to the fixed lattice.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from refsph import GAS, LIQUID
from refsph.scene import Scene, apply_overrides
from refsph.scenes import COLOUR, builtin_scene, curved_floor_fluid
from refsph.walls import box_walls, curved_floor_walls, curve_offset_layers, sinusoid

AREA = 2.6e-3 * 1.3e-3           # the Fig. 9 lump, m^2 per unit depth
BOX = (10e-3, 5e-3)
GROOVE_B, GROOVE_L = 1e-3, 8e-3  # the 'groove' scene's Eq. 28


@dataclass
class CapState:
    """One frozen cap: fluid particles, walls, and the exact geometry of the circle it samples."""
    positions: np.ndarray
    phase: np.ndarray
    walls: object
    axis_x: float                 # the cap's symmetry axis (the split between the halves)
    centre: np.ndarray            # circle centre
    radius: float
    theta_act: float              # deg, to the local wall tangent
    contacts: dict                # side (+1 right, -1 left) -> dict(point, tangent (liquid -> gas), normal)
    curve_fn: object = None       # y = f(x) of a curved floor (None: flat floor y = 0)
    liquid_inside: bool = True    # False: a concave meniscus (groove, small angles), the liquid lies outside the
    #                               circle (below its centre)


def flat_cap_geometry(area: float, theta_deg: float):
    """(R, centre height above the floor, half-width) of a circular cap on a flat floor."""
    th = math.radians(theta_deg)
    R = math.sqrt(area / (th - math.sin(th) * math.cos(th)))
    return R, -R * math.cos(th), R * math.sin(th)


def groove_cap_geometry(area: float, theta_deg: float, b: float = GROOVE_B, L: float = GROOVE_L):
    """(a, R, centre height above the groove bottom, alpha (rad)) of the symmetric circular cap in the groove
    y = b (1 - cos(q x)) meeting the floor at theta_deg to the local tangent (module docstring)."""
    th = math.radians(theta_deg)
    q = 2.0 * math.pi / L

    def parts(a):
        phi = math.atan(b * q * math.sin(q * a))
        alpha = th - phi
        if abs(alpha) < 1e-9:                      # a flat meniscus: no segment, infinite radius
            return 2.0 * b * (math.sin(q * a) / q - a * math.cos(q * a)), math.inf, alpha
        R = a / math.sin(alpha)
        seg = R * R * (alpha - math.sin(alpha) * math.cos(alpha))
        strip = 2.0 * b * (math.sin(q * a) / q - a * math.cos(q * a))
        return seg + strip, R, alpha

    lo, hi = 1e-9, 0.5 * L
    # alpha must stay in (0, pi): shrink the bracket's top where theta - phi <= 0
    while th - math.atan(b * q * math.sin(q * hi)) <= 1e-6:
        hi *= 0.99
    if parts(hi)[0] < area:
        raise ValueError(f"no cap of area {area:g} m^2 at {theta_deg} deg fits one groove period")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if parts(mid)[0] < area:
            lo = mid
        else:
            hi = mid
    a = 0.5 * (lo + hi)
    _, R, alpha = parts(a)
    y_contact = b * (1.0 - math.cos(q * a))
    yc = y_contact - R * math.cos(alpha)
    return a, R, yc, alpha


def cap_scene(nx: int, h_factor: float, kind: str = "sessile", **kw) -> Scene:
    """The balance's case scene: the Fig. 9 box (10 x 5 mm), water/air, g = 0, the 'refsph' preset with
    h = h_factor dx and 3 wall layers at h = dx, 5 at 1.5 dx (the support 3h must fit in the wall); the contact
    model is set on top by models.model_scene.  kw: further case fields (theta_eq_deg, ...)."""
    layers = 3 if h_factor <= 1.0 else 5
    base = dict(name="balance", box_x=BOX[0], box_y=BOX[1], nx=nx, gravity=0.0)
    if kind == "groove":
        base.update(kind="groove", groove_amplitude=GROOVE_B, groove_wavelength=GROOVE_L)
    base.update(kw)
    sc = builtin_scene("sessile", "refsph").replace(**base)
    return apply_overrides(sc, [f"numerics.h_factor={h_factor:g}", f"wall.layers={layers}"])


def h_factor(scene: Scene) -> float:
    return scene.method.numerics.h_factor


def wall_layers(scene: Scene) -> int:
    return scene.method.wall.layers


def wall_colour(scene: Scene) -> int:
    return COLOUR[scene.method.wall.colour]


def _lattice(scene: Scene):
    dx = scene.dx
    gx = (np.arange(scene.nx) + 0.5) * dx
    gy = (np.arange(scene.ny) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy, indexing="xy")
    return np.stack([X.ravel(), Y.ravel()], 1)


def flat_cap(scene: Scene, theta_deg: float, shift_dx: float, area: float = AREA) -> CapState:
    """A lattice-sampled cap on the flat floor of `scene`'s box, its axis at box_x/2 + shift_dx dx."""
    dx = scene.dx
    R, yc, a = flat_cap_geometry(area, theta_deg)
    xc = 0.5 * scene.box_x + shift_dx * dx
    pos = _lattice(scene)
    liq = (pos[:, 0] - xc) ** 2 + (pos[:, 1] - yc) ** 2 < R * R
    walls = box_walls(scene.box_x, scene.box_y, dx, wall_layers(scene), wall_colour(scene))
    up = np.array([0.0, 1.0])
    contacts = {s: dict(point=np.array([xc + s * a, 0.0]), tangent=np.array([float(s), 0.0]), normal=up)
                for s in (1, -1)}
    return CapState(pos, np.where(liq, LIQUID, GAS).astype(np.int8), walls, xc, np.array([xc, yc]), R,
                    float(theta_deg), contacts)


def groove_function(scene: Scene, shift_dx: float):
    """The groove floor of `scene` (Eq. 28) with its bottom at box_x/2 + shift_dx dx."""
    return sinusoid(scene.groove_amplitude, scene.groove_wavelength, 0.5 * scene.box_x + shift_dx * scene.dx)


def groove_cap(scene: Scene, theta_deg: float, shift_dx: float, area: float = AREA) -> CapState:
    """A cap at the bottom of the groove (floor and drop shifted together by shift_dx dx along x): body-fitted
    rows plus lattice (`curved_floor_fluid`), liquid inside the circle (and above the floor, as all fluid is)."""
    dx = scene.dx
    b, L = scene.groove_amplitude, scene.groove_wavelength
    a, R, yc, alpha = groove_cap_geometry(area, theta_deg, b, L)
    xc = 0.5 * scene.box_x + shift_dx * dx
    f = groove_function(scene, shift_dx)
    walls = curved_floor_walls(scene.box_x, scene.box_y, dx, wall_layers(scene), f, wall_colour(scene))
    pos = curved_floor_fluid(_lattice(scene), walls.curve, scene.box_x, dx)
    inside = (pos[:, 0] - xc) ** 2 + (pos[:, 1] - yc) ** 2 < R * R
    liq = inside if R > 0 else (~inside & (pos[:, 1] < yc))      # R < 0: concave meniscus (alpha < 0)
    q = 2.0 * np.pi / L
    contacts = {}
    for s in (1, -1):
        x = xc + s * a
        slope = b * q * np.sin(q * (x - xc))
        t = np.array([1.0, slope]) / math.hypot(1.0, slope)          # left -> right
        contacts[s] = dict(point=np.array([x, float(f(x))]), tangent=s * t, normal=np.array([-t[1], t[0]]))
    return CapState(pos, np.where(liq, LIQUID, GAS).astype(np.int8), walls, xc, np.array([xc, yc]), abs(R),
                    float(theta_deg), contacts, f, R > 0)


def make_cap(scene: Scene, floor: str, theta_deg: float, shift_dx: float, area: float = AREA) -> CapState:
    return (flat_cap if floor == "flat" else groove_cap)(scene, theta_deg, shift_dx, area)


# ------------------------------------------------------------------------------------------------------------
# free-interface references (no walls, periodic box)

def periodic_scene(scene: Scene, box_y: float) -> Scene:
    """`scene` without walls or contact model: a periodic box of the same width and height box_y."""
    ny = int(math.ceil(box_y / scene.dx))
    sc = scene.replace(kind="square-drop", boundary="periodic", box_y=ny * scene.dx,
                       lump_x=min(scene.lump_x, scene.box_x), lump_y=min(scene.lump_y, ny * scene.dx))
    return apply_overrides(sc, ["contact=none"])


def free_disk(scene: Scene, shift_dx=(0.0, 0.0), area: float = AREA, radius: float | None = None):
    """A lattice disk of the given area (or radius) at the scene's resolution in a periodic square box of side
    max(box_x, 2R + 3 mm): (positions, phase, centre, radius, periodic scene)."""
    dx = scene.dx
    R = math.sqrt(area / math.pi) if radius is None else float(radius)
    n = int(math.ceil(max(scene.box_x, 2.0 * R + 3e-3) / dx))
    side = n * dx
    sc = periodic_scene(scene.replace(box_x=side, nx=n), side)
    g = (np.arange(n) + 0.5) * dx
    X, Y = np.meshgrid(g, g, indexing="xy")
    pos = np.stack([X.ravel(), Y.ravel()], 1)
    c = np.array([0.5 * side + shift_dx[0] * dx, 0.5 * side + shift_dx[1] * dx])
    liq = row2(pos - c) < R * R
    return pos, np.where(liq, LIQUID, GAS).astype(np.int8), c, R, sc


def row2(v):
    return v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1]


def free_reference(scene: Scene, cap: CapState, depth_h: float = 7.0):
    """The cap's circle with no wall: the cap's own fluid particles (same positions and phases) plus a
    continuation of the particle arrangement below the floor down to depth_h h (flat floor: the lattice rows
    below y = 0; groove: the offset layers of the curve at (l - 1/2) dx, as the dummies are laid), phased by
    the same circle, in a periodic box tall enough that nothing wraps within 6h of the cap's particles (the
    reach of Eqs. 9-14: gradC 3h, curvature another 3h).  Below the continuation there is vacuum, which does
    not enter the colour sums.  Returns (positions, phase, n_cap (the first n_cap rows are the cap's
    particles), periodic scene, y offset added to every position)."""
    dx, h = scene.dx, scene.h
    nl = int(math.ceil(depth_h * h / dx)) + 1
    if cap.curve_fn is None:
        gx = (np.arange(scene.nx) + 0.5) * dx
        gy = -(np.arange(nl) + 0.5) * dx
        X, Y = np.meshgrid(gx, gy, indexing="xy")
        below = np.stack([X.ravel(), Y.ravel()], 1)
    else:
        below, _, _ = curve_offset_layers(cap.curve_fn, 0.0, scene.box_x, dx, [-(l + 0.5) * dx for l in range(nl)])
    liq = row2(below - cap.centre) < cap.radius ** 2
    if not cap.liquid_inside:
        liq = ~liq & (below[:, 1] < cap.centre[1])
    pos = np.concatenate([cap.positions, below])
    phase = np.concatenate([cap.phase, np.where(liq, LIQUID, GAS).astype(np.int8)])
    y_lo = float(pos[:, 1].min()) - 0.5 * dx
    # 6h of gas-free margin to the periodic image: the box spans the particles plus 8h
    height = float(pos[:, 1].max()) - y_lo + 8.0 * h
    sc = periodic_scene(scene, height)
    off = -y_lo + 4.0 * h
    pos = pos + np.array([0.0, off])
    return pos, phase, len(cap.positions), sc, off
