"""The force-balance measurement on frozen states (README.md, "What is measured").

For a cap with its axis at x_c, each half H (side +1: x > x_c, side -1: x < x_c; particles on the axis count
half to each) of the LIQUID gets

    F_H = sum_{i in H, liquid} (f^S_i + f^a_i) V_i + f^pair_i          (N/m; f^S of the model incl. Eq. 21)

projected on tau, the wall tangent at that side's contact point pointing from the liquid to the gas.  The free
interface's share of it is, in the continuum, the arc's CSF force sigma (t_B - t_A) . tau = sigma (cos theta -
cos phi) (t the arc's tangent traversed from the apex A to the contact point B; phi the wall's slope there,
cos phi = 1 on a flat floor), so

    F_Y(analytic) = F_H . tau - sigma_eff (cos theta_act - cos phi)

with sigma_eff from the free disk (its half's force is -2 sigma_eff), and

    F_Y(reference) = F_H . tau - F_H^free . tau

with F_H^free the same particles' Eq. 9 force in the free-circle reference (the cap's circle continued below
the floor, no wall: states.free_reference), which removes the staircase of this very lattice sample.  An
ideal contact model gives F_Y = sigma (cos theta_eq - cos theta_act) (README: the derivation).
"""
from __future__ import annotations

import math
import os

import numpy as np

from refsph import LIQUID
from refsph.simulation import Simulation

from .models import build_model
from .states import free_disk, free_reference, h_factor


def half_weights(x, axis_x, side, dx):
    """1 on side's half (side * (x - axis) > 0), 1/2 on the axis (within 1e-6 dx), 0 elsewhere."""
    d = side * (np.asarray(x) - axis_x)
    return np.where(np.abs(d) <= 1e-6 * dx, 0.5, (d > 0).astype(np.float64))


def liquid_forces(sim, ev):
    """(surface, pair) force (N/m) per fluid particle: (f^S + f^a) V and f^pair (gas rows 0)."""
    nf = sim.nf
    V = ev.volume[:nf]
    fs = np.zeros((nf, 2)) if ev.f_surface is None else ev.f_surface[:nf] * V[:, None]
    fp = ev.f_pair[:nf]
    liq = (sim.fluid_props["phase"] == LIQUID)[:, None]
    return np.where(liq, fs, 0.0), np.where(liq, fp, 0.0)


def evaluate_model(name, scene, cap, models=None, extra=()):
    """One model on one frozen cap: the step's contact-line stages at this state (triple points, dummy typing;
    none for a model without them), then one evaluation.  Returns (sim, evaluation)."""
    from .models import MODELS
    sim = build_model(name, scene, (cap.positions, cap.phase, cap.walls), models or MODELS, extra)
    sim.update_contact_line()
    ev = sim.evaluate(sim.x, sim.u)
    return sim, ev


def side_projection(sim, cap, forces):
    """{side: sum over that half of forces . tau_side} (sim's particle order is the cap's: no resort was done)."""
    out = {}
    for side, c in cap.contacts.items():
        w = half_weights(sim.x[:, 0], cap.axis_x, side, sim.dx)
        out[side] = float((w[:, None] * forces).sum(axis=0) @ c["tangent"])
    return out


def cap_balance(name, scene, cap, sigma_eff, ref_force=None, models=None, extra=()):
    """F_Y of model `name` on `cap` per side: dict side -> dict(F (the half's surface force (f^S + f^a) V . tau),
    pair (its f^pair . tau, reported apart: exactly 0 on a lattice cap, the frozen equation-of-state noise of a
    relaxed one), analytic (F_Y = F - sigma_eff (cos theta_act - cos phi)), reference (F - the free circle's;
    nan without ref_force), ideal), and contacts_dx (the model's p' x in dx, if it has a contact stage)."""
    sim, ev = evaluate_model(name, scene, cap, models, extra)
    assert np.array_equal(sim.x, cap.positions), "the evaluation re-sorted the particles"
    tot, pair = liquid_forces(sim, ev)
    F, P = side_projection(sim, cap, tot), side_projection(sim, cap, pair)
    th = math.radians(cap.theta_act)
    the = math.radians(scene.theta_eq_deg)
    out = {}
    for side, c in cap.contacts.items():
        cos_phi = abs(float(c["tangent"][0]))
        free = sigma_eff * (math.cos(th) - cos_phi)
        out[side] = dict(F=F[side], pair=P[side], analytic=F[side] - free,
                         reference=F[side] - ref_force[side] if ref_force is not None else float("nan"),
                         ideal=scene.sigma * (math.cos(the) - math.cos(th)))
    out["contacts_dx"] = [float(k.p_wall[0] / sim.dx) for k in getattr(sim, "contacts", [])]
    return out


def reference_force(scene, cap):
    """The free-circle reference's Eq. 9 force on the cap's liquid halves, projected on each side's tau."""
    pos, ph, ncap, sc, off = free_reference(scene, cap)
    sim = Simulation(sc, particles=(pos, ph, None))
    ev = sim.evaluate(sim.x, sim.u)
    assert np.array_equal(sim.x, pos)
    V = ev.volume[:sim.nf]
    f = ev.f_surface[:sim.nf] * V[:, None]
    f = np.where((ph == LIQUID)[:, None], f, 0.0)[:ncap]
    out = {}
    for side, c in cap.contacts.items():
        w = half_weights(cap.positions[:, 0], cap.axis_x, side, scene.dx)
        out[side] = float((w[:, None] * f).sum(axis=0) @ c["tangent"])
    return out


SHIFTS = ((0.0, 0.0), (0.5, 0.0), (0.25, 0.5), (0.75, 0.25))
RADII = (1.04e-3, 1.6e-3, 2.5e-3, 4.0e-3, 6.2e-3)


def sigma_eff(scene, shifts=SHIFTS, radius=None, relaxed=False, iterations=300):
    """sigma_eff = -(right half's Eq. 9 force)/2 of a free disk (lattice, or relaxed by relax.relax_positions) of
    the drop's area (or `radius`) at the scene's dx and h, averaged over sub-dx shifts of the disk; returns
    (mean, [per shift])."""
    vals = []
    for s in shifts:
        pos, ph, c, R, sc = free_disk(scene, s, radius=radius)
        if relaxed:
            from .relax import relax_positions
            pos, _ = relax_positions(pos, ph, None, c, R, sc.h, sc.dx, boxsize=np.array([sc.box_x, sc.box_y]),
                                     iterations=iterations)
        sim = Simulation(sc, particles=(pos, ph, None))
        ev = sim.evaluate(sim.x, sim.u)
        V = ev.volume[:sim.nf]
        f = np.where((ph == LIQUID)[:, None], ev.f_surface[:sim.nf] * V[:, None], 0.0)
        w = half_weights(pos[:, 0], c[0], 1, scene.dx)
        vals.append(-0.5 * float((w * f[:, 0]).sum()))
    return float(np.mean(vals)), vals


def sigma_eff_curve(scene, states="lattice", radii=RADII, cache=None):
    """sigma_eff of free disks at the scene's dx and h for each radius (lattice disks: 4 shifts; relaxed: 2),
    cached as JSON (logs/contact_balance/sigma_eff.json); returns (radii, sigma_eff) for np.interp at a cap's
    radius (a lattice disk's sigma_eff grows with R at h = dx: the staircase's flat runs; README)."""
    import json
    from pathlib import Path
    path = Path(cache) if cache else Path(__file__).resolve().parents[2] / "logs" / "contact_balance" / "sigma_eff.json"
    key = f"{states}_{scene.nx}_{h_factor(scene):g}_" + "_".join(f"{r:.5g}" for r in radii)
    data = json.loads(path.read_text()) if path.exists() else {}
    if key not in data:
        shifts = SHIFTS if states == "lattice" else SHIFTS[:2]
        vals = [sigma_eff(scene, shifts, radius=r, relaxed=states == "relaxed")[0] for r in radii]
        data = json.loads(path.read_text()) if path.exists() else {}      # merge with other writers' entries
        data[key] = vals
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(data, indent=1))
        os.replace(tmp, path)
    return list(radii), data[key]
