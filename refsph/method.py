"""The method: a small tree of frozen dataclasses, one type per model, and the named presets.

    Method(numerics=Numerics(...),
           wall=SummationWall(...) | AdamiWall(...),
           contact=None | VirtualInterface(..., adjust=None | Eq21(...) | MeasuredAngleForce(...)))

Each model validates its own fields on construction (`SceneError` naming `slot.field`, the value and the allowed
range), describes itself in one line (`describe()`), and names its equation.  `refsph.pipeline.build_step`
turns a method into the ordered stage list of a step once; nothing in the step branches on these values again.

Presets (`PRESETS`):
  paper   the method as printed: Eq. 13 curvature, Eq. 21 with the desired line through p', h = dx, three dummy
          layers, with only the fixes it cannot run without (`PAPER_FIXES`).
  refsph  the recommended method and the default of `refsph run` (the best measured setting: h = 1.5 dx, five
          dummy layers, the desired line through p, the measured-angle force of Eq. 19 read by the fixed-curvature
          sensor; docs/deviations.md).

The equilibrium angle theta_eq is a property of the case (the wall and the two fluids), not of a model: it lives
on the Scene, and every contact model reads it from there.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from typing import ClassVar

from .fields import SceneError, _f, check_fields


class Model:
    """Mixin of every method model: validation on construction, a one-line description, a dict form."""
    kind: ClassVar[str] = ""
    slot: ClassVar[str] = ""
    equation: ClassVar[str] = ""

    def __post_init__(self):
        check_fields(self, prefix=self.slot + ".")
        self.check()

    def check(self):
        """Cross-field rules of the model (none by default)."""

    def describe(self) -> str:
        vals = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in fields(self)
                         if not isinstance(getattr(self, f.name), Model) and getattr(self, f.name) is not None)
        return f"{self.kind or type(self).__name__}({vals})" + (f" [{self.equation}]" if self.equation else "")

    def to_dict(self) -> dict:
        d = {"kind": self.kind} if self.kind else {}
        for f in fields(self):
            v = getattr(self, f.name)
            d[f.name] = v.to_dict() if isinstance(v, Model) else ("none" if v is None and f.name in SUB else v)
        return d


@dataclass(frozen=True)
class Numerics(Model):
    """Kernel, equation of state, time step and integrator settings (Eqs. 5, 13, 15-17; section 2)."""
    slot: ClassVar[str] = "numerics"
    h_factor: float = _f(1.0, "dx", "smoothing length h/dx (paper: 1.0)", lo=0.5, hi=2.0)
    integrator: str = _f("kdk", "-", "'kdk' (kick-drift-kick, one force evaluation a step, D11) or 'pc' (midpoint "
                         "predictor-corrector)", choices=("kdk", "pc"))
    cfl_c: float = _f(1.0, "-", "CFL_c of Eq. 15 (paper 1.0)", lo=0.0, hi=2.0, lo_open=True)
    cfl_s: float = _f(0.5, "-", "CFL_s of Eq. 16 (paper 0.5)", lo=0.0, hi=2.0, lo_open=True)
    cfl_mu: float = _f(0.125, "-", "CFL_mu of Eq. 17 (paper 0.125)", lo=0.0, hi=1.0, lo_open=True)
    skin: float = _f(0.3, "h", "Verlet skin; the list is rebuilt once a particle moved more than skin/2", lo=0.0,
                     hi=3.0)
    curvature: str = _f("renormalised", "-", "'printed' (Eq. 13 as printed) or 'renormalised' (tensor "
                        "normalisation, D9)", choices=("printed", "renormalised"))
    interface_curvature: bool = _f(True, "-", "refer the Eq. 13 curvature to the interface (D8)")
    viscosity_eta2: float = _f(0.01, "h^2", "eta^2 in Eq. 8 (Morris: 0.01 h^2; paper text (0.01h)^2)", lo=0.0,
                               hi=1.0, lo_open=True)
    c_l: float = _f(10.0, "m/s", "liquid artificial sound speed", lo=0.0, lo_open=True)
    c_g: float = _f(0.0, "m/s", "gas sound speed; 0 = by c_g_rule", lo=0.0)
    c_g_rule: str = _f("equal-B", "-", "the gas sound speed when c_g = 0: 'equal-B' (c_l sqrt(rho_l gamma_g/(rho_g "
                       "gamma_l))) or 'capillary' (D37: the speed at which the Eq. 15 step equals the Eq. 16 step, "
                       "CFL_c h / dt_s, within [max(c_l, sqrt(0.3) equal B), equal B])", choices=("equal-B", "capillary"))
    gamma_l: float = _f(7.0, "-", "EOS exponent, liquid (Eq. 5)", lo=1.0)
    gamma_g: float = _f(1.4, "-", "EOS exponent, gas (Eq. 5)", lo=1.0)
    background_pressure: float = _f(0.1, "B_l", "P_b as a fraction of B_l = rho_l c_l^2/gamma_l (Eq. 5)", lo=0.0,
                                    hi=5.0)

    def describe(self) -> str:
        return (f"numerics: h = {self.h_factor:g} dx, {self.integrator}, CFL {self.cfl_c:g}/{self.cfl_s:g}/"
                f"{self.cfl_mu:g}, curvature {self.curvature}{' referred to the interface (D8)' if self.interface_curvature else ''}, "
                f"c_l = {self.c_l:g} m/s, c_g = {self.c_g_rule.replace('-', ' ') if self.c_g == 0 else f'{self.c_g:g} m/s'}, "
                f"P_b = {self.background_pressure:g} B_l")


@dataclass(frozen=True)
class _Wall(Model):
    slot: ClassVar[str] = "wall"
    layers: int = _f(3, "-", "dummy particle layers (they must cover the 3h support)", lo=3, hi=8)
    slip: str = _f("no-slip", "-", "'no-slip' (ghost velocity) or 'free-slip'", choices=("no-slip", "free-slip"))
    colour: str = _f("none", "-", "fixed colour type of the dummies without a contact model: 'none' (not in Eqs. "
                     "10-14), 'gas', 'liquid'", choices=("none", "gas", "liquid"))


@dataclass(frozen=True)
class SummationWall(_Wall):
    """Fixed dummy particles with their own summation density and Tait law (energy-conserving, D12)."""
    kind: ClassVar[str] = "summation"
    equation: ClassVar[str] = "D12"


@dataclass(frozen=True)
class AdamiWall(_Wall):
    """Adami, Hu & Adams 2012 extrapolated dummy pressure, per fluid phase (D18, D13)."""
    kind: ClassVar[str] = "adami"
    equation: ClassVar[str] = "Adami 2012, D13"


@dataclass(frozen=True)
class Eq21(Model):
    """The paper's adjusting force f^a = -delta kappa |grad C| tau_w on liquid particles within r_v of p'."""
    kind: ClassVar[str] = "eq21"
    slot: ClassVar[str] = "contact.adjust"
    equation: ClassVar[str] = "Eq. 21"
    radius: float = _f(3.0, "h", "radius r_v of the adjusting-force region around p' (Eqs. 20-21)", lo=0.5, hi=6.0)
    delta: float = _f(1.0, "sigma", "delta of Eq. 21 in units of sigma (paper: 1)", lo=0.0, hi=10.0)


@dataclass(frozen=True)
class MeasuredAngleForce(Model):
    """Eq. 19 at the measured angle as the adjusting force, spread over Omega_tri (D20), read by a local fit
    ('fit') or the fixed-curvature sensor ('arc', D22), with an optional integral action (D21)."""
    kind: ClassVar[str] = "measured-angle"
    slot: ClassVar[str] = "contact.adjust"
    equation: ClassVar[str] = "Eq. 19, D20"
    radius: float = _f(3.0, "h", "radius r_v of the force region around p'", lo=0.5, hi=6.0)
    band: float = _f(1.5, "dx", "lower edge above the wall of the 4.5 dx tall band that measures the angle", lo=0.5,
                     hi=20.0)
    sensor: str = _f("fit", "-", "'fit' (free quadratic of the band, D20) or 'arc' (the quadratic's curvature fixed "
                     "to that of the interface up to curvature_band, D22; bent with gravity, D36)", choices=("fit", "arc"))
    curvature_band: float = _f(12.0, "dx", "upper edge of the band whose quadratic gives the curvature of the "
                               "'arc' sensor (D22)", lo=6.0, hi=40.0)
    integral_time: float = _f(0.0, "s", "integral time tau_I of the integral action (D21): dI/dt = (cos theta_eq "
                              "- cos theta)/tau_I, F = sigma (cos theta_eq - cos theta + I); 0: off", lo=0.0, hi=10.0)
    integral_window: float = _f(10.0, "deg", "D21 integrates only while |theta - theta_eq| is below this", lo=0.0,
                                lo_open=True, hi=90.0)
    integral_deadband: float = _f(1.0, "deg", "D21 holds I while |theta - theta_eq| is below this", lo=0.0, hi=10.0)

    def check(self):
        if self.sensor == "arc" and self.curvature_band <= self.band + 4.5:
            raise SceneError(f"contact.adjust.curvature_band = {self.curvature_band!r} dx: must lie above the angle "
                             f"band's upper edge band + 4.5 = {self.band + 4.5!r} dx")
        if self.integral_deadband >= self.integral_window:
            raise SceneError(f"contact.adjust.integral_deadband = {self.integral_deadband!r} deg: must be below "
                             f"integral_window = {self.integral_window!r} deg")


@dataclass(frozen=True)
class VirtualInterface(Model):
    """Dong's virtual interface (section 3): triple points (section 3.3), the dummies typed liquid or gas by the
    desired contact line at theta_eq + delta_theta (Eq. 27, Fig. 4), and an adjusting force (`adjust`)."""
    kind: ClassVar[str] = "virtual-interface"
    slot: ClassVar[str] = "contact"
    types_dummies: ClassVar[bool] = True
    equation: ClassVar[str] = "section 3, Eq. 27"
    delta_theta_deg: float = _f(0.0, "deg", "correction angle of Eq. 27 (theta'_eq = theta_eq + delta)", lo=-30.0,
                                hi=30.0)
    anchor: str = _f("p", "-", "where the desired contact line is anchored: 'p' (through p, the l-g midpoint, D14) "
                     "or 'p_wall' (through p', as printed)", choices=("p", "p_wall"))
    detection: str = _f("first-layer", "-", "how l and g are found: the 'first-layer' rule or 'dilts' (arc "
                        "coverage, section 3.3)", choices=("first-layer", "dilts"))
    dilts_radius: float = _f(1.5, "h", "coverage radius of the Dilts test (paper: 3h)", lo=0.5, hi=3.0)
    update_every: int = _f(1, "steps", "steps between contact-line updates (triple points, dummy typing, the "
                           "measured-angle sensor's reading), held in between (paper: 1; D42)", lo=1, hi=100)
    adjust: Eq21 | MeasuredAngleForce | None = field(default_factory=Eq21)

    def check(self):
        if self.adjust is not None and not isinstance(self.adjust, (Eq21, MeasuredAngleForce)):
            raise SceneError(f"contact.adjust = {self.adjust!r}: allowed models {', '.join(map(repr, MODELS['adjust']))}")

    def describe(self) -> str:
        every = "every step" if self.update_every == 1 else f"every {self.update_every} steps"
        return (f"contact: virtual interface (anchor {self.anchor}, {self.detection} detection, delta_theta "
                f"{self.delta_theta_deg:g} deg, line updated {every}), adjusting force: "
                + ("none" if self.adjust is None else self.adjust.describe()))


@dataclass(frozen=True)
class ContinuousVirtualInterface(Model):
    """The virtual interface made continuous (beyond the paper, `refsph.contact.continuous_typing`): each dummy
    carries a liquid fraction from its signed distance to the desired line (a C1 step `width` dx wide), Eqs. 10-14
    accept the fraction, and the line is anchored where the smoothed colour crosses 1/2 (`anchor = 'smooth'`), so
    neither a dummy's type nor the line's anchor jumps in one step.  No adjusting force by default."""
    kind: ClassVar[str] = "continuous-virtual-interface"
    slot: ClassVar[str] = "contact"
    types_dummies: ClassVar[bool] = True
    equation: ClassVar[str] = "section 3, Eq. 27 with fractional typing"
    delta_theta_deg: float = _f(0.0, "deg", "correction angle of Eq. 27 (theta'_eq = theta_eq + delta)", lo=-30.0,
                                hi=30.0)
    anchor: str = _f("smooth", "-", "where the desired line is anchored: 'smooth' (the smoothed colour's 1/2 crossing "
                     "half a dx above the wall, continuous in the positions) or 'p' (through p, D14)",
                     choices=("smooth", "p"))
    width: float = _f(2.0, "dx", "full width of the dummies' colour step across the desired line", lo=0.0,
                      lo_open=True, hi=6.0)
    q_ref: float = _f(1e-3, "-", "a dummy's normal enters the curvature with weight min(1, q/q_ref), q its kernel share "
                      "of other colour (0: weight 1 wherever q > 0, the paper's rule)", lo=0.0, hi=0.5)
    detection: str = _f("first-layer", "-", "how l and g are found: the 'first-layer' rule or 'dilts'",
                        choices=("first-layer", "dilts"))
    dilts_radius: float = _f(1.5, "h", "coverage radius of the Dilts test (paper: 3h)", lo=0.5, hi=3.0)
    adjust: Eq21 | None = None

    def check(self):
        if self.adjust is not None and not isinstance(self.adjust, Eq21):
            raise SceneError(f"contact.adjust = {self.adjust!r}: the continuous virtual interface takes 'eq21' or "
                             f"'none'")

    def describe(self) -> str:
        return (f"contact: continuous virtual interface (anchor {self.anchor}, colour step {self.width:g} dx, "
                f"delta_theta {self.delta_theta_deg:g} deg), adjusting force: "
                + ("none" if self.adjust is None else self.adjust.describe()))


@dataclass(frozen=True)
class WallNormal(Model):
    """The wall adhesion condition of CSF (Brackbill, Kothe & Zemach 1992; SPHinXsys SurfaceNormWithWall, 4C's
    triple-point normal), beyond the paper (`refsph.contact.wall_normal`): near the floor each interface particle's
    normal is blended towards n* = t sin(theta) + n_w cos(theta) (theta_eq for the liquid, pi - theta_eq for the
    gas), weight 1 below `inner` h from the floor, 0 above `outer` h; the curvature and Eq. 9 use the blended
    normals.  No dummy typing, no triple points, no adjusting force: nothing in it is discontinuous."""
    kind: ClassVar[str] = "wall-normal"
    slot: ClassVar[str] = "contact"
    types_dummies: ClassVar[bool] = False
    equation: ClassVar[str] = "Brackbill 1992 wall adhesion (Eqs. 11, 13, 9 with blended normals)"
    inner: float = _f(1.5, "h", "below this distance from the floor the normal is n* (the blend's lower edge)",
                      lo=0.0, hi=6.0)
    outer: float = _f(3.0, "h", "above this distance the colour-gradient normal is kept (the blend's upper edge)",
                      lo=0.0, lo_open=True, hi=8.0)
    shape: str = _f("linear", "-", "the blend between the edges: 'linear' or 'smooth' (C1)", choices=("linear", "smooth"))
    fade_deg: float = _f(10.0, "deg", "the correction fades out where the normal is within this angle of the wall "
                         "normal (t undefined)", lo=0.0, hi=45.0)
    adjust: None = None

    def check(self):
        if self.outer <= self.inner:
            raise SceneError(f"contact.outer = {self.outer!r} h: must be above contact.inner = {self.inner!r} h")
        if self.adjust is not None:
            raise SceneError("contact.adjust: the wall-normal condition takes no adjusting force (allowed: 'none')")

    def describe(self) -> str:
        return (f"contact: wall-normal condition (n* below {self.inner:g} h, {self.shape} blend to {self.outer:g} h, "
                f"fade within {self.fade_deg:g} deg of the wall normal)")


@dataclass(frozen=True)
class Method(Model):
    """numerics + wall model + contact model (None: no contact-angle model)."""
    numerics: Numerics = field(default_factory=Numerics)
    wall: SummationWall | AdamiWall = field(default_factory=SummationWall)
    contact: VirtualInterface | ContinuousVirtualInterface | WallNormal | None = field(default_factory=VirtualInterface)

    def __post_init__(self):
        for name, types in (("numerics", (Numerics,)), ("wall", (SummationWall, AdamiWall)),
                            ("contact", (VirtualInterface, ContinuousVirtualInterface, WallNormal, type(None)))):
            if not isinstance(getattr(self, name), types):
                raise SceneError(f"method.{name} = {getattr(self, name)!r}: not a {name} model")

    def describe(self) -> str:
        return "\n".join([self.numerics.describe(), "wall: " + self.wall.describe(),
                          "contact: none" if self.contact is None else self.contact.describe()])

    def to_dict(self) -> dict:
        return dict(numerics=self.numerics.to_dict(), wall=self.wall.to_dict(),
                    contact="none" if self.contact is None else self.contact.to_dict())


# sub-model slots: a value "none" (or None) means no model
SUB = ("contact", "adjust")
MODELS = {
    "wall": {"summation": SummationWall, "adami": AdamiWall},
    "contact": {"virtual-interface": VirtualInterface, "continuous-virtual-interface": ContinuousVirtualInterface,
                "wall-normal": WallNormal, "none": None},
    "adjust": {"eq21": Eq21, "measured-angle": MeasuredAngleForce, "none": None},
}

# The fixes the printed method cannot run without (each a deviation, docs/deviations.md).
PAPER_FIXES = (
    "D12: the wall is fixed dummies with their own summation density and Tait law (the paper does not give its wall "
    "model; the Adami extrapolation does not conserve energy)",
    "D5: reference densities referred to the lattice sum (a nominal rho0 gives a spurious initial jump)",
    "D10: rho = rho_min (the gas) in Eq. 16 (rho_avg blows up)",
    "D4/D3: the kernel shifted to vanish at 3h with its value and slope (the printed one is discontinuous)",
    "D7: normals on particles with an other-phase neighbour (an absolute |grad C| threshold drops every gas "
    "particle at 1000:1)",
    "D11: kick-drift-kick time integration (the paper's modified predictor-corrector is not given; KDK measured as "
    "stable and as accurate as our predictor-corrector at half the cost)",
)

PRESETS: dict[str, Method] = {
    "paper": Method(numerics=Numerics(curvature="printed", interface_curvature=False),
                    wall=SummationWall(layers=3),
                    contact=VirtualInterface(anchor="p_wall", adjust=Eq21())),
    "refsph": Method(numerics=Numerics(h_factor=1.5, c_g_rule="capillary"), wall=SummationWall(layers=5),
                     contact=VirtualInterface(anchor="p", update_every=10,         # D42
                                              adjust=MeasuredAngleForce(sensor="arc"))),
}
DEFAULT_PRESET = "refsph"


def preset(name: str) -> Method:
    if name not in PRESETS:
        raise SceneError(f"preset = {name!r}: allowed values {', '.join(map(repr, PRESETS))}")
    return PRESETS[name]


# ---------------------------------------------------------------------------------------------------------------
# overrides by dotted path: "numerics.h_factor", "wall.layers", "wall" (model kind), "contact.anchor",
# "contact" (kind or "none"), "contact.adjust" (kind or "none"), "contact.adjust.radius"
def _model_at(method: Method, path: tuple[str, ...]):
    m = method
    for p in path:
        m = getattr(m, p)
    return m


def _replace_at(method: Method, path: tuple[str, ...], value) -> Method:
    if not path:
        return value
    head, rest = path[0], path[1:]
    return dataclasses.replace(method, **{head: _replace_at(getattr(method, head), rest, value)})


def field_of(model, name):
    for f in fields(model):
        if f.name == name:
            return f
    return None


def with_override(method: Method, key: str, value) -> Method:
    """The method with one dotted-path field or model kind changed (value: typed, or a text for kinds)."""
    from .fields import parse_text
    parts = tuple(key.split("."))
    if parts[0] == "method":
        parts = parts[1:]
    if not parts or parts[0] not in ("numerics", "wall", "contact"):
        raise SceneError(f"unknown method field {key!r}: method fields start with numerics., wall. or contact.")
    # a model slot: wall, contact, contact.adjust -> choose its kind (defaults of that model)
    slot = parts[-1]
    if slot in MODELS and (len(parts) == 1 or parts[:-1] == ("contact",)):
        kinds = MODELS[slot]
        if isinstance(value, str) and value in kinds:
            cls = kinds[value]
            cur = _model_at(method, parts)
            if cls is None:
                new = None
            elif type(cur) is cls:
                new = cur
            elif slot == "wall":                    # keep layers, slip, colour across wall models
                new = cls(**{f.name: getattr(cur, f.name) for f in fields(cur)})
            else:
                new = cls()
            if parts[:-1] == ("contact",) and method.contact is None:
                raise SceneError(f"{key} = {value!r}: the method has no contact model (set contact = "
                                 f"'virtual-interface' first)")
            return _replace_at(method, parts, new)
        raise SceneError(f"{key} = {value!r}: allowed values {', '.join(map(repr, kinds))}")
    model = _model_at(method, parts[:-1]) if len(parts) > 1 else None
    if model is None:
        where = ".".join(parts[:-1])
        raise SceneError(f"{key}: the method has no {where} model (set {where} to one of "
                         f"{', '.join(repr(k) for k, v in MODELS.get(parts[-2], {}).items() if v)} first)")
    f = field_of(model, slot)
    if f is None or f.name in SUB:
        names = [g.name for g in fields(model) if g.name not in SUB]
        raise SceneError(f"unknown method field {key!r}; {'.'.join(parts[:-1])} ({model.kind or type(model).__name__}) "
                         f"has: {', '.join(names)}")
    if isinstance(value, str) and f.type not in ("str", str):
        value = parse_text(f, value, key)
    from .fields import field_type
    if field_type(f) is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    return _replace_at(method, parts[:-1], dataclasses.replace(model, **{slot: value}))


def method_from_dict(d: dict | None, base: Method | None = None) -> Method:
    """A Method from its dict form (`Method.to_dict`, TOML tables); missing keys keep `base`'s values."""
    m = base if base is not None else PRESETS[DEFAULT_PRESET]
    if d is None:
        return m
    if not isinstance(d, dict):
        raise SceneError(f"method = {d!r}: must be a table (numerics, wall, contact)")
    unknown = [k for k in d if k not in ("numerics", "wall", "contact")]
    if unknown:
        raise SceneError(f"method: unknown table(s) {', '.join(map(repr, unknown))} (allowed: numerics, wall, contact)")

    def apply(m, prefix, sub):
        if isinstance(sub, str) or sub is None:
            return with_override(m, prefix, "none" if sub is None else sub)
        if not isinstance(sub, dict):
            raise SceneError(f"{prefix} = {sub!r}: must be a table or a model name")
        if "kind" in sub:
            m = with_override(m, prefix, sub["kind"])
        for k, v in sub.items():
            if k == "kind":
                continue
            if k == "adjust" and prefix == "contact":
                m = apply(m, "contact.adjust", v)
            else:
                m = with_override(m, f"{prefix}.{k}", v)
        return m
    for k in ("numerics", "wall", "contact"):
        if k in d:
            m = apply(m, k, d[k])
    return m


def method_field_rows(method: Method) -> list[tuple[str, object, str, str]]:
    """(dotted name, value, unit, doc) of every field of the method's models."""
    rows = []

    def walk(model, prefix):
        rows.append((prefix, model.kind or "-", "model", type(model).__doc__.split("\n")[0] if type(model).__doc__
                     else ""))
        for f in fields(model):
            v = getattr(model, f.name)
            if f.name in SUB:
                if v is None:
                    rows.append((f"{prefix}.{f.name}", "none", "model", "-"))
                else:
                    walk(v, f"{prefix}.{f.name}")
            else:
                rows.append((f"{prefix}.{f.name}", v, f.metadata.get("unit", ""), f.metadata.get("doc", "")))
    walk(method.numerics, "numerics")
    walk(method.wall, "wall")
    if method.contact is None:
        rows.append(("contact", "none", "model", "no contact-angle model"))
    else:
        walk(method.contact, "contact")
    return rows
