"""The step as one ordered list of stages, built once from the scene's method (`build_step`).

This file is the one place the order of a step is written.  Each entry is a `refsph.stages.Stage` (name, paper
equation, output arrays with units, port tolerance) with its `run(sim, ctx)`: the stage reads the state and the
outputs of earlier stages and writes its own outputs to `ctx.out[stage.name]` (a dict of arrays; the one
documented observer interface, `Simulation.outputs`).  Which stages a scene needs, and which implementation
of a stage its method uses (Eq. 13 printed or renormalised, summation or Adami wall, Eq. 21 or the measured-angle
force, KDK or predictor-corrector), is decided here, once; no stage branches on an option again.

One KDK step n -> n+1:

  at x^n:      boundary_particles -> triple_points -> dummy_typing              (a contact model only)
               time_step (Eqs. 15-17) -> integrator_drift (u^{n+1/2}, x^{n+1})
  at x^{n+1}:  neighbours -> kernel -> [wall_summation] -> density (Eq. 6) -> pressure (Eq. 5) -> [wall_extrapolation]
               -> colour_gradient (Eqs. 10, 12) -> normals (Eq. 11) -> curvature (Eqs. 13-14, D8/D9)
               -> surface_tension (Eq. 9) -> adjusting_force (Eq. 21 | Eq. 19) -> pair_forces (Eqs. 7-8)
               -> acceleration
               -> integrator_kick (u^{n+1})

The predictor-corrector runs the force stages twice: at x^n (predictor) and at the midpoint (corrector).
`evaluation_stages(stages)` is the force evaluation alone (`Simulation.evaluate`).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import GAS, LIQUID, WALL
from .integrator import corrector_step, drift, kick, predictor_half_step
from .fluid import (accelerations, equation_of_state, number_density, pair_velocity_difference,
                    pressure_pair_coefficient, scatter_pair_forces, summation_density, viscous_pair_coefficient)
from .method import AdamiWall, ContinuousVirtualInterface, Eq21, MeasuredAngleForce, SummationWall, WallNormal
from .neighbours import row_norm2
from .stages import INPUT, STAGE_BY_NAME
from .surface_tension import (colour_gradient, colour_pairs, curvature, curvature_at_interface, curvature_renormalised,
                              interface_distance, interface_particles, other_phase_fraction, surface_tension_force,
                              unit_normals)
from .timestep import ACOUSTIC, CAPILLARY, VISCOUS
from .walls import dummy_pressure, wall_ghost_velocity, wall_pressure_by_phase


def _spread(a, nodes, n, fill=0):
    """A band array (one row per band node) as an n-row array, `fill` off the band."""
    out = np.full((n,) + a.shape[1:], fill, dtype=a.dtype)
    out[nodes] = a
    return out


# ---------------------------------------------------------------------------------------------------------------
# contact line, once per step at x^n (section 3.3, Fig. 4)
def run_boundary_particles(sim, ctx):
    """Section 3.3 step 1: the interface particles near the wall: an other-colour neighbour (the first-layer
    rule: has_normal of the last evaluation at x^n)."""
    ev = sim.current_evaluation()
    ctx.out["boundary_particles"] = dict(is_interface=ev.has_normal[:sim.nf])


def run_boundary_particles_dilts(sim, ctx):
    """Section 3.3 step 1 by the Dilts arc-coverage test (radius contact.dilts_radius h); the wall covers as a
    half-plane along its local normal."""
    from .contact.boundary import dilts_boundary
    from .walls import project_on_curve
    ev = sim.current_evaluation()
    c, nf = sim.scene.method.contact, sim.nf
    xall = sim.all_positions()
    pi = ev.pairs.index
    ph = np.concatenate([sim.fluid_props["phase"], np.full(sim.nw, WALL, np.int8)])
    pr = project_on_curve(sim.x, sim.walls.curve)
    dist = np.concatenate([pr["distance"], np.full(sim.nw, np.inf)])
    kw = dict(wall_distance=dist, wall_normal=np.concatenate([pr["normal"], np.zeros((sim.nw, 2))]))
    is_int = np.zeros(sim.n, bool)
    for p_ in (LIQUID, GAS):
        is_int |= dilts_boundary(xall, ph == p_, ph == p_, c.dilts_radius * sim.h, pi.i, pi.j, **kw)
    ctx.out["boundary_particles"] = dict(is_interface=is_int[:nf])


def run_triple_points(sim, ctx):
    """Section 3.3 steps 2-3: l, g, p = (x_l + x_g)/2 and p' (its foot on the floor curve; a flat floor is the
    straight curve) of every contact point, with the wall tangent tau_w (liquid -> gas) and normal at p'."""
    from .contact.curved import contact_points_curved
    from .contact.virtual_interface import ContactPoint
    is_int = ctx.out["boundary_particles"]["is_interface"]
    phase = sim.fluid_props["phase"]
    cps = contact_points_curved(sim.x, phase, is_int, sim.walls.curve, sim.dx)
    out = []
    for c in cps:
        if c["l"] < 0 or not np.all(np.isfinite(c["p"])):
            continue
        tangent, normal = np.array(c["tangent"]), np.array(c["normal"])
        out.append(ContactPoint(int(c["side"]), int(c["drop"]), int(c["l"]), int(c["g"]), np.array(c["p"]),
                                np.array(c["p_wall"]), tangent, normal))
    sim.contacts = out

    def vec(name):
        return np.array([getattr(c, name) for c in out], np.float64).reshape(len(out), 2)
    ctx.out["triple_points"] = dict(side=np.array([c.side for c in out], np.int64),
                                    drop=np.array([c.drop for c in out], np.int64),
                                    l=np.array([c.l for c in out], np.int64), g=np.array([c.g for c in out], np.int64),
                                    p=vec("p"), p_wall=vec("p_wall"), tangent=vec("tangent"), normal=vec("normal"))


def run_dummy_typing(sim, ctx):
    """Eq. 27 and Fig. 4: the dummies typed liquid or gas by the desired line at theta_eq + delta_theta from
    each contact point (through p', as printed, or through p, D14)."""
    from .contact.curved import anchor_through_p_curved, type_dummies_curved
    s = sim.scene
    c = s.method.contact
    theta_in = s.theta_eq_deg + c.delta_theta_deg                 # Eq. 27
    lines = sim.contacts
    curve = sim.walls.curve
    if c.anchor == "p":                                           # deviation D14: the line passes through p
        lines = [anchor_through_p_curved(k, theta_in, curve) for k in sim.contacts]
    sim.contact_lines = lines
    sim.set_wall_colour(type_dummies_curved(sim.walls, lines, theta_in, sim.typing_reach()))
    ctx.out["dummy_typing"] = dict(wall_colour=sim.wall_colour)


def run_dummy_fraction(sim, ctx):
    """The continuous virtual interface (`contact.continuous_typing`): the paper's typing of the dummies by the
    desired line through p (D14), then the desired line anchored continuously ('smooth': where the Shepard-smoothed
    colour crosses 1/2 half a dx above the wall) and each dummy's liquid fraction from its signed distance to it,
    a C1 step `width` dx wide (no dummy changes colour in one step)."""
    from .contact.continuous_typing import fractional_colour, smooth_anchor
    from .contact.curved import anchor_through_p_curved, type_dummies_curved
    from .walls import project_on_curve
    s = sim.scene
    c = s.method.contact
    theta_in = s.theta_eq_deg + c.delta_theta_deg
    curve = sim.walls.curve
    lines = [anchor_through_p_curved(k, theta_in, curve) for k in sim.contacts]       # D14
    reach = sim.typing_reach()
    sim.set_wall_colour(type_dummies_curved(sim.walls, lines, theta_in, reach))
    if c.anchor == "smooth" and sim.contacts:
        ev = sim.current_evaluation()
        liq = sim.fluid_props["phase"] == LIQUID
        dist = np.asarray(project_on_curve(sim.x, curve)["distance"])
        lines = [smooth_anchor(sim.x, liq, ev.volume[:sim.nf], dist, k, theta_in, sim.h, sim.dx,
                               curve=None if curve.straight else curve) for k in sim.contacts]
    sim.contact_lines = lines
    sim.wall_fraction = fractional_colour(sim.walls, lines, theta_in, reach, 0.5 * c.width * sim.dx)
    ctx.out["dummy_fraction"] = dict(wall_colour=sim.wall_colour, wall_fraction=sim.wall_fraction)


def run_integral_update(sim, ctx):
    """D21: the measured-angle force's integral I, advanced with the last step's measured angles and dt, then
    carried to this step's contact points (before the triple points are replaced: it runs first)."""
    from .contact.virtual_interface import young_integral_step
    a = sim.scene.method.contact.adjust
    ev = sim.current_evaluation()
    th = ev.out.get("adjusting_force", {}).get("theta_measured")
    if sim.contacts and th is not None and len(th) == len(sim.young_integral) and sim.last_dt is not None:
        sim.young_integral = young_integral_step(sim.young_integral, sim.scene.theta_eq_deg, th, sim.last_dt,
                                                 a.integral_time, a.integral_window, a.integral_deadband)
    ctx.old_contacts = sim.contacts


def run_integral_carry(sim, ctx):
    """D21: the integral of each old contact point carried to the nearest new one on the same side."""
    from .contact.virtual_interface import carry_young_integral
    sim.young_integral = carry_young_integral(ctx.old_contacts, sim.young_integral, sim.contacts, 3.0 * sim.dx)


# ---------------------------------------------------------------------------------------------------------------
# time step and integrators
def run_time_step(sim, ctx):
    """Eqs. 15-17 at the state of step n; checks the dt floor."""
    dt, name, crit = sim.time_step()
    if sim.dt0 is None:
        sim.dt0 = dt
    sim.check_dt_floor(dt, name)
    ctx.dt, ctx.dt_name, ctx.dt_criteria = dt, name, crit
    ctx.out["time_step"] = dict(dt_acoustic=crit[ACOUSTIC], dt_capillary=crit[CAPILLARY], dt_viscous=crit[VISCOUS],
                                dt=dt)


def run_integrator_drift(sim, ctx):
    """KDK (D11): u^{n+1/2} = u^n + dt/2 a^n; x^{n+1} = x^n + dt u^{n+1/2}; the evaluation at (x^{n+1}, u^{n+1/2})."""
    if sim.a is None:
        sim.a = sim.current_evaluation().acceleration     # the first step: a^n of the evaluation at x^n
    uh, xn = drift(sim.x, sim.u, sim.a, ctx.dt)
    ctx.out["integrator_drift"] = dict(u_half=uh, x_new=xn)
    ctx.ev = sim.new_evaluation(xn, uh)


def run_integrator_kick(sim, ctx):
    """KDK: u^{n+1} = u^{n+1/2} + dt/2 a^{n+1}."""
    ev, an = ctx.ev, ctx.ev.acceleration
    sim.x, sim.u, sim.a = ev.x, kick(ev.u, an, ctx.dt), an
    ctx.out["integrator_kick"] = dict(u_new=sim.u)
    sim.finish_evaluation(ev)


def run_pc_begin(sim, ctx):
    """Predictor-corrector: the evaluation at (x^n, u^n)."""
    ctx.ev = sim.new_evaluation(sim.x, sim.u)


def run_pc_predict(sim, ctx):
    """Predictor: u* = u^n + dt/2 a^n, r* = r^n + dt/2 u^n; the evaluation at (r*, u*)."""
    a0 = ctx.ev.acceleration
    sim.finish_evaluation(ctx.ev)
    xs, us = predictor_half_step(sim.x, sim.u, a0, ctx.dt)
    ctx.out["pc_predict"] = dict(u_star=us, x_star=xs)
    ctx.ev = sim.new_evaluation(xs, us)


def run_pc_correct(sim, ctx):
    """Corrector: u^{n+1} = u^n + dt a*; r^{n+1} = r^n + dt (u^n + u^{n+1})/2."""
    a1 = ctx.ev.acceleration
    sim.finish_evaluation(ctx.ev)
    xn, un = corrector_step(sim.x, sim.u, a1, ctx.dt)
    sim.x, sim.u = xn, un
    ctx.out["pc_correct"] = dict(u_new=un, x_new=xn)


# ---------------------------------------------------------------------------------------------------------------
# one force evaluation
def run_neighbours(sim, ev):
    """Neighbour pairs (Verlet list, rebuilt past half the skin) and their geometry r_ij, |r_ij|^2."""
    pg = sim.pairs_for(ev.x)
    ev.pairs = pg
    ev.out["neighbours"] = dict(rx=pg.rx, ry=pg.ry, r2=pg.r2)


def run_kernel(sim, ev):
    """Kernel values W_ij and F_ij (grad_i W_ij = F_ij r_ij), computed with the pairs, shared by every stage."""
    ev.out["kernel"] = dict(W=ev.pairs.W, F=ev.pairs.F)


def run_density(sim, ev):
    """Eq. 6: number density n_i = sum_j W_ij (self term included), rho_i = m_i n_i, V_i = 1/n_i; dummies
    V_w = 1/n_w with the summation wall (D12, stage wall_summation, which runs first), else 1/(lattice sum)
    (D18)."""
    nf, n = sim.nf, sim.n
    nd = ev.number_density if ev.number_density is not None else _number_density(sim, ev)
    rho_f = summation_density(sim.fluid_props["mass"], nd[:nf])
    V = np.empty(n)
    V[:nf] = 1.0 / nd[:nf]
    if ev.wall_number_density is not None:
        V[nf:] = 1.0 / ev.wall_number_density
    else:
        V[nf:] = 1.0 / sim.lattice_sum   # V_w = the lattice volume 1/sum W (not dx^2: a 2.7e-4 mismatch of P V^2
        #                                  at P_b pushes near-wall gas; deviation D18)
    ev.volume = V
    ev.density = np.concatenate([rho_f, sim.wall_rho])
    ev.rho_f = rho_f
    ev.out["density"] = dict(number_density=nd[:nf], density=ev.density, volume=V)


def _number_density(sim, ev):
    ev.number_density = number_density(ev.pairs.index, ev.pairs.W, sim.w_self)
    return ev.number_density


def _velocities(sim, ev):
    """All particles' velocities for the viscous and wall stages: the fluid's, then 0 on the dummies."""
    if ev.uall is None:
        uall = np.empty((sim.n, 2))
        uall[:sim.nf] = ev.u
        uall[sim.nf:] = 0.0
        ev.uall = uall
    return ev.uall


def run_pressure(sim, ev):
    """Eq. 5 per phase: P = (c^2 rho0/gamma)((rho/rho0)^gamma - 1) + P_b (dummies: set by the wall stage)."""
    fp, nf = sim.fluid_props, sim.nf
    if ev.pressure is None:
        ev.pressure = np.empty(sim.n)
    ev.pressure[:nf] = equation_of_state(ev.rho_f, fp["rho0"], fp["c"], fp["gamma"], sim.scene.p_b)
    ev.out["pressure"] = dict(pressure=ev.pressure[:nf])


def _ghost(sim, ev, swl, swg, out):
    """No-slip ghost velocity per fluid phase (Adami 2012, D13), used in the viscous term only."""
    c = sim.fw_sets
    W_l, W_g = ev.pairs.W[c["fw_l"]], ev.pairs.W[c["fw_g"]]
    nf, nw = sim.nf, sim.nw
    uall = _velocities(sim, ev)
    gl = wall_ghost_velocity(c["fi_l"], c["wj_l"], W_l, uall, swl, nw, nf)
    gg = wall_ghost_velocity(c["fi_g"], c["wj_g"], W_g, uall, swg, nw, nf)
    ev.ghost_velocity = np.where((swl > 0)[:, None], gl, gg)
    ug = gg[c["k"]]                                              # u_j seen by i: its own phase's ghost
    ug[c["liq_at"]] = gl[c["k_l"]]
    ev.u_override = (sim.fw, ug)
    out.update(ghost_liquid=gl, ghost_gas=gg)


def run_wall_summation(sim, ev, no_slip):
    """D12: dummies are fixed particles with their own number density n_w = sum_j W_wj (fluid neighbours and the
    other dummies, self term included) and Tait law P_w = B_w ((n_w/n0_w)^gamma_g - 1) + P_b (their volume
    V_w = 1/n_w is set by the density stage); plus the no-slip ghost velocity (D13).  Runs before the density."""
    s, nf, nw = sim.scene, sim.nf, sim.nw
    nd = _number_density(sim, ev)
    n_w = nd[nf:] + sim.wall_nd_static
    ev.wall_number_density = n_w
    ev.pressure = np.empty(sim.n)
    ev.pressure[nf:] = dummy_pressure(n_w, sim.wall_n0, sim.wall_B, s.method.numerics.gamma_g, s.p_b)
    out = dict(wall_number_density=n_w, pressure=ev.pressure[nf:])
    if no_slip:
        c = sim.fw_sets
        swl = np.bincount(c["k_l"], ev.pairs.W[c["fw_l"]], nw)
        swg = np.bincount(c["k_g"], ev.pairs.W[c["fw_g"]], nw)
        _ghost(sim, ev, swl, swg, out)
    ev.out["wall_summation"] = out


def run_wall_extrapolation(sim, ev, no_slip):
    """Adami, Hu & Adams 2012: the dummy pressure extrapolated from the fluid with the gravity term, one per fluid
    phase (D13; each fluid particle sees its own phase's); plus the no-slip ghost velocity."""
    nf, nw = sim.nf, sim.nw
    c, pg = sim.fw_sets, ev.pairs
    fw = sim.fw
    byp = wall_pressure_by_phase(c["fi"], c["wj"], pg.W[fw], pg.rx[fw], pg.ry[fw], ev.pressure, ev.density,
                                 sim.gravity_vec, nw, nf, sim.fluid_props["phase"])
    (Pl, swl), (Pg, swg) = byp[LIQUID], byp[GAS]
    ev.pressure[nf:] = np.where(swl > 0, Pl, Pg)                 # reported: the liquid's where it sees liquid
    ev.p_override = (fw, np.where(c["liq"], Pl[c["k"]], Pg[c["k"]]) * ev.volume[nf] ** 2)
    out = dict(pressure_liquid=Pl, pressure_gas=Pg, weight_liquid=swl, weight_gas=swg, pressure=ev.pressure[nf:])
    if no_slip:
        _ghost(sim, ev, swl, swg, out)
    ev.out["wall_extrapolation"] = out


def run_colour_gradient(sim, ev):
    """Eqs. 10, 12 on the interface band: C_i^j = 2 rho_i/(rho_i + rho_j) across colours,
    grad C_i = (1/V_i) sum_j (V_i^2 + V_j^2) (C_i^i + C_i^j)/2 grad_i W_ij."""
    b = sim.band_view(ev)
    col, rho_b, V_b = sim.colour[b.nodes], ev.density[b.nodes], ev.volume[b.nodes]
    cross = colour_pairs(b.index, b.W, col)
    cp = b.index.subset(cross)
    gradC = colour_gradient(cp, b.F[cross], b.rx[cross], b.ry[cross], rho_b, V_b)
    b.col, b.V, b.cross, b.gradC = col, V_b, cross, gradC
    ev.band = b
    ev.grad_c = _spread(gradC, b.nodes, sim.n)
    ev.out["colour_gradient"] = dict(grad_c=ev.grad_c)


def run_normals(sim, ev):
    """Eq. 11: n_i = grad C_i/|grad C_i| on the particles with an other-colour neighbour (D7)."""
    b = ev.band
    b.has = interface_particles(b.index, b.cross)
    b.normals, _ = unit_normals(b.gradC, b.has)
    ev.has_normal = _spread(b.has, b.nodes, sim.n)
    ev.normals = _spread(b.normals, b.nodes, sim.n)
    ev.out["normals"] = dict(has_normal=ev.has_normal, normals=ev.normals)


def _curvature_common(sim, ev, fn):
    b = ev.band
    use = b.index.gather_i(b.has) & b.index.gather_j(b.has) & (b.W > 0)
    return b, use


def run_curvature_printed(sim, ev, at_interface):
    """Eq. 13 as printed: kappa_i = -dim sum_j (n_i - phi_ij n_j).grad_i W_ij V_j / sum_j |r_ij||grad_i W_ij| V_j."""
    b, use = _curvature_common(sim, ev, curvature)
    kappa = curvature(b.index.subset(use), b.F[use], b.rx[use], b.ry[use], b.r2[use], b.normals, b.has, b.col, b.V)
    _finish_curvature(sim, ev, kappa, at_interface)


def run_curvature_renormalised(sim, ev, at_interface):
    """Eqs. 13-14 with the tensor normalisation of the divergence (D9)."""
    b, use = _curvature_common(sim, ev, curvature_renormalised)
    kappa = curvature_renormalised(b.index.subset(use), b.F[use], b.rx[use], b.ry[use], b.normals, b.has, b.col, b.V)
    _finish_curvature(sim, ev, kappa, at_interface)


def _finish_curvature(sim, ev, kappa, at_interface):
    """D8 (at_interface): the curvature referred to the interface by the other-phase fraction's distance."""
    b, n = ev.band, sim.n
    out = dict(curvature_raw=_spread(kappa, b.nodes, n))
    ev.curvature_raw = out["curvature_raw"]
    if at_interface:
        frac = other_phase_fraction(b.index, b.W, b.cross, b.V)
        dist = interface_distance(frac, sim.h)
        kappa = curvature_at_interface(kappa, dist)
        out.update(other_phase_fraction=_spread(frac, b.nodes, n),
                   interface_distance=_spread(dist, b.nodes, n, interface_distance(np.zeros(1), sim.h)[0]))
    b.kappa = kappa
    ev.curvature = out["curvature"] = _spread(kappa, b.nodes, n)
    ev.out["curvature"] = out


def run_surface_tension(sim, ev):
    """Eq. 9: f^S_i = -sigma kappa_i |grad C_i| n_i (force per volume); dummies carry normals, not forces."""
    b = ev.band
    fs = surface_tension_force(b.kappa, b.gradC, sim.scene.sigma, b.has)
    fs[b.dummy] = 0.0
    ev.f_surface = _spread(fs, b.nodes, sim.n)
    ev.out["surface_tension"] = dict(f_tension=ev.f_surface)


def run_fractional_surface_tension(sim, ev, at_interface):
    """Eqs. 10-14 and 9 with the dummies' fractional colour (`contact.continuous_typing.fractional_surface_tension`):
    a dummy of fraction c is read as c parts liquid and 1 - c parts gas, Eq. 12 is linear in c, the renormalised
    curvature (D9) weighs each dummy by its share of differently coloured kernel."""
    from .contact.continuous_typing import fractional_surface_tension
    b = sim.band_view(ev)
    nf, n = sim.nf, sim.n
    phase = sim.fluid_props["phase"]
    c = np.where(b.dummy, sim.wall_fraction[np.maximum(b.nodes - nf, 0)],
                 (phase[np.minimum(b.nodes, nf - 1)] == LIQUID).astype(np.float64))
    s = sim.scene
    r = fractional_surface_tension(b.index, b.W, b.F, b.rx, b.ry, c, ~b.dummy, ev.density[b.nodes],
                                   ev.volume[b.nodes], s.sigma, sim.h, s.rho_l, s.rho_g, at_interface,
                                   s.method.contact.q_ref)
    ev.grad_c, ev.has_normal, ev.normals, ev.curvature, ev.f_surface = (
        _spread(r[k], b.nodes, n) for k in ("grad_c", "has_normal", "normals", "curvature", "f_surface"))
    ev.curvature_raw = _spread(r["curvature_raw"], b.nodes, n)
    ev.out["fractional_surface_tension"] = dict(grad_c=ev.grad_c, has_normal=ev.has_normal, normals=ev.normals,
                                                curvature_raw=ev.curvature_raw, curvature=ev.curvature,
                                                f_tension=ev.f_surface)


def run_wall_normal(sim, ev):
    """The wall-normal condition (`contact.wall_normal.blend_normals`, Brackbill 1992 wall adhesion): each
    normal within `outer` h of the floor blended towards n* = t sin(theta) + n_w cos(theta) (theta_eq liquid,
    pi - theta_eq gas; t the wall tangent the normal leans to, n_w the floor normal at the particle's foot)."""
    from .contact.wall_normal import blend_normals
    from .walls import project_on_curve
    c, b = sim.scene.method.contact, ev.band
    fluid = ~b.dummy
    dist = np.full(len(b.nodes), np.inf)
    nw = np.zeros((len(b.nodes), 2))
    pr = project_on_curve(ev.x[b.nodes[fluid]], sim.walls.curve)
    dist[fluid], nw[fluid] = pr["distance"], pr["normal"]
    normals, w = blend_normals(b.normals, b.has, b.col == LIQUID, dist, nw, sim.scene.theta_eq_deg, c.inner * sim.h,
                               c.outer * sim.h, c.shape, float(np.sin(np.deg2rad(c.fade_deg))))
    b.normals = normals
    ev.normals = _spread(normals, b.nodes, sim.n)
    ev.out["wall_normal"] = dict(normals=ev.normals, weight=_spread(w, b.nodes, sim.n))


def run_surface_tension_blended(sim, ev):
    """Eq. 9 along the blended normals: f^S_i = -sigma kappa_i |grad C_i| n_i, n_i the wall-normal stage's (the
    field whose divergence kappa is); dummies carry no force."""
    from .contact.wall_normal import blended_surface_tension_force
    b = ev.band
    fs = blended_surface_tension_force(b.kappa, b.gradC, b.normals, sim.scene.sigma, b.has)
    fs[b.dummy] = 0.0
    ev.f_surface = _spread(fs, b.nodes, sim.n)
    ev.out["surface_tension"] = dict(f_tension=ev.f_surface)


def _adjust_inputs(sim, ev):
    nf = sim.nf
    liq = np.zeros(sim.n, bool)
    liq[:nf] = sim.fluid_props["phase"] == LIQUID
    return sim.all_positions(ev.x), liq


def _members_count(members, n):
    count = np.zeros(n, np.int64)
    for idx in members:
        count[idx] += 1
    return count


def run_adjusting_force_eq21(sim, ev):
    """Eq. 21: f^a_i = -delta kappa_i |grad C_i| tau_w on the liquid particles with normals within r_v of p'."""
    from .contact.virtual_interface import adjusting_force
    if not sim.contacts:
        return
    a, s = sim.scene.method.contact.adjust, sim.scene
    xall, liq = _adjust_inputs(sim, ev)
    fa, members = adjusting_force(xall, liq, ev.has_normal, ev.curvature, np.sqrt(row_norm2(ev.grad_c)),
                                  sim.contacts, a.radius * sim.h, a.delta * s.sigma)
    _finish_adjust(sim, ev, fa, members, {})


def run_adjusting_force_measured(sim, ev):
    """Eq. 19 at the measured angle as the force (D20): F = sigma (cos theta_eq - cos theta) (+ sigma I, D21)
    spread over Omega_tri by |grad C|; the angle from the fit band (D20) or the fixed-curvature sensor (D22), read
    in the evaluations of the steps that update the contact line and held in between (D42)."""
    from .contact.virtual_interface import contact_angles_at_curved, young_adjusting_force
    if not sim.contacts:
        return
    a, s = sim.scene.method.contact.adjust, sim.scene
    xall, liq = _adjust_inputs(sim, ev)
    th = sim.sensor_theta
    if sim.contact_update or th is None or len(th) != len(sim.contacts):    # D42: held between line updates
        pts = sim.young_interface_points(ev)
        band = (a.band, a.band + 4.5)
        kband = a.curvature_band if a.sensor == "arc" else None         # deviation D22
        th = contact_angles_at_curved(pts, sim.contacts, sim.walls.curve, sim.dx, band=band, curvature_band=kband,
                                      curvature_gradient=sim.curvature_gradient)     # D36: the arc bends with gravity
        sim.sensor_theta = th
    integral = None
    if a.integral_time > 0:                                          # deviation D21
        integral = sim.young_integral if len(sim.young_integral) == len(sim.contacts) else np.zeros(len(sim.contacts))
    fa, members, forces = young_adjusting_force(xall, liq, ev.has_normal, np.sqrt(row_norm2(ev.grad_c)),
                                                ev.volume, sim.contacts, a.radius * sim.h, s.sigma,
                                                s.theta_eq_deg, th, integral)
    _finish_adjust(sim, ev, fa, members, dict(theta_measured=np.array(th), young_force=np.array(forces)))


def _finish_adjust(sim, ev, fa, members, extra):
    ev.f_adjust = fa
    ev.adjust_members = members
    ev.f_surface = ev.f_surface + fa
    ev.out["adjusting_force"] = dict(f_adjust=fa, adjust_count=_members_count(members, sim.n),
                                     f_surface=ev.f_surface, **extra)


def run_pair_forces(sim, ev, viscous):
    """Eqs. 7-8: pressure and viscous pair forces, one scatter (action = -reaction):
    g_ij = -(P_i V_i^2 + P_j V_j^2) F_ij r_ij + mu_ij (V_i^2 + V_j^2) F_ij/(r^2 + eta^2) r^2 u_ij."""
    pg = ev.pairs
    pi = pg.index
    V2 = ev.volume * ev.volume
    sp = pressure_pair_coefficient(pi, pg.F, ev.pressure * V2, ev.p_override)    # Eq. 7: g_ij = -s r_ij
    out = dict(pressure_coefficient=sp)
    if viscous:                                                         # Eq. 8: g_ij = v u_ij
        dux, duy = pair_velocity_difference(pi, _velocities(sim, ev), ev.u_override)
        vp = viscous_pair_coefficient(pi, pg.F, pg.r2, sim.mu_ij, V2,
                                      sim.scene.method.numerics.viscosity_eta2 * sim.h ** 2)
        gx, gy = dux, duy                                               # in place: u_ij is not kept
        gx *= vp
        t = sp * pg.rx
        gx -= t
        gy *= vp
        np.multiply(sp, pg.ry, out=t)
        gy -= t
        out["viscous_coefficient"] = vp
    else:
        gx, gy = -sp * pg.rx, -sp * pg.ry
    ev.f_pair = scatter_pair_forces(pi, gx, gy)
    out["f_pair"] = ev.f_pair[:sim.nf]
    ev.out["pair_forces"] = out


def run_acceleration(sim, ev):
    """Eq. 7 solved for du/dt: a_i = f_pair_i/m_i + f^S_i/rho_i + g."""
    nf = sim.nf
    ev.acceleration = accelerations(ev.f_pair[:nf], sim.fluid_props["mass"],
                                    None if ev.f_surface is None else ev.f_surface[:nf], ev.rho_f, sim.gravity_vec)
    ev.out["acceleration"] = dict(acceleration=ev.acceleration)


# ---------------------------------------------------------------------------------------------------------------
def _stage(name, run, **kw):
    """The stage `name` of refsph.stages with its run function (keyword arguments bound now)."""
    spec = STAGE_BY_NAME[name]
    fn = (lambda sim, ctx, _r=run, _k=kw: _r(sim, ctx, **_k)) if kw else run
    return dataclasses.replace(spec, run=fn, implementation=_implementation(run, kw))


def _eval_stage(name, run, **kw):
    """A force-evaluation stage: its function works on the step's current evaluation (ctx.ev)."""
    spec = STAGE_BY_NAME[name]
    fn = (lambda sim, ctx, _r=run, _k=kw: _r(sim, ctx.ev, **_k)) if kw else (lambda sim, ctx, _r=run: _r(sim, ctx.ev))
    return dataclasses.replace(spec, run=fn, implementation=_implementation(run, kw))


def _implementation(run, kw):
    name = run.__name__.removeprefix("run_")
    return name + ("(" + ", ".join(f"{k}={v}" for k, v in kw.items()) + ")" if kw else "")


def evaluation_stages(scene, has_walls: bool) -> tuple:
    """The stages of one force evaluation for this scene and method, in order."""
    m = scene.method
    st = [_eval_stage("neighbours", run_neighbours), _eval_stage("kernel", run_kernel)]
    no_slip = m.wall.slip == "no-slip"
    if has_walls and isinstance(m.wall, SummationWall):       # D12: the dummies' own density first
        st.append(_eval_stage("wall_summation", run_wall_summation, no_slip=no_slip))
    st += [_eval_stage("density", run_density), _eval_stage("pressure", run_pressure)]
    if has_walls and isinstance(m.wall, AdamiWall):            # extrapolated from the fluid's pressure
        st.append(_eval_stage("wall_extrapolation", run_wall_extrapolation, no_slip=no_slip))
    if scene.sigma > 0 and has_walls and scene.typed_contact and isinstance(m.contact, ContinuousVirtualInterface):
        st.append(_eval_stage("fractional_surface_tension", run_fractional_surface_tension,
                              at_interface=m.numerics.interface_curvature))
        if m.contact.adjust is not None:
            st.append(_eval_stage("adjusting_force", run_adjusting_force_eq21))
    elif scene.sigma > 0:
        curv = run_curvature_printed if m.numerics.curvature == "printed" else run_curvature_renormalised
        wall_normal = has_walls and scene.contact_on and isinstance(m.contact, WallNormal)
        st += [_eval_stage("colour_gradient", run_colour_gradient), _eval_stage("normals", run_normals)]
        if wall_normal:
            st.append(_eval_stage("wall_normal", run_wall_normal))
        st += [_eval_stage("curvature", curv, at_interface=m.numerics.interface_curvature),
               _eval_stage("surface_tension", run_surface_tension_blended if wall_normal else run_surface_tension)]
        if has_walls and scene.typed_contact and m.contact.adjust is not None:
            adj = m.contact.adjust
            if isinstance(adj, Eq21):
                st.append(_eval_stage("adjusting_force", run_adjusting_force_eq21))
            elif isinstance(adj, MeasuredAngleForce):
                st.append(_eval_stage("adjusting_force", run_adjusting_force_measured))
    st += [_eval_stage("pair_forces", run_pair_forces, viscous=scene.mu_l > 0 or scene.mu_g > 0),
           _eval_stage("acceleration", run_acceleration)]
    return tuple(st)


def build_step(scene, has_walls: bool) -> tuple:
    """The ordered stages of one time step for this scene and method (built once per Simulation)."""
    m = scene.method
    st = []
    if has_walls and scene.typed_contact:
        integral = isinstance(m.contact.adjust, MeasuredAngleForce) and m.contact.adjust.integral_time > 0
        if integral:
            st.append(_stage("integral_update", run_integral_update))
        st.append(_stage("boundary_particles", run_boundary_particles_dilts if m.contact.detection == "dilts"
                         else run_boundary_particles))
        st.append(_stage("triple_points", run_triple_points))
        if integral:
            st.append(_stage("integral_carry", run_integral_carry))
        if isinstance(m.contact, ContinuousVirtualInterface):
            st.append(_stage("dummy_fraction", run_dummy_fraction))
        else:
            st.append(_stage("dummy_typing", run_dummy_typing))
    st.append(_stage("time_step", run_time_step))
    ev = evaluation_stages(scene, has_walls)
    if m.numerics.integrator == "kdk":
        st += [_stage("integrator_drift", run_integrator_drift), *ev, _stage("integrator_kick", run_integrator_kick)]
    else:
        st += [_stage("pc_begin", run_pc_begin), *ev, _stage("pc_predict", run_pc_predict), *ev,
               _stage("pc_correct", run_pc_correct)]
    return tuple(st)


# the stages that update the contact line: run on the steps that update it (every contact.update_every steps,
# D42), skipped in between, when the contact points, the dummy typing and the sensor's angle are held
CONTACT_LINE_STAGES = ("boundary_particles", "triple_points", "integral_carry", "dummy_typing", "dummy_fraction")


def held_step(stages: tuple) -> tuple:
    """The step between two contact-line updates (D42): `stages` without the contact-line stages."""
    return tuple(st for st in stages if st.name not in CONTACT_LINE_STAGES)


def contact_every(scene, has_walls: bool) -> int:
    """Steps between two contact-line updates (D42): contact.update_every where the dummies are typed, else 1."""
    return int(getattr(scene.method.contact, "update_every", 1)) if scene.typed_contact and has_walls else 1


def _cadence(stage, every: int) -> str:
    """'every N steps' for a contact-line stage updated every N > 1 steps (D42), else ''."""
    return f"every {every} steps" if every > 1 and stage.name in CONTACT_LINE_STAGES else ""


def is_evaluation_stage(stage) -> bool:
    return stage.at == "x^{n+1}"


def describe(stages, every: int = 1) -> list[str]:
    """One entry per stage: name [implementation] (equation), the contact-line stages with their cadence (D42)."""
    return [f"{s.name} [{s.implementation}] ({', '.join(filter(None, (s.equation, _cadence(s, every))))})"
            for s in stages]


def stage_table(scene, markdown: bool = False) -> str:
    """The step of `scene` as the solver runs it (`build_step`): one row per stage with its equation, the
    function that runs it and its output arrays (shape, unit)."""
    has_walls = scene.boundary == "box"
    stages = build_step(scene, has_walls)
    every = contact_every(scene, has_walls)

    def cadence(s):
        return f" ({_cadence(s, every)}, D42)" if _cadence(s, every) else ""
    if not markdown:
        return "\n".join(f"{k + 1:>2}. {s.name:<20} {s.implementation:<42} {s.equation}{cadence(s)}"
                         for k, s in enumerate(stages))
    rows = ["| # | stage | equation | runs | outputs |", "|---|---|---|---|---|"]
    for k, s in enumerate(stages):
        outs = ", ".join(f"`{a.name}` {a.shape_text()} [{a.unit}]" for a in s.arrays
                         if a.name not in ("pair_i", "pair_j")) or "-"
        fn = s.implementation.split("(")[0]
        rows.append(f"| {k + 1} | `{s.name}` | {s.equation}{cadence(s)} | `pipeline.run_{fn}` | {outs} |")
    return "\n".join(rows)


__all__ = ["build_step", "evaluation_stages", "describe", "stage_table", "INPUT"]
