"""Recompute a small subset of the force balance in a few seconds and compare it with reference.json.

The subset: lattice caps at 50x25, h = 1.5 dx, theta_eq = 90 on the flat floor (dtheta -6, 0, +6; shifts 0 and
1/2 dx) and one groove cap (theta_eq = 90, dtheta 0, shift 0), for the stock models (none, eq21_pwall, eq21_p,
vi_only), the wall-normal model and the continuous virtual interface; F_Y of every half, and the fitted static angle, slope and spread of the flat
rows.  "study_flat" holds the same figures as the instrument gave before it was ported to refsph's current API
(the stock models only: the wall-normal model is now refsph's own, with different settings), kept on --update.
Exits 1 when a figure leaves its tolerance (reference.json: "tolerance"), printing which.  Also checks
that the halves of the centred caps mirror each other (a symmetric model on a symmetric state), and that an
ideal model (measure's bookkeeping fed a force field that is sigma (cos theta_eq - cos theta_act) by
construction) reads back a static angle of theta_eq and a slope of 1.

    python -m verification.contact_balance.compare             # check
    python -m verification.contact_balance.compare --update    # rewrite reference.json from this code
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from verification.contact_balance.balance import fit_rows  # noqa: E402
from verification.contact_balance.measure import cap_balance, sigma_eff  # noqa: E402
from verification.contact_balance.states import cap_scene, make_cap  # noqa: E402

HERE = Path(__file__).resolve().parent
REFERENCE = HERE / "reference.json"
MODELS = ("none", "eq21_pwall", "eq21_p", "vi_only", "wall_normal", "cvi")
THETA_EQ, NX, HF = 90.0, 50, 1.5
TOLERANCE = dict(F_Y=2e-6, static_deg=0.02, slope=0.002, spread=2e-6, sigma_eff=1e-6, mirror=1e-9)


def ideal_model_check(theta_eq=60.0, sigma=0.072, s_eff=0.07):
    """The instrument fed an ideal force field: per side, the free arc's force -s_eff (cos phi - cos theta_act)
    plus sigma (cos theta_eq - cos theta_act) on the liquid particle nearest the contact point (along tau).  Its
    fit must give the static angle theta_eq and slope 1.  Returns the fit."""
    from verification.contact_balance.measure import half_weights, side_projection
    rows = []
    sc = cap_scene(NX, HF, theta_eq_deg=theta_eq)
    for d in (-6.0, 0.0, 6.0):
        for shift in (0.0, 0.5):
            cap = make_cap(sc, "flat", theta_eq + d, shift)
            th = math.radians(cap.theta_act)
            f = np.zeros_like(cap.positions)
            liq = np.nonzero(cap.phase == 1)[0]
            for side, c in cap.contacts.items():
                k = liq[np.argmin(np.linalg.norm(cap.positions[liq] - c["point"], axis=1))]
                cos_phi = abs(c["tangent"][0])
                F = s_eff * (math.cos(th) - cos_phi) + sigma * (math.cos(math.radians(theta_eq)) - math.cos(th))
                f[k] += F * c["tangent"] / half_weights(cap.positions[k:k + 1, 0], cap.axis_x, side, sc.dx)[0]

            class _S:                                      # the attributes side_projection reads
                x, dx = cap.positions, sc.dx
            proj = side_projection(_S, cap, f)
            for side, c in cap.contacts.items():
                free = s_eff * (math.cos(th) - abs(c["tangent"][0]))
                rows.append(dict(dtheta=d, theta_act=cap.theta_act, F_Y=proj[side] - free))
    return fit_rows(rows, theta_eq, sigma)


def compute():
    sc = cap_scene(NX, HF, theta_eq_deg=THETA_EQ)
    s_eff = sigma_eff(sc)[0]
    out = dict(sigma_eff=s_eff, flat={}, groove={}, fits={}, mirror={})
    for m in MODELS:
        rows = []
        for d in (-6.0, 0.0, 6.0):
            for shift in (0.0, 0.5):
                cap = make_cap(sc, "flat", THETA_EQ + d, shift)
                r = cap_balance(m, sc, cap, s_eff)
                for side in (1, -1):
                    out["flat"][f"{m} d{d:+g} s{shift:g} side{side:+d}"] = r[side]["analytic"]
                    rows.append(dict(dtheta=d, theta_act=cap.theta_act, F_Y=r[side]["analytic"]))
                if shift == 0.0:
                    out["mirror"][f"{m} d{d:+g}"] = abs(r[1]["F"] - r[-1]["F"]) / max(abs(r[1]["F"]), 1e-300)
        f = fit_rows(rows, THETA_EQ)
        out["fits"][m] = {k: f[k] for k in ("static_deg", "slope", "spread")}
    scg = cap_scene(NX, HF, kind="groove", theta_eq_deg=THETA_EQ)
    cap = make_cap(scg, "groove", THETA_EQ, 0.0)
    for m in ("eq21_p", "wall_normal"):
        r = cap_balance(m, scg, cap, s_eff)
        for side in (1, -1):
            out["groove"][f"{m} side{side:+d}"] = r[side]["analytic"]
    out["ideal"] = {k: v for k, v in ideal_model_check().items() if k in ("static_deg", "slope", "spread")}
    return out


def check(new, ref, tol=TOLERANCE):
    """List of failures (strings): figures beyond tolerance, missing keys, broken mirror or ideal checks."""
    bad = []
    if abs(new["sigma_eff"] - ref["sigma_eff"]) > tol["sigma_eff"]:
        bad.append(f"sigma_eff {new['sigma_eff']:.7f} vs {ref['sigma_eff']:.7f}")
    for part in ("flat", "groove"):
        for k, v in ref[part].items():
            if k not in new[part]:
                bad.append(f"{part} {k}: missing")
            elif abs(new[part][k] - v) > tol["F_Y"]:
                bad.append(f"{part} {k}: F_Y {new[part][k]:+.6e} vs {v:+.6e} N/m")
    for k, v in ref.get("study_flat", {}).items():       # the figures of the instrument before the port
        if k not in new["flat"] or abs(new["flat"][k] - v) > tol["F_Y"]:
            bad.append(f"study figure {k}: {new['flat'].get(k, float('nan')):+.6e} vs {v:+.6e} N/m")
    for m, f in ref["fits"].items():
        for k in ("static_deg", "slope", "spread"):
            if m in new["fits"] and abs(new["fits"][m][k] - f[k]) > tol[k]:
                bad.append(f"fit {m} {k}: {new['fits'][m][k]:.5g} vs {f[k]:.5g}")
    for k, v in new["mirror"].items():
        if v > tol["mirror"]:
            bad.append(f"mirror {k}: left and right halves of the centred cap differ by {v:.2e} (relative)")
    ideal = new["ideal"]
    if abs(ideal["static_deg"]) > 1e-6 or abs(ideal["slope"] - 1.0) > 1e-9:
        bad.append(f"ideal model reads static {ideal['static_deg']:+.3g} deg, slope {ideal['slope']:.6f}")
    return bad


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--update", action="store_true", help="rewrite reference.json from this code")
    p.add_argument("--reference", default=str(REFERENCE))
    a = p.parse_args(argv)
    new = compute()
    if a.update:
        old = json.loads(Path(a.reference).read_text()) if Path(a.reference).exists() else {}
        keep = {"study_flat": old["study_flat"]} if "study_flat" in old else {}
        Path(a.reference).write_text(json.dumps(dict(tolerance=TOLERANCE, **new, **keep), indent=1))
        print(f"wrote {a.reference}")
        return 0
    ref = json.loads(Path(a.reference).read_text())
    bad = check(new, ref, ref.get("tolerance", TOLERANCE))
    for m, f in new["fits"].items():
        print(f"{m:12s} static {f['static_deg']:+7.3f} deg  slope {f['slope']:.3f}  spread {f['spread'] * 1e3:.3f} mN/m")
    if bad:
        print(f"{len(bad)} figure(s) beyond tolerance:\n  " + "\n  ".join(bad))
        return 1
    print(f"all {sum(len(ref[k]) for k in ('flat', 'groove'))} F_Y figures and {len(ref['fits'])} fits within "
          f"tolerance; halves mirror; the ideal model reads back theta_eq")
    return 0


if __name__ == "__main__":
    sys.exit(main())
