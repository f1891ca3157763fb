"""Method settings shared by the verification scripts, and the reading of records written before the scene was
split into a case and a method.

`OLD_DEFAULT` is the method that was the default before the `refsph` preset (h = dx, three dummy layers, the
paper's adjusting force Eq. 21, the desired line through p): the cases whose committed references were measured
with it set it explicitly (`old_default`), so that each reference stays the method it measured.

`new_assignments` turns `FIELD=VALUE` overrides of the old flat scene (`h_factor=1.5`, `wall_layers=5`,
`adjust_variant=young`, ...) into the dotted method paths (`numerics.h_factor=1.5`, ...); `scene_from_dict`
reads a scene dict of either form (a run folder's scene.json, a summary's `scene`).
"""
from __future__ import annotations

from refsph.method import Method
from refsph.scene import Scene, SceneError, apply_overrides

OLD_DEFAULT = ("numerics.h_factor=1.0", "wall.layers=3", "contact=virtual-interface", "contact.adjust=eq21")

# old flat field -> dotted method path (same value)
RENAMED = {
    **{k: f"numerics.{k}" for k in ("h_factor", "integrator", "cfl_c", "cfl_s", "cfl_mu", "skin", "c_l", "c_g",
                                    "gamma_l", "gamma_g", "background_pressure", "viscosity_eta2")},
    "curvature_correction": "numerics.interface_curvature",
    "wall_layers": "wall.layers", "wall_slip": "wall.slip", "wall_colour": "wall.colour",
    "delta_theta_deg": "contact.delta_theta_deg", "virtual_line_anchor": "contact.anchor",
    "contact_detection": "contact.detection", "dilts_radius": "contact.dilts_radius",
    "adjust_radius": "contact.adjust.radius", "adjust_delta": "contact.adjust.delta",
    "young_band": "contact.adjust.band", "young_sensor": "contact.adjust.sensor",
    "young_curvature_band": "contact.adjust.curvature_band", "young_integral_time": "contact.adjust.integral_time",
    "young_integral_window": "contact.adjust.integral_window",
    "young_integral_deadband": "contact.adjust.integral_deadband",
}
# old flat field -> (dotted path, old value -> new value)
RENAMED_VALUES = {
    "curvature_scheme": ("numerics.curvature", {"paper": "printed", "renormalised": "renormalised"}),
    "wall_pressure": ("wall", {"summation": "summation", "adami": "adami"}),
    "contact_angle": ("contact", {"true": "virtual-interface", "false": "none"}),
    "adjust_variant": ("contact.adjust", {"paper": "eq21", "young": "measured-angle"}),
}
# removed fields and their old defaults (a record that used another value has no counterpart)
REMOVED = {"typing_samples": "1", "typing_play": "0.0", "young_gain": "1.0", "young_line_friction": "0.0",
           "colour_gradient_correction": "false"}
ORDER = ("contact", "contact.adjust")      # model kinds before the fields of the models


def old_default(scene: Scene) -> Scene:
    """`scene` with the method of `OLD_DEFAULT` (a scene without a contact model keeps none)."""
    if scene.method.contact is None:
        return apply_overrides(scene, [a for a in OLD_DEFAULT if not a.startswith("contact")])
    return apply_overrides(scene, list(OLD_DEFAULT))


def _text(v) -> str:
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


def new_assignment(a: str) -> str | None:
    """One `FIELD=VALUE` in the new names (unchanged if it already is one); None for a removed field at its old
    default (it did nothing); SceneError for a removed field set to anything else."""
    k, _, v = a.partition("=")
    k, v = k.strip(), v.strip()
    if k in RENAMED:
        return f"{RENAMED[k]}={v}"
    if k in RENAMED_VALUES:
        path, values = RENAMED_VALUES[k]
        if v.lower() not in values:
            raise SceneError(f"{k} = {v!r}: removed value (the method has {path} = {', '.join(values.values())})")
        return f"{path}={values[v.lower()]}"
    if k in REMOVED:
        try:
            same = float(v) == float(REMOVED[k])
        except ValueError:
            same = v.lower() == REMOVED[k]
        if same:
            return None
        raise SceneError(f"{k} = {v!r}: this option was removed from refsph")
    return f"{k}={v}"


def new_assignments(assignments) -> list[str]:
    """`new_assignment` of each, model kinds first (the old fields were order-free)."""
    out = [n for n in (new_assignment(a) for a in assignments) if n is not None]
    return sorted(out, key=lambda a: 0 if a.split("=")[0] in ORDER else 1)


def scene_from_dict(d: dict) -> Scene:
    """A Scene from its dict: the new form (`Scene.to_dict`, with `method`) or the old flat one (its method fields
    on top of `OLD_DEFAULT`, the contact model on when `contact_angle` was true; fields of an unused model are
    dropped)."""
    if "method" in d:
        return Scene.from_dict(d)
    d = dict(d)
    on = bool(d.pop("contact_angle", False))
    variant = d.get("adjust_variant", "paper")
    case = {k: v for k, v in d.items() if k not in RENAMED and k not in RENAMED_VALUES and k not in REMOVED}
    rest = [f"{k}={_text(v)}" for k, v in d.items() if k not in case]
    if not on:
        rest = [a for a in rest if not a.startswith(("delta_theta_deg", "virtual_line_anchor", "contact_detection",
                                                     "dilts_radius", "adjust_", "young_"))]
    elif variant == "paper":
        rest = [a for a in rest if not a.startswith("young_")]
    else:
        rest = [a for a in rest if not a.startswith("adjust_delta")]
    scene = Scene(method=Method(contact=None) if not on else Method(), **case)
    return apply_overrides(scene, new_assignments(rest))
