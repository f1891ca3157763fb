"""The method settings the verification scripts print and key their tables by, read from a Scene's method tree
(refsph.method) under the flat names of the scripts' tables (h_factor, delta_theta_deg, adjust_variant 'paper'
for Eq. 21 or 'young' for the measured-angle force, young_sensor, ...)."""
from __future__ import annotations

from refsph.method import Eq21, MeasuredAngleForce


def method_fields(scene) -> dict:
    m = scene.method
    c = m.contact
    adj = c.adjust if c is not None else None
    young = adj if isinstance(adj, MeasuredAngleForce) else MeasuredAngleForce()
    return dict(
        h_factor=m.numerics.h_factor, wall_layers=m.wall.layers,
        delta_theta_deg=c.delta_theta_deg if c is not None else 0.0,
        virtual_line_anchor=c.anchor if c is not None else "p",
        adjust_variant="young" if isinstance(adj, MeasuredAngleForce) else ("paper" if isinstance(adj, Eq21)
                                                                           else "none"),
        adjust_delta=adj.delta if isinstance(adj, Eq21) else 1.0,
        young_band=young.band, young_sensor=young.sensor, young_curvature_band=young.curvature_band,
        young_integral_time=young.integral_time if adj is young else 0.0,
        young_integral_window=young.integral_window, young_integral_deadband=young.integral_deadband,
        young_line_friction=0.0, young_gain=1.0)
