"""Where a Laplace drop's pressure-jump error comes from: the force balance of the upper half of the box.

At rest every particle's net force vanishes, so does the sum over any set of particles.  Take the set U of
fluid particles above the horizontal line through the drop centre (up to the periodic half-box line above
it).  Pair forces inside U cancel; what is left is

    F_S(U)  = sum_{i in U} f^S_i V_i                 surface tension on U (exact continuum value: -2 sigma)
    F_P(U)  = sum over pairs crossing the two cuts of the Eq. (7) force on the U side

and F_S + F_P + (viscous, inertia) = 0.  The Eq. (7) pairs crossing the cuts are split by the phases of the
pair: liquid-liquid (the chord through the drop), gas-gas (the rest of both cuts) and liquid-gas (the two
points where the cut meets the interface).  With the measured jump dP = P_l - P_g this gives three numbers
that tell the error's source apart:

    st_factor     F_S / (-2 sigma): the discrete surface-tension integral over the half interface (1 = exact)
    dP_force      -F_S / (2 R): the jump that the surface-tension force alone supports
    dP_eos        P_l - P_g from the equation of state (what `laplace.py` reports)

dP_eos - dP_force is the part of the error that the pressure term's discretisation carries (its liquid-gas
crossing pairs, the chord's effective length); st_factor - 1 is the part the surface-tension force carries.
Also printed: radial profiles of the number density sum_j W_ij relative to the lattice value (a gap or a
compressed layer at the interface shows there) and of the pressure (where the jump sits).

    python -m verification.laplace.balance CHECKPOINT.npz
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from refsph import GAS, LIQUID  # noqa: E402
from refsph.checkpoint import load_checkpoint  # noqa: E402
from refsph.golden import capture_step  # noqa: E402
from refsph.kernel import lattice_kernel_sum  # noqa: E402


def half_box_balance(arrays: dict, scene) -> dict:
    """Force balance of the upper half box (see the module docstring) from one captured step's arrays
    (`refsph.golden.capture_step`: rows of fluid particles by id, pairs i < j with minimum-image r_ij)."""
    inp = arrays["input"]
    nf = len(inp["mass"])
    x = arrays["integrator_drift"]["x_new"]
    phase = inp["phase"][:nf]
    liq = phase == LIQUID
    L = np.array([scene.box_x, scene.box_y])
    c = x[liq].mean(axis=0)
    d = x - c
    d -= L * np.round(d / L)
    upper = d[:, 1] > 0.0                          # U: the half box above the centre line (minimum image)
    V = arrays["density"]["volume"][:nf]
    fs = arrays["surface_tension"]["f_tension"][:nf] * V[:, None]
    F_S = fs[upper].sum(axis=0)
    pf = arrays["pair_forces"]
    i, j = pf["pair_i"], pf["pair_j"]
    keep = (i < nf) & (j < nf)
    i, j = i[keep], j[keep]
    s = pf["pressure_coefficient"][keep]
    nb = arrays["neighbours"]
    rx, ry = nb["rx"][keep], nb["ry"][keep]
    cross = upper[i] != upper[j]                    # pairs crossing either cut line
    sign = np.where(upper[i], 1.0, -1.0)           # -s r_ij is the force on i; on j it is +s r_ij
    fy = sign * (-s * ry)
    fx = sign * (-s * rx)
    kinds = {"liquid-liquid": liq[i] & liq[j], "gas-gas": ~liq[i] & ~liq[j], "liquid-gas": liq[i] != liq[j]}
    F_P = {k: float(fy[cross & m].sum()) for k, m in kinds.items()}
    area = scene.lump_x * scene.lump_y
    R = math.sqrt(area / math.pi)
    # equation-of-state jump, as laplace.py measures it
    r = np.hypot(d[:, 0], d[:, 1])
    P = arrays["pressure"]["pressure"][:nf]
    h = scene.h
    core, far = liq & (r < R - 3 * h), (phase == GAS) & (r > R + 3 * h)
    dP_eos = float(P[core].mean() - P[far].mean())
    # virial coefficient of the particle arrangement: q_i = -(1/2) sum_j (V_i^2 + V_j^2) F_ij ry_ij^2 / V_i,
    # 1 in the continuum (int y d/dy W = -1); a uniform pressure P pushes on a horizontal cut with P q, so the
    # mechanical jump is P_l q_l - P_g q_g and the equation-of-state jump carries P_l (1 - q_l) - P_g (1 - q_g)
    F = arrays["kernel"]["F"][keep]
    t = (V[i] ** 2 + V[j] ** 2) * F * ry * ry        # the yy part: the cuts are horizontal
    q = -0.5 * (np.bincount(i, t, nf) + np.bincount(j, t, nf)) / V
    P_l, P_g, q_l, q_g = float(P[core].mean()), float(P[far].mean()), float(q[core].mean()), float(q[far].mean())
    dP_pred = float(-F_S[1] / (2 * R) + P_l * (1 - q_l) - P_g * (1 - q_g))
    # the gap between the phases: for each liquid particle with a gas neighbour, the distance to its nearest
    # gas particle (dx); and the same-phase nearest distance of those particles, for comparison
    lg = liq[i] != liq[j]
    rr = np.sqrt(nb["r2"][keep])
    near_g = np.full(nf, np.inf)
    np.minimum.at(near_g, np.where(liq[i], i, j)[lg], rr[lg])
    ll = liq[i] & liq[j]
    near_l = np.full(nf, np.inf)
    np.minimum.at(near_l, i[ll], rr[ll])
    np.minimum.at(near_l, j[ll], rr[ll])
    edge = liq & np.isfinite(near_g) & (near_g < 2 * scene.dx)
    gap_dx = float(np.median(near_g[edge]) / scene.dx)
    same_dx = float(np.median(near_l[edge]) / scene.dx)
    # radial number-density profile relative to the lattice sum
    nd = arrays["density"]["number_density"][:nf] / lattice_kernel_sum(h, scene.dx)
    edges = np.arange(0.0, R + 6 * h, 0.5 * scene.dx)
    k = np.digitize(r, edges) - 1
    prof = []
    for b in range(len(edges) - 1):
        m = k == b
        if m.sum() >= 3:
            prof.append(((edges[b] + 0.25 * scene.dx - R) / scene.dx, float(nd[m].mean() - 1.0), int(m.sum()),
                         float(liq[m].mean()), float(P[m].mean() - P[far].mean())))
    return dict(R=R, sigma=scene.sigma, F_S=F_S.tolist(), F_P=F_P, F_P_total_y=float(sum(F_P.values())),
                F_P_x=float(fx[cross].sum()), st_factor=float(F_S[1] / (-2 * scene.sigma)),
                dP_force=float(-F_S[1] / (2 * R)), dP_eos=dP_eos, P_l=P_l, P_g=P_g, q_l=q_l, q_g=q_g,
                dP_predicted=dP_pred, cross_phase_nearest_dx=gap_dx, same_phase_nearest_dx=same_dx,
                sigma_over_R=scene.sigma / R,
                residual_y=float(F_S[1] + sum(F_P.values())), number_density_profile=prof)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoint")
    p.add_argument("--json", help="also write the result as JSON")
    a = p.parse_args(argv)
    sim, _ = load_checkpoint(a.checkpoint)
    arrays, _ = capture_step(sim)
    b = half_box_balance(arrays, sim.scene)
    s = b["sigma_over_R"]
    print(f"R/dx {b['R'] / sim.scene.dx:.1f}  sigma/R {s:.3f} Pa  t {sim.time:.4f} s")
    print(f"  surface tension on the upper half: F_S,y = {b['F_S'][1]:.6e} N/m  (-2 sigma = {-2 * b['sigma']:.6e});"
          f"  st_factor {b['st_factor']:.4f}")
    print("  Eq. 7 pairs across the cuts (y force on the upper half, N/m): "
          + ", ".join(f"{k} {v:.6e}" for k, v in b["F_P"].items()) + f"; total {b['F_P_total_y']:.6e}")
    print(f"  residual F_S + F_P = {b['residual_y']:.3e} N/m ({b['residual_y'] / (2 * b['sigma']):+.2%} of 2 sigma)")
    print(f"  dP_eos {b['dP_eos']:.3f} Pa ({b['dP_eos'] / s - 1:+.2%})   dP_force = -F_S/2R {b['dP_force']:.3f} Pa "
          f"({b['dP_force'] / s - 1:+.2%})")
    print(f"  virial coefficient q (1 = continuum): liquid core {b['q_l'] - 1:+.3e}, far gas {b['q_g'] - 1:+.3e}"
          f"  (P_l {b['P_l']:.2f}, P_g {b['P_g']:.2f} Pa)")
    print(f"  predicted EOS jump dP_force + P_l (1 - q_l) - P_g (1 - q_g) = {b['dP_predicted']:.3f} Pa "
          f"({b['dP_predicted'] / s - 1:+.2%}; measured {b['dP_eos'] / s - 1:+.2%})")
    print(f"  outer liquid particles: nearest gas particle {b['cross_phase_nearest_dx']:.3f} dx, nearest liquid "
          f"{b['same_phase_nearest_dx']:.3f} dx (medians)")
    print("  radial profile against (r - R)/dx: number density / lattice - 1, count, liquid fraction, "
          "(P - far gas P)/(sigma/R):")
    for rr, dn, cnt, fl, dp in b["number_density_profile"]:
        if abs(rr) <= 6:
            print(f"    {rr:+5.2f}  {dn:+.2e}  n={cnt:4d}  liquid {fl:.2f}  P {dp / s:+.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(b, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
