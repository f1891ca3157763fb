"""The solver's state and step loop.  The step itself is the ordered stage list of `refsph.pipeline.build_step`
(built once per Simulation from the scene's method; `Simulation.stages`); `Simulation.evaluate` runs its force
evaluation alone.  Observers read stage outputs through `Simulation.outputs()` (the last step's
`{stage: {array: value}}`, solver order) and the `Evaluation` fields, never private attributes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import GAS, LIQUID, WALL
from .fluid import tait_internal_energy, harmonic_mean_viscosity, reference_density
from .kernel import SUPPORT, kernel, kernel_pair_values, lattice_kernel_sum
from ._perf import tune_malloc
from .neighbours import PairIndex, VerletList, row_norm2, spatial_order
from .scene import Scene
from .scenes import build
from .timestep import select_time_step, time_step_criteria
from .walls import dummy_static_number_density
from . import pipeline


class InstabilityError(RuntimeError):
    """A run went unstable; the message names the step, the stage, the particle(s) and the values."""

    def __init__(self, message, step=None, stage=None, particles=None):
        super().__init__(message)
        self.step, self.stage, self.particles = step, stage, particles


@dataclass
class PairGeometry:
    """Pair arrays of one force evaluation, shared by all stages (i < j, r_ij = r_i - r_j)."""
    index: PairIndex
    rx: np.ndarray
    ry: np.ndarray
    r2: np.ndarray
    W: np.ndarray
    F: np.ndarray     # grad_i W_ij = F r_ij


@dataclass
class Band:
    """The interface band of one evaluation in its own index space (pairs touching a particle with a possible
    other-colour neighbour; `nodes` are the global ids of its particles, in global order)."""
    nodes: np.ndarray
    index: PairIndex
    rx: np.ndarray
    ry: np.ndarray
    r2: np.ndarray
    W: np.ndarray
    F: np.ndarray
    dummy: np.ndarray


@dataclass
class Evaluation:
    """One force evaluation: its inputs (x, u), the per-stage outputs `out[stage][array]` (solver order), and
    the main arrays as fields (over all N particles unless noted)."""
    x: np.ndarray                               # (Nf, 2) fluid positions evaluated at
    u: np.ndarray                               # (Nf, 2) fluid velocities evaluated at
    out: dict = field(default_factory=dict)     # {stage name: {array name: value}}
    pairs: PairGeometry | None = None
    number_density: np.ndarray | None = None    # sum_j W_ij (1/m^2)
    density: np.ndarray | None = None           # fluid: Eq. 6; dummies: colour density (rho_l/rho_g) or 0
    volume: np.ndarray | None = None            # V_i = 1/n_i (m^2); dummies: 1/n_w (D12) or 1/lattice sum (D18)
    pressure: np.ndarray | None = None          # fluid: Eq. 5; dummies: own Tait law (D12) or extrapolation
    ghost_velocity: np.ndarray | None = None    # (Nw, 2) no-slip ghost velocity of dummies
    grad_c: np.ndarray | None = None            # (N, 2) Eq. 12
    has_normal: np.ndarray | None = None
    normals: np.ndarray | None = None           # (N, 2) Eq. 11
    curvature: np.ndarray | None = None         # Eq. 13 (referred to the interface with D8)
    curvature_raw: np.ndarray | None = None     # Eq. 13 before D8
    f_surface: np.ndarray | None = None         # (N, 2) Eq. 9 (+ the adjusting force), force per volume
    f_adjust: np.ndarray | None = None          # (N, 2) adjusting force per volume (included in f_surface)
    f_pair: np.ndarray | None = None            # (N, 2) pressure + viscous force (N/m) from Eqs. 7-8
    acceleration: np.ndarray | None = None      # (Nf, 2)
    # working arrays handed from stage to stage (not an observer interface)
    rho_f: np.ndarray | None = None
    wall_number_density: np.ndarray | None = None
    uall: np.ndarray | None = None
    p_override: tuple | None = None
    u_override: tuple | None = None
    band: Band | None = None
    adjust_members: list | None = None


@dataclass
class StepContext:
    """What the stages of one step hand to each other: dt, the current evaluation, the step-level outputs."""
    out: dict = field(default_factory=dict)
    ev: Evaluation | None = None
    dt: float | None = None
    dt_name: str | None = None
    dt_criteria: dict | None = None
    old_contacts: list | None = None


def _finite_sum(a) -> bool:
    """True when the sum of `a` is finite, so every element is (False may also mean an overflow)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(np.isfinite(a.sum()))


class Simulation:
    """State + walls + neighbour list for one Scene; `step()` runs the stage list once."""

    def __init__(self, scene: Scene, particles=None):
        """`particles` = (fluid positions, fluid phases, Walls or None) replaces the scene builder's lattice
        (e.g. a disk instead of the square lump); None builds them from the scene."""
        self.scene = s = scene
        num = s.method.numerics
        tune_malloc()
        pos_f, phase_f, walls = build(s) if particles is None else particles
        self.walls = walls
        nf = len(pos_f)
        nw = 0 if walls is None else walls.n
        self.nf, self.nw, self.n = nf, nw, nf + nw
        self.h = s.h
        self.dx = s.dx
        self.periodic = s.boundary == "periodic"
        self.boxsize = (s.box_x, s.box_y) if self.periodic else None
        self.gravity_vec = np.array([0.0, -s.gravity]) if s.gravity > 0 else None
        self.surface_tension_on = s.sigma > 0
        # D36: the interface curvature's gradient under gravity, (rho_l - rho_g) g / sigma (Young-Laplace), which
        # the arc sensor (D22) bends with
        self.curvature_gradient = (None if self.gravity_vec is None or not s.sigma > 0
                                   else (s.rho_l - s.rho_g) * self.gravity_vec / s.sigma)
        self.w_self = float(kernel(0.0, self.h))
        self.lattice_sum = lattice_kernel_sum(self.h, self.dx)
        liq = phase_f == LIQUID
        # per-fluid-particle constants (permuted with the particles on spatial sorts)
        rho_nom = np.where(liq, s.rho_l, s.rho_g)
        c = np.where(liq, num.c_l, s.c_gas)
        gamma = np.where(liq, num.gamma_l, num.gamma_g)
        rho0 = reference_density(rho_nom, self.dx, self.lattice_sum)   # deviation D5
        self.fluid_props = dict(
            mass=rho_nom * self.dx ** 2, rho0=rho0, gamma=gamma, c=c,
            mu=np.where(liq, s.mu_l, s.mu_g), phase=phase_f.astype(np.int8), ids=np.arange(nf))
        self.x = pos_f.copy()
        self.u = np.zeros_like(self.x)
        self.a = None
        self.time, self.step_count = 0.0, 0
        self.initial_mass = float(self.fluid_props["mass"].sum())
        # walls: fixed arrays after the fluid
        if walls is not None:
            self.wall_x = walls.positions
            self.wall_colour = walls.colour.copy()
            self.wall_rho = self.colour_density(self.wall_colour)
        else:
            self.wall_x = np.zeros((0, 2))
            self.wall_colour = np.zeros(0, np.int8)
            self.wall_rho = np.zeros(0)
        from .method import SummationWall
        self.summation_wall = walls is not None and isinstance(s.method.wall, SummationWall)
        if self.summation_wall:
            # deviation D12: dummies are fixed particles with their own number density and Tait law
            self.wall_nd_static = dummy_static_number_density(self.wall_x, self.h)
            self.wall_n0 = self._initial_dummy_number_density(pos_f)
            self.wall_B = s.rho_g * s.c_gas ** 2 / num.gamma_g
        self.c_max = max(num.c_l, s.c_gas)
        self.rho_min = min(s.rho_l, s.rho_g)
        mus = [(s.rho_l, s.mu_l), (s.rho_g, s.mu_g)]
        self.rho_over_mu_min = min((r / m for r, m in mus if m > 0), default=math.inf)
        self.verlet = VerletList(SUPPORT * self.h, num.skin * self.h, self.boxsize, exclude_from=nf)
        # contact model (section 3): dummies are re-typed every step and carry normals, so the colour stages
        # also need the (static) dummy-dummy pairs
        self.contact_on = bool(s.typed_contact and walls is not None)   # the virtual interface's typing machinery
        self.contacts, self.contact_lines = [], []
        self.wall_fraction = np.zeros(nw)          # the continuous virtual interface's dummy liquid fractions
        self.young_integral = np.zeros(0)          # D21: per contact point, in units of sigma
        if self.contact_on:
            from .neighbours import find_pairs
            dd = find_pairs(self.wall_x, SUPPORT * self.h)
            rx = self.wall_x[dd.i, 0] - self.wall_x[dd.j, 0]
            ry = self.wall_x[dd.i, 1] - self.wall_x[dd.j, 1]
            r2 = rx * rx + ry * ry
            W, F = kernel_pair_values(r2, self.h)
            self.dd_pairs = (dd.i + nf, dd.j + nf, rx, ry, r2, W, F)
            self.wall_colour[:] = GAS
            self.set_wall_colour(self.wall_colour)
        self.resort_pending = True
        self.dt0 = None
        self.last_dt, self.last_criterion, self.last_criteria = None, None, None
        self.last_eval = None
        self.last_step = StepContext()
        self.evaluations = 0
        self.stages = pipeline.build_step(s, walls is not None)
        self.evaluation_stages = pipeline.evaluation_stages(s, walls is not None)
        # D42: the contact line (triple points, typing, the sensor's angle) is updated every `contact_every` steps
        # and held in between (`held_stages`); an evaluation outside a step (frozen-state studies) updates it
        self.contact_every = pipeline.contact_every(s, walls is not None)
        self.held_stages = pipeline.held_step(self.stages)
        self.contact_update = True
        self.sensor_theta = None                   # the measured-angle sensor's last reading (D20, D42)
        self.active_stages = pipeline.describe(self.stages, self.contact_every)

    def _initial_dummy_number_density(self, pos_f):
        """n0_w = sum_j W_wj over the initial fluid lattice and all dummies (the summation wall's reference)."""
        from scipy.spatial import cKDTree
        nw = len(self.wall_x)
        tf = cKDTree(pos_f)
        sp = cKDTree(self.wall_x).sparse_distance_matrix(tf, SUPPORT * self.h, output_type="coo_matrix")
        W, _ = kernel_pair_values(sp.data ** 2, self.h)
        return self.wall_nd_static + self.w_self + np.bincount(sp.row, W, nw)

    def set_wall_colour(self, colour):
        """Dummy colour types (0 gas, 1 liquid, -1 none) and their colour densities (Fig. 4)."""
        self.wall_colour = np.asarray(colour, np.int8)
        self.wall_rho = self.colour_density(self.wall_colour)

    def colour_density(self, colour):
        """The dummies' colour densities of Eq. 10 for a colour type array: rho_l (liquid), rho_g (gas), 0 (none)."""
        s = self.scene
        return np.where(colour == LIQUID, s.rho_l, np.where(colour == GAS, s.rho_g, 0.0))

    def typing_reach(self):
        """How far from the wetted wall segment the typing colours dummies liquid: 3h + the wall's layers."""
        return SUPPORT * self.h + self.scene.method.wall.layers * self.dx

    # ------------------------------------------------------------------------------------------------

    @property
    def phase(self):
        return np.concatenate([self.fluid_props["phase"], np.full(self.nw, WALL, np.int8)])

    @property
    def colour(self):
        """Colour type per particle for Eqs. 10-14: fluid phase; dummies 0 gas, 1 liquid, -1 none."""
        return np.concatenate([self.fluid_props["phase"], self.wall_colour])

    def all_positions(self, x=None):
        return np.concatenate([self.x if x is None else x, self.wall_x])

    def outputs(self) -> dict:
        """The stage outputs of the last step: {stage name: {array name: value}} in solver order (the step-level
        stages of the last step, then the force stages of the last evaluation)."""
        out = dict(self.last_step.out)
        if self.last_eval is not None:
            out.update(self.last_eval.out)
        return out

    # ------------------------------------------------------------------------------------------------
    def sort_and_rebuild(self):
        """Spatially sort the fluid particles (cache locality), wrap periodic positions, rebuild pairs."""
        if self.periodic:
            L = np.array(self.boxsize)
            self.x = np.mod(self.x, L)
            self.x = np.where(self.x >= L, self.x - L, self.x)
        order = spatial_order(self.x, (SUPPORT + self.scene.method.numerics.skin) * self.h)
        self.x, self.u = self.x[order], self.u[order]
        if self.a is not None:
            self.a = self.a[order]
        for k, v in self.fluid_props.items():
            self.fluid_props[k] = v[order]
        # the last evaluation's arrays are in the old order: drop it, so that the contact-line stage (which
        # reads its interface flags and pairs) re-evaluates in the new order instead of mixing the two
        self.last_eval = None
        self.build_pairs(self.all_positions())
        self.resort_pending = False

    def build_pairs(self, xall):
        pl = self.verlet.build(xall)
        nf, n = self.nf, self.n
        i, j = pl.i, pl.j
        self.pair_index = PairIndex(i, j, n, fast=True)
        mu = np.concatenate([self.fluid_props["mu"], np.zeros(self.nw)])
        muij = harmonic_mean_viscosity(mu[i], mu[j])
        self.fw = np.nonzero(j >= nf)[0]            # fluid-wall pairs: i fluid, j dummy (i < j)
        if self.nw:                         # their index subsets by the fluid's phase, fixed until the next build
            fi, wj = i[self.fw], j[self.fw]
            lp = self.fluid_props["phase"][fi] == LIQUID
            self.fw_sets = dict(fi=fi, wj=wj, k=wj - nf, liq=lp, liq_at=np.nonzero(lp)[0],
                                 fw_l=self.fw[lp], fw_g=self.fw[~lp],
                                 fi_l=fi[lp], wj_l=wj[lp], k_l=wj[lp] - nf,
                                 fi_g=fi[~lp], wj_g=wj[~lp], k_g=wj[~lp] - nf)
            if self.scene.method.wall.slip == "no-slip":
                muij[self.fw] = mu[i[self.fw]]        # the fluid's own viscosity against the wall
            else:
                muij[self.fw] = 0.0                   # free-slip: walls drop out of the viscous term
        self.mu_ij = muij
        if self.surface_tension_on:
            col = self.colour
            ci, cj = col[i], col[j]
            pot = (ci != cj) & (ci >= 0) & (cj >= 0)
            if self.contact_on:
                pot |= j >= nf                        # re-typed dummies may take either colour
            band = np.zeros(n, bool)
            band[i[pot]] = True
            band[j[pot]] = True
            self.band_pairs = np.nonzero(band[i] & band[j])[0]
            bi, bj = i[self.band_pairs], j[self.band_pairs]
            if self.contact_on:
                di, dj = self.dd_pairs[0], self.dd_pairs[1]
                # every dummy-dummy pair: a dummy outside the band (no fluid neighbour) may differ in colour from
                # its neighbour dummies, whose colour gradient (and so the normals the fluid's curvature uses)
                # needs that pair; the band test would drop it (measured on a curved floor: 1.3% in f^S)
                self.band_dd = np.arange(len(di))
                bi, bj = np.concatenate([bi, di[self.band_dd]]), np.concatenate([bj, dj[self.band_dd]])
                # the band's pair geometry: the dummy-dummy part is fixed, so it is filled once per rebuild and each
                # evaluation writes only the fluid part (rx, ry, r2, W, F)
                nb = len(self.band_pairs)
                self._band_geometry = []
                for b in self.dd_pairs[2:]:
                    buf = np.empty(nb + len(self.band_dd))
                    buf[nb:] = b[self.band_dd]
                    self._band_geometry.append(buf)
            # the band in its own index space (the particles its pairs touch, in global order, so sums keep their
            # order and values): every per-particle array of Eqs. 9-14 is then as long as the band, not as n
            nodes = np.zeros(n, bool)
            nodes[bi] = True
            nodes[bj] = True
            self.band_nodes = np.nonzero(nodes)[0]
            local = np.full(n, -1, dtype=np.int64)
            local[self.band_nodes] = np.arange(len(self.band_nodes))
            self.band_index = PairIndex(local[bi], local[bj], len(self.band_nodes))
            self.band_dummy = self.band_nodes >= nf
        self.pair_count = len(i)

    def pairs_for(self, x):
        """The pair geometry at fluid positions x (rebuilds the Verlet list past half the skin)."""
        xall = self.all_positions(x)
        if self.verlet.needs_rebuild(xall):
            self.build_pairs(xall)
            self.resort_pending = True
        pl, pi = self.verlet.pairs, self.pair_index
        xs, ys = np.ascontiguousarray(xall[:, 0]), np.ascontiguousarray(xall[:, 1])
        rx = pi.gather_i(xs)
        rx -= pi.gather_j(xs)
        ry = pi.gather_i(ys)
        ry -= pi.gather_j(ys)
        if pl.shift is not None:
            rx[pl.shifted] += pl.shift[:, 0]
            ry[pl.shifted] += pl.shift[:, 1]
        r2 = rx * rx
        r2 += ry * ry
        W, F = kernel_pair_values(r2, self.h)
        return PairGeometry(pi, rx, ry, r2, W, F)

    # ------------------------------------------------------------------------------------------------

    def band_view(self, ev) -> Band:
        """The interface band's pair geometry for this evaluation (the dummy-dummy part, fixed, filled once per
        rebuild: each evaluation writes only the fluid part)."""
        pg = ev.pairs
        bp = self.band_pairs
        if self.contact_on:
            for a, buf in zip((pg.rx, pg.ry, pg.r2, pg.W, pg.F), self._band_geometry):
                np.take(a, bp, out=buf[:len(bp)])
            rx, ry, r2, W, F = self._band_geometry
        else:
            rx, ry, r2, W, F = pg.rx[bp], pg.ry[bp], pg.r2[bp], pg.W[bp], pg.F[bp]
        return Band(self.band_nodes, self.band_index, rx, ry, r2, W, F, self.band_dummy)

    # ------------------------------------------------------------------------------------------------
    def new_evaluation(self, x, u) -> Evaluation:
        return Evaluation(x, u)

    def finish_evaluation(self, ev: Evaluation):
        self.evaluations += 1
        self.last_eval = ev

    def evaluate(self, x, u) -> Evaluation:
        """One force evaluation at fluid positions x and velocities u: the force stages of the step, in order."""
        ev = self.new_evaluation(x, u)
        ctx = StepContext(ev=ev)
        for st in self.evaluation_stages:
            st.run(self, ctx)
        self.finish_evaluation(ev)
        return ev

    def update_contact_line(self) -> dict:
        """Run the step's contact-line stages (those before the time step: triple points, dummy typing) at the
        current state, as the next step would; returns their outputs.  For frozen-state studies (the force
        balance); a step runs them itself."""
        ctx = StepContext()
        for st in self.stages:
            if st.name == "time_step":
                break
            st.run(self, ctx)
        return ctx.out

    def current_evaluation(self) -> Evaluation:
        """The last evaluation (at the current state between steps), evaluated now if there is none."""
        return self.last_eval if self.last_eval is not None else self.evaluate(self.x, self.u)

    def young_interface_points(self, ev):
        """The interface points the measured-angle force (D20) reads its angles from: midpoints of this
        evaluation's fluid liquid-gas pairs closer than 1.5 dx (`contact.measure.interface_points`)."""
        from .contact.measure import interface_points
        nf, pg = self.nf, ev.pairs
        pi = pg.index
        if getattr(self, "_lg_pairs_of", None) is not pi:      # the fluid pairs of unlike phase, once per rebuild
            ph = self.fluid_props["phase"]
            fluid = np.nonzero((pi.i < nf) & (pi.j < nf))[0]
            self._lg_pairs = fluid[ph[pi.i[fluid]] != ph[pi.j[fluid]]]
            self._lg_pairs_of = pi
        ff = self._lg_pairs[pg.r2[self._lg_pairs] < (1.5 * self.dx) ** 2]
        return interface_points(ev.x, self.fluid_props["phase"], pi.i[ff], pi.j[ff], self.dx)

    # ------------------------------------------------------------------------------------------------
    def time_step(self):
        """Eqs. 15-17 at the current state; returns (dt, limiting criterion, all criteria)."""
        num = self.scene.method.numerics
        umax = float(np.sqrt(np.max(row_norm2(self.u), initial=0.0)))
        if not np.isfinite(umax):
            self.check_invariants()          # names the particles with non-finite velocities
        crit = time_step_criteria(self.h, self.c_max, umax, self.rho_min, self.scene.sigma, self.rho_over_mu_min,
                                  num.cfl_c, num.cfl_s, num.cfl_mu)
        dt, name = select_time_step(crit)
        return dt, name, crit

    def fastest_particles(self, k: int = 3):
        """(ids, 'fastest particle(s) [...] at |u| = [...] m/s') of the k fastest fluid particles, for diagnoses."""
        speed = np.sqrt(np.einsum("ij,ij->i", self.u, self.u))
        fast = np.argsort(speed)[::-1][:k]
        p = self.fluid_props["ids"][fast]
        return p, f"fastest particle(s) {p.tolist()} at |u| = {[float(f'{v:.4g}') for v in speed[fast]]} m/s"

    def check_dt_floor(self, dt, name):
        """Stop (InstabilityError) when dt fell below dt_floor times the first dt."""
        if dt < self.scene.dt_floor * self.dt0:
            p, fast = self.fastest_particles()
            raise InstabilityError(f"step {self.step_count}: time step collapsed to {dt:.3e} s "
                                   f"(< {self.scene.dt_floor:g} x first dt {self.dt0:.3e} s), limited by {name}; "
                                   f"{fast} (stage time step)", self.step_count, "time step", p)

    def _rebuild_due_this_step(self) -> bool:
        """Will this step's evaluation need a neighbour rebuild?  The drift x + dt (u + dt/2 a) with the last dt
        (x 1.1) is checked against the Verlet skin.  If so, the step sorts and rebuilds at x^n instead: a rebuild
        found inside the evaluation builds the list there and again, sorted, at the next step's start (two
        builds per event); predicted, it is one.  A miss (dt grew more) falls back to that path."""
        if self.verlet.pairs is None or self.last_dt is None:
            return False
        dt = 1.1 * self.last_dt
        v = self.u if self.a is None else self.u + (0.5 * dt) * self.a
        d = self.x + dt * v                      # fluid rows only: the dummies never move
        d -= self.verlet.x_build[:self.nf]
        return bool(np.max(row_norm2(d), initial=0.0) > (0.5 * self.verlet.skin) ** 2)


    def step(self):
        """Advance one time step: the stages of `self.stages` in order (between two contact-line updates those
        of `self.held_stages`, D42); then the invariant checks."""
        if not self.resort_pending and self._rebuild_due_this_step():
            self.resort_pending = True
        if self.resort_pending:
            self.sort_and_rebuild()
        if self.a is None and not self.contact_on and self.scene.method.numerics.integrator == "kdk":
            self.evaluate(self.x, self.u)               # a^n of the first step (the contact stages evaluate at x^n)
        ctx = StepContext()
        self.contact_update = self.step_count % self.contact_every == 0          # D42
        try:
            for st in (self.stages if self.contact_update else self.held_stages):
                st.run(self, ctx)
        finally:
            self.contact_update = True
        self.last_step = ctx
        self.time += ctx.dt
        self.step_count += 1
        self.last_dt, self.last_criterion, self.last_criteria = ctx.dt, ctx.dt_name, ctx.dt_criteria
        ce = self.scene.check_every
        if ce and self.step_count % ce == 0:
            self.check_invariants()


    # ------------------------------------------------------------------------------------------------
    def check_invariants(self):
        """Finite positions/velocities/density/pressure, fluid inside the box (not in a wall; a periodic box:
        within 3h of it), mass constant.  Run every `check_every` steps (0: off); the dt floor is checked in
        `step` (dt_floor = 0: off).  A violation raises InstabilityError naming the step, the stage, the
        particle ids and the offending values."""
        k = self.step_count
        ids = self.fluid_props["ids"]
        # fast paths: a sum is finite when every term is (an overflow to inf only sends it to the exact test),
        # column extremes instead of per-particle masks; the masks are built only to name a violation
        for name, arr in (("positions", self.x), ("velocities", self.u)):
            if _finite_sum(arr):
                continue
            bad = ~np.isfinite(arr).all(axis=1)
            if bad.any():
                p = ids[bad][:5]
                raise InstabilityError(f"step {k}: non-finite {name} (integrator update) at particle(s) "
                                       f"{p.tolist()}: {arr[bad][:3].tolist()}", k, "integrator", p)
        ev = self.last_eval
        if ev is not None:
            for name, arr in (("density", ev.density[:self.nf]), ("pressure", ev.pressure[:self.nf])):
                if _finite_sum(arr):
                    continue
                bad = ~np.isfinite(arr)
                if bad.any():
                    p = ids[bad][:5]
                    raise InstabilityError(f"step {k}: non-finite {name} (stage {name}) at particle(s) "
                                           f"{p.tolist()}: {arr[bad][:3].tolist()}", k, name, p)
        if self.walls is not None:
            # through the wall = past the first dummy row (depth dx/2): with dummy walls (Adami 2012) a fluid
            # particle may come closer than dx/2 to the dummies under load without leaving the fluid
            x0, x1, y0, y1 = self.walls.fluid_region
            t = 0.5 * self.dx
            px, py = self.x[:, 0], self.x[:, 1]
            inside = px.min() >= x0 - t and px.max() <= x1 + t and py.min() >= y0 - t and py.max() <= y1 + t
            bad = np.zeros(self.nf, bool) if inside else (px < x0 - t) | (px > x1 + t) | (py < y0 - t) | (py > y1 + t)
            if bad.any():
                p = ids[bad][:5]
                raise InstabilityError(f"step {k}: fluid particle(s) {p.tolist()} crossed a wall (past the first dummy "
                                       f"row of the fluid region [{x0:g},{x1:g}]x[{y0:g},{y1:g}] m) at "
                                       f"{self.x[bad][:3].tolist()} (integrator update)",
                                       k, "integrator", p)
        elif self.periodic:
            # positions are wrapped into [0, L) on every re-sort and move less than the skin in between: one
            # kernel support outside the box means the wrap (or the integrator) failed
            L, t = np.array(self.boxsize), SUPPORT * self.h
            px, py = self.x[:, 0], self.x[:, 1]
            inside = px.min() >= -t and px.max() <= L[0] + t and py.min() >= -t and py.max() <= L[1] + t
            bad = np.zeros(self.nf, bool) if inside else np.any((self.x < -t) | (self.x > L + t), axis=1)
            if bad.any():
                p = ids[bad][:5]
                raise InstabilityError(f"step {k}: fluid particle(s) {p.tolist()} left the periodic box "
                                       f"[0,{L[0]:g}]x[0,{L[1]:g}] m by more than 3h at {self.x[bad][:3].tolist()} "
                                       f"(integrator update / periodic wrap)", k, "integrator", p)
        if self.walls is not None and not self.walls.curve.straight:
            # curved floor: through the wall = more than dx/2 on the solid side of the surface
            from .contact.curved import fluid_through_curve
            bad, d = fluid_through_curve(self.x, self.walls.curve, self.dx)
            if bad.any():
                p = ids[bad][:5]
                raise InstabilityError(f"step {k}: fluid particle(s) {p.tolist()} crossed the curved floor (more "
                                       f"than dx/2 on the solid side; signed distances {d[bad][:3].tolist()} m) at "
                                       f"{self.x[bad][:3].tolist()}", k, "integrator", p)
        mass, phase = self.fluid_props["mass"], self.fluid_props["phase"]
        m = float(mass.sum())
        if not abs(m - self.initial_mass) <= 1e-12 * self.initial_mass:
            s = self.scene
            expected = np.where(phase == LIQUID, s.rho_l, s.rho_g) * self.dx ** 2      # as set in __init__
            bad = ~(mass == expected)
            p = ids[bad][:5]
            raise InstabilityError(f"step {k}: total fluid mass changed {self.initial_mass:.12g} -> {m:.12g} kg/m "
                                   f"(stage mass); particle(s) {p.tolist()} carry {mass[bad][:3].tolist()} kg/m "
                                   f"instead of {expected[bad][:3].tolist()}", k, "mass", p)

    # ------------------------------------------------------------------------------------------------
    def kinetic_energy(self):
        """Kinetic energy per unit depth (J/m) by phase: {'liquid': ..., 'gas': ...}."""
        m, ph = self.fluid_props["mass"], self.fluid_props["phase"]
        e = 0.5 * m * np.einsum("ij,ij->i", self.u, self.u)
        return {"liquid": float(e[ph == LIQUID].sum()), "gas": float(e[ph == GAS].sum())}

    def energy(self):
        """Energy per unit depth (J/m) at the current state: kinetic, internal (Tait law of every fluid particle
        and, with the summation wall, every dummy), gravitational (m g y).  Surface energy is not included.
        Without viscosity, surface tension and contact forces the sum is conserved up to the integrator's
        O(dt^2) error when the walls are 'summation' (D12); the Adami extrapolation does not conserve it.
        For tests and verification: it runs one extra force evaluation (last_eval, the evaluation count and a
        pending neighbour rebuild may change), so a run that calls it is not bit-identical to one that does not."""
        ev = self.evaluate(self.x, self.u)
        s, fp, nf = self.scene, self.fluid_props, self.nf
        n_f = ev.number_density[:nf]
        n0_f = fp["rho0"] / fp["mass"]
        B_f = fp["c"] ** 2 * fp["rho0"] / fp["gamma"]
        internal = float(tait_internal_energy(n_f, n0_f, B_f, fp["gamma"], s.p_b).sum())
        wall = 0.0
        if self.summation_wall:
            wall = float(tait_internal_energy(ev.out["wall_summation"]["wall_number_density"], self.wall_n0,
                                              self.wall_B, s.method.numerics.gamma_g, s.p_b).sum())
        ke = self.kinetic_energy()
        grav = float((fp["mass"] * s.gravity * self.x[:, 1]).sum()) if self.gravity_vec is not None else 0.0
        kin = ke["liquid"] + ke["gas"]
        return dict(kinetic=kin, internal=internal, wall=wall, gravity=grav, total=kin + internal + wall + grav)

    def state_arrays(self):
        """Arrays for state.npz, ordered by particle id (docs/formats.md)."""
        ev = self.current_evaluation()
        fp = self.fluid_props
        order = np.argsort(fp["ids"])
        nf = self.nf
        pos = np.concatenate([self.x[order], self.wall_x])
        vel = np.concatenate([self.u[order], np.zeros((self.nw, 2))])
        phase = np.concatenate([fp["phase"][order], np.full(self.nw, WALL, np.int8)])
        dens = np.concatenate([ev.density[:nf][order], ev.density[nf:]])
        pres = np.concatenate([ev.pressure[:nf][order], ev.pressure[nf:]])
        mass = np.concatenate([fp["mass"][order], np.zeros(self.nw)])
        colour = np.concatenate([fp["phase"][order], self.wall_colour])
        out = dict(positions=pos, velocities=vel, phase=phase, density=dens, pressure=pres, mass=mass,
                   colour=colour.astype(np.int8), time=np.float64(self.time), step=np.int64(self.step_count))
        if ev.curvature is not None:
            out["curvature"] = np.concatenate([ev.curvature[:nf][order], ev.curvature[nf:]])
        return out


