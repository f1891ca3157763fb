"""The contact models of the force balance, chosen by scene overrides of refsph's own models (refsph/method.py);
nothing here subclasses the solver.

MODELS maps a model name to its list of `FIELD=VALUE` overrides (refsph.scene.apply_overrides), applied on top of
the balance's case scene (states.cap_scene: the 'refsph' preset, h and wall layers set there):

  none           no contact model, dummies not coloured (the wall only truncates the kernel)
  eq21_pwall     the paper's Eq. 21 as printed: virtual interface, desired line through p_wall
  eq21_p         Eq. 21 with the desired line through p (D14)
  vi_only        the virtual interface alone (no adjusting force), line through p
  wall_normal    the wall-normal condition (n* below 1.5 h, linear blend to 3 h)
  cvi            the continuous virtual interface (smooth anchor, 2 dx colour step), no adjusting force
  cvi_eq21       the continuous virtual interface with Eq. 21

Variants measured in the study that are not models of refsph (kernel completion at the wall, 'wc_*', liquid-
coloured walls) are not here; README.md quotes their measured figures.
"""
from __future__ import annotations

from refsph.scene import apply_overrides
from refsph.simulation import Simulation

_CVI = ["contact=continuous-virtual-interface", "contact.anchor=smooth", "contact.width=2.0"]
MODELS = {
    "none": ["contact=none", "wall.colour=none"],
    "eq21_pwall": ["contact=virtual-interface", "contact.anchor=p_wall", "contact.adjust=eq21"],
    "eq21_p": ["contact=virtual-interface", "contact.anchor=p", "contact.adjust=eq21"],
    "vi_only": ["contact=virtual-interface", "contact.anchor=p", "contact.adjust=none"],
    "wall_normal": ["contact=wall-normal", "contact.inner=1.5", "contact.outer=3.0", "contact.shape=linear"],
    "cvi": _CVI + ["contact.adjust=none"],
    "cvi_eq21": _CVI + ["contact.adjust=eq21"],
}


def model_scene(name, scene, models=MODELS, extra=()):
    """`scene` with model `name`'s overrides (then `extra` overrides) applied."""
    return apply_overrides(scene, list(models[name]) + list(extra))


def build_model(name, scene, particles, models=MODELS, extra=()):
    """A Simulation of model `name` on the given frozen particles (positions, phase, walls)."""
    return Simulation(model_scene(name, scene, models, extra), particles=particles)
