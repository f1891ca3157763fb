"""The solver: one step is an ordered list of the pure stage functions of `kernel`, `fluid`, `walls`,
`surface_tension`, `timestep` and `integrator`.  `Simulation.evaluate` is one force evaluation and returns
every stage's output in an `Evaluation`, which observers (invariant checks, recorder) read.

Stage order of one force evaluation:
  neighbours (Verlet list, rebuilt past half the skin) -> pair geometry (r_ij, W, F: once, shared)
  -> number density / density (Eq. 6) -> pressure (Eq. 5) -> wall pressure and ghost velocity (Adami 2012)
  -> colour gradient (Eqs. 10, 12) -> normals (Eq. 11) -> curvature (Eqs. 13-14) -> surface tension (Eq. 9)
  -> pressure and viscous pair forces (Eqs. 7, 8) -> gravity -> accelerations
Stages a scene does not need are not called (no walls: no wall stage; sigma = 0: no colour/curvature;
g = 0: no gravity term); `Simulation.active_stages` lists what runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import GAS, LIQUID, WALL
from .fluid import (equation_of_state, tait_internal_energy, harmonic_mean_viscosity, number_density, pair_velocity_difference,
                    pressure_pair_coefficient, reference_density, scatter_pair_forces, summation_density,
                    viscous_pair_coefficient)
from .fluid import accelerations
from .kernel import SUPPORT, kernel, kernel_pair_values, lattice_kernel_sum
from ._perf import tune_malloc
from .neighbours import PairIndex, VerletList, row_norm2, spatial_order
from .scene import Scene, SceneError
from .scenes import build
from .surface_tension import (colour_gradient, colour_pairs, curvature, curvature_at_interface, curvature_renormalised,
                              interface_distance, interface_particles, other_phase_fraction,
                              surface_tension_force, unit_normals)
from .timestep import select_time_step, time_step_criteria
from .walls import dummy_pressure, dummy_static_number_density, wall_ghost_velocity, wall_pressure_by_phase
from .integrator import kick_drift_kick_step, predictor_corrector_step
from .contact.virtual_interface import (adjusting_force, anchor_through_p, drop_curvature_near, shifted_lines,
                                        type_dummies, typing_offsets)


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
class Evaluation:
    """Every stage output of one force evaluation (arrays over all N particles unless noted)."""
    pairs: PairGeometry
    number_density: np.ndarray        # sum_j W_ij (1/m^2)
    density: np.ndarray               # fluid: Eq. 6; dummies: colour density (rho_l/rho_g) or 0
    volume: np.ndarray                # V_i = 1/n_i (m^2); dummies: 1/n_w (summation wall, D15) or 1/lattice sum (D10)
    pressure: np.ndarray              # fluid: Eq. 5; dummies: own Tait law (D15) or Adami extrapolation
    ghost_velocity: np.ndarray | None  # (Nw, 2) no-slip ghost velocity of dummies
    grad_c: np.ndarray | None = None   # (N, 2) Eq. 12
    has_normal: np.ndarray | None = None
    normals: np.ndarray | None = None  # (N, 2) Eq. 11
    curvature: np.ndarray | None = None  # Eq. 13 (referred to the interface if curvature_correction)
    curvature_raw: np.ndarray | None = None  # Eq. 13 as in the paper
    f_surface: np.ndarray | None = None  # (N, 2) Eq. 9, force per volume
    f_adjust: np.ndarray | None = None   # (N, 2) Eq. 21 adjusting force per volume (included in f_surface)
    f_pair: np.ndarray | None = None     # (N, 2) pressure + viscous force (N/m) from Eqs. 7-8
    acceleration: np.ndarray | None = None  # (Nf, 2)
    extra: dict = field(default_factory=dict)  # x, u (the evaluation's inputs) and intermediate stage outputs kept
    #                                             for observers (port kit: refsph.golden)


def _finite_sum(a) -> bool:
    """True when the sum of `a` is finite, so every element is (False may also mean an overflow)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(np.isfinite(a.sum()))


def _spread(a, nodes, n, fill=0):
    """A band array (one row per band node) as an n-row array, `fill` off the band."""
    out = np.full((n,) + a.shape[1:], fill, dtype=a.dtype)
    out[nodes] = a
    return out


class Simulation:
    """State + walls + neighbour list for one Scene; `step()` advances by one time step."""

    def __init__(self, scene: Scene, particles=None):
        """`particles` = (fluid positions, fluid phases, Walls or None) replaces the scene builder's lattice
        (e.g. a disk instead of the square lump); None builds them from the scene."""
        self.scene = s = scene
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
        self.viscous_on = s.mu_l > 0 or s.mu_g > 0
        self.w_self = float(kernel(0.0, self.h))
        self.lattice_sum = lattice_kernel_sum(self.h, self.dx)
        liq = phase_f == LIQUID
        # per-fluid-particle constants (permuted with the particles on spatial sorts)
        rho_nom = np.where(liq, s.rho_l, s.rho_g)
        self.c_phase = {LIQUID: s.c_l, GAS: s.c_gas}
        c = np.where(liq, s.c_l, s.c_gas)
        gamma = np.where(liq, s.gamma_l, s.gamma_g)
        rho0 = reference_density(rho_nom, self.dx, self.lattice_sum)   # deviation D4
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
        self.summation_wall = walls is not None and s.wall_pressure == "summation"
        if self.summation_wall:
            # deviation D15: dummies are fixed particles with their own number density and Tait law
            self.wall_nd_static = dummy_static_number_density(self.wall_x, self.h)
            self.wall_n0 = self._initial_dummy_number_density(pos_f)
            self.wall_B = s.rho_g * s.c_gas ** 2 / s.gamma_g
        self.c_max = max(s.c_l, s.c_gas)
        self.rho_min = min(s.rho_l, s.rho_g)
        mus = [(s.rho_l, s.mu_l), (s.rho_g, s.mu_g)]
        self.rho_over_mu_min = min((r / m for r, m in mus if m > 0), default=math.inf)
        self.verlet = VerletList(SUPPORT * self.h, s.skin * self.h, self.boxsize, exclude_from=nf)
        # contact angle (section 3): dummies are re-typed every step and carry normals, so the colour stages
        # also need the (static) dummy-dummy pairs
        self.contact_on = bool(s.contact_angle and walls is not None)
        self.contacts, self.contact_diag = [], {}
        self.young_integral = np.zeros(0)          # D23: per contact point, in units of sigma
        if self.contact_on:
            from .neighbours import find_pairs
            dd = find_pairs(self.wall_x, SUPPORT * self.h)
            rx = self.wall_x[dd.i, 0] - self.wall_x[dd.j, 0]
            ry = self.wall_x[dd.i, 1] - self.wall_x[dd.j, 1]
            r2 = rx * rx + ry * ry
            W, F = kernel_pair_values(r2, self.h)
            self.dd_pairs = (dd.i + nf, dd.j + nf, rx, ry, r2, W, F)
            self.wall_colour[:] = GAS
            self._set_wall_colour(self.wall_colour)
        self._resort_pending = True
        self.dt0 = None
        self.last_dt, self.last_criterion, self.last_criteria = None, None, None
        self.evaluations = 0
        self.active_stages = self._active_stages()

    def _initial_dummy_number_density(self, pos_f):
        """n0_w = sum_j W_wj over the initial fluid lattice and all dummies (the summation wall's reference)."""
        from scipy.spatial import cKDTree
        nw = len(self.wall_x)
        tf = cKDTree(pos_f)
        sp = cKDTree(self.wall_x).sparse_distance_matrix(tf, SUPPORT * self.h, output_type="coo_matrix")
        W, _ = kernel_pair_values(sp.data ** 2, self.h)
        return self.wall_nd_static + self.w_self + np.bincount(sp.row, W, nw)

    def _set_wall_colour(self, colour):
        """Dummy colour types (0 gas, 1 liquid, -1 none) and their colour densities (Fig. 4)."""
        self.wall_colour = np.asarray(colour, np.int8)
        self.wall_rho = self.colour_density(self.wall_colour)

    def colour_density(self, colour):
        """The dummies' colour densities of Eq. 10 for a colour type array: rho_l (liquid), rho_g (gas), 0 (none)."""
        s = self.scene
        return np.where(colour == LIQUID, s.rho_l, np.where(colour == GAS, s.rho_g, 0.0))

    def typing_reach(self):
        """How far from the wetted wall segment the typing colours dummies liquid: 3h + the wall's layers."""
        return SUPPORT * self.h + self.scene.wall_layers * self.dx

    # ------------------------------------------------------------------------------------------------
    def _active_stages(self):
        st = ["neighbours", "kernel", "density (Eq. 6)", "pressure (Eq. 5)"]
        if self.walls is not None:
            st.append("wall pressure (summation wall, D15)" if self.summation_wall
                      else "wall pressure (Adami 2012, per phase D14)")
            if self.scene.wall_slip == "no-slip":
                st.append("wall ghost velocity (no-slip)")
        if self.contact_on:
            st += ["boundary particles / triple points (section 3.3, " + self.scene.contact_detection + ")",
                   "dummy typing (virtual interface, Eq. 27)"]
        if self.surface_tension_on:
            st += ["colour gradient (Eqs. 10, 12)", "normals (Eq. 11)",
                   "curvature (Eqs. 13-14" + (")" if self.scene.curvature_scheme == "paper" else ", renormalised D8)")]
            if self.scene.curvature_correction:
                st.append("curvature at interface (D7)")
            st.append("surface tension (Eq. 9)")
            if self.contact_on:
                v = self.scene.adjust_variant
                st.append({"paper": "adjusting force (Eq. 21)", "kink": "adjusting force (Eq. 21, kink D16)",
                           "young": "adjusting force (Eq. 19 at the measured angle, D19"
                                    + (" + integral D23" if self.scene.young_integral_time > 0 else "")
                                    + (" + line friction D24" if self.scene.young_line_friction > 0 else "")
                                    + (f", gain {self.scene.young_gain:g} D26" if self.scene.young_gain != 1 else "")
                                    + (", fixed-curvature angle D27" if self.scene.young_sensor == "arc" else "")
                                    + ")"}[v])
        st += ["pressure force (Eq. 7)"]
        if self.scene.mu_l > 0 or self.scene.mu_g > 0:
            st.append("viscous force (Eq. 8)")
        if self.gravity_vec is not None:
            st.append("gravity")
        st += ["time step (Eqs. 15-17)", f"integrator ({self.scene.integrator})"]
        return st

    @property
    def phase(self):
        return np.concatenate([self.fluid_props["phase"], np.full(self.nw, WALL, np.int8)])

    @property
    def colour(self):
        """Colour type per particle for Eqs. 10-14: fluid phase; dummies 0 gas, 1 liquid, -1 none."""
        return np.concatenate([self.fluid_props["phase"], self.wall_colour])

    def all_positions(self, x=None):
        return np.concatenate([self.x if x is None else x, self.wall_x])

    # ------------------------------------------------------------------------------------------------
    def _sort_and_rebuild(self):
        """Spatially sort the fluid particles (cache locality), wrap periodic positions, rebuild pairs."""
        if self.periodic:
            L = np.array(self.boxsize)
            self.x = np.mod(self.x, L)
            self.x = np.where(self.x >= L, self.x - L, self.x)
        order = spatial_order(self.x, (SUPPORT + self.scene.skin) * self.h)
        self.x, self.u = self.x[order], self.u[order]
        if self.a is not None:
            self.a = self.a[order]
        for k, v in self.fluid_props.items():
            self.fluid_props[k] = v[order]
        # the last evaluation's arrays are in the old order: drop it, so that the contact-line stage (which
        # reads its interface flags and pairs) re-evaluates in the new order instead of mixing the two
        self.last_eval = None
        self._build_pairs(self.all_positions())
        self._resort_pending = False

    def _build_pairs(self, xall):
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
            self._fw_sets = dict(fi=fi, wj=wj, k=wj - nf, liq=lp, liq_at=np.nonzero(lp)[0],
                                 fw_l=self.fw[lp], fw_g=self.fw[~lp],
                                 fi_l=fi[lp], wj_l=wj[lp], k_l=wj[lp] - nf,
                                 fi_g=fi[~lp], wj_g=wj[~lp], k_g=wj[~lp] - nf)
            if self.scene.wall_slip == "no-slip":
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

    def _pairs_for(self, x):
        xall = self.all_positions(x)
        if self.verlet.needs_rebuild(xall):
            self._build_pairs(xall)
            self._resort_pending = True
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
    def evaluate(self, x, u) -> Evaluation:
        """One force evaluation at fluid positions x and velocities u: every stage, in order."""
        s, nf, nw, n = self.scene, self.nf, self.nw, self.n
        fp = self.fluid_props
        pg = self._pairs_for(x)
        pi = pg.index
        i, j = pi.i, pi.j
        # density (Eq. 6) and pressure (Eq. 5)
        nd = number_density(pi, pg.W, self.w_self)
        rho_f = summation_density(fp["mass"], nd[:nf])
        V_f = 1.0 / nd[:nf]
        P_f = equation_of_state(rho_f, fp["rho0"], fp["c"], fp["gamma"], s.p_b)      # Eq. 5, per phase
        P = np.empty(n)
        P[:nf] = P_f
        V = np.empty(n)
        V[:nf] = V_f
        V[nf:] = 1.0 / self.lattice_sum    # V_w = the lattice volume 1/sum W (not dx^2: a 2.7e-4 mismatch of
        #                                    P V^2 at P_b pushes near-wall gas; deviation D10)
        rho = np.concatenate([rho_f, self.wall_rho])
        ghost = None
        uall = np.empty((n, 2))
        uall[:nf] = u
        p_override = u_override = None
        kept = {}                            # intermediate stage outputs kept for observers (port kit)
        if nw:
            fw, c = self.fw, self._fw_sets
            fi, wj, k, liq_pair = c["fi"], c["wj"], c["k"], c["liq"]
            Wfw = pg.W[fw]
            W_l, W_g = pg.W[c["fw_l"]], pg.W[c["fw_g"]]
            if self.summation_wall:
                # dummies: fixed particles with their own number density and Tait law (D15)
                n_w = nd[nf:] + self.wall_nd_static
                P[nf:] = dummy_pressure(n_w, self.wall_n0, self.wall_B, s.gamma_g, s.p_b)
                V[nf:] = 1.0 / n_w
                kept["wall_number_density"] = n_w
                if s.wall_slip == "no-slip":
                    swl = np.bincount(c["k_l"], W_l, nw)
                    swg = np.bincount(c["k_g"], W_g, nw)
            else:
                # dummies: one pressure (and ghost velocity) per fluid phase, each fluid particle sees its own (D14)
                byp = wall_pressure_by_phase(fi, wj, Wfw, pg.rx[fw], pg.ry[fw], P, rho, self.gravity_vec, nw, nf,
                                             fp["phase"])
                (Pl, swl), (Pg, swg) = byp[LIQUID], byp[GAS]
                P[nf:] = np.where(swl > 0, Pl, Pg)                   # reported: the liquid's where it sees liquid
                kept["wall_pressure_by_phase"] = byp
                p_override = (fw, np.where(liq_pair, Pl[k], Pg[k]) * V[nf] ** 2)
            if s.wall_slip == "no-slip":
                # ghost velocity per fluid phase (D14), used in the viscous term only
                gl = wall_ghost_velocity(c["fi_l"], c["wj_l"], W_l, uall, swl, nw, nf)
                gg = wall_ghost_velocity(c["fi_g"], c["wj_g"], W_g, uall, swg, nw, nf)
                ghost = np.where((swl > 0)[:, None], gl, gg)
                kept["ghost_velocity_by_phase"] = {LIQUID: gl, GAS: gg}
                ug = gg[k]                                           # u_j seen by i: its own phase's ghost
                ug[c["liq_at"]] = gl[c["k_l"]]
                u_override = (fw, ug)
            uall[nf:] = 0.0
        ev = Evaluation(pg, nd, rho, V, P, ghost)
        ev.extra["x"] = x
        ev.extra["u"] = u
        ev.extra.update(kept)
        # surface tension (Eqs. 9-14) on the interface band only
        if self.surface_tension_on:
            self._surface_tension(ev)
        # pressure (Eq. 7) + viscous (Eq. 8) pair forces, one scatter
        V2 = V * V
        sp = pressure_pair_coefficient(pi, pg.F, P * V2, p_override)    # Eq. 7: g_ij = -s r_ij
        if self.viscous_on:                                             # Eq. 8: g_ij = v u_ij
            dux, duy = pair_velocity_difference(pi, uall, u_override)
            vp = viscous_pair_coefficient(pi, pg.F, pg.r2, self.mu_ij, V2, s.viscosity_eta2 * self.h ** 2)
            gx, gy = dux, duy                                           # in place: u_ij is not kept
            gx *= vp
            t = sp * pg.rx
            gx -= t
            gy *= vp
            np.multiply(sp, pg.ry, out=t)
            gy -= t
            ev.extra["viscous_coefficient"] = vp
        else:
            gx, gy = -sp * pg.rx, -sp * pg.ry
        ev.extra["pressure_coefficient"] = sp
        fpair = scatter_pair_forces(pi, gx, gy)
        acc = accelerations(fpair[:nf], fp["mass"], None if ev.f_surface is None else ev.f_surface[:nf], rho_f,
                            self.gravity_vec)
        ev.f_pair, ev.acceleration = fpair, acc
        self.evaluations += 1
        self.last_eval = ev
        return ev

    def _surface_tension(self, ev: Evaluation):
        s, pg = self.scene, ev.pairs
        bp, bi = self.band_pairs, self.band_index
        if self.contact_on:
            for a, buf in zip((pg.rx, pg.ry, pg.r2, pg.W, pg.F), self._band_geometry):
                np.take(a, bp, out=buf[:len(bp)])
            rx, ry, r2, W, F = self._band_geometry
        else:
            rx, ry, r2, W, F = pg.rx[bp], pg.ry[bp], pg.r2[bp], pg.W[bp], pg.F[bp]
        # Eqs. 9-14 run in the band's index space (`band_nodes`, local ids); the results are spread back to all
        # n particles at the end (zero off the band, as the sums over band pairs give there)
        nodes, n = self.band_nodes, self.n
        V_b = ev.volume[nodes]
        L = None
        if s.colour_gradient_correction:                 # D22 (experimental): L^-1 gradC over all neighbours
            from .surface_tension import gradient_correction_matrix
            L = gradient_correction_matrix(pg.index, pg.F, pg.rx, pg.ry, ev.volume)[nodes]

        def tension(col, rho_b):
            """Eqs. 10-14 and 9 in the band for one colouring: (gradC, has, normals, raw kappa, kappa, fs, frac,
            dist), frac and dist None without the D7 correction."""
            cross = colour_pairs(bi, W, col)
            cp = bi.subset(cross)
            gradC = colour_gradient(cp, F[cross], rx[cross], ry[cross], rho_b, V_b)
            has = interface_particles(bi, cross)
            if L is not None:
                from .surface_tension import corrected_colour_gradient
                gradC = corrected_colour_gradient(gradC, L, has)
            normals, _ = unit_normals(gradC, has)
            use = bi.gather_i(has) & bi.gather_j(has) & (W > 0)
            if s.curvature_scheme == "paper":
                kappa = curvature(bi.subset(use), F[use], rx[use], ry[use], r2[use], normals, has, col, V_b)
            else:
                kappa = curvature_renormalised(bi.subset(use), F[use], rx[use], ry[use], normals, has, col, V_b)
            raw, frac, dist = kappa, None, None
            if s.curvature_correction:
                frac = other_phase_fraction(bi, W, cross, V_b)
                dist = interface_distance(frac, self.h)
                kappa = curvature_at_interface(kappa, dist)
            fs = surface_tension_force(kappa, gradC, s.sigma, has)
            fs[self.band_dummy] = 0.0            # dummies are fixed: they carry normals, not forces
            return gradC, has, normals, raw, kappa, fs, frac, dist

        gradC, has, normals, raw, kappa, fs, frac, dist = tension(self.colour[nodes], ev.density[nodes])
        ev.curvature_raw = _spread(raw, nodes, n)
        if s.curvature_correction:
            ev.extra["other_phase_fraction"] = _spread(frac, nodes, n)
            ev.extra["interface_distance"] = _spread(dist, nodes, n, interface_distance(np.zeros(1), self.h)[0])
        samples = self.shifted_typings() if s.typing_samples > 1 else None
        if samples:                              # deviation D28: Eq. 9 averaged over the shifted typings
            phase, nf = self.fluid_props["phase"], self.nf
            rho_f = ev.density[:nf]
            fs = np.zeros_like(fs)
            for c in samples:
                wr = self.colour_density(c)
                fs += tension(np.concatenate([phase, c])[nodes], np.concatenate([rho_f, wr])[nodes])[5]
            fs /= len(samples)
        gradC, has, normals, kappa, fs = (_spread(a, nodes, n) for a in (gradC, has, normals, kappa, fs))
        ev.extra["f_tension"] = fs               # Eq. 9 alone (f_surface adds the adjusting force)
        ev.grad_c, ev.has_normal, ev.normals, ev.curvature, ev.f_surface = gradC, has, normals, kappa, fs
        if self.contact_on and self.contacts:
            nf = self.nf
            liq = np.zeros(self.n, bool)
            liq[:nf] = self.fluid_props["phase"] == LIQUID
            xall = self.all_positions(ev.extra["x"])
            r_v = s.adjust_radius * self.h
            kref = None
            if s.adjust_variant == "kink":                                  # deviation D16
                kref = drop_curvature_near(xall, liq, has, kappa, self.contacts, r_v)
                ev.extra["adjust_kappa_ref"] = np.array(kref)
            if s.adjust_variant == "young":                                 # deviation D19
                fa, members, forces = self._young_force(ev, xall, liq, has, gradC, r_v)
            else:
                fa, members = adjusting_force(xall, liq, has, kappa, np.sqrt(row_norm2(gradC)), self.contacts,
                                              r_v, s.adjust_delta * s.sigma, kref)
            ev.f_adjust = fa
            ev.extra["adjust_members"] = members
            ev.f_surface = fs + fa

    def shifted_typings(self):
        """Deviation D28: the dummy colours of the `typing_samples` typings with the desired lines of this step
        (`contact_lines`) shifted along the wall by `typing_offsets` (flat floor), once per step."""
        s, lines = self.scene, getattr(self, "contact_lines", None)
        if not lines:
            return None
        if getattr(self, "_shifted_for", None) is not lines:
            theta_in = s.theta_eq_deg + s.delta_theta_deg
            reach = self.typing_reach()
            self._shifted = [type_dummies(self.wall_x, shifted_lines(lines, d), theta_in, reach=reach)
                             for d in typing_offsets(s.typing_samples, self.dx)]
            self._shifted_for = lines
        return self._shifted

    def young_interface_points(self, ev):
        """The interface points the measured-angle force (D19) reads its angles from: midpoints of this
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
        return interface_points(ev.extra["x"], self.fluid_props["phase"], pi.i[ff], pi.j[ff], self.dx)

    def _young_force(self, ev, xall, liq, has, gradC, r_v):
        """Variant 'young' (D19): the contact angles measured from this evaluation's liquid-gas pairs closer
        than 1.5 dx (`young_interface_points`), then Eq. 19 spread over Omega_tri."""
        from .contact.virtual_interface import contact_angles_at, contact_angles_at_curved, young_adjusting_force
        s, nf = self.scene, self.nf
        pts = self.young_interface_points(ev)
        band = (s.young_band, s.young_band + 4.5)
        kband = s.young_curvature_band if s.young_sensor == "arc" else None         # deviation D27
        if self.walls.curve is not None:                  # against the local tangent (curved floor, Eq. 30)
            th, cross = contact_angles_at_curved(pts, self.contacts, self.walls.curve, self.dx, band=band,
                                                 crossings=True, curvature_band=kband)
            ev.extra["adjust_fit_crossing"] = cross                                 # for D25's anchor
        else:
            th = contact_angles_at(pts, self.contacts, self.walls.fluid_region[2], self.dx, band=band,
                                   curvature_band=kband)
        integral = self.young_integral if s.young_integral_time > 0 else None       # deviation D23
        uall = None
        if s.young_line_friction > 0:                                                # deviation D24
            uall = np.zeros((self.n, 2))
            uall[:nf] = ev.extra["u"]
        fa, members, forces = young_adjusting_force(xall, liq, has, np.sqrt(row_norm2(gradC)), ev.volume,
                                                    self.contacts, r_v, s.sigma, s.theta_eq_deg, th, integral,
                                                    uall, s.young_line_friction, s.young_gain)
        ev.extra["adjust_theta_measured"] = np.array(th)
        ev.extra["adjust_young_force"] = np.array(forces)
        return fa, members, forces

    # ------------------------------------------------------------------------------------------------
    def time_step(self):
        """Eqs. 15-17 at the current state; returns (dt, limiting criterion, all criteria)."""
        s = self.scene
        umax = float(np.sqrt(np.max(row_norm2(self.u), initial=0.0)))
        if not np.isfinite(umax):
            self.check_invariants()          # names the particles with non-finite velocities
        crit = time_step_criteria(self.h, self.c_max, umax, self.rho_min, s.sigma, self.rho_over_mu_min,
                                  s.cfl_c, s.cfl_s, s.cfl_mu)
        dt, name = select_time_step(crit)
        return dt, name, crit

    def update_contact_line(self):
        """Section 3.3 + Fig. 4, once per step: triple points from the current state, then dummy typing."""
        s = self.scene
        ev = self.last_eval if getattr(self, "last_eval", None) is not None else self.evaluate(self.x, self.u)
        if self.a is None and s.integrator == "kdk":
            self.a = ev.acceleration
        old = self.contacts
        integral_on = s.adjust_variant == "young" and s.young_integral_time > 0         # deviation D23
        if integral_on:
            # the last step's integral update (at its measured angles and dt), here so that a checkpoint
            # between steps holds the integral its last evaluation used
            from .contact.virtual_interface import carry_young_integral, young_integral_step
            th = ev.extra.get("adjust_theta_measured")
            if old and th is not None and len(th) == len(self.young_integral) and self.last_dt is not None:
                self.young_integral = young_integral_step(self.young_integral, s.theta_eq_deg, th, self.last_dt,
                                                          s.young_integral_time, s.young_integral_window,
                                                          s.young_integral_deadband)
        self.contacts = self.find_contact_points(ev)
        if integral_on:
            self.young_integral = carry_young_integral(old, self.young_integral, self.contacts, 3.0 * self.dx)
        theta_in = s.theta_eq_deg + s.delta_theta_deg                 # Eq. 27
        lines = self.contacts
        if s.virtual_line_anchor == "fit":                            # deviation D25: at the fit's crossing
            from .contact.curved import anchor_at_fit_crossing, anchor_through_p_curved
            cross = ev.extra.get("adjust_fit_crossing")
            lines = []
            for c in self.contacts:
                at = _matching_crossing(c, old, cross, 3.0 * self.dx)
                lines.append(anchor_at_fit_crossing(c, at, self.walls.curve) if at is not None
                             else anchor_through_p_curved(c, theta_in, self.walls.curve))
        elif s.virtual_line_anchor == "p":                            # deviation D17: the line passes through p
            if self.walls.curve is not None:
                from .contact.curved import anchor_through_p_curved
                lines = [anchor_through_p_curved(c, theta_in, self.walls.curve) for c in self.contacts]
            else:
                lines = [anchor_through_p(c, theta_in) for c in self.contacts]
        if s.typing_play > 0:                                          # deviation D29: a play on the lines
            from .contact.virtual_interface import play_lines
            lines = play_lines(lines, getattr(self, "contact_lines", None) or [], s.typing_play * self.dx,
                               3.0 * self.dx)
        self.contact_lines = lines
        reach = self.typing_reach()
        if self.walls.curve is not None:                              # curved floor (section 4.3)
            from .contact.curved import type_dummies_curved
            colour = type_dummies_curved(self.walls, lines, theta_in, reach)
        else:
            colour = type_dummies(self.wall_x, lines, theta_in, reach=reach)
        self._set_wall_colour(colour)

    def find_contact_points(self, ev):
        """Section 3.3 on the floor: interface particles (the first-layer rule: an other-colour neighbour, or
        the Dilts arc test), then l, g, p and p' for every contact point of every drop."""
        from .contact.boundary import contact_points_flat, dilts_boundary
        from .contact.virtual_interface import ContactPoint
        if self.walls.curve is not None:                              # curved floor (section 4.3)
            from .contact.curved import find_contact_points_curved
            return find_contact_points_curved(self, ev)
        s, nf = self.scene, self.nf
        phase = self.fluid_props["phase"]
        if s.contact_detection == "dilts":
            xall = self.all_positions()
            pi = ev.pairs.index
            ph = np.concatenate([phase, np.full(self.nw, WALL, np.int8)])
            is_int = np.zeros(self.n, bool)
            y0 = self.walls.fluid_region[2]
            for p_ in (LIQUID, GAS):   # the wall covers as a half-plane (dummies over-cover the contact corner)
                is_int |= dilts_boundary(xall, ph == p_, ph == p_, s.dilts_radius * self.h, pi.i, pi.j,
                                         wall_distance=xall[:, 1] - y0)
            is_int = is_int[:nf]
        else:
            is_int = ev.has_normal[:nf]
        self.contact_diag["interface"] = is_int
        y0 = self.walls.fluid_region[2]
        cps = contact_points_flat(self.x, phase, is_int, y0, self.dx)
        up = np.array([0.0, 1.0])
        out = []
        for c in cps:
            if c["l"] < 0 or not np.all(np.isfinite(c["p"])):
                continue
            out.append(ContactPoint(int(c["side"]), int(c["drop"]), int(c["l"]), int(c["g"]), np.array(c["p"]),
                                    np.array(c["p_wall"]), np.array([float(c["side"]), 0.0]), up))
        return out

    def _acc(self, x, u):
        return self.evaluate(x, u).acceleration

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
        """Advance one time step with the scene's integrator; check invariants."""
        if not self._resort_pending and self._rebuild_due_this_step():
            self._resort_pending = True
        if self._resort_pending:
            self._sort_and_rebuild()
        if self.contact_on:
            self.update_contact_line()
        dt, name, crit = self.time_step()
        if self.dt0 is None:
            self.dt0 = dt
        if dt < self.scene.dt_floor * self.dt0:
            speed = np.sqrt(np.einsum("ij,ij->i", self.u, self.u))
            fast = np.argsort(speed)[::-1][:3]
            p = self.fluid_props["ids"][fast]
            raise InstabilityError(f"step {self.step_count}: time step collapsed to {dt:.3e} s "
                                   f"(< {self.scene.dt_floor:g} x first dt {self.dt0:.3e} s), limited by {name}; "
                                   f"fastest particle(s) {p.tolist()} at |u| = "
                                   f"{[float(f'{v:.4g}') for v in speed[fast]]} m/s (stage time step)",
                                   self.step_count, "time step", p)
        if self.scene.integrator == "kdk":
            if self.a is None:
                self.a = self._acc(self.x, self.u)
            self.x, self.u, self.a = kick_drift_kick_step(self.x, self.u, self.a, dt, self._acc)
        else:
            self.x, self.u = predictor_corrector_step(self.x, self.u, dt, self._acc)
        self.time += dt
        self.step_count += 1
        self.last_dt, self.last_criterion, self.last_criteria = dt, name, crit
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
        ev = getattr(self, "last_eval", None)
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
        if self.walls is not None and self.walls.curve is not None:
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
        O(dt^2) error when the walls are 'summation' (D15); the Adami extrapolation does not conserve it.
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
            wall = float(tait_internal_energy(ev.extra["wall_number_density"], self.wall_n0, self.wall_B,
                                              s.gamma_g, s.p_b).sum())
        ke = self.kinetic_energy()
        grav = float((fp["mass"] * s.gravity * self.x[:, 1]).sum()) if self.gravity_vec is not None else 0.0
        kin = ke["liquid"] + ke["gas"]
        return dict(kinetic=kin, internal=internal, wall=wall, gravity=grav, total=kin + internal + wall + grav)

    def state_arrays(self):
        """Arrays for state.npz, ordered by particle id (see refsph.state)."""
        ev = self.last_eval if getattr(self, "last_eval", None) is not None else self.evaluate(self.x, self.u)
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


def _matching_crossing(c, old_contacts, crossings, reach):
    """D25: the fit crossing (of the last evaluation, one per contact point of `old_contacts`) on the side of
    contact point c whose contact point lies nearest to c's p', if nearer than `reach` and finite; else None."""
    from .contact.virtual_interface import nearest_same_side
    if crossings is None or not old_contacts or len(crossings) != len(old_contacts):
        return None
    m = nearest_same_side(c, old_contacts, reach, np.all(np.isfinite(crossings), axis=1))
    return None if m is None else crossings[m]
