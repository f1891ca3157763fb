"""The catalogue of stages: what each stage of a step is (name, paper equation, the refsph functions it calls,
what it reads, the arrays it produces with shape, unit and dtype, and the port tolerance).  The ORDER of a step,
and which stages a scene runs, is `refsph.pipeline.build_step`'s alone; `refsph.golden` captures each run
stage's outputs (`Simulation.outputs()`) by the arrays declared here; it computes no physics.

Array kinds (rows): "particle" N = Nf + Nw (fluid by id, then dummies), "fluid" Nf, "dummy" Nw,
"pair" P (one row per pair (i, j), i < j, original ids; keys `pair_i`, `pair_j`), "contact" K (contact
points, left to right), "scalar" ().  Exactly one of the two wall stages runs: `wall_summation` (wall model
'summation', D12) or `wall_extrapolation` ('adami', D18/D13).  Pair arrays have a parity: "odd" ones (r_ij)
change sign when i and j swap, "even" ones do not.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

# Tolerance: |port - ref| <= atol + rtol |ref| elementwise.  Justification (float64, eps = 2.2e-16): every stage
# output is a sum of at most ~60 terms (28 neighbours inside 3h in 2D, counted from both sides) or a few
# operations on such sums; summing in another order changes a sum of n terms by at most about
# n eps max|term| = 1.3e-14 max|term| (typically sqrt(n) eps).  The absolute tolerance is therefore referred to
# the size of the terms: atol = atol_factor * max|ref| over the array (per case), which bounds the terms where
# sums do not cancel much (densities, weights, colour gradients, curvature: the largest term sum is within a
# factor ~20 of the array's largest value, measured for the curvature on the canonical cases); the sums that do cancel get a per-row scale, the size of their own terms
# (`golden.row_scales`: the Eq. 7 pair force, the accelerations and the kicked velocity; at 1000:1 a gas
# particle's pressure terms per mass are up to ~1e4 times its net acceleration, recorded per case as
# cancellation_ratio in the manifest).  rtol = atol_factor = 1e-10 leaves a margin of about 1e3-1e4 over the
# worst-case round-off, and stays far below any modelling change (h = 1.001 dx instead of dx moves the density
# by 1e-4).  Measured: the plain-loop re-implementation in tests/loop_reference.py stays below 4e-3 of these
# tolerances on every stage.
RTOL = 1e-10
ATOL_FACTOR = 1e-10
TOLERANCE_RULE = ("pass iff |port - ref| <= atol + rtol*|ref| for every element; atol = atol_factor * max|ref| over "
                  "the array (per case), or per row for the arrays whose atol says so (tolerances.npz); integer "
                  "and boolean arrays must match exactly; pair arrays are matched by (pair_i, pair_j) keys first; "
                  "a missing or extra pair is a failure")
TOLERANCE_JUSTIFICATION = (
    "float64 round-off of the summation order: a sum of n <= 60 terms (28 neighbours inside 3h, both sides) "
    "changes by at most n*eps*max|term| = 1.3e-14 max|term| when summed in another order. atol is referred to the "
    "size of the terms: the array's largest value where sums cancel little, and per row the size of the summed "
    "terms for the pair force, the accelerations and u_new (a gas particle's pressure terms per mass exceed its "
    "acceleration by up to ~1e4 at 1000:1; cancellation_ratio per case). 1e-10 leaves a margin of 1e3-1e4.")


@dataclass(frozen=True)
class Array:
    """One output array of a stage."""
    name: str
    kind: str            # particle | fluid | dummy | pair | contact | scalar
    unit: str
    doc: str
    cols: int = 0        # 0: one value per row; 2: (rows, 2) vectors (x, y)
    dtype: str = "float64"   # float64 | int64 | int8 | bool
    parity: str = "even"     # pair arrays only: "odd" flips sign when (i, j) -> (j, i)
    index: bool = False      # values are fluid particle rows (solver order): written as particle ids (-1 kept)

    @property
    def exact(self) -> bool:
        return self.dtype != "float64"

    def shape_text(self) -> str:
        rows = {"particle": "N", "fluid": "Nf", "dummy": "Nw", "pair": "P", "contact": "K", "scalar": ""}[self.kind]
        if self.kind == "scalar":
            return "()"
        return f"({rows}, 2)" if self.cols == 2 else f"({rows},)"


@dataclass(frozen=True)
class Stage:
    name: str
    title: str
    equation: str
    functions: tuple[str, ...]     # refsph functions the solver calls for this stage
    inputs: tuple[str, ...]        # what it reads: "stage.array" or "scene.field"
    arrays: tuple[Array, ...]
    at: str = "x^{n+1}"            # the positions it is evaluated at
    rtol: float = RTOL
    atol_factor: float = ATOL_FACTOR
    notes: str = ""
    array_names: tuple[str, ...] = field(init=False, default=())
    run: Callable | None = field(default=None, compare=False, repr=False)   # run(sim, ctx), set by refsph.pipeline
    implementation: str = ""       # the pipeline function (and its bound options) that runs it

    def __post_init__(self):
        object.__setattr__(self, "array_names", tuple(a.name for a in self.arrays))

    @property
    def has_pairs(self) -> bool:
        return any(a.kind == "pair" for a in self.arrays)


P_KEYS = (Array("pair_i", "pair", "-", "first particle id of the pair (i < j)", dtype="int64"),
          Array("pair_j", "pair", "-", "second particle id of the pair", dtype="int64"))

# The input state of the step (stage "input", not compared).
INPUT = Stage(
    "input", "input state at step n", "-", ("Simulation.step",), (),
    (Array("positions", "particle", "m", "x^n of the fluid particles (by id), then the fixed dummies", cols=2),
     Array("velocities", "fluid", "m/s", "u^n", cols=2),
     Array("acceleration", "fluid", "m/s^2", "a^n, from the previous step's evaluation (KDK carries it)", cols=2),
     Array("phase", "particle", "-", "0 gas, 1 liquid, 2 wall dummy", dtype="int8"),
     Array("mass", "fluid", "kg/m", "mass per unit depth m_i = rho_nominal dx^2"),
     Array("rho0", "fluid", "kg/m^3", "reference density of Eq. 5 (deviation D5: rho_nominal dx^2 lattice sum W)"),
     Array("sound_speed", "fluid", "m/s", "c of Eq. 5 (the particle's phase)"),
     Array("gamma", "fluid", "-", "gamma of Eq. 5"),
     Array("viscosity", "fluid", "Pa s", "dynamic viscosity mu_i"),
     Array("wall_colour", "dummy", "-", "dummy colour types before this step's typing (0 gas, 1 liquid, -1 none)",
           dtype="int8"),
     Array("wall_n0", "dummy", "1/m^2", "summation wall only: n0_w, the reference number density of the dummy "
           "Tait law = n_w of the initial state (t = 0: the scene's unperturbed fluid lattice and all dummies, self "
           "term included); a constant of the run, not recomputable from x^n"),
     Array("wall_static_number_density", "dummy", "1/m^2", "summation wall only: sum_{w' != w} W_ww' over the "
           "other dummies (fixed positions, so a constant; a port may recompute it from the dummy positions)"),
     Array("wall_B", "scalar", "Pa", "summation wall only: B_w = rho_g c_g^2/gamma_g, the dummy Tait law's "
           "stiffness (the gas's; c_g = the gas sound speed, by numerics.c_g_rule when numerics.c_g = 0: equal B or "
           "D37's Eq. 16-matched speed)"),
     Array("time", "scalar", "s", "t^n"),
     Array("step", "scalar", "-", "n", dtype="int64")),
    at="x^n")

STEP: tuple[Stage, ...] = (
    Stage("boundary_particles", "boundary (interface) particles near the wall", "section 3.3 step 1",
          ("surface_tension.interface_particles", "contact.boundary.dilts_boundary"),
          ("input.positions", "input.phase", "input.wall_colour", "contact.detection"),
          (Array("is_interface", "fluid", "-", "fluid particles taken as interface particles", dtype="bool"),), at="x^n",
          notes="contact_detection = 'first-layer' (default): fluid particles with an other-colour neighbour "
                "(W > 0; dummies coloured by input.wall_colour), i.e. has_normal of an evaluation at x^n; "
                "'dilts': the arc-coverage test; like triple_points and dummy_typing it runs only on the steps that "
                "update the contact line (step count a multiple of contact.update_every, D42)"),
    Stage("triple_points", "triple contact points", "section 3.3 steps 2-3",
          ("contact.curved.contact_points_curved",),
          ("input.positions", "input.phase", "boundary_particles.is_interface"),
          (Array("side", "contact", "-", "+1 right contact point (liquid on its -x side), -1 left", dtype="int64"),
           Array("drop", "contact", "-", "drop index (runs of first-layer liquid, left to right)", dtype="int64"),
           Array("l", "contact", "-", "id of the lowest liquid interface particle near the wall", dtype="int64",
                 index=True),
           Array("g", "contact", "-", "id of the lowest gas interface particle near the wall (-1: none)",
                 dtype="int64", index=True),
           Array("p", "contact", "m", "p = (x_l + x_g)/2", cols=2),
           Array("p_wall", "contact", "m", "p' = projection of p on the wall", cols=2),
           Array("tangent", "contact", "-", "wall tangent tau_w at p', from the liquid to the gas", cols=2),
           Array("normal", "contact", "-", "wall normal at p', into the fluid", cols=2)), at="x^n",
          notes="only on the steps that update the contact line (D42); the other steps keep the last contact points"),
    Stage("dummy_typing", "virtual-interface typing of the dummies", "Eq. 27, Fig. 4",
          ("contact.curved.type_dummies_curved", "contact.curved.anchor_through_p_curved",
           "contact.virtual_interface.desired_line_direction"),
          ("input.positions", "triple_points.*", "scene.theta_eq_deg", "contact.delta_theta_deg"),
          (Array("wall_colour", "dummy", "-", "dummy colour types used by this step's evaluation", dtype="int8"),), at="x^n",
          notes="only on the steps that update the contact line (D42); the other steps keep the last typing"),
    Stage("time_step", "time-step criteria", "Eqs. 15-17",
          ("timestep.time_step_criteria", "timestep.select_time_step"),
          ("input.velocities", "numerics.cfl_c", "numerics.cfl_s", "numerics.cfl_mu"),
          (Array("dt_acoustic", "scalar", "s", "Eq. 15, c = the largest phase sound speed, u_max = max |u^n|"),
           Array("dt_capillary", "scalar", "s", "Eq. 16 with rho = the smallest (gas) density, beta = sigma (D10); "
                 "inf without surface tension"),
           Array("dt_viscous", "scalar", "s", "Eq. 17 with the smallest rho/mu (inf if inviscid)"),
           Array("dt", "scalar", "s", "min of the three")),
          at="x^n"),
    Stage("integrator_drift", "half kick and drift", "section 2.4 (KDK, deviation D11)",
          ("integrator.drift",),
          ("input.positions", "input.velocities", "input.acceleration", "time_step.dt"),
          (Array("u_half", "fluid", "m/s", "u^{n+1/2} = u^n + dt/2 a^n (the velocity the evaluation sees)", cols=2),
           Array("x_new", "fluid", "m", "x^{n+1} = x^n + dt u^{n+1/2} (not wrapped into a periodic box)", cols=2)),
          at="x^n"),
    Stage("neighbours", "neighbour pairs and pair geometry", "section 2.2 (support 3h, D4)",
          ("neighbours.VerletList", "neighbours.find_pairs", "Simulation.pairs_for"),
          ("integrator_drift.x_new", "input.positions (dummies)", "numerics.h_factor"),
          P_KEYS + (Array("rx", "pair", "m", "x component of r_ij = r_i - r_j (periodic: minimum image)",
                          parity="odd"),
                    Array("ry", "pair", "m", "y component of r_ij", parity="odd"),
                    Array("r2", "pair", "m^2", "|r_ij|^2")),
          notes="every pair with (|r_ij|/h)^2 < 9 (1 - 1e-9) (D4), fluid-fluid and fluid-dummy; dummy-dummy pairs "
                "are in stage wall_pairs"),
    Stage("kernel", "kernel values", "section 2.2, deviation D3",
          ("kernel.kernel_pair_values", "kernel.kernel"),
          ("neighbours.r2", "numerics.h_factor"),
          P_KEYS + (Array("W", "pair", "1/m^2", "W_ij = A (exp(-q^2) - e^-9 (10 - q^2)), A = 1/(pi h^2 (1 - 50.5 e^-9))"),
                    Array("F", "pair", "1/m^4", "F_ij with grad_i W_ij = F_ij r_ij: -(2/h^2) A (exp(-q^2) - e^-9)"))),
    Stage("wall_pairs", "dummy-dummy pairs (static)", "section 2.2",
          ("neighbours.find_pairs", "kernel.kernel_pair_values"),
          ("input.positions (dummies)",),
          P_KEYS + (Array("rx", "pair", "m", "r_ij x", parity="odd"), Array("ry", "pair", "m", "r_ij y", parity="odd"),
                    Array("r2", "pair", "m^2", "|r_ij|^2"), Array("W", "pair", "1/m^2", "W_ij"),
                    Array("F", "pair", "1/m^4", "F_ij")), at="static", notes="only the colour stages use them (re-typed dummies carry colour and "
                                             "normals)"),
    Stage("wall_summation", "summation wall: dummy number density, pressure and ghost velocity",
          "D12 (dummy Tait law of the Eq. 5 form); ghost velocity Adami, Hu & Adams 2012, per phase (D13)",
          ("fluid.number_density", "walls.dummy_static_number_density", "walls.dummy_pressure",
           "walls.wall_ghost_velocity"),
          ("kernel.W", "input.wall_static_number_density", "input.wall_n0", "input.wall_B", "numerics.gamma_g",
           "numerics.background_pressure", "integrator_drift.u_half", "input.phase"),
          (Array("wall_number_density", "dummy", "1/m^2", "n_w = W(0) + sum_f W_wf + sum_{w' != w} W_ww': over the "
                 "fluid neighbours (at x^{n+1}) and the other dummies, self term included"),
           Array("pressure", "dummy", "Pa", "P_w = B_w ((n_w/n0_w)^gamma_g - 1) + P_b (D12; both phases see it)"),
           Array("ghost_liquid", "dummy", "m/s", "no-slip ghost velocity -sum_f u_f W_wf/sum_f W_wf over liquid f "
                 "(0 without liquid neighbour)", cols=2),
           Array("ghost_gas", "dummy", "m/s", "the same over gas f", cols=2)),
          notes="the dummy volume V_w = 1/n_w is in stage density; ghost_* only with wall_slip = 'no-slip'; no "
                "extrapolation and no gravity term"),
    Stage("density", "number density, density, volume", "Eq. 6",
          ("fluid.number_density", "fluid.summation_density", "kernel.lattice_kernel_sum"),
          ("kernel.W", "input.mass", "dummy_typing.wall_colour", "wall_summation.wall_number_density"),
          (Array("number_density", "fluid", "1/m^2", "sum_j W_ij + W(0) over all neighbours (fluid and dummies)"),
           Array("density", "particle", "kg/m^3", "fluid: rho_i = m_i sum_j W_ij (Eq. 6); dummy: colour density "
                 "(rho_l liquid-typed, rho_g gas-typed, 0 colourless)"),
           Array("volume", "particle", "m^2", "fluid: V_i = 1/sum_j W_ij; dummy: 1/n_w (summation wall, D12: "
                 "n_w = wall_summation.wall_number_density) or 1/lattice sum of W (Adami wall, D18)"))),
    Stage("pressure", "equation of state", "Eq. 5",
          ("fluid.equation_of_state", "fluid.reference_density"),
          ("density.density", "input.rho0", "input.sound_speed", "input.gamma", "numerics.background_pressure"),
          (Array("pressure", "fluid", "Pa", "P = c^2 rho0/gamma ((rho/rho0)^gamma - 1) + P_b"),)),
    Stage("wall_extrapolation", "Adami wall: extrapolated wall pressure and ghost velocity",
          "Adami, Hu & Adams 2012; D18, D13",
          ("walls.wall_pressure_by_phase", "walls.wall_pressure", "walls.wall_ghost_velocity"),
          ("pressure.pressure", "density.density", "kernel.W", "neighbours.rx", "neighbours.ry", "scene.gravity",
           "integrator_drift.u_half"),
          (Array("pressure_liquid", "dummy", "Pa", "[sum_f P_f W_wf + g . sum_f rho_f r_wf W_wf]/sum_f W_wf over liquid f"),
           Array("pressure_gas", "dummy", "Pa", "the same over gas f"),
           Array("weight_liquid", "dummy", "1/m^2", "sum_f W_wf over liquid f"),
           Array("weight_gas", "dummy", "1/m^2", "sum_f W_wf over gas f"),
           Array("pressure", "dummy", "Pa", "reported dummy pressure: the liquid value where weight_liquid > 0, "
                 "else the gas value (a fluid particle sees its own phase's value)"),
           Array("ghost_liquid", "dummy", "m/s", "no-slip ghost velocity -sum_f u_f W_wf/sum_f W_wf over liquid f",
                 cols=2),
           Array("ghost_gas", "dummy", "m/s", "the same over gas f", cols=2)), notes="wall_pressure = 'adami' only; ghost_* only with wall_slip = 'no-slip'"),
    Stage("colour_gradient", "colour gradient", "Eqs. 10, 12",
          ("surface_tension.colour_pairs", "surface_tension.colour_gradient"),
          ("kernel.F", "neighbours.rx", "neighbours.ry", "density.density", "density.volume",
           "dummy_typing.wall_colour", "wall_pairs.*"),
          (Array("grad_c", "particle", "1/m", "gradC_i = (1/V_i) sum_{j other colour} (V_i^2 + V_j^2) "
                 "rho_i/(rho_i + rho_j) grad_i W_ij", cols=2),)),
    Stage("normals", "interface particles and unit normals", "Eq. 11, deviation D7",
          ("surface_tension.interface_particles", "surface_tension.unit_normals"),
          ("colour_gradient.grad_c", "kernel.W"),
          (Array("has_normal", "particle", "-", "particles with an other-colour neighbour (W > 0)", dtype="bool"),
           Array("normals", "particle", "-", "n_i = gradC_i/|gradC_i| (0 without normal)", cols=2))),
    Stage("curvature", "curvature", "Eqs. 13-14; deviations D9 (tensor normalisation), D8 (referred to the interface)",
          ("surface_tension.curvature_renormalised", "surface_tension.curvature",
           "surface_tension.other_phase_fraction", "surface_tension.interface_distance",
           "surface_tension.curvature_at_interface"),
          ("normals.*", "kernel.F", "kernel.W", "neighbours.rx", "neighbours.ry", "density.volume",
           "numerics.curvature", "numerics.interface_curvature"),
          (Array("curvature_raw", "particle", "1/m", "div n over neighbours with normals: numerics.curvature 'renormalised' "
                 "sum_j V_j (phi_ij n_j - n_i) . (M_i^-1 grad_i W_ij), M_i = sum_j V_j r_ji (x) grad_i W_ij; "
                 "'printed': Eq. 13 as printed"),
           Array("other_phase_fraction", "particle", "-", "sum_{j other colour} W_ij V_j (numerics.interface_curvature only)"),
           Array("interface_distance", "particle", "m", "h erfcinv(2 fraction), clipped to [1e-12, 1] "
                 "(numerics.interface_curvature only)"),
           Array("curvature", "particle", "1/m", "kappa/(1 + kappa d) where 1 + kappa d > 0.2, else kappa (D8); "
                 "= curvature_raw without the correction"))),
    Stage("surface_tension", "surface tension force", "Eq. 9",
          ("surface_tension.surface_tension_force",),
          ("curvature.curvature", "colour_gradient.grad_c", "normals.has_normal", "scene.sigma"),
          (Array("f_tension", "particle", "N/m^3", "f^S_i = -sigma kappa_i |gradC_i| n_i (0 on dummies), per volume "
                 "(D2)", cols=2),)),
    Stage("adjusting_force", "adjusting force", "Eq. 21 (or Eq. 19 at the measured angle, D20)",
          ("contact.virtual_interface.adjusting_force", "contact.virtual_interface.young_adjusting_force"),
          ("curvature.curvature", "colour_gradient.grad_c", "normals.has_normal", "triple_points.*",
           "integrator_drift.x_new", "contact.adjust.radius", "contact.adjust.delta"),
          (Array("f_adjust", "particle", "N/m^3", "f^a_i = -delta kappa_i |gradC_i| tau_w on liquid particles with "
                 "normals within r_v of p' (one term per contact point)", cols=2),
           Array("adjust_count", "particle", "-", "number of contact points acting on the particle", dtype="int64"),
           Array("f_surface", "particle", "N/m^3", "f^S + f^a: the interfacial force of the accelerations", cols=2)),
          notes="the measured-angle force (D20) reads its sensor in the evaluations of the steps that update the "
                "contact line and holds that angle in between (D42); a golden step is always such a step"),
    Stage("pair_forces", "pressure and viscous pair forces", "Eqs. 7-8 (D1, D6)",
          ("fluid.pressure_pair_coefficient", "fluid.viscous_pair_coefficient", "fluid.pair_velocity_difference",
           "fluid.harmonic_mean_viscosity", "fluid.scatter_pair_forces"),
          ("pressure.pressure", "wall_summation.* or wall_extrapolation.*", "density.volume", "kernel.F", "neighbours.*",
           "integrator_drift.u_half", "input.viscosity", "numerics.viscosity_eta2", "wall.slip"),
          P_KEYS + (Array("pressure_coefficient", "pair", "N m^-3", "s_ij = (P_i V_i^2 + P_j V_j^2) F_ij; the "
                          "pressure force on i is -s_ij r_ij (a fluid-dummy pair: P_j = the "
                          "summation wall's P_w, or the Adami value for i's phase)"),
                    Array("viscous_coefficient", "pair", "N s m^-4", "v_ij = mu_ij (V_i^2 + V_j^2) F_ij r^2/(r^2 + "
                          "eta^2); the viscous force on i is v_ij u_ij (fluid-dummy: u_j = the ghost velocity)"),
                    Array("f_pair", "fluid", "N/m", "sum_j (-s_ij r_ij + v_ij u_ij), force per unit depth", cols=2)),
          notes="viscous_coefficient only when a viscosity is > 0"),
    Stage("acceleration", "accelerations", "Eq. 7 solved for du/dt",
          ("fluid.accelerations",),
          ("pair_forces.f_pair", "input.mass", "adjusting_force.f_surface or surface_tension.f_tension",
           "density.density", "scene.gravity"),
          (Array("acceleration", "fluid", "m/s^2", "a_i = F_i/m_i + f^S_i/rho_i + g", cols=2),)),
    Stage("integrator_kick", "second half kick", "section 2.4 (KDK)",
          ("integrator.kick",),
          ("integrator_drift.u_half", "acceleration.acceleration", "time_step.dt"),
          (Array("u_new", "fluid", "m/s", "u^{n+1} = u^{n+1/2} + dt/2 a^{n+1}", cols=2),)),
)

# stages of the other step variants (the continuous virtual interface, the measured-angle force's integral, the
# predictor-corrector)
EXTRA = (
    Stage("dummy_fraction", "continuous virtual interface: the dummies' liquid fractions",
          "Eq. 27 with fractional typing (contact.continuous_typing)",
          ("contact.curved.type_dummies_curved", "contact.continuous_typing.smooth_anchor",
           "contact.continuous_typing.fractional_colour"),
          ("input.positions", "triple_points.*", "scene.theta_eq_deg", "contact.width", "contact.anchor"),
          (Array("wall_colour", "dummy", "-", "the paper's typing through p (D14): the dummies' colour density",
                 dtype="int8"),
           Array("wall_fraction", "dummy", "-", "liquid fraction c in [0, 1]: prod over the drop's lines of the C1 "
                 "step S(s/w), s the signed distance to the line, w = width dx / 2")), at="x^n"),
    Stage("fractional_surface_tension", "Eqs. 10-14 and 9 with fractional dummy colour",
          "Eqs. 9-14 (contact.continuous_typing), D8, D9",
          ("contact.continuous_typing.fractional_surface_tension",),
          ("dummy_fraction.wall_fraction", "kernel.*", "neighbours.*", "density.*", "wall_pairs.*"),
          (Array("grad_c", "particle", "1/m", "Eq. 12 linear in the dummies' fractions", cols=2),
           Array("has_normal", "particle", "-", "carriers of a normal", dtype="bool"),
           Array("normals", "particle", "-", "unit normals (Eq. 11)", cols=2),
           Array("curvature_raw", "particle", "1/m", "renormalised Eq. 13 with the dummies' carrier weights"),
           Array("curvature", "particle", "1/m", "referred to the interface (D8)"),
           Array("f_tension", "particle", "N/m^3", "Eq. 9 (0 on dummies)", cols=2))),
    Stage("wall_normal", "wall-normal condition: the normals near the floor blended towards theta_eq",
          "Brackbill, Kothe & Zemach 1992 wall adhesion (contact.wall_normal)",
          ("contact.wall_normal.blend_normals", "walls.project_on_curve"),
          ("normals.*", "integrator_drift.x_new", "scene.theta_eq_deg", "contact.inner", "contact.outer"),
          (Array("normals", "particle", "-", "n_i <- normalize(f n_i + (1 - f) g n*_i), f the blend weight of the "
                 "distance to the floor, g the fade where n_i is parallel to the wall normal", cols=2),
           Array("weight", "particle", "-", "(1 - f) g: the weight of n*"))),
    Stage("integral_update", "integral of the measured-angle force", "D21",
          ("contact.virtual_interface.young_integral_step",),
          ("adjusting_force.theta_measured", "time_step.dt (of the last step)"), (), at="x^n"),
    Stage("integral_carry", "integral carried to the new contact points", "D21",
          ("contact.virtual_interface.carry_young_integral",), ("triple_points.*",), (), at="x^n"),
    Stage("pc_begin", "predictor-corrector: evaluation at x^n", "section 2.4 (method notes 5)", (), (), (),
          at="x^n"),
    Stage("pc_predict", "predictor half step", "section 2.4 (method notes 5)", ("integrator.predictor_half_step",),
          ("acceleration.acceleration", "time_step.dt"),
          (Array("u_star", "fluid", "m/s", "u* = u^n + dt/2 a^n", cols=2),
           Array("x_star", "fluid", "m", "r* = r^n + dt/2 u^n", cols=2))),
    Stage("pc_correct", "corrector step", "section 2.4 (method notes 5)", ("integrator.corrector_step",),
          ("acceleration.acceleration", "time_step.dt"),
          (Array("u_new", "fluid", "m/s", "u^{n+1} = u^n + dt a*", cols=2),
           Array("x_new", "fluid", "m", "r^{n+1} = r^n + dt (u^n + u^{n+1})/2", cols=2))),
)

# The catalogue of every stage a step can hold (the order of a step is refsph.pipeline.build_step's)
CATALOGUE = STEP + EXTRA
STAGE_BY_NAME = {s.name: s for s in (INPUT,) + CATALOGUE}
