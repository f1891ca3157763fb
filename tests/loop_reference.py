"""An independent, deliberately plain re-implementation of one step's stages, written from the paper's formulas
(and the deviations of docs/deviations.md the solver adopts), with Python loops over particles and pairs and
the `math` module only.  It does not import refsph: it is a "port" in the sense of PORTING.md, reading a
golden case's input state and writing its outputs in the port layout, so that `refsph compare` can check it.
numpy is used only to read and write the .npz files.  The contact-line stages (boundary particles, triple
points, dummy typing, Eq. 21 and the measured-angle force of D20/D22) are in tests/loop_contact.py, with
their formulas; they are computed from the input state, on the flat floor y = 0 and on the curved floor of
the groove case (Eq. 28, section 4.3: the curve rebuilt from the scene, the dummies' wall frames from the
rebuilt dummy layers).  No stage of any golden case is read from the golden data: the loops compute every
stage of every golden case (refsph/golden.py CASES).  Not implemented (NotImplementedError from `flat_scene`,
no golden case uses them): contact models other than the virtual interface with first-layer detection, the
measured-angle force with another sensor, with integral action (D21) or on a curved floor; a curved floor
other than the groove's sinusoid (a polyline floor); the predictor-corrector integrator (the golden step is
KDK).

Formulas (r_ij = r_i - r_j, q = |r_ij|/h, 2D):
  kernel (section 2.2, D3): W = A (exp(-q^2) - e^-9 (10 - q^2)), A = 1/(pi h^2 (1 - 50.5 e^-9)),
      grad_i W_ij = F r_ij with F = -(2/h^2) A (exp(-q^2) - e^-9); pairs with q^2 < 9 (1 - 1e-9) (D4)
  Eq. 6: rho_i = m_i sum_j W_ij (self term included), V_i = 1/sum_j W_ij
  Eq. 5: P = c^2 rho0/gamma ((rho/rho0)^gamma - 1) + P_b
  summation wall (wall_pressure = "summation", the default, D12): n_w = sum_j W_wj over fluid and dummies (self
      term included), P_w = B_w ((n_w/n0_w)^gamma_g - 1) + P_b with B_w = rho_g c_g^2/gamma_g and n0_w (the initial
      state's n_w) from input.npz, V_w = 1/n_w, ghost velocity as below; every fluid particle sees the same P_w
  Eq. 7: m_i du_i/dt = -sum_j (P_i V_i^2 + P_j V_j^2) grad_i W_ij
  Eq. 8: + sum_j mu_ij (V_i^2 + V_j^2) (r_ij . grad_i W_ij)/(r^2 + eta^2) u_ij, eta^2 = 0.01 h^2 (D6)
  Adami wall (wall_pressure = "adami", per phase D13): P_w = [sum_f P_f W + g . sum_f rho_f (r_w - r_f) W]/sum_f W,
      V_w = 1/(lattice sum of W) (D18); ghost u_w = -sum_f u_f W/sum_f W (both wall models, no-slip)
  Eqs. 10, 12: gradC_i = (1/V_i) sum_{j other colour} (V_i^2 + V_j^2) rho_i/(rho_i + rho_j) grad_i W_ij
  Eq. 11: n = gradC/|gradC| on particles with an other-colour neighbour (D7)
  Eq. 13 (printed): kappa_i = -2 sum_j (n_i - phi_ij n_j) . grad_i W_ij V_j / sum_j |r_ij| |grad_i W_ij| V_j
  D9 (solver default): kappa_i = sum_j V_j (phi_ij n_j - n_i) . (M_i^-1 grad_i W_ij), M_i = sum_j V_j r_ji (x) grad_i W_ij
      (sums over neighbours j with normals; phi = +1 same colour, -1 other)
  D8 (solver default): frac_i = sum_{j other colour} W_ij V_j, d = h erfcinv(2 frac), kappa -> kappa/(1 + kappa d)
  Eq. 9: f^S = -sigma kappa |gradC| n;  Eq. 21: f^a = -delta kappa |gradC| tau_w near each contact point
      (or D20: F |gradC| tau_w/sum |gradC| V with F = sigma (cos theta_eq - cos theta), tests/loop_contact.py)
  Eqs. 15-17, KDK: dt = min(...);  u^{n+1/2} = u + dt/2 a;  x^{n+1} = x + dt u^{n+1/2};  u^{n+1} = u^{n+1/2} + dt/2 a^{n+1}
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

if __package__:                          # imported as tests.loop_reference
    from . import loop_contact as lc
else:
    import loop_contact as lc

E9 = math.exp(-9.0)
GAS, LIQUID = 0, 1


def erfcinv(z):
    """Inverse of math.erfc on (0, 2) by Newton's method."""
    if z == 1.0:
        return 0.0
    y = 0.0
    for _ in range(100):
        f = math.erfc(y) - z
        step = f / (2.0 / math.sqrt(math.pi) * math.exp(-y * y))
        y += step
        if abs(step) <= 1e-17 * max(1.0, abs(y)):
            break
    return y


class Kernel:
    def __init__(self, h):
        self.h = h
        self.A = 1.0 / (math.pi * h * h * (1.0 - 50.5 * E9))

    def inside(self, r2):
        return r2 / (self.h * self.h) < 9.0 * (1.0 - 1e-9)

    def W(self, r2):
        q2 = r2 / (self.h * self.h)
        return self.A * (math.exp(-q2) - E9 * (10.0 - q2))

    def F(self, r2):
        q2 = r2 / (self.h * self.h)
        return -2.0 / (self.h * self.h) * self.A * (math.exp(-q2) - E9)


def lattice_sum(kern, dx):
    n = int(math.ceil(3.0 * kern.h / dx)) + 1
    s = 0.0
    for a in range(-n, n + 1):
        for b in range(-n, n + 1):
            r2 = (a * dx) ** 2 + (b * dx) ** 2
            if kern.inside(r2):
                s += kern.W(r2)
    return s


def flat_scene(scene):
    """The scene fields the loops read, from a manifest scene (case fields plus the nested `method` table:
    numerics, wall, contact with its adjust) as one flat dict; a flat dict is returned as it is.  The loops
    implement the virtual interface with first-layer detection, and Eq. 21 or the measured-angle force read by
    the arc sensor without integral (D20, D22): NotImplementedError for another contact model or force."""
    if "method" not in scene:
        return dict(scene)
    sc = {k: v for k, v in scene.items() if k != "method"}
    m = scene["method"]
    num, wall, con = m["numerics"], m["wall"], m["contact"]
    sc.update({k: num[k] for k in ("h_factor", "integrator", "cfl_c", "cfl_s", "cfl_mu", "c_l", "c_g", "c_g_rule", "gamma_l",
                                   "gamma_g", "background_pressure", "viscosity_eta2")})
    sc["curvature_scheme"] = {"printed": "paper", "renormalised": "renormalised"}[num["curvature"]]
    sc["curvature_correction"] = bool(num["interface_curvature"])
    sc["wall_pressure"], sc["wall_slip"], sc["wall_layers"] = wall["kind"], wall["slip"], wall["layers"]
    sc["contact"], sc["adjust"] = None, None
    if con == "none" or sc["boundary"] != "box":
        return sc
    if con["kind"] != "virtual-interface" or con["detection"] != "first-layer":
        raise NotImplementedError(f"contact {con['kind']!r} ({con.get('detection')} detection): the loops "
                                  f"implement the virtual interface with first-layer detection only")
    sc["contact"] = dict(anchor=con["anchor"], delta_theta_deg=con["delta_theta_deg"])
    adj = con.get("adjust", "none")
    if adj == "none":
        return sc
    if adj["kind"] == "eq21":
        sc.update(adjust="eq21", adjust_radius=adj["radius"], adjust_delta=adj["delta"])
    elif adj["kind"] == "measured-angle" and sc["kind"] == "groove":
        raise NotImplementedError("the measured-angle force on a curved floor: the loops read the angle against "
                                  "a flat floor only")
    elif adj["kind"] == "measured-angle" and adj["sensor"] == "arc" and adj["integral_time"] == 0:
        sc.update(adjust="measured", adjust_radius=adj["radius"], adjust_band=adj["band"],
                  adjust_curvature_band=adj["curvature_band"])
    else:
        raise NotImplementedError(f"adjusting force {adj['kind']!r}: the loops implement Eq. 21 and the "
                                  f"measured-angle force with the arc sensor and no integral")
    return sc


def covers(scene) -> bool:
    """Whether the loops implement the scene's method (flat_scene: the virtual interface with Eq. 21 or the
    measured-angle force of the arc sensor)."""
    try:
        flat_scene(scene)
    except NotImplementedError:
        return False
    return True


def computes_contact(scene) -> bool:
    """Whether the scene has the contact-line stages (a virtual interface in a box); the loops compute them from
    the input state, on the flat floor and on the curved floor of the groove alike."""
    return flat_scene(scene)["contact"] is not None


def run_step(inp, scene, strict=True):
    """One KDK step from the input state `inp` (dict of numpy arrays, as in input.npz); the contact-line stages
    too are computed from it (on a curved floor with the curve rebuilt from the scene's groove_amplitude,
    groove_wavelength and box_x, and the dummies' foot arc lengths and depths from the rebuilt dummy layers,
    which must coincide with input.positions' dummies within 1e-9 dx; `strict=False` only asks for an
    unambiguous match, dx/4, so that a port with a wrong curve still writes its outputs).  Returns
    {stage: {array: value}} in the port layout (lists converted to numpy by `write_port`)."""
    sc = flat_scene(scene)
    X = inp["positions"].tolist()
    phase = inp["phase"].tolist()
    n = len(X)
    nf = len(inp["velocities"])
    nw = n - nf
    u0 = inp["velocities"].tolist()
    a0 = inp["acceleration"].tolist()
    mass = inp["mass"].tolist()
    rho0 = inp["rho0"].tolist()
    csnd = inp["sound_speed"].tolist()
    gam = inp["gamma"].tolist()
    mu = inp["viscosity"].tolist()
    dx = sc["box_x"] / sc["nx"]
    h = sc["h_factor"] * dx
    kern = Kernel(h)
    periodic = sc["boundary"] == "periodic"
    L = (sc["box_x"], sc["box_y"])
    g = (0.0, -sc["gravity"]) if sc["gravity"] > 0 else None
    sigma = sc["sigma"]
    summation_wall = nw > 0 and sc["wall_pressure"] == "summation"
    p_b = sc["background_pressure"] * sc["rho_l"] * sc["c_l"] ** 2 / sc["gamma_l"]
    out = {}

    # contact line at x^n (section 3.3, Eq. 27, Fig. 4; on a curved floor section 4.3; tests/loop_contact.py)
    typed = sc.get("contact") is not None
    wall_colour = inp["wall_colour"].tolist()         # the previous step's typing: the colours seen at x^n
    tp = []
    if typed:
        is_int = lc.boundary_particles(X, phase[:nf] + wall_colour, nf, kern)
        theta_in = sc["theta_eq_deg"] + sc["contact"]["delta_theta_deg"]
        reach = 3.0 * h + sc["wall_layers"] * dx
        through_p = sc["contact"]["anchor"] == "p"
        if sc["kind"] == "groove":
            curve = lc.FloorCurve(sc["groove_amplitude"], sc["groove_wavelength"], sc["box_x"], dx)
            tp = lc.triple_points_curved(X[:nf], phase[:nf], is_int, dx, curve)
            frames = lc.curve_dummy_frames(curve, X[nf:], sc["wall_layers"], sc["box_x"], sc["box_y"],
                                           1e-9 if strict else 0.25)
            wall_colour = lc.dummy_typing_curved(X[nf:], frames, tp, theta_in, reach, through_p, curve)
        else:
            tp = lc.triple_points(X[:nf], phase[:nf], is_int, dx)
            wall_colour = lc.dummy_typing(X[nf:], tp, theta_in, reach, through_p)
        out["boundary_particles"] = dict(is_interface=is_int)
        out["triple_points"] = {k: [c[k] for c in tp] for k in lc.CONTACT_ARRAYS}
        out["dummy_typing"] = dict(wall_colour=wall_colour)

    # time step (Eqs. 15-17) and drift
    c_max = max(csnd)
    umax = max(math.sqrt(u[0] * u[0] + u[1] * u[1]) for u in u0)
    c_gas = sc["c_g"] if sc["c_g"] > 0 else sc["c_l"] * math.sqrt(sc["rho_l"] * sc["gamma_g"] / (sc["rho_g"] * sc["gamma_l"]))
    if sc["c_g"] == 0 and sc["c_g_rule"] == "capillary" and sigma > 0:      # D37: Eq. 15's step = Eq. 16's
        c_cap = sc["cfl_c"] / sc["cfl_s"] * math.sqrt(2.0 * math.pi * sigma / (min(sc["rho_l"], sc["rho_g"]) * h))
        c_gas = min(c_gas, max(sc["c_l"], c_cap, math.sqrt(0.3) * c_gas))     # the gas's B at least 0.3 B_l
    assert abs(c_max - max(sc["c_l"], c_gas)) <= 1e-12 * c_max
    dt_c = sc["cfl_c"] * h / (c_max + umax)
    dt_s = sc["cfl_s"] * math.sqrt(min(sc["rho_l"], sc["rho_g"]) * h ** 3 / (2.0 * math.pi * sigma)) if sigma > 0 else math.inf
    ratios = [r / m for r, m in ((sc["rho_l"], sc["mu_l"]), (sc["rho_g"], sc["mu_g"])) if m > 0]
    dt_mu = sc["cfl_mu"] * min(ratios) * h * h if ratios else math.inf
    dt = min(dt_c, dt_s, dt_mu)
    out["time_step"] = dict(dt_acoustic=dt_c, dt_capillary=dt_s, dt_viscous=dt_mu, dt=dt)
    uh = [[u0[i][k] + 0.5 * dt * a0[i][k] for k in range(2)] for i in range(nf)]
    xn = [[X[i][k] + dt * uh[i][k] for k in range(2)] for i in range(nf)]
    out["integrator_drift"] = dict(u_half=uh, x_new=xn)
    x = xn + X[nf:]

    # neighbours and kernel (brute force over all pairs; dummy-dummy pairs kept apart)
    pairs, wpairs = [], []
    for i in range(n):
        xi, yi = x[i]
        for j in range(i + 1, n):
            rx, ry = xi - x[j][0], yi - x[j][1]
            if periodic:
                rx -= L[0] * round(rx / L[0])
                ry -= L[1] * round(ry / L[1])
            r2 = rx * rx + ry * ry
            if kern.inside(r2):
                (wpairs if i >= nf else pairs).append((i, j, rx, ry, r2, kern.W(r2), kern.F(r2)))
    out["neighbours"] = dict(pair_i=[p[0] for p in pairs], pair_j=[p[1] for p in pairs],
                             rx=[p[2] for p in pairs], ry=[p[3] for p in pairs], r2=[p[4] for p in pairs])
    out["kernel"] = dict(pair_i=out["neighbours"]["pair_i"], pair_j=out["neighbours"]["pair_j"],
                         W=[p[5] for p in pairs], F=[p[6] for p in pairs])
    if typed:
        out["wall_pairs"] = dict(pair_i=[p[0] for p in wpairs], pair_j=[p[1] for p in wpairs],
                                 rx=[p[2] for p in wpairs], ry=[p[3] for p in wpairs], r2=[p[4] for p in wpairs],
                                 W=[p[5] for p in wpairs], F=[p[6] for p in wpairs])

    # wall sums over the fluid neighbours of each dummy, per fluid phase: weights, velocities (both wall models)
    sw = {LIQUID: [0.0] * nw, GAS: [0.0] * nw}
    su = {LIQUID: [[0.0, 0.0] for _ in range(nw)], GAS: [[0.0, 0.0] for _ in range(nw)]}
    for (i, j, rx, ry, r2, W, F) in pairs:
        if j >= nf:
            k, ph = j - nf, phase[i]
            sw[ph][k] += W
            su[ph][k][0] += uh[i][0] * W
            su[ph][k][1] += uh[i][1] * W
    uw = {LIQUID: [[0.0, 0.0] for _ in range(nw)], GAS: [[0.0, 0.0] for _ in range(nw)]}
    for ph in (LIQUID, GAS):
        for k in range(nw):
            if sw[ph][k] > 0:
                uw[ph][k] = [-su[ph][k][0] / sw[ph][k], -su[ph][k][1] / sw[ph][k]]
    noslip = sc["wall_slip"] == "no-slip"

    # summation wall (D12): the dummies' own number density over fluid AND dummies, their own Tait law
    Pw = {LIQUID: [0.0] * nw, GAS: [0.0] * nw}
    if summation_wall:
        n_w = [kern.W(0.0)] * nw
        for (i, j, rx, ry, r2, W, F) in pairs:
            if j >= nf:
                n_w[j - nf] += W
        for (i, j, rx, ry, r2, W, F) in wpairs:          # dummy-dummy: both are dummies
            n_w[i - nf] += W
            n_w[j - nf] += W
        B_w = sc["rho_g"] * c_gas ** 2 / sc["gamma_g"]
        assert abs(B_w - float(inp["wall_B"])) <= 1e-12 * B_w
        n0 = inp["wall_n0"].tolist()
        p_w = [B_w * ((n_w[k] / n0[k]) ** sc["gamma_g"] - 1.0) + p_b for k in range(nw)]
        Pw = {LIQUID: p_w, GAS: p_w}                      # both phases see the same dummy pressure
        ws = dict(wall_number_density=n_w, pressure=p_w)
        if noslip:
            ws.update(ghost_liquid=uw[LIQUID], ghost_gas=uw[GAS])
        out["wall_summation"] = ws

    # density (Eq. 6), volumes, colour densities of the dummies
    nsum = [kern.W(0.0)] * nf
    for (i, j, rx, ry, r2, W, F) in pairs:
        nsum[i] += W
        if j < nf:
            nsum[j] += W
    rho = [mass[i] * nsum[i] for i in range(nf)]
    V = [1.0 / nsum[i] for i in range(nf)]
    Vw = 1.0 / lattice_sum(kern, dx) if nw else 0.0
    for k, c in enumerate(wall_colour):
        rho.append(sc["rho_l"] if c == LIQUID else (sc["rho_g"] if c == GAS else 0.0))
        V.append(1.0 / n_w[k] if summation_wall else Vw)      # D12: V_w = 1/n_w; Adami: the lattice volume (D18)
    out["density"] = dict(number_density=nsum, density=rho, volume=V)

    # pressure (Eq. 5)
    P = [csnd[i] ** 2 * rho0[i] / gam[i] * ((rho[i] / rho0[i]) ** gam[i] - 1.0) + p_b for i in range(nf)]
    out["pressure"] = dict(pressure=P)

    # Adami wall (2012, per fluid phase, D13): extrapolated pressure
    if nw and not summation_wall:
        num = {LIQUID: [0.0] * nw, GAS: [0.0] * nw}
        for (i, j, rx, ry, r2, W, F) in pairs:
            if j < nf:
                continue
            k, ph = j - nf, phase[i]
            num[ph][k] += P[i] * W
            if g is not None:       # r_w - r_f = -(r_f - r_w) = -(rx, ry)
                num[ph][k] += rho[i] * W * (g[0] * -rx + g[1] * -ry)
        for ph in (LIQUID, GAS):
            for k in range(nw):
                if sw[ph][k] > 0:
                    Pw[ph][k] = num[ph][k] / sw[ph][k]
        out["wall_extrapolation"] = dict(
            pressure_liquid=Pw[LIQUID], pressure_gas=Pw[GAS], weight_liquid=sw[LIQUID], weight_gas=sw[GAS],
            pressure=[Pw[LIQUID][k] if sw[LIQUID][k] > 0 else Pw[GAS][k] for k in range(nw)],
            ghost_liquid=uw[LIQUID], ghost_gas=uw[GAS])
        if not noslip:
            del out["wall_extrapolation"]["ghost_liquid"], out["wall_extrapolation"]["ghost_gas"]

    # surface tension (Eqs. 9-14, D8, D9, D7)
    colour = phase[:nf] + wall_colour
    allpairs = pairs + wpairs
    fs = [[0.0, 0.0] for _ in range(n)]
    kappa = [0.0] * n
    gradC = [[0.0, 0.0] for _ in range(n)]
    has = [False] * n
    if sigma > 0:
        for (i, j, rx, ry, r2, W, F) in allpairs:
            ci, cj = colour[i], colour[j]
            if ci == cj or ci < 0 or cj < 0 or not W > 0:
                continue
            has[i] = has[j] = True
            a = (V[i] ** 2 + V[j] ** 2) * F
            wi = a * rho[i] / (rho[i] + rho[j])      # seen from i: grad_i W_ij = F r_ij
            wj = a * rho[j] / (rho[i] + rho[j])      # seen from j: grad_j W_ji = -F r_ij
            gradC[i][0] += wi * rx / V[i]
            gradC[i][1] += wi * ry / V[i]
            gradC[j][0] -= wj * rx / V[j]
            gradC[j][1] -= wj * ry / V[j]
        nrm = [[0.0, 0.0] for _ in range(n)]
        for i in range(n):
            m = math.hypot(gradC[i][0], gradC[i][1])
            if has[i] and m > 0:
                nrm[i] = [gradC[i][0] / m, gradC[i][1] / m]
        out["colour_gradient"] = dict(grad_c=gradC)
        out["normals"] = dict(has_normal=has, normals=nrm)
        raw = curvature_loops(n, allpairs, has, nrm, colour, V, sc["curvature_scheme"])
        cur = dict(curvature_raw=raw)
        kappa = raw
        if sc["curvature_correction"]:
            frac = [0.0] * n
            for (i, j, rx, ry, r2, W, F) in allpairs:
                ci, cj = colour[i], colour[j]
                if ci != cj and ci >= 0 and cj >= 0 and W > 0:
                    frac[i] += W * V[j]
                    frac[j] += W * V[i]
            dist = [h * erfcinv(min(max(2.0 * f, 1e-12), 1.0)) for f in frac]
            kappa = []
            for k, d in zip(raw, dist):
                den = 1.0 + k * d
                kappa.append(k / den if den > 0.2 else k)
            cur.update(other_phase_fraction=frac, interface_distance=dist)
        cur["curvature"] = kappa
        out["curvature"] = cur
        for i in range(nf):
            if has[i]:
                fs[i] = [-sigma * kappa[i] * gradC[i][0], -sigma * kappa[i] * gradC[i][1]]
        out["surface_tension"] = dict(f_tension=[list(v) for v in fs])
        if sc.get("adjust") is not None and tp:
            rv = sc["adjust_radius"] * h
            if sc["adjust"] == "eq21":
                delta = sc["adjust_delta"] * sigma
                fa = [[0.0, 0.0] for _ in range(n)]
                count = [0] * n
                for c in tp:
                    pw, tau = c["p_wall"], c["tangent"]
                    for i in range(nf):
                        if phase[i] == LIQUID and has[i] and (x[i][0] - pw[0]) ** 2 + (x[i][1] - pw[1]) ** 2 < rv * rv:
                            b = -delta * kappa[i] * math.hypot(gradC[i][0], gradC[i][1])
                            fa[i][0] += b * tau[0]
                            fa[i][1] += b * tau[1]
                            count[i] += 1
            else:                                          # the measured-angle force (D20, D22)
                band = sc["adjust_band"]
                pts = lc.interface_points(x, phase, pairs, dx)
                G = None if g is None else ((sc["rho_l"] - sc["rho_g"]) * g[0] / sigma, (sc["rho_l"] - sc["rho_g"]) * g[1] / sigma)
                thetas = lc.measured_angles(pts, tp, dx, band * dx, (band + 4.5) * dx, sc["adjust_curvature_band"] * dx,
                                            G=G)
                fa, count = lc.measured_angle_force(x, phase, has, gradC, V, tp, thetas, rv, sigma,
                                                    sc["theta_eq_deg"], nf)
            fs = [[fs[i][0] + fa[i][0], fs[i][1] + fa[i][1]] for i in range(n)]
            out["adjusting_force"] = dict(f_adjust=fa, adjust_count=count, f_surface=fs)

    # pressure and viscous pair forces (Eqs. 7-8)
    eta2 = sc["viscosity_eta2"] * h * h
    viscous = sc["mu_l"] > 0 or sc["mu_g"] > 0
    fp = [[0.0, 0.0] for _ in range(nf)]
    scoef, vcoef = [], []
    for (i, j, rx, ry, r2, W, F) in pairs:
        if j < nf:
            PVj, uj = P[j] * V[j] ** 2, uh[j]
            mu_ij = 2.0 * mu[i] * mu[j] / (mu[i] + mu[j]) if mu[i] + mu[j] > 0 else 0.0
        else:
            PVj, uj = Pw[phase[i]][j - nf] * V[j] ** 2, uw[phase[i]][j - nf]
            mu_ij = mu[i] if noslip else 0.0
        s = (P[i] * V[i] ** 2 + PVj) * F
        scoef.append(s)
        fx, fy = -s * rx, -s * ry
        if viscous:
            v = mu_ij * (V[i] ** 2 + V[j] ** 2) * F * r2 / (r2 + eta2)
            vcoef.append(v)
            fx += v * (uh[i][0] - uj[0])
            fy += v * (uh[i][1] - uj[1])
        fp[i][0] += fx
        fp[i][1] += fy
        if j < nf:
            fp[j][0] -= fx
            fp[j][1] -= fy
    pf = dict(pair_i=out["neighbours"]["pair_i"], pair_j=out["neighbours"]["pair_j"], pressure_coefficient=scoef)
    if viscous:
        pf["viscous_coefficient"] = vcoef
    pf["f_pair"] = fp
    out["pair_forces"] = pf

    # accelerations and the second half kick
    acc = []
    for i in range(nf):
        a = [fp[i][0] / mass[i] + fs[i][0] / rho[i], fp[i][1] / mass[i] + fs[i][1] / rho[i]]
        if g is not None:
            a = [a[0] + g[0], a[1] + g[1]]
        acc.append(a)
    out["acceleration"] = dict(acceleration=acc)
    out["integrator_kick"] = dict(u_new=[[uh[i][k] + 0.5 * dt * acc[i][k] for k in range(2)] for i in range(nf)])
    return out


def curvature_loops(n, allpairs, has, nrm, colour, V, scheme):
    """Eq. 13 as printed ('paper') or with the tensor normalisation (D9, 'renormalised'), over neighbours with
    normals.  Each pair contributes to both particles: grad_i W_ij = F r_ij, grad_j W_ji = -F r_ij."""
    use = [p for p in allpairs if has[p[0]] and has[p[1]] and p[5] > 0]
    kappa = [0.0] * n
    if scheme == "paper":
        num, den = [0.0] * n, [0.0] * n
        for (i, j, rx, ry, r2, W, F) in use:
            phi = 1.0 if colour[i] == colour[j] else -1.0
            for a, b, sx, sy in ((i, j, rx, ry), (j, i, -rx, -ry)):
                gx, gy = F * sx, F * sy                     # grad_a W_ab
                num[a] += ((nrm[a][0] - phi * nrm[b][0]) * gx + (nrm[a][1] - phi * nrm[b][1]) * gy) * V[b]
                den[a] += math.sqrt(r2) * math.hypot(gx, gy) * V[b]
        for i in range(n):
            if has[i] and den[i] > 0:
                kappa[i] = -2.0 * num[i] / den[i]
        return kappa
    M = [[0.0, 0.0, 0.0] for _ in range(n)]
    for (i, j, rx, ry, r2, W, F) in use:
        for a, b, sx, sy in ((i, j, rx, ry), (j, i, -rx, -ry)):
            gx, gy = F * sx, F * sy                         # grad_a W_ab, with r_ba = -(sx, sy)
            M[a][0] += V[b] * -sx * gx
            M[a][1] += V[b] * -sx * gy
            M[a][2] += V[b] * -sy * gy
    ok = [False] * n
    Minv = [None] * n
    for i in range(n):
        mxx, mxy, myy = M[i]
        det = mxx * myy - mxy * mxy
        ok[i] = has[i] and det > 1e-12 * (mxx + myy) ** 2
        if ok[i]:
            Minv[i] = (myy / det, -mxy / det, mxx / det)
    for (i, j, rx, ry, r2, W, F) in use:
        phi = 1.0 if colour[i] == colour[j] else -1.0
        for a, b, sx, sy in ((i, j, rx, ry), (j, i, -rx, -ry)):
            if not ok[a]:
                continue
            lxx, lxy, lyy = Minv[a]
            gx, gy = F * sx, F * sy
            mx, my = lxx * gx + lxy * gy, lxy * gx + lyy * gy
            kappa[a] += V[b] * ((phi * nrm[b][0] - nrm[a][0]) * mx + (phi * nrm[b][1] - nrm[a][1]) * my)
    return kappa


DTYPES = {"pair_i": np.int64, "pair_j": np.int64, "has_normal": bool, "adjust_count": np.int64, "is_interface": bool,
          "wall_colour": np.int8, "side": np.int64, "drop": np.int64, "l": np.int64, "g": np.int64}
VECTORS = ("p", "p_wall", "tangent", "normal")


def write_port(out, port_dir, case):
    """Write the stage outputs in the port layout <port_dir>/<case>/<stage>.npz."""
    d = Path(port_dir) / case
    d.mkdir(parents=True, exist_ok=True)
    for stage, arrays in out.items():
        a = {k: np.asarray(v, dtype=DTYPES.get(k, np.float64)) for k, v in arrays.items()}
        a.update({k: a[k].reshape(-1, 2) for k in VECTORS if k in a})       # (K, 2), also for K = 0
        np.savez(d / f"{stage}.npz", **a)
