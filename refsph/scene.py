"""Scene: a case (geometry, fluids, run control) plus a method (`refsph.method`: numerics, wall model, contact
model), with units, defaults and validation.

Defaults are water/air as in the paper (section 4) and the method notes (section 8): rho 1000/1 kg/m^3,
mu 1e-3/1e-4 Pa s, sigma 0.072 N/m, g 9.81 m/s^2; the method defaults to the `refsph` preset.  A Scene is
validated on construction: an invalid value raises `SceneError` naming the field, the value and the allowed
range.  Scenes are readable from TOML: case fields at the top level, `preset = "..."`, and `[method.numerics]`,
`[method.wall]`, `[method.contact]`, `[method.contact.adjust]` tables of overrides (`refsph.scenes.load_toml`).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields

from .fields import SceneError, _f, check_field, field_type, parse_text
from .timestep import gas_sound_speed
from .method import (DEFAULT_PRESET, PRESETS, Method, method_field_rows, method_from_dict, preset, with_override)

__all__ = ["Scene", "SceneError", "apply_overrides", "parse_value", "nx_for_resolution", "resolution_name"]

# The paper names its flat-floor resolutions by particles across the box (Fig. 9: "Particle spacing: 100x50") but
# does not give the box; refsph assumes 10 x 5 mm (so 100x50 is dx = 0.1 mm, the groove cases' stated spacing).
# `resolution = NXxNY` names that spacing in any box: dx = PAPER_BOX[0] / NX (nx = box_x / dx).
PAPER_BOX = (10e-3, 5e-3)


def nx_for_resolution(text, box_x: float, box_y: float) -> int:
    """nx of a box for the paper's resolution name `text` = "NXxNY": the spacing dx = 10 mm / NX = 5 mm / NY of
    NX x NY particles across the paper's 10 x 5 mm box (PAPER_BOX), nx = box_x / dx, which must be a whole number,
    as box_y / dx.  SceneError (one line, the allowed values) otherwise."""
    if not isinstance(text, str):
        raise SceneError(f"resolution = {text!r}: must be a string \"NXxNY\", e.g. \"100x50\"")
    try:
        nx_p, ny_p = (int(s) for s in text.lower().split("x"))
    except ValueError:
        raise SceneError(f"resolution = {text!r}: expected NXxNY, e.g. 100x50") from None
    if nx_p < 1 or ny_p < 1:
        raise SceneError(f"resolution = {text!r}: NX and NY must be >= 1 (allowed: NXxNY with NY = NX/2, e.g. 100x50)")
    if nx_p != 2 * ny_p:
        raise SceneError(f"resolution = {text!r}: NXxNY names the spacing of NX x NY particles across the paper's "
                         f"10 x 5 mm box, so NY = NX/2 (allowed: e.g. {nx_p}x{nx_p / 2:g}, 100x50, 200x100)")
    dx = PAPER_BOX[0] / nx_p
    nx, ny = box_x / dx, box_y / dx
    if abs(nx - round(nx)) > 1e-6 or abs(ny - round(ny)) > 1e-6:
        raise SceneError(f"resolution = {text!r}: its spacing dx = {dx:.6g} m does not divide the box {box_x:g} x "
                         f"{box_y:g} m ({nx:.6g} x {ny:.6g} particles); set nx instead")
    return int(round(nx))


def resolution_name(dx: float) -> str:
    """The paper's name "NXxNY" of the spacing dx (`nx_for_resolution`), or "dx = ... m" where it has none."""
    nx_p = PAPER_BOX[0] / dx
    if abs(nx_p - round(nx_p)) < 1e-6 and round(nx_p) % 2 == 0:
        return f"{round(nx_p)}x{round(nx_p) // 2}"
    return f"dx = {dx:.6g} m"


@dataclass(frozen=True)
class Scene:
    # --- what is built -------------------------------------------------------------------------------
    kind: str = _f("sessile", "-", "scene builder", choices=("square-drop", "sessile", "groove"))
    name: str = _f("sessile", "-", "run name (output folder under logs/)")
    boundary: str = _f("box", "-", "'periodic' box (cKDTree boxsize) or closed 'box' with dummy walls",
                       choices=("periodic", "box"))
    box_x: float = _f(10e-3, "m", "domain width L_x (fluid region)", lo=0.0, lo_open=True)
    box_y: float = _f(5e-3, "m", "domain height L_y (fluid region)", lo=0.0, lo_open=True)
    nx: int = _f(50, "-", "particles across box_x (dx = box_x/nx); or --set resolution=NXxNY, the paper's names of dx "
                 "(10 mm / NX: 50x25, 100x50, 200x100)", lo=8, hi=4000)
    lump_x: float = _f(2.6e-3, "m", "liquid lump width l_x", lo=0.0, lo_open=True)
    lump_y: float = _f(1.3e-3, "m", "liquid lump height l_y", lo=0.0, lo_open=True)
    lump_offset_x: float = _f(0.0, "m", "lump centre offset from the box centre along x")
    perturbation: float = _f(0.0, "dx", "random initial position perturbation amplitude (seeded)", lo=0.0, hi=0.3)
    seed: int = _f(0, "-", "random seed", lo=0)
    groove_amplitude: float = _f(1e-3, "m", "'groove' scene: b of Eq. 28, floor y = b (1 - cos(2 pi (x - box_x/2)/L)) "
                                 "(0: flat floor)", lo=0.0)
    groove_wavelength: float = _f(8e-3, "m", "'groove' scene: wavelength L of Eq. 28", lo=0.0, lo_open=True)
    # --- fluids --------------------------------------------------------------------------------------
    rho_l: float = _f(1000.0, "kg/m^3", "liquid reference density", lo=0.0, lo_open=True)
    rho_g: float = _f(1.0, "kg/m^3", "gas reference density", lo=0.0, lo_open=True)
    mu_l: float = _f(1e-3, "Pa s", "liquid dynamic viscosity", lo=0.0)
    mu_g: float = _f(1e-4, "Pa s", "gas dynamic viscosity", lo=0.0)
    sigma: float = _f(0.072, "N/m", "liquid-gas surface tension (beta in Eq. 16)", lo=0.0)
    gravity: float = _f(9.81, "m/s^2", "gravity magnitude, acting along -y (0 switches the term off)", lo=0.0)
    theta_eq_deg: float = _f(60.0, "deg", "equilibrium contact angle theta_eq of the floor (read by the contact "
                             "model)", lo=0.0, hi=180.0, lo_open=True, hi_open=True)
    # --- run -----------------------------------------------------------------------------------------
    t_end: float = _f(0.01, "s", "physical end time", lo=0.0, lo_open=True)
    max_steps: int = _f(0, "-", "stop after this many steps (0: no limit)", lo=0)
    dt_floor: float = _f(1e-3, "dt_0", "stop if dt falls below this fraction of the first dt", lo=0.0, hi=1.0)
    check_every: int = _f(1, "-", "invariant checks every N steps (0: off)", lo=0)
    stop_at_rest: bool = _f(False, "-", "stop before t_end once the run is at rest (refsph.rest: kinetic energy "
                            "below rest_ke_fraction of its peak, contact points and Young angle still over "
                            "rest_window)")
    rest_window: float = _f(5e-3, "s", "stop_at_rest: time over which the run must stay at rest", lo=0.0,
                            lo_open=True)
    rest_ke_fraction: float = _f(1e-3, "-", "stop_at_rest: kinetic energy limit, a fraction of its peak", lo=0.0,
                                 hi=1.0, lo_open=True)
    rest_contact_dx: float = _f(0.5, "dx", "stop_at_rest: largest motion of a contact point p' over the window",
                                lo=0.0, lo_open=True)
    rest_angle_deg: float = _f(0.1, "deg", "stop_at_rest: largest change of the drop's Young angle over the window "
                               "(flat floor)", lo=0.0, lo_open=True)

    # --- method -------------------------------------------------------------------------------------
    method: Method = field(default_factory=lambda: PRESETS[DEFAULT_PRESET])

    # ------------------------------------------------------------------------------------------------
    def __post_init__(self):
        for f in fields(self):
            if f.name != "method":
                check_field(f, getattr(self, f.name))
        if not isinstance(self.method, Method):
            raise SceneError(f"method = {self.method!r}: must be a refsph.method.Method")
        self._check_geometry()

    @property
    def dx(self) -> float:
        return self.box_x / self.nx

    @property
    def ny(self) -> int:
        return int(round(self.box_y / self.dx))

    @property
    def numerics(self):
        return self.method.numerics

    @property
    def h(self) -> float:
        return self.method.numerics.h_factor * self.dx

    @property
    def contact_on(self) -> bool:
        """A contact model acts (a method with a contact model, on a scene with walls)."""
        return self.method.contact is not None and self.boundary == "box"

    @property
    def typed_contact(self) -> bool:
        """A contact model that types the dummies and tracks triple points (the virtual interfaces) acts."""
        return self.contact_on and getattr(self.method.contact, "types_dummies", False)

    @property
    def B_l(self) -> float:
        n = self.method.numerics
        return self.rho_l * n.c_l ** 2 / n.gamma_l

    @property
    def c_l(self) -> float:
        return self.method.numerics.c_l

    @property
    def c_gas(self) -> float:
        """Gas sound speed: the given c_g, or by `numerics.c_g_rule` (`gas_sound_speed`)."""
        n = self.method.numerics
        if n.c_g > 0:
            return n.c_g
        return gas_sound_speed(n.c_g_rule, n.c_l, self.rho_l, self.rho_g, n.gamma_l, n.gamma_g, self.h, self.sigma,
                               n.cfl_c, n.cfl_s)

    @property
    def p_b(self) -> float:
        return self.method.numerics.background_pressure * self.B_l

    def _check_geometry(self):
        dx = self.dx
        ny = self.box_y / dx
        if abs(ny - round(ny)) > 1e-6:
            raise SceneError(f"box_y = {self.box_y!r} m: must be a whole number of dx = box_x/nx = {dx:.6g} m "
                             f"(box_y/dx = {ny:.6g})")
        support = 3.0 * self.h
        for name in ("lump_x", "lump_y"):
            v = getattr(self, name)
            if v < support * (1.0 - 1e-9):      # equal to 3h in decimal (0.9 mm at h = 0.3 mm) is allowed
                raise SceneError(f"{name} = {v!r} m: the lump must be at least the kernel support 3h = "
                                 f"{support:.6g} m (allowed range [{support:.6g}, box])")
        half = 0.5 * self.box_x
        left = half + self.lump_offset_x - 0.5 * self.lump_x
        right = half + self.lump_offset_x + 0.5 * self.lump_x
        if left < 0 or right > self.box_x + 1e-12:
            raise SceneError(f"lump_offset_x = {self.lump_offset_x!r} m with lump_x = {self.lump_x!r} m: the lump "
                             f"[{left:.6g}, {right:.6g}] m lies outside the box [0, {self.box_x:.6g}] m")
        if self.lump_y > self.box_y:
            raise SceneError(f"lump_y = {self.lump_y!r} m: exceeds box_y = {self.box_y!r} m "
                             f"(allowed range [3h, box_y])")
        m = self.method
        if m.contact is not None and hasattr(m.contact, "delta_theta_deg"):
            th = self.theta_eq_deg + m.contact.delta_theta_deg
            if not 0.0 < th < 180.0:
                raise SceneError(f"contact.delta_theta_deg = {m.contact.delta_theta_deg!r}: theta_eq_deg + "
                                 f"delta_theta_deg = {th:g} must lie in (0, 180) deg")
        if self.boundary == "box" and m.wall.layers * dx < 3.0 * self.h * (1 - 1e-9):
            need = math.ceil(3.0 * self.h / dx - 1e-9)
            raise SceneError(f"wall.layers = {m.wall.layers!r}: the dummy layers must cover the kernel support "
                             f"3h = {3.0 * self.h / dx:g} dx (numerics.h_factor = {m.numerics.h_factor:g}); allowed "
                             f"range [{need}, 8]")
        if self.contact_on and not self.sigma > 0:
            raise SceneError(f"sigma = {self.sigma!r}: a contact model needs surface tension (allowed: sigma > 0 "
                             f"N/m, or contact = 'none')")
        if self.kind == "groove":
            self._check_groove()
        if self.kind == "sessile" and self.boundary != "box":
            raise SceneError(f"boundary = {self.boundary!r}: the 'sessile' scene needs a floor "
                             f"(allowed: 'box')")

    def _check_groove(self):
        """The sinusoidal floor must fit in the box and its crests must be resolved by the surface points."""
        if self.boundary != "box":
            raise SceneError(f"boundary = {self.boundary!r}: the 'groove' scene needs walls (allowed: 'box')")
        b, L = self.groove_amplitude, self.groove_wavelength
        if 2.0 * b > 0.5 * self.box_y:
            raise SceneError(f"groove_amplitude = {b!r} m: the crests (2b high) must stay in the lower half of the box "
                             f"(allowed range [0, {0.25 * self.box_y:.6g}] m)")
        # the surface points (spacing dx) must resolve the crests; deeper dummy layers are cut there (D15)
        if b > 0 and L * L / (4.0 * math.pi ** 2 * b) < self.dx * (1 - 1e-9):
            bmax = L * L / (4.0 * math.pi ** 2 * self.dx)
            raise SceneError(f"groove_amplitude = {b!r} m: the crest radius of curvature L^2/(4 pi^2 b) = "
                             f"{L * L / (4.0 * math.pi ** 2 * b):.6g} m is below the particle spacing dx = "
                             f"{self.dx:.6g} m (allowed range [0, {bmax:.6g}] m for groove_wavelength = {L:g} m)")

    # ------------------------------------------------------------------------------------------------
    def replace(self, **changes) -> "Scene":
        """A copy with case fields (and `method`) changed; method fields by dotted path: `override`."""
        bad = [k for k in changes if k not in FIELD_TYPES and k != "method"]
        if bad:
            raise SceneError(f"unknown scene field(s) {', '.join(map(repr, bad))}; method fields are set by "
                             f"dotted path (numerics.h_factor, wall.layers, contact.anchor, ...): Scene.override")
        return dataclasses.replace(self, **changes)

    def override(self, changes: dict) -> "Scene":
        """A copy with fields changed by name: case fields, `preset`, or dotted method paths."""
        case, m = {}, self.method
        if "preset" in changes:
            m = preset(changes["preset"])
        for k, v in changes.items():
            if k == "preset":
                continue
            if "." in k or k in ("wall", "contact"):
                m = with_override(m, k, v)
            else:
                case[k] = v
        return self.replace(method=m, **case)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "method"}
        d["method"] = self.method.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Scene":
        """The inverse of `to_dict` (the scene of a checkpoint, summary or recording).  A method field that the
        stored form lacks (written before the field existed) takes its model's own default, which is the behaviour
        of the code that wrote it (e.g. contact.update_every = 1 before D42), not the preset's."""
        if not isinstance(d, dict):
            raise SceneError(f"scene = {d!r}: must be a table of scene fields")
        d = dict(d)
        md = d.pop("method", None)
        m = method_from_dict(md, None if md is None else Method())
        unknown = [k for k in d if k not in FIELD_TYPES]
        if unknown:
            raise SceneError(f"unknown scene field(s) {', '.join(map(repr, unknown))}")
        return cls(method=m, **d)

    def describe(self) -> str:
        """The resolved scene: every case field and the method tree, one line each."""
        rows = [f"{k:<22} {v!r}" for k, v in self.to_dict().items() if k != "method"]
        rows += [f"{n:<22} {v!r}" for n, v, u, doc in method_field_rows(self.method)]
        return "\n".join(rows)

    @classmethod
    def field_table(cls, scene: "Scene | None" = None) -> list[tuple[str, object, str, str]]:
        """(name, value, unit, doc) of every case field and method field, with `scene`'s values."""
        scene = scene or cls()
        rows = [(f.name, getattr(scene, f.name), f.metadata["unit"], f.metadata["doc"]) for f in fields(cls)
                if f.name != "method"]
        return rows + method_field_rows(scene.method)


FIELD_TYPES = {f.name: field_type(f) for f in fields(Scene) if f.name != "method"}


def parse_value(name: str, text: str):
    """Parse a command-line `FIELD=VALUE` value of a case field to the field's type (error names the field)."""
    if name not in FIELD_TYPES:
        raise SceneError(f"unknown scene field {name!r}; case fields: {', '.join(FIELD_TYPES)}; method fields by "
                         f"dotted path (numerics.h_factor, wall.layers, contact.anchor, contact.adjust.radius, ...)")
    f = next(f for f in fields(Scene) if f.name == name)
    return parse_text(f, text, name)


def apply_overrides(scene: Scene, assignments: list[str]) -> Scene:
    """Apply `FIELD=VALUE` strings: case fields, `preset=NAME`, dotted method fields (`numerics.h_factor=1.5`,
    `wall=adami`, `contact.adjust=eq21`); `resolution=NXxNY` is shorthand for nx: the spacing the paper calls NXxNY
    (`nx_for_resolution`, dx = 10 mm / NX) in the box the other assignments give, whatever their order."""
    changes = []                       # applied in the order given (a model kind resets that model's fields)
    resolution = None
    for a in assignments:
        if "=" not in a:
            raise SceneError(f"--set {a!r}: expected FIELD=VALUE")
        k, v = a.split("=", 1)
        k = k.strip()
        if k == "resolution":
            resolution = v                 # resolved below, in the final box
        elif k == "preset":
            changes.append(("preset", v))
        elif "." in k or k in ("wall", "contact"):
            changes.append((k, v))
        else:
            changes.append((k, parse_value(k, v)))
    case, m = {}, scene.method
    for k, v in changes:
        if k == "preset":
            m = preset(v)
        elif "." in k or k in ("wall", "contact"):
            m = with_override(m, k, v)
        else:
            case[k] = v
    if resolution is not None:
        case["nx"] = nx_for_resolution(resolution, case.get("box_x", scene.box_x), case.get("box_y", scene.box_y))
    return scene.replace(method=m, **case)
