"""Rerun recordings of a run: the only module that imports rerun.  An observer of the solver's stage
outputs (`Simulation.last_eval`); it computes no physics.

Entities:  /scene (static text + values), /walls (static points + surface line), /particles (positions,
class ids = phase; AnyValues density, pressure, curvature, grad_c), /stages/normals and
/stages/surface_tension (arrows), /scalars/* (per-step time series), /status (why the run stopped).
Timelines: `step` (sequence) and `sim_time` (duration).
"""
from __future__ import annotations

import json

import numpy as np

from . import GAS, LIQUID, WALL, __version__

STAGES = ("particles", "normals", "surface_tension", "contact", "scalars")


def _blueprint():
    import rerun.blueprint as rrb
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(name="particles", origin="/", contents=["/particles/**", "/walls/**", "/stages/**"]),
            rrb.Vertical(
                rrb.TimeSeriesView(name="kinetic energy", origin="/scalars/kinetic_energy"),
                rrb.TimeSeriesView(name="time step", origin="/scalars/dt"),
                rrb.TimeSeriesView(name="max |u|", origin="/scalars/max_speed"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class Recorder:
    """Writes `path` (.rrd).  `log_every`: particle fields every K steps; scalars every step."""

    def __init__(self, path, sim, log_every: int = 50, stages=STAGES, recording_id: str | None = None):
        import rerun as rr
        self.rr = rr
        self.sim = sim
        self.log_every = max(1, int(log_every))
        self.stages = set(stages)
        self.rec = rr.RecordingStream("refsph", recording_id=recording_id or f"refsph-{sim.scene.name}")
        self.rec.set_log_time_enabled(False)
        self.rec.save(str(path), default_blueprint=_blueprint())
        self._static()

    def _static(self):
        rr, rec, sim = self.rr, self.rec, self.sim
        rec.log("/", rr.AnnotationContext([(GAS, "gas", (120, 170, 255)), (LIQUID, "liquid", (20, 60, 200)),
                                           (WALL, "wall", (90, 90, 90))]), static=True)
        d = sim.scene.to_dict()
        rec.log("/scene", rr.TextDocument(json.dumps({"refsph": __version__, "scene": d,
                                                      "active_stages": sim.active_stages}, indent=1)), static=True)
        num = {k: float(v) for k, v in d.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        rec.log("/scene/values", rr.AnyValues(**num), static=True)
        if sim.walls is not None:
            w = sim.walls
            rec.log("/walls/dummies", rr.Points2D(w.positions, radii=0.35 * sim.dx,
                                                  class_ids=np.full(w.n, WALL)), static=True)
            rec.log("/walls/surface", rr.Points2D(w.surface_points, radii=0.1 * sim.dx), static=True)

    def log_step(self):
        rr, rec, sim = self.rr, self.rec, self.sim
        k = sim.step_count
        rec.set_time("step", sequence=k)
        rec.set_time("sim_time", duration=sim.time)
        if "scalars" in self.stages:
            ke = sim.kinetic_energy()
            rec.log("/scalars/kinetic_energy/liquid", rr.Scalars(ke["liquid"]))
            rec.log("/scalars/kinetic_energy/gas", rr.Scalars(ke["gas"]))
            rec.log("/scalars/dt", rr.Scalars(sim.last_dt or 0.0))
            rec.log("/scalars/max_speed", rr.Scalars(float(np.sqrt(np.max(np.einsum("ij,ij->i", sim.u, sim.u))))))
            rec.log("/scalars/neighbour_builds", rr.Scalars(float(sim.verlet.builds)))
        if k % self.log_every == 0:
            self.log_fields()

    def log_fields(self):
        rr, rec, sim = self.rr, self.rec, self.sim
        ev = sim.last_eval
        nf = sim.nf
        if ev is None:
            return
        if "particles" in self.stages:
            vals = dict(density=ev.density[:nf], pressure=ev.pressure[:nf], ids=sim.fluid_props["ids"].astype(float))
            if ev.curvature is not None:
                vals["curvature"] = ev.curvature[:nf]
                vals["grad_c"] = np.linalg.norm(ev.grad_c[:nf], axis=1)
            rec.log("/particles", rr.Points2D(sim.x, radii=0.4 * sim.dx, class_ids=sim.fluid_props["phase"]),
                    rr.AnyValues(**vals))
        if ev.normals is not None and "normals" in self.stages:
            m = ev.has_normal[:nf]
            rec.log("/stages/normals", rr.Arrows2D(origins=sim.x[m], vectors=ev.normals[:nf][m] * sim.dx))
        if sim.contact_on and "contact" in self.stages:
            self._log_contact(ev)
        if ev.f_surface is not None and "surface_tension" in self.stages:
            m = ev.has_normal[:nf]
            f = ev.f_surface[:nf][m] / ev.density[:nf][m, None]        # acceleration
            scale = sim.dx / max(float(np.max(np.linalg.norm(f, axis=1), initial=0.0)), 1e-30)
            rec.log("/stages/surface_tension", rr.Arrows2D(origins=sim.x[m], vectors=f * scale))

    def _log_contact(self, ev):
        rr, rec, sim = self.rr, self.rec, self.sim
        from .contact.virtual_interface import desired_line_direction
        typed = np.where(sim.wall_colour == LIQUID, LIQUID, GAS)
        rec.log("/stages/dummy_typing", rr.Points2D(sim.wall_x, radii=0.3 * sim.dx, class_ids=typed))
        if not sim.contacts:
            return
        th = sim.scene.theta_eq_deg + sim.scene.delta_theta_deg
        L = 6 * sim.h
        lines, pts = [], []
        xall = sim.all_positions()
        for c in sim.contacts:
            t = desired_line_direction(th, c.tangent, c.normal)
            lines.append(np.stack([c.p_wall - 0.5 * L * t, c.p_wall + L * t]))
            pts += [xall[c.l], xall[c.g] if c.g >= 0 else xall[c.l], c.p, c.p_wall]
        rec.log("/stages/contact/desired_lines", rr.LineStrips2D(lines))
        rec.log("/stages/contact/triple_points", rr.Points2D(np.array(pts), radii=0.5 * sim.dx,
                                                           labels=["l", "g", "p", "p'"] * len(sim.contacts)))
        if ev.f_adjust is not None:
            m = np.any(ev.f_adjust != 0, axis=1)
            if m.any():
                f = ev.f_adjust[m]
                scale = 2 * sim.dx / max(float(np.max(np.linalg.norm(f, axis=1))), 1e-30)
                rec.log("/stages/contact/adjusting_force", rr.Arrows2D(origins=xall[m], vectors=f * scale))

    def close(self, reason: str):
        rr, rec = self.rr, self.rec
        rec.set_time("step", sequence=self.sim.step_count)
        rec.set_time("sim_time", duration=self.sim.time)
        self.log_fields()
        rec.log("/status", rr.TextLog(reason))
        rec.flush()
        rec.disconnect()
