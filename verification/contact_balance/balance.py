"""The contact-angle force balance: judge a contact model in seconds, without time stepping (README.md).

For each frozen cap (lattice-sampled or relaxed, flat floor or groove, theta_act = theta_eq + dtheta, sub-dx
shifts) and each model, one force evaluation gives the Young residual F_Y of each half of the liquid
(measure.py); per (states, floor, resolution, h, theta_eq, model) a straight-line fit of F_Y against the ideal
sigma (cos theta_eq - cos theta_act) gives the static angle (its zero), the stiffness (its slope, ideal 1) and
the pinning (the spread over shifts and sides, N/m and degrees' worth at the ideal slope).

    python -m verification.contact_balance.balance                       # the lattice table (all rows)
    python -m verification.contact_balance.balance --states relaxed --res 100 --h 1.5
    python -m verification.contact_balance.balance --res 50 --thetas 60,120 --shifts 4 --models eq21_p,wall_normal

Writes the records (one row per state, model and side) to --records (CSV) and the fitted table to --out
(JSON); prints the table as markdown.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from verification.contact_balance.measure import cap_balance, sigma_eff_curve  # noqa: E402
from verification.contact_balance.models import MODELS  # noqa: E402
from verification.contact_balance.states import cap_scene, h_factor, make_cap  # noqa: E402

HERE = Path(__file__).resolve().parent
SIGMA = 0.072
DEFAULT_MODELS = ("none", "eq21_pwall", "eq21_p", "vi_only", "wall_normal", "cvi", "cvi_eq21")
CACHE = ROOT / "logs" / "contact_balance" / "cache"


def get_cap(scene, floor, theta_act, shift, states, cache=CACHE, iterations=300):
    """A lattice cap, or its relaxed version (relax.relaxed_cap), cached as npz under `cache`."""
    cap = make_cap(scene, floor, theta_act, shift)
    if states == "lattice":
        return cap
    from dataclasses import replace
    from verification.contact_balance.relax import relaxed_cap
    key = f"{floor}_{scene.nx}_{h_factor(scene):g}_{theta_act:.4f}_{shift:.5f}_{iterations}.npz"
    path = Path(cache) / key
    if path.exists():
        x = np.load(path)["positions"]
        if x.shape == cap.positions.shape:
            return replace(cap, positions=x)
    rc = relaxed_cap(scene, cap, iterations)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(tmp, positions=rc.positions)
    os.replace(tmp, path)
    return rc


def run_state(args):
    """All models on one state: list of record dicts."""
    (states, floor, nx, hf, the, d, shift, models, seff, cache) = args
    sc = cap_scene(nx, hf, kind="groove" if floor == "groove" else "sessile", theta_eq_deg=the)
    cap = get_cap(sc, floor, the + d, shift, states, cache)
    s_eff = float(np.interp(cap.radius, seff[0], seff[1]))
    rows = []
    for m in models:
        t0 = time.time()
        try:
            r = cap_balance(m, sc, cap, s_eff)
        except Exception as e:                  # a model that fails on a state is recorded, not fatal
            rows.append(dict(states=states, floor=floor, nx=nx, h=hf, theta_eq=the, dtheta=d, shift=shift,
                             model=m, side=0, error=repr(e)[:200]))
            continue
        for side in (1, -1):
            q = r[side]
            rows.append(dict(states=states, floor=floor, nx=nx, h=hf, theta_eq=the, dtheta=d, shift=shift, model=m,
                             side=side, theta_act=cap.theta_act, radius=cap.radius, sigma_eff=s_eff, F=q["F"],
                             pair=q["pair"], F_Y=q["analytic"], ideal=q["ideal"], seconds=time.time() - t0,
                             contacts=" ".join(f"{v:.3f}" for v in r["contacts_dx"])))
    return rows


def fit_rows(rows, theta_eq, sigma=SIGMA):
    """Fit F_Y = a + b sigma X, X = cos theta_eq - cos theta_act, over the rows of one (model, case): static angle
    (deg, minus theta_eq), slope b (ideal 1), pooled spread over shifts and sides (N/m and deg at the ideal
    slope sigma sin theta_eq), and the mean F_Y at dtheta = 0."""
    X = np.array([math.cos(math.radians(theta_eq)) - math.cos(math.radians(r["theta_act"])) for r in rows])
    Y = np.array([r["F_Y"] for r in rows])
    A = np.stack([np.ones_like(X), sigma * X], 1)
    (a, b), *_ = np.linalg.lstsq(A, Y, rcond=None)
    c = math.cos(math.radians(theta_eq)) + a / (b * sigma) if b != 0 else float("nan")
    static = math.degrees(math.acos(c)) - theta_eq if abs(c) <= 1 else float("nan")
    groups = {}
    for r in rows:
        groups.setdefault(r["dtheta"], []).append(r["F_Y"])
    var = [np.var(v) for v in groups.values() if len(v) > 1]
    spread = float(math.sqrt(np.mean(var))) if var else float("nan")
    rng = float(np.mean([np.ptp(v) for v in groups.values()])) if groups else float("nan")
    stiff = sigma * math.sin(math.radians(theta_eq))
    at0 = [r["F_Y"] for r in rows if r["dtheta"] == 0]
    return dict(static_deg=static, slope=float(b), spread=spread, spread_deg=math.degrees(spread / stiff),
                range=rng, range_deg=math.degrees(rng / stiff), F_Y0=float(np.mean(at0)) if at0 else float("nan"),
                n=len(rows))


def summarise(records):
    cases = {}
    for r in records:
        if "error" in r:
            continue
        key = (r["states"], r["floor"], r["nx"], r["h"], r["theta_eq"], r["model"])
        cases.setdefault(key, []).append(r)
    out = []
    for key, rows in sorted(cases.items()):
        f = fit_rows(rows, key[4])
        out.append(dict(states=key[0], floor=key[1], nx=key[2], h=key[3], theta_eq=key[4], model=key[5], **f))
    return out


def markdown(table, models=None):
    lines = ["| states | floor | res | h/dx | theta_eq | model | static - theta_eq (deg) | slope / ideal | "
             "spread (1e-3 N/m) | spread (deg) | F_Y(theta_eq) (1e-3 N/m) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in table:
        if models and t["model"] not in models:
            continue
        lines.append(f"| {t['states']} | {t['floor']} | {t['nx']}x{t['nx'] // 2} | {t['h']:g} | {t['theta_eq']:g} | "
                     f"{t['model']} | {t['static_deg']:+.2f} | {t['slope']:.2f} | {t['spread'] * 1e3:.2f} | "
                     f"{t['spread_deg']:.2f} | {t['F_Y0'] * 1e3:+.2f} |")
    return "\n".join(lines)


def read_records(paths):
    """The union of record CSVs, later files replacing earlier rows of the same state, model and side."""
    key = ("states", "floor", "nx", "h", "theta_eq", "dtheta", "shift", "model", "side")
    rows = {}
    for p in paths:
        with open(p) as f:
            for r in csv.DictReader(f):
                if r.get("error"):
                    continue
                for k in ("nx", "side"):
                    r[k] = int(float(r[k]))
                for k in ("h", "theta_eq", "dtheta", "shift", "theta_act", "radius", "sigma_eff", "F", "pair", "F_Y",
                          "ideal", "seconds"):
                    if r.get(k) not in (None, ""):
                        r[k] = float(r[k])
                rows[tuple(r[k] for k in key)] = r
    return list(rows.values())


def refit(paths, out, models=None):
    records = read_records(paths)
    if models:
        records = [r for r in records if r["model"] in models]
    table = summarise(records)
    if out:
        Path(out).write_text(json.dumps(dict(command=" ".join(sys.argv), records=paths, table=table), indent=1))
    print(markdown(table))
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--states", default="lattice", choices=("lattice", "relaxed"))
    p.add_argument("--floors", default="flat,groove")
    p.add_argument("--res", default="50,100,200", help="nx values (50: 50x25 = dx 2e-4 m)")
    p.add_argument("--h", default="1.0,1.5", help="h/dx values (5 wall layers at 1.5)")
    p.add_argument("--thetas", default="30,60,90,120,150")
    p.add_argument("--dthetas", default="-6,-3,0,3,6")
    p.add_argument("--shifts", type=int, default=8, help="sub-dx shifts k/N dx, k = 0..N-1")
    p.add_argument("--shifts-200", type=int, default=4, help="shifts at nx = 200 (cost)")
    p.add_argument("--dthetas-200", default="-6,0,6", help="dtheta values at nx = 200 (cost)")
    p.add_argument("--models", default=",".join(DEFAULT_MODELS))
    p.add_argument("--model", action="append", default=[], metavar="NAME=FIELD=VALUE[,FIELD=VALUE...]",
                   help="a model of your own, measured besides --models (repeatable): its name and scene overrides, "
                        "e.g. wn_10_20=contact=wall-normal,contact.inner=1.0,contact.outer=2.0")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--cache", default=str(CACHE), help="folder of the relaxed caps (npz, made when missing)")
    p.add_argument("--sigma-cache", default=None, help="sigma_eff JSON cache (default logs/contact_balance/"
                   "sigma_eff.json; made when missing)")
    p.add_argument("--records", default=None, help="CSV of every record (default logs/contact_balance/...)")
    p.add_argument("--out", default=None, help="fitted table JSON (default: table_<states>.json here)")
    p.add_argument("--from-records", default=None, help="comma-separated record CSVs: re-fit their union (a later "
                   "file's rows replace an earlier one's for the same state, model and side) instead of computing")
    a = p.parse_args(argv)
    if a.from_records:
        return refit(a.from_records.split(","), a.out, a.models.split(",") if a.models else None)
    models = [m for m in a.models.split(",") if m]
    for spec in a.model:
        name, sep, overrides = spec.partition("=")
        if not name or not sep or "=" not in overrides:
            p.error(f"--model {spec!r}: expected NAME=FIELD=VALUE[,FIELD=VALUE...]")
        MODELS[name] = [o for o in overrides.split(",") if o]
        if name not in models:
            models.append(name)
    missing = [m for m in models if m not in MODELS]
    if missing:
        print(f"models not available (skipped): {missing}", file=sys.stderr)
        models = [m for m in models if m in MODELS]
    floors = a.floors.split(",")
    res = [int(v) for v in a.res.split(",")]
    hs = [float(v) for v in a.h.split(",")]
    thetas = [float(v) for v in a.thetas.split(",")]
    dths = [float(v) for v in a.dthetas.split(",")]
    dths200 = [float(v) for v in a.dthetas_200.split(",")]
    t0 = time.time()
    seffs = {}
    for nx in res:
        for hf in hs:
            seffs[(nx, hf)] = sigma_eff_curve(cap_scene(nx, hf), a.states, cache=a.sigma_cache)
            print(f"sigma_eff/sigma at {nx}x{nx // 2}, h = {hf:g} dx ({a.states}): "
                  + ", ".join(f"R {r * 1e3:.2f} mm {s / SIGMA:.4f}" for r, s in zip(*seffs[(nx, hf)])), flush=True)
    jobs = []
    for floor in floors:
        for nx in res:
            ns = a.shifts_200 if nx >= 200 else a.shifts
            for hf in hs:
                for the in thetas:
                    for d in (dths200 if nx >= 200 else dths):
                        for k in range(ns):
                            jobs.append((a.states, floor, nx, hf, the, d, k / ns, models, seffs[(nx, hf)], a.cache))
    records = []
    if a.jobs > 1:
        from multiprocessing import Pool
        with Pool(a.jobs) as pool:
            for k, rows in enumerate(pool.imap(run_state, jobs, chunksize=1)):
                records += rows
                if k % 20 == 0:
                    print(f"  {k + 1}/{len(jobs)} states, {time.time() - t0:.0f} s", flush=True)
    else:
        for k, job in enumerate(jobs):
            records += run_state(job)
            if k % 20 == 0:
                print(f"  {k + 1}/{len(jobs)} states, {time.time() - t0:.0f} s", flush=True)
    rec_path = Path(a.records) if a.records else ROOT / "logs" / "contact_balance" / f"records_{a.states}.csv"
    rec_path.parent.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in records for k in r})
    with open(rec_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(records)
    table = summarise(records)
    out = Path(a.out) if a.out else HERE / f"table_{a.states}.json"
    out.write_text(json.dumps(dict(command=" ".join(sys.argv), sigma_eff={f"{k[0]}x{k[0] // 2}_h{k[1]:g}":
                                   dict(R=v[0], sigma_eff=v[1]) for k, v in seffs.items()},
                                   table=table), indent=1))
    print(markdown(table))
    errs = [r for r in records if "error" in r]
    if errs:
        print(f"{len(errs)} model evaluations failed, e.g. {errs[0]}", file=sys.stderr)
    print(f"{len(jobs)} states, {len(records)} records in {time.time() - t0:.0f} s; records {rec_path}, table {out}")


if __name__ == "__main__":
    main()
