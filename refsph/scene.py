"""Scene: every physical and numerical parameter of a run, with units, defaults and validation.

Defaults are water/air as in the paper (section 4) and the method notes (section 8): rho 1000/1 kg/m^3,
mu 1e-3/1e-4 Pa s, sigma 0.072 N/m, g 9.81 m/s^2, gamma 7/1.4, c_l = 10 m/s, c_g from equal
B = rho c^2/gamma, P_b = 0.1 B_l.  A Scene is validated on construction: an invalid value raises
`SceneError` naming the field, the value and the allowed range.  Scenes are readable from TOML.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path


class SceneError(ValueError):
    """An invalid scene parameter (the message names the field, the value and the allowed range)."""


def _f(default, unit, doc, lo=None, hi=None, lo_open=False, hi_open=False, choices=None):
    return field(default=default, metadata=dict(unit=unit, doc=doc, lo=lo, hi=hi, lo_open=lo_open,
                                                hi_open=hi_open, choices=choices))


@dataclass(frozen=True)
class Scene:
    # --- what is built -------------------------------------------------------------------------------
    kind: str = _f("sessile", "-", "scene builder", choices=("square-drop", "sessile", "groove"))
    name: str = _f("sessile", "-", "run name (output folder under logs/)")
    boundary: str = _f("box", "-", "'periodic' box (cKDTree boxsize) or closed 'box' with dummy walls",
                       choices=("periodic", "box"))
    box_x: float = _f(10e-3, "m", "domain width L_x (fluid region)", lo=0.0, lo_open=True)
    box_y: float = _f(5e-3, "m", "domain height L_y (fluid region)", lo=0.0, lo_open=True)
    nx: int = _f(50, "-", "particles across box_x (dx = box_x/nx); '50x25', '100x50', '200x100'", lo=8, hi=4000)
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
    gamma_l: float = _f(7.0, "-", "EOS exponent, liquid (Eq. 5)", lo=1.0)
    gamma_g: float = _f(1.4, "-", "EOS exponent, gas (Eq. 5)", lo=1.0)
    c_l: float = _f(10.0, "m/s", "liquid artificial sound speed", lo=0.0, lo_open=True)
    c_g: float = _f(0.0, "m/s", "gas sound speed; 0 = equal B: c_l sqrt(rho_l gamma_g/(rho_g gamma_l))", lo=0.0)
    background_pressure: float = _f(0.1, "B_l", "P_b as a fraction of B_l = rho_l c_l^2/gamma_l (Eq. 5)",
                                    lo=0.0, hi=5.0)
    # --- numerics ------------------------------------------------------------------------------------
    h_factor: float = _f(1.0, "dx", "smoothing length h/dx (paper: 1.0)", lo=0.5, hi=2.0)
    cfl_c: float = _f(1.0, "-", "CFL_c of Eq. 15 (paper 1.0)", lo=0.0, hi=2.0, lo_open=True)
    cfl_s: float = _f(0.5, "-", "CFL_s of Eq. 16 (paper 0.5)", lo=0.0, hi=2.0, lo_open=True)
    cfl_mu: float = _f(0.125, "-", "CFL_mu of Eq. 17 (paper 0.125)", lo=0.0, hi=1.0, lo_open=True)
    integrator: str = _f("kdk", "-", "'kdk' (one force evaluation a step) or 'pc' (midpoint predictor-corrector)",
                         choices=("kdk", "pc"))
    skin: float = _f(0.3, "h", "Verlet skin; the list is rebuilt once a particle moved more than skin/2",
                     lo=0.0, hi=3.0)
    curvature_scheme: str = _f("renormalised", "-", "'paper' (Eq. 13 as printed) or 'renormalised' (tensor "
                               "normalisation, deviation D8)", choices=("paper", "renormalised"))
    curvature_correction: bool = _f(True, "-", "refer the Eq. 13 curvature to the interface (deviation D7)")
    colour_gradient_correction: bool = _f(False, "-", "experimental (D22): multiply the Eq. 12 colour gradient by "
                                          "the inverse of the kernel-gradient matrix L_i = sum_j V_j r_ji (x) "
                                          "grad_i W_ij")
    viscosity_eta2: float = _f(0.01, "h^2", "eta^2 in Eq. 8 (Morris: 0.01 h^2; paper text (0.01h)^2)", lo=0.0, hi=1.0,
                               lo_open=True)
    # --- walls ---------------------------------------------------------------------------------------
    wall_layers: int = _f(3, "-", "dummy particle layers (>= 3 for the 3h support)", lo=3, hi=8)
    wall_pressure: str = _f("summation", "-", "dummy pressure: 'summation' (fixed particles with their own "
                            "summation density and EOS: energy-conserving, deviation D15) or 'adami' (Adami 2012 "
                            "extrapolation)", choices=("summation", "adami"))
    wall_slip: str = _f("no-slip", "-", "'no-slip' (ghost velocity) or 'free-slip'", choices=("no-slip", "free-slip"))
    wall_colour: str = _f("none", "-", "fixed colour type of the dummies: 'none' (not in Eqs. 10-14), 'gas', "
                          "'liquid'", choices=("none", "gas", "liquid"))
    # --- contact angle (paper section 3) ---------------------------------------------------------------
    contact_angle: bool = _f(False, "-", "virtual-interface contact angle on the floor (needs walls)")
    theta_eq_deg: float = _f(60.0, "deg", "equilibrium contact angle theta_eq", lo=0.0, hi=180.0, lo_open=True,
                             hi_open=True)
    delta_theta_deg: float = _f(0.0, "deg", "correction angle of Eq. 27 (theta'_eq = theta_eq + delta)", lo=-30.0,
                                hi=30.0)
    adjust_radius: float = _f(3.0, "h", "radius r_v of the adjusting-force region around p' (Eqs. 20-21)", lo=0.5,
                              hi=6.0)
    adjust_delta: float = _f(1.0, "sigma", "delta of Eq. 21 in units of sigma (paper: 1)", lo=0.0, hi=10.0)
    adjust_variant: str = _f("paper", "-", "'paper' (Eq. 21 with kappa_i), 'kink' (kappa_i minus the drop's own "
                             "curvature next to the region, deviation D16) or 'young' (Eq. 19 at the measured "
                             "angle, D19; on a curved floor against the local tangent)",
                             choices=("paper", "kink", "young"))
    virtual_line_anchor: str = _f("p", "-", "where the desired contact line of the dummy typing is anchored: 'p' "
                                  "(through p, the l-g midpoint, deviation D17), 'p_wall' (through p', as printed) "
                                  "or 'fit' (at the measured-angle fit's crossing with a curved floor, D25; needs "
                                  "adjust_variant = 'young')", choices=("p", "p_wall", "fit"))
    typing_samples: int = _f(1, "-", "N > 1: Eq. 9's force is the mean over N dummy typings, each with the desired "
                             "lines shifted along the wall by offsets spread evenly over one dx (deviation D28: one "
                             "dummy's change of type is then a step of 1/N); 1: one typing (the paper)", lo=1, hi=9)
    typing_play: float = _f(0.0, "dx", "half-width of a play on the typed lines' wall points (deviation D29): the "
                            "typing holds while a line moves by less than twice it and follows a moving line that far "
                            "behind; 0: the line of this step (the paper)", lo=0.0, hi=2.0)
    young_band: float = _f(1.5, "dx", "lower edge above the wall of the 4.5 dx tall local-fit band that measures the "
                           "angle of the 'young' variant (D19)", lo=0.5, hi=20.0)
    young_sensor: str = _f("fit", "-", "how the 'young' variant reads its angle: 'fit' (the free quadratic of the "
                           "4.5 dx band, D19) or 'arc' (the same band with the quadratic's curvature fixed to that "
                           "of the side's interface up to young_curvature_band dx, D27)", choices=("fit", "arc"))
    young_curvature_band: float = _f(12.0, "dx", "upper edge above the wall of the band whose quadratic gives the "
                                     "interface curvature of young_sensor = 'arc' (D27)", lo=6.0, hi=40.0)
    young_integral_time: float = _f(0.0, "s", "integral time tau_I of the 'young' variant's integral action "
                                    "(D23): dI/dt = (cos theta_eq - cos theta)/tau_I, F = sigma (cos theta_eq - "
                                    "cos theta + I); 0: off (Eq. 19 alone)", lo=0.0, hi=10.0)
    young_integral_window: float = _f(10.0, "deg", "D23 integrates only while |theta - theta_eq| is below this "
                                      "(no wind-up while the drop spreads)", lo=0.0, lo_open=True, hi=90.0)
    young_integral_deadband: float = _f(1.0, "deg", "D23 holds I while |theta - theta_eq| is below this (the fit's "
                                        "sample noise near theta_eq is not integrated)", lo=0.0, hi=10.0)
    young_gain: float = _f(1.0, "-", "gain k of the 'young' variant's proportional part (D26): F = sigma (k (cos "
                           "theta_eq - cos theta) + I); 1: Eq. 19 as D19 uses it; 0: the integral (D23) alone; "
                           "above 1: stronger than Eq. 19 (against the dummy-typing kicks)", lo=0.0, hi=10.0)
    young_line_friction: float = _f(0.0, "Pa s", "contact-line friction zeta of the 'young' variant (D24): F "
                                    "loses zeta U, U the adjusted particles' mean velocity along tau_w "
                                    "(dissipative: the force's power is -zeta U^2); 0: off", lo=0.0, hi=100.0)
    contact_detection: str = _f("first-layer", "-", "how l and g are found: 'first-layer' rule or 'dilts' "
                                "(arc coverage, section 3.3)", choices=("first-layer", "dilts"))
    dilts_radius: float = _f(1.5, "h", "coverage radius of the Dilts test (paper: 3h)", lo=0.5, hi=3.0)
    # --- run -----------------------------------------------------------------------------------------
    t_end: float = _f(0.01, "s", "physical end time", lo=0.0, lo_open=True)
    max_steps: int = _f(0, "-", "stop after this many steps (0: no limit)", lo=0)
    dt_floor: float = _f(1e-3, "dt_0", "stop if dt falls below this fraction of the first dt", lo=0.0, hi=1.0)
    check_every: int = _f(1, "-", "invariant checks every N steps (0: off)", lo=0)
    stop_at_rest: bool = _f(False, "-", "stop before t_end once the run is at rest (refsph.rest: kinetic energy "
                            "below rest_ke_fraction of its peak and contact points still over rest_window)")
    rest_window: float = _f(5e-3, "s", "stop_at_rest: time over which the run must stay at rest", lo=0.0,
                            lo_open=True)
    rest_ke_fraction: float = _f(1e-3, "-", "stop_at_rest: kinetic energy limit, a fraction of its peak", lo=0.0,
                                 hi=1.0, lo_open=True)
    rest_contact_dx: float = _f(0.5, "dx", "stop_at_rest: largest motion of a contact point p' over the window",
                                lo=0.0, lo_open=True)

    # ------------------------------------------------------------------------------------------------
    def __post_init__(self):
        for f in fields(self):
            _check_field(f, getattr(self, f.name))
        self._check_geometry()

    @property
    def dx(self) -> float:
        return self.box_x / self.nx

    @property
    def ny(self) -> int:
        return int(round(self.box_y / self.dx))

    @property
    def h(self) -> float:
        return self.h_factor * self.dx

    @property
    def B_l(self) -> float:
        return self.rho_l * self.c_l ** 2 / self.gamma_l

    @property
    def c_gas(self) -> float:
        """Gas sound speed: the given c_g, or from equal B = rho c^2/gamma (method notes, section 8)."""
        if self.c_g > 0:
            return self.c_g
        return self.c_l * math.sqrt(self.rho_l * self.gamma_g / (self.rho_g * self.gamma_l))

    @property
    def p_b(self) -> float:
        return self.background_pressure * self.B_l

    def _check_geometry(self):
        dx = self.dx
        ny = self.box_y / dx
        if abs(ny - round(ny)) > 1e-6:
            raise SceneError(f"box_y = {self.box_y!r} m: must be a whole number of dx = box_x/nx = {dx:.6g} m "
                             f"(box_y/dx = {ny:.6g})")
        support = 3.0 * self.h
        for name in ("lump_x", "lump_y"):
            v = getattr(self, name)
            if v < support:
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
        th = self.theta_eq_deg + self.delta_theta_deg
        if not 0.0 < th < 180.0:
            raise SceneError(f"delta_theta_deg = {self.delta_theta_deg!r}: theta_eq_deg + delta_theta_deg = {th:g} "
                             f"must lie in (0, 180) deg")
        if self.young_integral_time > 0 and self.adjust_variant != "young":
            raise SceneError(f"young_integral_time = {self.young_integral_time!r} s: the integral action (D23) acts "
                             f"on the measured-angle force; it needs adjust_variant = 'young' (got "
                             f"{self.adjust_variant!r}), or young_integral_time = 0")
        if self.young_gain == 0 and not self.young_integral_time > 0:
            raise SceneError(f"young_gain = 0: without its proportional part the measured-angle force is the "
                             f"integral alone (D23); it needs young_integral_time > 0 (got "
                             f"{self.young_integral_time!r}), or young_gain in (0, 10]")
        if self.young_line_friction > 0 and self.adjust_variant != "young":
            raise SceneError(f"young_line_friction = {self.young_line_friction!r} Pa s: the contact-line friction "
                             f"(D24) acts on the measured-angle force; it needs adjust_variant = 'young' (got "
                             f"{self.adjust_variant!r}), or young_line_friction = 0")
        if self.virtual_line_anchor == "fit" and (self.adjust_variant != "young" or self.kind != "groove"):
            raise SceneError(f"virtual_line_anchor = 'fit': the anchor at the measured-angle fit's crossing (D25) "
                             f"needs adjust_variant = 'young' (got {self.adjust_variant!r}) on a curved floor "
                             f"(kind = 'groove', got {self.kind!r}); allowed otherwise: 'p', 'p_wall'")
        if self.typing_samples > 1 and (self.kind == "groove" or not self.contact_angle):
            raise SceneError(f"typing_samples = {self.typing_samples!r}: the shifted typings (D28) are for the "
                             f"contact line on a flat floor; it needs contact_angle = true (got {self.contact_angle!r}) "
                             f"and kind 'sessile' (got {self.kind!r}), or typing_samples = 1")
        if self.typing_play > 0 and (self.kind == "groove" or not self.contact_angle):
            raise SceneError(f"typing_play = {self.typing_play!r} dx: the play on the typed lines (D29) is for the "
                             f"contact line on a flat floor; it needs contact_angle = true (got {self.contact_angle!r}) "
                             f"and kind 'sessile' (got {self.kind!r}), or typing_play = 0")
        if self.young_sensor != "fit" and self.adjust_variant != "young":
            raise SceneError(f"young_sensor = {self.young_sensor!r}: the angle reading of the measured-angle force "
                             f"(D27) needs adjust_variant = 'young' (got {self.adjust_variant!r}), or young_sensor "
                             f"= 'fit'")
        if self.young_sensor == "arc" and self.young_curvature_band <= self.young_band + 4.5:
            raise SceneError(f"young_curvature_band = {self.young_curvature_band!r} dx: must lie above the angle "
                             f"band's upper edge young_band + 4.5 = {self.young_band + 4.5!r} dx")
        if self.young_integral_deadband >= self.young_integral_window:
            raise SceneError(f"young_integral_deadband = {self.young_integral_deadband!r} deg: must be below "
                             f"young_integral_window = {self.young_integral_window!r} deg")
        if self.boundary == "box" and self.wall_layers * dx < 3.0 * self.h * (1 - 1e-9):
            need = math.ceil(3.0 * self.h / dx - 1e-9)
            raise SceneError(f"wall_layers = {self.wall_layers!r}: the dummy layers must cover the kernel support "
                             f"3h = {3.0 * self.h / dx:g} dx (h_factor = {self.h_factor:g}); allowed range "
                             f"[{need}, 8]")
        if self.contact_angle and not self.sigma > 0:
            raise SceneError(f"sigma = {self.sigma!r}: contact_angle = true needs surface tension (allowed: sigma > 0 "
                             f"N/m, or contact_angle = false)")
        if self.contact_angle and self.boundary != "box":
            raise SceneError(f"contact_angle = true needs a wall: boundary = {self.boundary!r} (allowed: 'box')")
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
        # the surface points (spacing dx) must resolve the crests; deeper dummy layers are cut there (D20)
        if b > 0 and L * L / (4.0 * math.pi ** 2 * b) < self.dx * (1 - 1e-9):
            bmax = L * L / (4.0 * math.pi ** 2 * self.dx)
            raise SceneError(f"groove_amplitude = {b!r} m: the crest radius of curvature L^2/(4 pi^2 b) = "
                             f"{L * L / (4.0 * math.pi ** 2 * b):.6g} m is below the particle spacing dx = "
                             f"{self.dx:.6g} m (allowed range [0, {bmax:.6g}] m for groove_wavelength = {L:g} m)")

    # ------------------------------------------------------------------------------------------------
    def replace(self, **changes) -> "Scene":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def field_table(cls) -> list[tuple[str, object, str, str]]:
        return [(f.name, f.default, f.metadata["unit"], f.metadata["doc"]) for f in fields(cls)]


def _allowed(md) -> str:
    """' (allowed range [lo, hi] unit)' or ' (allowed values ...)' of a field's metadata, or ''."""
    if md["choices"] is not None:
        return f" (allowed values {', '.join(map(repr, md['choices']))})"
    lo, hi = md["lo"], md["hi"]
    if lo is None and hi is None:
        return ""
    lb = "(" if md["lo_open"] else "["
    rb = ")" if md["hi_open"] else "]"
    return f" (allowed range {lb}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{rb} {md['unit']})"


def _check_field(f, value):
    md = f.metadata
    name = f.name
    typ = f.type if isinstance(f.type, type) else {"str": str, "float": float, "int": int, "bool": bool}[f.type]
    if typ is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{name} = {value!r}: must be true or false")
        return
    if typ is str:
        if not isinstance(value, str):
            raise SceneError(f"{name} = {value!r}: must be a string{_allowed(md)}")
    elif typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(f"{name} = {value!r}: must be an integer{_allowed(md)}")
    elif typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{name} = {value!r}: must be a number{_allowed(md) or ' (' + md['unit'] + ')'}")
        if not math.isfinite(value):
            raise SceneError(f"{name} = {value!r}: must be finite{_allowed(md)}")
    if md["choices"] is not None and value not in md["choices"]:
        raise SceneError(f"{name} = {value!r}: allowed values are {', '.join(map(repr, md['choices']))}")
    lo, hi = md["lo"], md["hi"]
    if lo is not None or hi is not None:
        bad = (lo is not None and (value < lo or (md["lo_open"] and value == lo))) or \
              (hi is not None and (value > hi or (md["hi_open"] and value == hi)))
        if bad:
            lb = "(" if md["lo_open"] else "["
            rb = ")" if md["hi_open"] else "]"
            rng = f"{lb}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{rb}"
            raise SceneError(f"{name} = {value!r}: allowed range {rng} {md['unit']}")


FIELD_TYPES = {f.name: (f.type if isinstance(f.type, type) else
                        {"str": str, "float": float, "int": int, "bool": bool}[f.type]) for f in fields(Scene)}
_KIND = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def parse_value(name: str, text: str):
    """Parse a command-line `FIELD=VALUE` value to the field's type (error names the field)."""
    if name not in FIELD_TYPES:
        raise SceneError(f"unknown scene field {name!r}; known fields: {', '.join(FIELD_TYPES)}")
    typ = FIELD_TYPES[name]
    try:
        if typ is bool:
            low = text.strip().lower()
            if low not in ("true", "false", "1", "0", "yes", "no", "on", "off"):
                raise ValueError
            return low in ("true", "1", "yes", "on")
        if typ is int:
            return int(text)
        if typ is float:
            return float(text)
        return text
    except ValueError:
        md = next(f.metadata for f in fields(Scene) if f.name == name)
        raise SceneError(f"{name} = {text!r}: must be {_KIND[typ]}{_allowed(md)}") from None


def apply_overrides(scene: Scene, assignments: list[str]) -> Scene:
    """Apply `FIELD=VALUE` strings; `resolution=NXxNY` is shorthand for nx (and checks NY)."""
    changes = {}
    for a in assignments:
        if "=" not in a:
            raise SceneError(f"--set {a!r}: expected FIELD=VALUE")
        k, v = a.split("=", 1)
        k = k.strip()
        if k == "resolution":
            try:
                nx, ny = (int(s) for s in v.lower().split("x"))
            except ValueError:
                raise SceneError(f"resolution = {v!r}: expected NXxNY, e.g. 100x50") from None
            if nx < 1 or ny < 1:
                nx_md = next(f.metadata for f in fields(Scene) if f.name == "nx")
                raise SceneError(f"resolution = {v!r}: NX and NY must be >= 1{_allowed(nx_md).replace('allowed', 'nx allowed')}")
            box_y = changes.get("box_y", scene.box_y)
            box_x = changes.get("box_x", scene.box_x)
            if abs(box_y / (box_x / nx) - ny) > 1e-6:
                raise SceneError(f"resolution = {v!r}: box {box_x:g} x {box_y:g} m gives "
                                 f"{nx}x{box_y / (box_x / nx):g}, not {nx}x{ny}")
            changes["nx"] = nx
        else:
            changes[k] = parse_value(k, v)
    return scene.replace(**changes)


def load_toml(path: str | Path, base: Scene | None = None) -> Scene:
    """Read a scene from TOML (top-level keys are Scene fields; optional `base = "sessile"`)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as e:
        raise SceneError(f"scene file {str(path)!r}: cannot be read ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"scene file {str(path)!r}: not valid TOML ({e})") from None
    except UnicodeDecodeError as e:
        raise SceneError(f"scene file {str(path)!r}: not UTF-8 text, so not TOML ({e.reason} at byte {e.start})") from None
    from .scenes import BUILTIN, builtin_scene
    if "base" in data:
        b = data.pop("base")
        if not isinstance(b, str) or b not in BUILTIN:
            raise SceneError(f"scene file {str(path)!r}: base = {b!r}: allowed values {', '.join(map(repr, BUILTIN))}")
        base = builtin_scene(b)
    base = base or Scene()
    unknown = [k for k in data if k not in FIELD_TYPES]
    if unknown:
        raise SceneError(f"scene file {str(path)!r}: unknown field(s) {', '.join(map(repr, unknown))}")
    for k, v in data.items():
        if FIELD_TYPES[k] is float and isinstance(v, int) and not isinstance(v, bool):
            data[k] = float(v)
    try:
        return base.replace(**data)
    except SceneError as e:
        raise SceneError(f"scene file {str(path)!r}: {e}") from None


def dump_toml(scene: Scene) -> str:
    out = []
    for k, v in scene.to_dict().items():
        if isinstance(v, bool):
            out.append(f"{k} = {'true' if v else 'false'}")
        elif isinstance(v, str):
            out.append(f'{k} = "{v}"')
        else:
            out.append(f"{k} = {v!r}")
    return "\n".join(out) + "\n"
