"""Rerun recordings of a run: the only solver-side module that imports rerun (`refsph.replay` reads the
files back).  An observer of the solver's stage outputs (`Simulation.last_eval`, the contact-line state);
it computes no physics beyond sums and the contact-angle measurement of `refsph.contact.measure`.

The content is produced by `FrameLog` (no rerun import), which hands each entity to a sink: `Recorder`
writes it to a .rrd file, `refsph.replay` collects it from a re-simulation and compares (`refsph check`).
Timelines: `step` (sequence) and `sim_time` (duration).  Entities (stage name of `--record-stages` first):

static
  /                        annotation context (the legend: class ids 0 gas, 1 liquid, 2 wall dummy, 3 dummy typed
                           liquid, 4 dummy typed gas, each with a label and colour) and view coordinates
                           right-handed y up: the 2D view draws y upwards (floor at the bottom, gravity down)
                           while every logged position keeps the solver's own coordinates
  /legend                  one labelled point per class, above the box (drawing only)
  /scene                   text (JSON): refsph version, every scene parameter, the active stages
  /scene/values            every scene parameter as a value
  /recording               refsph_version, log_every, stages, n_fluid, n_dummy
  /initial                 initial fluid state by particle id: x, y, u, v (float64), phase, mass, ids,
                           at_step, at_time
  /walls/dummies, /walls/surface   dummy particles, wall surface line
every step
  scalars                  /scalars/time, /scalars/dt/{used, acoustic, surface_tension, viscous} (s),
                           /dt_limit (name of the limiting criterion; /events entry when it changes),
                           /scalars/kinetic_energy/{liquid, gas} (J/m), /scalars/mass_drift ((M - M0)/M0),
                           /scalars/max_speed (m/s), /scalars/neighbour_builds, /scalars/pairs
  adjusting_force          /scalars/adjusting_force/eq21_{left, right}: sum of f^a . tau_w V over the
                           particles of each contact point (Eq. 21, N/m; a particle within r_v of both
                           contact points counts for both); nan without a contact point
every K steps (--log-every; the fields are those of the step's last force evaluation)
  particles                /particles: positions, class id = phase; density, pressure, curvature,
                           grad_c (= |grad C|, Eq. 12), ids.  Step 0: the initial positions only
  interface                /stages/interface (particles with a normal, D7), /stages/boundary (the contact
                           detection's interface particles: first-layer rule or Dilts, section 3.3)
  normals                  /stages/normals: n dx (Eq. 11) as arrows
  surface_tension          /stages/surface_tension: f^S/rho (Eq. 9, Eq. 21 included) as arrows, times `scale`
  adjusting_force          /stages/adjusting_force: f^a/rho (Eq. 21) as arrows, times `scale`
  dummies                  /stages/dummies: dummies with their liquid/gas typing as class id (3 liquid-typed,
                           4 gas-typed, 2 untyped), colour, pressure
  contact_line             /stages/contact/triple_points (l, g, p, p' of each contact point, labelled),
                           /stages/contact/construction (segments l-g and p-p'), /stages/contact/desired_lines
                           (the Eq. 27 line through p' at theta_eq + delta, continued into the wall)
  contact_angles           /scalars/contact_angle/{left, right} (deg, `measure_contact_angles`, local fit) and
                           /scalars/adjusting_force/eq19_{left, right} (Eq. 19 at the measured angle, N/m);
                           every K steps, not every step: one measurement costs about 30% of a step
at the end
  /status                  "<status>: <reason>" (completed, interrupted, unstable, error) with status, at_step
A view is recorded only when the run's stage list (refsph.pipeline.build_step) holds a stage it shows
(`VIEW_STAGES`): the contact views need the contact-line stages, the surface views sigma > 0.  Per-particle physics
values are float64, positions and arrows float32 (rerun's storage).

Drawing (colours, legend, y up, the view's bounds, the panel names) lives in `Recorder` and `blueprint`, not
in `FrameLog`: it is not part of the values `refsph check` compares, and no logged value is transformed for
display.
"""
from __future__ import annotations

import json
import math
import uuid

import numpy as np

from . import GAS, LIQUID, WALL, __version__
from .scene import SceneError

STAGES = {
    "scalars": "every step: t, dt and its criteria, kinetic energy per phase, mass drift, max |u|, rebuilds",
    "particles": "every K steps: positions (class id = phase), density, pressure, curvature, |grad C|, ids",
    "interface": "every K steps: interface particles (normals) and contact-detection boundary particles",
    "normals": "every K steps: colour-gradient normals (Eq. 11) as arrows",
    "surface_tension": "every K steps: surface-tension force (Eq. 9) as arrows",
    "adjusting_force": "adjusting force (Eq. 21): summed per contact point every step, arrows every K steps",
    "dummies": "every K steps: wall dummies with their current liquid/gas typing",
    "contact_line": "every K steps: triple points (g, l, p, p') and desired contact lines (Eq. 27)",
    "contact_angles": "every K steps: measured contact angles and the Eq. 19 force",
}
FORMAT = 1          # version of the entity layout above (checked by refsph.replay)

# Which stages of the step (refsph.pipeline.build_step) each recorded view shows: a view is recorded only when one of
# its stages is in the run's stage list (and the view is selected), so the recording follows that same list.
VIEW_STAGES = {
    "scalars": ("time_step",),
    "particles": ("density",),
    "interface": ("normals", "fractional_surface_tension"),
    "normals": ("normals", "fractional_surface_tension"),
    "surface_tension": ("surface_tension", "fractional_surface_tension"),
    "adjusting_force": ("adjusting_force",),
    "dummies": ("wall_summation", "wall_extrapolation", "dummy_typing", "dummy_fraction"),
    "contact_line": ("triple_points",),
    "contact_angles": ("triple_points",),
}

DUMMY_LIQUID, DUMMY_GAS = 3, 4     # class ids of liquid- and gas-typed wall dummies in /stages/dummies
# The legend (annotation context): class id -> label, colour (RGB).  Three clearly different hues for the
# three kinds of particle (gas grey, liquid blue, wall dummies brown); a typed dummy is drawn as a small disk
# (light blue: typed liquid, dark grey: typed gas) on its brown wall-dummy disk.
CLASSES = (
    (GAS, "gas", (150, 150, 150)),
    (LIQUID, "liquid", (30, 100, 230)),
    (WALL, "wall dummy", (190, 110, 35)),
    (DUMMY_LIQUID, "dummy typed liquid", (100, 185, 255)),
    (DUMMY_GAS, "dummy typed gas", (95, 95, 95)),
)


def parse_stages(text: str) -> tuple[str, ...]:
    """`--record-stages` value: comma-separated stage names (or 'all') -> tuple in canonical order."""
    names = [t.strip() for t in str(text).split(",") if t.strip()]
    if names == ["all"]:
        return tuple(STAGES)
    bad = [n for n in names if n not in STAGES]
    if bad or not names:
        what = f"unknown stage(s) {', '.join(map(repr, bad))}" if bad else "no stage given"
        raise SceneError(f"--record-stages {text!r}: {what}; allowed: {', '.join(STAGES)} (or 'all')")
    return tuple(n for n in STAGES if n in names)


def _slug(criterion: str) -> str:
    return criterion.split(" (")[0].replace(" ", "_")


def _status_level(status: str) -> str:
    return {"completed": "INFO", "interrupted": "WARN"}.get(status, "ERROR")


class FrameLog:
    """What a recording holds, independent of rerun: every entity goes through `_emit(entity, columns,
    static)` with columns named as rerun stores them ('Points2D:positions', ...; plain names are
    AnyValues).  Call `start()` once before the first step, `log_step()` after every step, `close(reason)`
    at the end (logs the fields of the last step if not logged yet, and /status)."""

    def __init__(self, sim, log_every: int = 50, stages=tuple(STAGES)):
        self.sim = sim
        self.log_every = max(1, int(log_every))
        self.stages = parse_stages(",".join(stages)) if not isinstance(stages, str) else parse_stages(stages)
        self._fields_at = self._scalars_at = None
        self._limit = None
        self._closed = False

    # sink ---------------------------------------------------------------------------------------------
    def _set_time(self, step: int, t: float):
        raise NotImplementedError

    def _emit(self, entity: str, columns: dict, static: bool = False):
        raise NotImplementedError

    def _finish(self):
        pass

    # content ------------------------------------------------------------------------------------------
    def _on(self, view):
        """The view is selected and shows a stage of this run's step (`VIEW_STAGES`)."""
        if view not in self.stages:
            return False
        names = getattr(self, "_step_names", None)
        if names is None:
            names = self._step_names = {st.name for st in self.sim.stages}
        return any(s in names for s in VIEW_STAGES[view])

    def start(self):
        """Static entities (scene, initial state, walls) and the step-0 positions."""
        sim, e = self.sim, self._emit
        d = sim.scene.to_dict()
        e("/scene", {"TextDocument:text": json.dumps({"refsph": __version__, "scene": d,
                                                      "active_stages": sim.active_stages}, indent=1)}, True)
        e("/scene/values", {n: v for n, v, _, _ in sim.scene.field_table(sim.scene)}, True)
        e("/recording", dict(refsph_version=__version__, format=FORMAT, log_every=self.log_every,
                             stages=list(self.stages), n_fluid=sim.nf, n_dummy=sim.nw), True)
        fp = sim.fluid_props
        order = np.argsort(fp["ids"])
        e("/initial", dict(x=sim.x[order, 0].copy(), y=sim.x[order, 1].copy(), u=sim.u[order, 0].copy(),
                           v=sim.u[order, 1].copy(), phase=fp["phase"][order].astype(np.int8),
                           mass=fp["mass"][order].copy(), ids=fp["ids"][order].astype(np.int32),
                           at_step=int(sim.step_count), at_time=float(sim.time)), True)
        if sim.walls is not None:
            w = sim.walls
            e("/walls/dummies", {"Points2D:positions": w.positions, "Points2D:radii": 0.45 * sim.dx,
                                 "Points2D:class_ids": np.full(w.n, WALL, np.uint16),
                                 "Points2D:draw_order": 20.0}, True)      # below the typed dummies
            e("/walls/surface", {"LineStrips2D:strips": [np.concatenate([w.surface_points, w.surface_points[:1]])]},
              True)
        self._set_time(sim.step_count, sim.time)
        self._fields_at = sim.step_count          # one /particles row per step: the first fields come at step K
        if self._on("particles"):
            e("/particles", {"Points2D:positions": sim.x, "Points2D:radii": 0.4 * sim.dx,
                             "Points2D:class_ids": fp["phase"].astype(np.uint16), "ids": fp["ids"].astype(np.int32)})

    def log_step(self):
        """After a step: per-step scalars; particle fields every `log_every` steps."""
        sim = self.sim
        self._set_time(sim.step_count, sim.time)
        self._log_scalars()
        if sim.step_count % self.log_every == 0:
            self.log_fields()

    def _log_scalars(self):
        sim, e = self.sim, self._emit
        self._scalars_at = sim.step_count
        if self._on("scalars"):
            S = "Scalars:scalars"
            ke = sim.kinetic_energy()
            u2 = np.einsum("ij,ij->i", sim.u, sim.u)
            e("/scalars/time", {S: float(sim.time)})
            e("/scalars/dt/used", {S: math.nan if sim.last_dt is None else float(sim.last_dt)})
            for name, v in (sim.last_criteria or {}).items():
                if np.isfinite(v) or name == sim.last_criterion:
                    e(f"/scalars/dt/{_slug(name)}", {S: float(v)})
            if sim.last_criterion is not None:
                e("/dt_limit", {"criterion": sim.last_criterion})
                if sim.last_criterion != self._limit:
                    e("/events", {"TextLog:text": f"step {sim.step_count}: dt limited by {sim.last_criterion}",
                                  "TextLog:level": "INFO"})
                    self._limit = sim.last_criterion
            e("/scalars/kinetic_energy/liquid", {S: ke["liquid"]})
            e("/scalars/kinetic_energy/gas", {S: ke["gas"]})
            m0 = float(sim.initial_mass)
            e("/scalars/mass_drift", {S: (float(sim.fluid_props["mass"].sum()) - m0) / m0 if m0 else math.nan})
            e("/scalars/max_speed", {S: float(np.sqrt(np.max(u2, initial=0.0)))})
            e("/scalars/neighbour_builds", {S: float(sim.verlet.builds)})
            e("/scalars/pairs", {S: float(getattr(sim, "pair_count", 0))})
        if self._on("adjusting_force"):
            for side, v in self._eq21_per_side().items():
                e(f"/scalars/adjusting_force/eq21_{side}", {"Scalars:scalars": v})

    def _eq21_per_side(self):
        """Sum of f^a_i . tau_w V_i (N/m) over the particles of the contact points of each side."""
        sim = self.sim
        ev = sim.last_eval
        out = {"left": math.nan, "right": math.nan}
        if ev is None or ev.f_adjust is None:
            return out
        for c, idx in zip(sim.contacts, ev.adjust_members or []):
            key = "right" if c.side > 0 else "left"
            v = float(np.sum((ev.f_adjust[idx] @ c.tangent) * ev.volume[idx]))
            out[key] = v if math.isnan(out[key]) else out[key] + v
        return out

    def log_fields(self):
        """The particle fields and stage entities of the current step (once per step)."""
        sim, e = self.sim, self._emit
        ev = sim.last_eval
        if ev is None or self._fields_at == sim.step_count:
            return
        self._fields_at = sim.step_count
        nf, dx, x = sim.nf, sim.dx, sim.x
        phase = sim.fluid_props["phase"]
        ids = sim.fluid_props["ids"].astype(np.int32)
        if self._on("particles"):
            cols = {"Points2D:positions": x, "Points2D:radii": 0.4 * dx, "Points2D:class_ids": phase.astype(np.uint16),
                    "density": ev.density[:nf], "pressure": ev.pressure[:nf], "ids": ids}
            if ev.curvature is not None:
                cols["curvature"] = ev.curvature[:nf]
                cols["grad_c"] = np.linalg.norm(ev.grad_c[:nf], axis=1)
            e("/particles", cols)
        has = ev.has_normal[:nf] if ev.has_normal is not None else None
        if self._on("interface"):
            if has is not None:
                e("/stages/interface", _points(x[has], 0.5 * dx, phase[has], ids[has]))
            b = sim.outputs().get("boundary_particles", {}).get("is_interface")
            if b is not None:
                e("/stages/boundary", _points(x[b], 0.55 * dx, phase[b], ids[b]))
        if has is not None and self._on("normals"):
            e("/stages/normals", {"Arrows2D:origins": x[has], "Arrows2D:vectors": ev.normals[:nf][has] * dx})
        if ev.f_surface is not None and self._on("surface_tension"):
            e("/stages/surface_tension", _arrows(x[has], ev.f_surface[:nf][has] / ev.density[:nf][has, None], dx))
        if self._on("adjusting_force"):
            fa = ev.f_adjust[:nf] if ev.f_adjust is not None else np.zeros((nf, 2))
            m = np.any(fa != 0, axis=1)
            e("/stages/adjusting_force", _arrows(x[m], fa[m] / ev.density[:nf][m, None], 2 * dx))
        if self._on("dummies"):
            col = sim.wall_colour
            typed = np.where(col == LIQUID, DUMMY_LIQUID, np.where(col == GAS, DUMMY_GAS, WALL)).astype(np.uint16)
            e("/stages/dummies", {"Points2D:positions": sim.wall_x, "Points2D:radii": 0.25 * dx,
                                  "Points2D:class_ids": typed, "colour": col.astype(np.int8),
                                  "pressure": ev.pressure[nf:]})
        if self._on("contact_line"):
            self._contact_line()
        if self._on("contact_angles"):
            self._contact_angles()

    def _contact_line(self):
        """Triple-point construction (section 3.3) and the desired contact lines (Eq. 27) of this step."""
        from .contact.virtual_interface import desired_line_direction
        sim, e = self.sim, self._emit
        s = sim.scene
        th = s.theta_eq_deg + s.method.contact.delta_theta_deg
        L = 6 * sim.h
        xall = sim.all_positions()
        pts, sides, segs, lines = [], [], [], []
        for c in sim.contacts:
            xl = xall[c.l]
            xg = xall[c.g] if c.g >= 0 else np.full(2, np.nan)
            pts += [xl, xg, c.p, c.p_wall]
            sides += [c.side] * 4
            segs += [np.stack([xl, xg]), np.stack([c.p, c.p_wall])]
            t = desired_line_direction(th, c.tangent, c.normal)
            lines.append(np.stack([c.p_wall - 0.5 * L * t, c.p_wall + L * t]))
        P = np.array(pts, dtype=np.float64).reshape(-1, 2)
        cols = {"Points2D:positions": P, "Points2D:radii": 0.5 * sim.dx,
                "Points2D:labels": ["l", "g", "p", "p'"] * len(sim.contacts)}
        if sides:
            cols["side"] = np.array(sides, np.int8)
        e("/stages/contact/triple_points", cols)
        e("/stages/contact/construction", {"LineStrips2D:strips": segs})
        e("/stages/contact/desired_lines", {"LineStrips2D:strips": lines})

    def _contact_angles(self):
        """Measured left/right contact angles (local fit) and Eq. 19 at those angles."""
        from .contact.measure import measure_contact_angles
        from .contact.virtual_interface import young_force_eq19
        sim, e = self.sim, self._emit
        s = sim.scene
        try:
            m = measure_contact_angles(sim.x, sim.fluid_props["phase"], sim.walls.fluid_region[2], sim.h, sim.dx)
            ang = {"left": float(m["left_deg"]), "right": float(m["right_deg"])}
        except (ValueError, IndexError, np.linalg.LinAlgError):     # no drop on the floor, non-finite state
            ang = {"left": math.nan, "right": math.nan}
        for side, th in ang.items():
            e(f"/scalars/contact_angle/{side}", {"Scalars:scalars": th})
            e(f"/scalars/adjusting_force/eq19_{side}", {"Scalars:scalars": float(young_force_eq19(s.sigma, s.theta_eq_deg, th))})

    def close(self, reason: str):
        """Final entry: the last step's scalars and fields if not logged yet, then /status."""
        if self._closed:
            return
        self._closed = True
        sim = self.sim
        self._set_time(sim.step_count, sim.time)
        if sim.step_count > 0 and self._scalars_at != sim.step_count:
            self._log_scalars()
        self.log_fields()
        status = reason.split(":", 1)[0].strip()
        self._emit("/status", {"TextLog:text": reason, "TextLog:level": _status_level(status), "status": status,
                               "at_step": int(sim.step_count)})
        self._finish()


def _points(x, radius, class_ids, ids):
    cols = {"Points2D:positions": x, "Points2D:radii": radius, "Points2D:class_ids": class_ids.astype(np.uint16)}
    if len(ids):
        cols["ids"] = ids
    return cols


def _arrows(origins, vectors, length):
    """Arrows scaled so that the longest is `length`; `scale` converts back (vector = scale x value)."""
    vmax = float(np.max(np.linalg.norm(vectors, axis=1), initial=0.0))
    scale = length / vmax if vmax > 0 and np.isfinite(vmax) else 1.0
    return {"Arrows2D:origins": origins, "Arrows2D:vectors": vectors * scale, "scale": scale}


def view_bounds(sim) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x range, y range) of the 2D view: the box with its wall dummies and the legend row above it (m)."""
    s = sim.scene
    x0, x1, y0, y1 = 0.0, float(s.box_x), 0.0, float(s.box_y)
    if sim.walls is not None and sim.walls.n:
        w = sim.walls.positions
        x0, x1 = min(x0, float(w[:, 0].min())), max(x1, float(w[:, 0].max()))
        y0, y1 = min(y0, float(w[:, 1].min())), max(y1, float(w[:, 1].max()))
    pad = sim.dx
    return (x0 - pad, x1 + pad), (y0 - pad, _legend_y(sim, y1) + 2 * sim.dx)


def _legend_y(sim, top: float) -> float:
    return top + 2.5 * sim.dx


def legend_points(sim):
    """One labelled point per class of the annotation context, in a row above the box (drawing only)."""
    x0, x1 = 0.0, float(sim.scene.box_x)
    top = float(sim.scene.box_y)
    if sim.walls is not None and sim.walls.n:
        top = max(top, float(sim.walls.positions[:, 1].max()))
    n = len(CLASSES)
    xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    pos = np.stack([xs, np.full(n, _legend_y(sim, top))], 1)
    return pos, np.array([c[0] for c in CLASSES], np.uint16), [c[1] for c in CLASSES]


def blueprint(contact: bool = True, bounds=None):
    """Default layout: the 2D particle view (y up, fitted to `bounds` = (x range, y range) when given; stage
    entities toggle in the entity tree) and time series named for what they show."""
    import rerun.blueprint as rrb
    ts = rrb.TimeSeriesView
    panels = [rrb.Vertical(ts(name="kinetic energy per phase (J/m)", origin="/scalars/kinetic_energy"),
                           ts(name="time step and its limits (s)", origin="/scalars/dt"),
                           ts(name="max |u| (m/s)", origin="/scalars/max_speed"), name="flow")]
    if contact:
        panels.append(rrb.Vertical(ts(name="measured contact angles (deg)", origin="/scalars/contact_angle"),
                                   ts(name="adjusting force: Eq. 19 and summed Eq. 21 (N/m)",
                                      origin="/scalars/adjusting_force"), name="contact"))
    panels.append(rrb.Vertical(ts(name="relative mass drift (M - M0)/M0", origin="/scalars/mass_drift"),
                               ts(name="neighbour-list rebuilds (count)", origin="/scalars/neighbour_builds"),
                               rrb.TextLogView(name="events and status", origin="/", contents=["/events", "/status"]),
                               rrb.TextDocumentView(name="scene", origin="/scene"), name="run"))
    view = dict(name="particles (y up)", origin="/",
                contents=["/particles/**", "/walls/**", "/stages/**", "/legend/**"],
                rulers=rrb.archetypes.Rulers(True, name_x="x (m)", name_y="y (m)"))
    if bounds is not None:
        view["visual_bounds"] = rrb.VisualBounds2D(x_range=list(bounds[0]), y_range=list(bounds[1]))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(**view),
            rrb.Tabs(*panels),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="step", state="collapsed"),
        collapse_panels=True,
    )


def _archetypes(rr, columns: dict):
    """rerun archetypes for a column dict ('Arch:component' -> rr.Arch(component=...), others AnyValues)."""
    arch, anyv = {}, {}
    for k, v in columns.items():
        if ":" in k:
            a, c = k.split(":", 1)
            arch.setdefault(a, {})[c] = v
        else:
            anyv[k] = v
    out = [getattr(rr, a)(**kw) for a, kw in arch.items()]
    if anyv:
        out.append(rr.AnyValues(**anyv))
    return out


FLUSH_TIMEOUT_S = 15.0     # longest wait for one flush to reach the file (a healthy one takes well under 1 s)

_ABANDONED = []           # recording streams whose writer failed (never flushed, disconnected or dropped)


def writer_abandoned() -> bool:
    """Whether a recording's writer failed in this process (see cli.entry for why that matters at exit)."""
    return bool(_ABANDONED)


class Recorder(FrameLog):
    """Writes `path` (.rrd): static entities at construction, `log_step()` after every step (particle
    fields every `log_every` steps), `close(reason)` at the end."""

    def __init__(self, path, sim, log_every: int = 50, stages=tuple(STAGES), recording_id: str | None = None):
        import rerun as rr
        super().__init__(sim, log_every, stages)
        self.rr = rr
        self.path, self.failed = str(path), None      # failed: why the writer stopped (the run stops)
        self._rows, self._now, self._rerun_time = {}, (0, 0.0), None
        self.rec = rr.RecordingStream("refsph", recording_id=recording_id or
                                      f"refsph-{sim.scene.name}-{uuid.uuid4().hex[:12]}")
        self.rec.set_log_time_enabled(False)
        self.rec.save(str(path), default_blueprint=blueprint(sim.contact_on, view_bounds(sim)))
        # drawing only (not compared by refsph check): legend colours and labels, y up on screen
        self.rec.log("/", rr.AnnotationContext(list(CLASSES)), rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
        pos, cls, labels = legend_points(sim)
        self.rec.log("/legend", rr.Points2D(pos, radii=0.45 * sim.dx, class_ids=cls, labels=labels, show_labels=True),
                     static=True)
        self.start()

    def _set_time(self, step, t):
        self._now = (int(step), float(t))        # passed to rerun when something is logged at this time

    def _emit(self, entity, columns, static=False):
        if not static and _is_row(columns):
            # per-step scalars: one rerun call per entity and field frame instead of one per step (a log call
            # costs about 50 us; 20 of them a step were a third of a small scene's step)
            self._rows.setdefault((entity, tuple(columns)), []).append((*self._now, *columns.values()))
            return
        if self.failed:
            return
        try:
            if not static and self._rerun_time != self._now:
                self.rec.set_time("step", sequence=self._now[0])
                self.rec.set_time("sim_time", duration=self._now[1])
                self._rerun_time = self._now
            self.rec.log(entity, *_archetypes(self.rr, columns), static=static)
        except Exception as e:      # noqa: BLE001  (the writer's failure ends the recording, not the run)
            self._fail(e)

    def log_fields(self):
        super().log_fields()
        self._send_rows()
        self.healthy()

    def healthy(self) -> bool:
        """Flush to the file and report whether the writer still works (rerun's file writer is a thread: a
        full disk or a file-size limit kills it silently; its next flush raises)."""
        if not self.failed:
            try:
                # with a bound: a writer thread that died between two flushes can leave an unbounded flush
                # waiting forever (seen under a file-size limit); a timeout raises and ends the recording
                self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            except Exception as e:  # noqa: BLE001
                self._fail(e)
        return not self.failed

    def _fail(self, e):
        self.failed = f"writer failed at step {self._now[0]}: {type(e).__name__}: {e}"
        self._rows.clear()
        # no disconnect and no shutdown flush at exit: both wait without a bound for a writer that died; the dead
        # stream is kept referenced so that dropping it cannot wait either
        _ABANDONED.append(self.rec)
        try:
            self.rr.unregister_shutdown()
        except Exception:           # noqa: BLE001
            pass

    def _send_rows(self):
        if self.failed:
            self._rows.clear()
            return
        try:
            self._send_rows_now()
        except Exception as e:      # noqa: BLE001
            self._fail(e)

    def _send_rows_now(self):
        rr = self.rr
        for (entity, names), rows in self._rows.items():
            if not rows:
                continue
            cols = list(zip(*rows))
            idx = [rr.TimeColumn("step", sequence=np.array(cols[0], np.int64)),
                   rr.TimeColumn("sim_time", duration=np.array(cols[1], np.float64))]
            comp = []
            for name, vals in zip(names, cols[2:]):
                if name == "Scalars:scalars":
                    comp += rr.Scalars.columns(scalars=np.array(vals, np.float64))
                else:
                    comp += rr.AnyValues.columns(**{name: list(vals)})
            self.rec.send_columns(entity, indexes=idx, columns=comp)
            rows.clear()

    def _finish(self):
        self._send_rows()
        if self.healthy():
            try:
                self.rec.disconnect()
            except Exception as e:  # noqa: BLE001
                self._fail(e)


def _is_row(columns) -> bool:
    """One float per step (Scalars) or one plain AnyValues value: buffered and sent as columns."""
    if set(columns) == {"Scalars:scalars"}:
        return True
    return all(":" not in k and isinstance(v, (str, int, float)) and not isinstance(v, bool)
               for k, v in columns.items())
