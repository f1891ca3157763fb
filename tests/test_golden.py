"""Port conformance kit: golden data, comparator, and an independent loop-based "port" checked through it."""
import copy
import dataclasses
import inspect
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import refsph
from refsph import golden, pipeline, simulation
from refsph.cli import main
from refsph.golden import CASES, CASE_BY_NAME, compare, first_failure, format_report, load_manifest, write_golden
from refsph.scenes import builtin_scene
from refsph.simulation import Simulation
from refsph.stages import STAGE_BY_NAME, STEP

import loop_reference as loops

CONTACT_STAGES = ("boundary_particles", "triple_points", "dummy_typing")   # the loops compute them, flat or curved


def _active(case):
    sim = Simulation(case.scene, None if case.particles is None else case.particles(case.scene))
    return [s.name for s in golden.captured_stages(sim)]


ACTIVE = {c.name: _active(c) for c in CASES}
# the union of the cases' stage orders (each stage where it first appears)
STAGE_ORDER = []
for _order in ACTIVE.values():
    STAGE_ORDER += [s for s in _order if s not in STAGE_ORDER]
LOOP_CASES = [c.name for c in CASES if loops.covers(c.scene.to_dict())]
# the cases with contact-line stages: the loops compute them from the input state (flat floors and the groove)
LOOP_CONTACT_CASES = [c for c in LOOP_CASES if loops.computes_contact(CASE_BY_NAME[c].scene.to_dict())]
D7_ARRAYS = ("other_phase_fraction", "interface_distance")      # the curvature referred to the interface only


def _produces(case, stage, array):
    """Whether the case's method produces this stage array (D8's arrays only with numerics.interface_curvature)."""
    return not (stage == "curvature" and array in D7_ARRAYS
                and not CASE_BY_NAME[case].scene.numerics.interface_curvature)


PERTURB = [(c, s, a.name) for c in ACTIVE for s in ACTIVE[c] for a in STAGE_BY_NAME[s].arrays
           if a.name not in ("pair_i", "pair_j") and _produces(c, s, a.name)]


@pytest.fixture(scope="module")
def gold(tmp_path_factory):
    d = tmp_path_factory.mktemp("golden")
    write_golden(d)
    return d


@pytest.fixture(scope="module")
def loop_port(gold, tmp_path_factory):
    """The loop re-implementation run on every canonical case, written in the port layout."""
    d = tmp_path_factory.mktemp("loops")
    m = load_manifest(gold)
    for case, c in m["cases"].items():
        if case not in LOOP_CASES:
            continue
        loops.write_port(loops.run_step(*_loop_inputs(gold, case, c)), d, case)
    return d


def _loop_inputs(gdir, case, c):
    """The loops' inputs: the case's input state and its scene (nothing else is read from the golden data)."""
    return dict(np.load(Path(gdir) / case / "input.npz")), c["scene"]


def _copy(src, dst):
    shutil.copytree(src, dst)
    return Path(dst)


def _rewrite(path, **changes):
    d = dict(np.load(path))
    d.update(changes)
    np.savez(path, **d)


# ------------------------------------------------------------------------------------------------------------
def test_manifest_lists_stages_arrays_units_and_small_files(gold):
    m = load_manifest(gold)
    assert m["stage_order"] == STAGE_ORDER
    assert list(m["cases"]) == [c.name for c in CASES]
    for name, st in m["stages"].items():
        assert st["equation"]
        if name in m["stage_order"]:                          # every stage of a golden case names its functions
            assert st["functions"], name
        for a, spec in st["arrays"].items():
            assert spec["unit"] and spec["shape"].startswith("(") and spec["dtype"]
    for case, c in m["cases"].items():
        assert c["stages"] == ACTIVE[case]                   # every stage the solver runs is in the golden data
        assert c["method"] == CASE_BY_NAME[case].scene.method.describe().split("\n")
        assert 300 <= c["n_fluid"] + c["n_dummy"] <= 5000
        assert c["evaluations_in_step"] == 1                 # KDK: one force evaluation in the captured step
        pairs_per_particle = CASE_BY_NAME[case].scene.numerics.h_factor ** 2     # pair files grow as h^2
        for sname, f in c["files"].items():
            assert f["bytes"] < 400_000 * pairs_per_particle, (case, sname)
            stage = STAGE_BY_NAME[sname]
            assert set(f["arrays"]) <= set(stage.array_names)
            if sname == "curvature":
                assert set(f["arrays"]) == {a for a in stage.array_names if _produces(case, sname, a)}
            for a, meta in f["arrays"].items():
                spec = m["stages"][sname]["arrays"][a]
                rows = {"particle": c["n_fluid"] + c["n_dummy"], "fluid": c["n_fluid"], "dummy": c["n_dummy"],
                        "pair": None, "contact": c["n_contacts"], "scalar": None}[spec["kind"]]
                if rows is not None:
                    assert meta["shape"][0] == rows, (sname, a)
                if spec["kind"] == "pair" and sname in ("neighbours", "kernel", "pair_forces"):
                    assert meta["shape"][0] == c["n_pairs"]
    total = sum(p.stat().st_size for p in Path(gold).rglob("*") if p.is_file())
    # 750 kB per case at h = dx (pair arrays grow as h^2)
    assert total < sum(750_000 * CASE_BY_NAME[case].scene.numerics.h_factor ** 2 for case in m["cases"])
    for case in ("sessile-mid", "sessile-adami"):
        sess = m["cases"][case]
        assert sess["n_contacts"] == 2 and min(sess["contact_angle_circle_deg"]) > 75    # far from theta_eq = 60
    # one wall stage per walled case: the summation wall by default, the extrapolation with wall = adami
    assert m["cases"]["sessile-mid"]["scene"]["method"]["wall"]["kind"] == "summation"
    assert m["cases"]["sessile-adami"]["scene"]["method"]["wall"]["kind"] == "adami"
    walls = {case: [s for s in c["stages"] if s.startswith("wall_") and s != "wall_pairs"]
             for case, c in m["cases"].items()}
    assert walls == {"disk-periodic": [], "sessile-mid": ["wall_summation"], "sessile-adami": ["wall_extrapolation"],
                     "groove-mid": ["wall_summation"], "sessile-paper": ["wall_summation"],
                     "sessile-refsph": ["wall_summation"]}
    # the methods tell the cases apart: the paper preset has no D8 arrays
    assert "other_phase_fraction" not in m["cases"]["sessile-paper"]["files"]["curvature"]["arrays"]
    assert "other_phase_fraction" in m["cases"]["sessile-mid"]["files"]["curvature"]["arrays"]
    constants = {"wall_n0", "wall_static_number_density", "wall_B"}
    assert constants <= set(m["cases"]["sessile-mid"]["files"]["input"]["arrays"])
    assert not constants & set(m["cases"]["sessile-adami"]["files"]["input"]["arrays"])
    order = m["cases"]["sessile-adami"]["stages"]
    assert order.index("pressure") < order.index("wall_extrapolation") < order.index("pair_forces")


def test_summation_wall_runs_before_the_density_stage_it_feeds(gold):
    """The stage catalogue lists wall_summation.wall_number_density as an input of the density stage (the dummy
    volumes 1/n_w), so a case's stage order must run the summation wall before the density stage."""
    assert "wall_summation.wall_number_density" in STAGE_BY_NAME["density"].inputs
    for case, c in load_manifest(gold)["cases"].items():
        order = c["stages"]
        if "wall_summation" in order:
            assert order.index("kernel") < order.index("wall_summation") < order.index("density"), (case, order)


def test_perturbation_tests_cover_every_wall_stage_array():
    covered = {(s, a) for _, s, a in PERTURB}
    for stage in ("wall_summation", "wall_extrapolation", "density", "pair_forces"):
        for a in STAGE_BY_NAME[stage].arrays:
            if a.name not in ("pair_i", "pair_j"):
                assert (stage, a.name) in covered, (stage, a.name)


def _brute_number_density(targets, sources, h, exclude_self):
    """sum over sources of W(|t - s|) for each target (numpy, all pairs, kernel formula of D3, cutoff D4)."""
    d2 = ((targets[:, None, :] - sources[None, :, :]) ** 2).sum(-1) / h ** 2
    A = 1.0 / (np.pi * h * h * (1.0 - 50.5 * np.exp(-9.0)))
    W = np.where(d2 < 9.0 * (1 - 1e-9), A * (np.exp(-d2) - np.exp(-9.0) * (10.0 - d2)), 0.0)
    if exclude_self:
        np.fill_diagonal(W, 0.0)
    return W.sum(1)


def test_summation_wall_golden_follows_its_equations(gold):
    """The summation-wall data (D12) of sessile-mid against its definitions, from the golden files alone: n0_w is
    n_w of the scene's initial lattice, the static sum is over the other dummies, P_w the dummy Tait law, the
    dummy volumes 1/n_w, and dummies with no fluid neighbour sit exactly at n0_w and P_b."""
    case = CASE_BY_NAME["sessile-mid"]
    sc = case.scene
    g = Path(gold) / case.name
    inp, ws = np.load(g / "input.npz"), np.load(g / "wall_summation.npz")
    nf = len(inp["mass"])
    xw = inp["positions"][nf:]
    x0, _, _ = refsph.scenes.build(sc)
    static = _brute_number_density(xw, xw, sc.h, exclude_self=True)
    assert np.allclose(inp["wall_static_number_density"], static, rtol=1e-13, atol=0)
    w_self = 1.0 / (np.pi * sc.h ** 2 * (1.0 - 50.5 * np.exp(-9.0))) * (1.0 - 10.0 * np.exp(-9.0))
    n0 = static + w_self + _brute_number_density(xw, x0, sc.h, exclude_self=False)      # the t = 0 lattice
    assert np.allclose(inp["wall_n0"], n0, rtol=1e-13, atol=0)
    assert float(inp["wall_B"]) == pytest.approx(sc.rho_g * sc.c_gas ** 2 / sc.numerics.gamma_g, rel=1e-14)
    n_w = ws["wall_number_density"]
    x1 = np.load(g / "integrator_drift.npz")["x_new"]                                    # x^{n+1}
    assert np.allclose(n_w, static + w_self + _brute_number_density(xw, x1, sc.h, exclude_self=False),
                       rtol=1e-13, atol=0)
    assert not np.allclose(n_w, n0, rtol=1e-6, atol=0)                                    # the fluid has moved
    P = float(inp["wall_B"]) * ((n_w / inp["wall_n0"]) ** sc.numerics.gamma_g - 1.0) + sc.p_b
    assert np.allclose(ws["pressure"], P, rtol=1e-14, atol=1e-12 * sc.p_b)
    assert np.array_equal(np.load(g / "density.npz")["volume"][nf:], 1.0 / n_w)
    kp = np.load(g / "kernel.npz")
    lonely = np.ones(len(xw), bool)
    lonely[kp["pair_j"][kp["pair_j"] >= nf] - nf] = False
    assert 50 < lonely.sum() < len(xw) - 50                      # deep and corner dummies, and wetted ones
    assert np.array_equal(n_w[lonely], inp["wall_n0"][lonely]) and np.all(ws["pressure"][lonely] == sc.p_b)
    assert np.ptp(ws["pressure"][~lonely]) > 1.0                 # the wetted dummies do respond (Pa)
    nog = np.all(ws["ghost_liquid"] == 0, axis=1) & np.all(ws["ghost_gas"] == 0, axis=1)
    assert np.all(nog[lonely]) and not np.all(nog)


def test_pairs_canonical_original_ids_and_consistent_with_positions(gold):
    """Pairs sorted by (i, j), i < j, original ids: r_ij recomputed from the golden positions (by id) matches."""
    for case in CASE_BY_NAME:
        nb = np.load(Path(gold) / case / "neighbours.npz")
        i, j = nb["pair_i"], nb["pair_j"]
        assert np.all(i < j)
        key = i * 10 ** 6 + j
        assert np.all(np.diff(key) > 0)
        drift = np.load(Path(gold) / case / "integrator_drift.npz")
        x = np.concatenate([drift["x_new"], np.load(Path(gold) / case / "input.npz")["positions"][len(drift["x_new"]):]])
        r = x[i] - x[j]
        sc = load_manifest(gold)["cases"][case]["scene"]
        if sc["boundary"] == "periodic":
            L = np.array([sc["box_x"], sc["box_y"]])
            r -= L * np.round(r / L)
        assert np.allclose(r[:, 0], nb["rx"], rtol=0, atol=1e-15) and np.allclose(r[:, 1], nb["ry"], rtol=0, atol=1e-15)
        q2 = nb["r2"] / (sc["method"]["numerics"]["h_factor"] * sc["box_x"] / sc["nx"]) ** 2
        assert q2.max() < 9.0


def test_golden_regenerates_bit_identically(gold, tmp_path):
    write_golden(tmp_path)
    m1, m2 = load_manifest(gold), load_manifest(tmp_path)
    for m in (m1, m2):
        for c in m["cases"].values():
            c.pop("tolerance_file_bytes")
            for f in c["files"].values():
                f.pop("bytes")
    assert m1 == m2                                           # includes every array's sha256
    files = sorted(p.relative_to(gold) for p in Path(gold).rglob("*.npz"))
    assert files == sorted(p.relative_to(tmp_path) for p in Path(tmp_path).rglob("*.npz"))
    for f in files:
        a, b = np.load(Path(gold) / f), np.load(tmp_path / f)
        assert sorted(a.files) == sorted(b.files)
        for k in a.files:
            assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), (f, k)


def test_capture_is_an_observer():
    """A run with a captured step is bit-identical to a plain run (the kit reads the solver, does not steer it)."""
    case = CASE_BY_NAME["sessile-mid"]
    case = dataclasses.replace(case, steps=30)
    a = golden.case_simulation(case)
    golden.capture_step(a)
    for _ in range(3):
        a.step()
    b = golden.case_simulation(dataclasses.replace(case, steps=34))
    oa, ob = np.argsort(a.fluid_props["ids"]), np.argsort(b.fluid_props["ids"])
    assert np.array_equal(a.x[oa], b.x[ob]) and np.array_equal(a.u[oa], b.u[ob])


def _called_names(source: str, skip_def: str | None = None) -> set[str]:
    """Names called in `source` (`f(...)` and `obj.f(...)`), parsed with ast, outside a definition named
    `skip_def` (a method's own body does not count as a call of it)."""
    import ast
    import textwrap
    tree = ast.parse(textwrap.dedent(source))
    out = set()

    def visit(node):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == skip_def:
            return
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name):
                out.add(f.id)
            elif isinstance(f, ast.Attribute):
                out.add(f.attr)
        for child in ast.iter_child_nodes(node):
            visit(child)
    visit(tree)
    return out


def test_stage_functions_exist_and_are_the_solvers():
    """Every function the stage table names exists, and the solver (or another function of the same stage)
    calls it: the kit documents the solver's own functions, not a second implementation.  A call is an ast
    Call node naming the function (a substring of the source would also match longer names, field names and
    the method's own definition)."""
    src = inspect.getsource(simulation) + inspect.getsource(pipeline)
    for st in STEP:
        for fn in st.functions:
            parts = fn.split(".")
            if parts[0] == "Simulation":
                obj = getattr(Simulation, parts[1])
            else:
                mod = __import__("refsph." + ".".join(parts[:-1]), fromlist=[parts[-1]])
                obj = getattr(mod, parts[-1])
            assert callable(obj) or inspect.isclass(obj), fn
            called = _called_names(src, skip_def=parts[-1])
            for f in st.functions:
                if f != fn:
                    called |= _called_names(inspect.getsource(_resolve(f)))
            assert parts[-1] in called, f"{st.name}: {fn} is not called by the solver"


def test_called_names_sees_calls_not_substrings():
    src = "def wall_pressure_by_phase(x):\n    return x.wall_pressure\n\ndef g():\n    return h(1) + o.k(2)\n"
    assert _called_names(src) == {"h", "k"}
    assert "g" not in _called_names("def g():\n    return g()\n", skip_def="g")


def _resolve(fn):
    parts = fn.split(".")
    if parts[0] == "Simulation":
        return getattr(Simulation, parts[1])
    return getattr(__import__("refsph." + ".".join(parts[:-1]), fromlist=[parts[-1]]), parts[-1])


# ------------------------------------------------------------------------------------------------------------
def test_compare_reference_against_itself_passes(gold, capsys):
    res = compare(gold, gold)
    assert len(res) == sum(len(v) for v in ACTIVE.values()) and all(r.ok for r in res)
    assert all(r.max_abs == 0 for r in res)
    assert main(["compare", str(gold), str(gold)]) == 0
    assert "PASS" in capsys.readouterr().out


@pytest.mark.parametrize("case, stage, array", PERTURB)
def test_compare_names_the_perturbed_stage(gold, tmp_path, case, stage, array):
    m = load_manifest(gold)
    c = m["cases"][case]
    meta = c["files"][stage]["arrays"][array]      # KeyError: a stage array the golden data lacks
    port = tmp_path / "port"
    (port / case).mkdir(parents=True)
    for f in (Path(gold) / case).iterdir():        # the golden files as the port's, one of them perturbed
        (port / case / f.name).symlink_to(f)
    path = port / c["files"][stage]["file"]
    d = dict(np.load(path))
    path.unlink()
    v = d[array].copy()
    flat = v.reshape(-1)
    if v.dtype == bool:
        flat[0] = ~flat[0]
    elif v.dtype.kind in "iu":
        flat[0] = flat[0] + 1 if flat[0] != 1 else 0
    else:
        k = int(np.argmax(np.abs(flat)))
        atol = meta["atol"]
        if isinstance(atol, str):
            with np.load(Path(gold) / c["tolerance_file"]) as tz:
                rows = tz[f"{stage}.{array}"]
            atol = np.repeat(rows, v.shape[1])[k] if v.ndim == 2 else rows[k]
        tol = atol + meta["rtol"] * abs(flat[k])
        assert tol > 0
        flat[k] += 10 * tol
    d[array] = v
    np.savez(path, **d)
    res = compare(gold, port, cases=[case])
    f = first_failure(res, case)
    assert f is not None and f.stage == stage and f.worst_array == array, format_report(res)
    assert [r.stage for r in res if not r.ok] == [stage]


def test_compare_tolerance_boundary(gold, tmp_path):
    """Half the tolerance passes, twice fails, on a per-array (pressure) and a per-row (acceleration) tolerance."""
    m = load_manifest(gold)
    c = m["cases"]["sessile-mid"]
    with np.load(Path(gold) / c["tolerance_file"]) as tz:
        row = tz["acceleration.acceleration"]
    for factor, ok in ((0.5, True), (2.0, False)):
        port = _copy(gold, tmp_path / f"p{factor}")
        p = dict(np.load(port / "sessile-mid/pressure.npz"))["pressure"]
        meta = c["files"]["pressure"]["arrays"]["pressure"]
        p[7] += factor * (meta["atol"] + meta["rtol"] * abs(p[7]))
        _rewrite(port / "sessile-mid/pressure.npz", pressure=p)
        a = dict(np.load(port / "sessile-mid/acceleration.npz"))["acceleration"]
        a[11, 1] += factor * (row[11] + 1e-10 * abs(a[11, 1]))
        _rewrite(port / "sessile-mid/acceleration.npz", acceleration=a)
        res = {r.stage: r for r in compare(gold, port, cases=["sessile-mid"])}
        assert res["pressure"].ok is ok and res["acceleration"].ok is ok


def test_compare_pairs_in_any_order_but_complete(gold, tmp_path):
    case = "disk-periodic"
    rng = np.random.default_rng(0)
    port = _copy(gold, tmp_path / "shuffled")
    for stage in ("neighbours", "kernel", "pair_forces"):
        path = port / case / f"{stage}.npz"
        d = dict(np.load(path))
        P = len(d["pair_i"])
        perm = rng.permutation(P)
        swap = rng.random(P) < 0.5
        odd = [a.name for a in STAGE_BY_NAME[stage].arrays if a.parity == "odd"]
        for k in list(d):
            if len(d[k]) == P:
                d[k] = d[k][perm]
        i, j = d["pair_i"].copy(), d["pair_j"].copy()
        d["pair_i"], d["pair_j"] = np.where(swap, j, i), np.where(swap, i, j)
        for k in odd:
            d[k] = np.where(swap, -d[k], d[k])
        np.savez(path, **d)
    assert all(r.ok for r in compare(gold, port, cases=[case]))
    # swapped (j, i) rows without flipping r_ij: neighbours fails on rx
    d = dict(np.load(port / case / "neighbours.npz"))
    flip = d["pair_i"] > d["pair_j"]
    d["rx"] = np.where(flip, -d["rx"], d["rx"])
    np.savez(port / case / "neighbours.npz", **d)
    f = first_failure(compare(gold, port, cases=[case]))
    assert f.stage == "neighbours" and f.worst_array in ("rx",)
    # a missing pair, an extra pair, a duplicated pair
    for what in ("missing", "extra", "duplicated"):
        q = _copy(gold, tmp_path / what)
        d = dict(np.load(q / case / "kernel.npz"))
        if what == "missing":
            d = {k: v[1:] for k, v in d.items()}
        elif what == "extra":
            d = {k: np.concatenate([v, v[:1]]) for k, v in d.items()}
            d["pair_j"][-1] = d["pair_i"][-1] + 450       # a pair farther apart than 3h
        else:
            d = {k: np.concatenate([v, v[:1]]) for k, v in d.items()}
        np.savez(q / case / "kernel.npz", **d)
        f = first_failure(compare(gold, q, cases=[case]))
        assert f.stage == "kernel" and what in f.message, f.message


def test_compare_clear_errors_for_missing_files_arrays_shapes(gold, tmp_path, capsys):
    case = "sessile-mid"
    port = _copy(gold, tmp_path / "p")
    (port / case / "curvature.npz").unlink()
    d = dict(np.load(port / case / "density.npz"))
    d.pop("volume")
    np.savez(port / case / "density.npz", **d)
    _rewrite(port / case / "pressure.npz", pressure=np.zeros(5))
    res = compare(gold, port, cases=[case])
    bad = {r.stage: r.message for r in res if not r.ok}
    assert set(bad) == {"density", "pressure", "curvature"}
    assert "missing array(s) volume" in bad["density"]
    assert "shape (5,)" in bad["pressure"]
    assert "missing file" in bad["curvature"]
    assert first_failure(res).stage == "density"              # step order
    assert main(["compare", str(gold), str(port)]) == 1
    out = capsys.readouterr().out
    assert "first failing stage (in step order): density" in out
    # restricting to the stages a port has
    assert main(["compare", str(gold), str(port), "--stages", "kernel,neighbours"]) == 0
    # unusable directories and names: one-line error, exit 2
    (tmp_path / "afile").write_text("")
    for args, text in ((["golden", str(tmp_path / "afile" / "sub")], "cannot write golden data"),
                       (["compare", str(tmp_path / "none"), str(port)], "no manifest.json"),
                       (["compare", str(gold), str(tmp_path / "none")], "does not exist"),
                       (["compare", str(gold), str(port), "--stages", "nosuch"], "unknown"),
                       (["compare", str(gold), str(port), "--case", "nosuch"], "not in the golden manifest"),
                       (["golden", str(tmp_path / "g"), "--case", "nosuch"], "unknown case")):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert text in err and err.count("\n") == 1


# ------------------------------------------------------------------------------------------------------------
def test_loop_reimplementation_passes_compare(gold, loop_port, capsys):
    """The plain-loop port (tests/loop_reference.py with tests/loop_contact.py, not importing refsph) reproduces
    every stage of every golden case within tolerance, the contact-line stages included (boundary particles,
    triple points, dummy typing, Eq. 21 and the measured-angle force), on the flat floors and on the groove's
    curved floor (Eq. 28): nothing but input.npz and the scene is read from the golden data."""
    m = load_manifest(gold)
    assert set(LOOP_CASES) == set(m["cases"]) == {"disk-periodic", "sessile-mid", "sessile-adami", "groove-mid",
                                                  "sessile-paper", "sessile-refsph"}
    assert set(LOOP_CONTACT_CASES) == {c for c in LOOP_CASES if "triple_points" in ACTIVE[c]} \
        == {"sessile-mid", "sessile-adami", "groove-mid", "sessile-paper", "sessile-refsph"}
    res = compare(gold, loop_port, stages=STAGE_ORDER, cases=LOOP_CASES)
    print(format_report(res, m))
    assert len(res) == sum(len(ACTIVE[c]) for c in LOOP_CASES)      # every stage of every case compared
    for c in LOOP_CONTACT_CASES:      # the contact-line stages were compared, not skipped
        assert set(CONTACT_STAGES) | {"adjusting_force"} <= {r.stage for r in res if r.case == c}
    assert all(r.ok for r in res), format_report(res, m)
    for r in res:
        assert r.tol_ratio < 0.05, (r.case, r.stage, r.tol_ratio)    # a margin of at least 20 to the tolerance
    # the loops are a genuinely different summation: not bit-identical everywhere
    assert any(r.max_abs > 0 for r in res if r.stage in ("density", "colour_gradient", "curvature", "pair_forces"))
    # the groove's contact points lie on the curve, off the flat floor y = 0, with tilted tangents
    tp = np.load(Path(gold) / "groove-mid" / "triple_points.npz")
    assert len(tp["side"]) == 2 and np.all(tp["p_wall"][:, 1] > 0.1 * CASE_BY_NAME["groove-mid"].scene.dx)
    assert np.all(np.abs(tp["tangent"][:, 1]) > 0.1)


def test_loop_port_with_the_wrong_wall_model_fails_at_the_wall(gold, tmp_path):
    """A port that still uses the Adami wall on the summation-wall case is caught: the wall stage is missing and
    the dummy volumes of the density stage (1/lattice sum instead of 1/n_w) are out of tolerance."""
    case = "sessile-mid"
    inp, sc = _loop_inputs(gold, case, load_manifest(gold)["cases"][case])
    loops.write_port(loops.run_step(inp, dict(loops.flat_scene(sc), wall_pressure="adami")), tmp_path, case)
    res = compare(gold, tmp_path, cases=[case])
    bad = {r.stage: r for r in res if not r.ok}
    assert first_failure(res).stage == "wall_summation" and "missing file" in bad["wall_summation"].message
    assert bad["density"].worst_array == "volume" and bad["density"].worst.startswith("dummy")
    assert "pair_forces" in bad and "pressure" not in bad


@pytest.mark.parametrize("case, change, stage, array", [
    ("sessile-paper", dict(theta_eq_deg=70.0), "dummy_typing", "wall_colour"),
    ("sessile-refsph", dict(theta_eq_deg=60.5), "adjusting_force", "f_adjust"),
    ("sessile-paper", dict(adjust_radius=3.1), "adjusting_force", "adjust_count"),
    ("groove-mid", dict(theta_eq_deg=70.0), "dummy_typing", "wall_colour"),
])
def test_loop_port_with_a_wrong_contact_line_fails_at_the_contact_line(gold, tmp_path, case, change, stage, array):
    """The contact-line part of the loop port is checked, not copied: the angle of the desired line off by 10 deg
    mis-types dummies (Eq. 27); off by 0.5 deg it types the same dummies, but the measured-angle force
    sigma (cos theta_eq - cos theta) moves (D20); Eq. 21's region r_v = 3.1 h instead of 3 h takes other
    particles; on the groove's curved floor the 10 deg mis-types dummies against the local tangent.  Every stage
    before the named one passes."""
    inp, sc = _loop_inputs(gold, case, load_manifest(gold)["cases"][case])
    loops.write_port(loops.run_step(inp, dict(loops.flat_scene(sc), **change)), tmp_path, case)
    res = compare(gold, tmp_path, cases=[case])
    f = first_failure(res)
    assert f is not None and (f.stage, f.worst_array) == (stage, array), format_report(res)
    before = res[:[r.stage for r in res].index(stage)]
    assert all(r.ok for r in before) and {"boundary_particles", "triple_points"} <= {r.stage for r in before}


def test_loop_port_with_a_wrong_groove_fails_at_the_triple_points(gold, tmp_path):
    """The curved floor of the loop port is checked, not copied: a groove amplitude off by 1/300 (b = 0.301 mm
    instead of 0.3 mm) puts its dummy layers 1.5e-8 m off the input's dummies, which the port refuses; matching
    them loosely instead (strict=False), compare fails first at the triple points (p' and tau_w on the wrong
    curve), every earlier stage passing.  The wavelength off by 0.3% likewise."""
    case = "groove-mid"
    inp, sc = _loop_inputs(gold, case, load_manifest(gold)["cases"][case])
    for change in (dict(groove_amplitude=0.301e-3), dict(groove_wavelength=3.64e-3)):
        wrong = dict(loops.flat_scene(sc), **change)
        with pytest.raises(ValueError, match="not a rebuilt curve dummy"):
            loops.run_step(inp, wrong)
        loops.write_port(loops.run_step(inp, wrong, strict=False), tmp_path / str(change), case)
        res = compare(gold, tmp_path / str(change), cases=[case])
        f = first_failure(res)
        assert f is not None and f.stage == "triple_points" and f.worst_array in ("p_wall", "tangent", "normal"), \
            format_report(res)
        before = res[:[r.stage for r in res].index("triple_points")]
        assert [r.stage for r in before] == ["wall_pairs", "boundary_particles"] and all(r.ok for r in before)


def test_loop_paper_curvature_variant(tmp_path):
    """Eq. 13 as printed (numerics.curvature = 'printed', no D8 correction): a case is one GoldenCase entry."""
    base = CASE_BY_NAME["disk-periodic"]
    case = dataclasses.replace(base, name="disk-paper-eq13",
                               scene=base.scene.override({"numerics.curvature": "printed",
                                                          "numerics.interface_curvature": False}))
    g = tmp_path / "g"
    write_golden(g, cases=[case])
    c = load_manifest(g)["cases"][case.name]
    assert "other_phase_fraction" not in c["files"]["curvature"]["arrays"]
    loops.write_port(loops.run_step(*_loop_inputs(g, case.name, c)), tmp_path / "p", case.name)
    res = compare(g, tmp_path / "p")
    assert all(r.ok for r in res), format_report(res)
    # and the kit tells the schemes apart: the loops' D9 curvature against Eq. 13 golden data fails there first
    inp, sc = _loop_inputs(g, case.name, c)
    loops.write_port(loops.run_step(inp, dict(loops.flat_scene(sc), curvature_scheme="renormalised")),
                     tmp_path / "q", case.name)
    f = first_failure(compare(g, tmp_path / "q"))
    assert f is not None and f.stage == "curvature"


# ------------------------------------------------------------------------------------------------------------
def test_golden_cli_writes_manifest(tmp_path, capsys):
    assert main(["golden", str(tmp_path / "g"), "--case", "disk-periodic"]) == 0
    out = capsys.readouterr().out
    assert "disk-periodic: 900 fluid" in out and "13 stages" in out
    m = json.loads((tmp_path / "g" / "manifest.json").read_text())
    assert list(m["cases"]) == ["disk-periodic"]


def test_contact_stage_reads_interface_flags_in_the_current_order():
    """After a neighbour rebuild the step re-sorts the particles; the contact-line stage must then see the
    interface flags of the new order (it used to read the previous evaluation's, in the old order).  The step
    re-sorts when a rebuild is pending or predicted for this step (`_rebuild_due_this_step`)."""
    sc = builtin_scene("sessile").replace(nx=40, box_x=5e-3, box_y=2.5e-3).override(
        {"numerics.h_factor": 1.0, "wall.layers": 3, "contact": "virtual-interface", "contact.adjust": "eq21", "numerics.skin": 0.05,
         "contact.update_every": 1})
    sim = Simulation(sc)
    checked = 0
    for _ in range(80):
        if (sim.resort_pending or sim._rebuild_due_this_step()) and sim.step_count > 0:
            ref = copy.deepcopy(sim)
            ref.sort_and_rebuild()
            expected = ref.evaluate(ref.x, ref.u).has_normal[:sim.nf]
            stale = sim.last_eval.has_normal[:sim.nf]
            sim.step()
            assert np.array_equal(sim.outputs()["boundary_particles"]["is_interface"], expected)
            checked += int(not np.array_equal(stale, expected))
        else:
            sim.step()
    assert checked >= 1          # the old order really differed at least once


def test_porting_md_documents_every_stage_and_array():
    text = (Path(refsph.__file__).parent.parent / "docs" / "porting.md").read_text()
    for st in (STAGE_BY_NAME["input"],) + STEP:
        assert f"`{st.name}`" in text, st.name
        for a in st.arrays:
            assert f"`{a.name}`" in text, (st.name, a.name)
    for word in ("out of the particle's own phase", "kappa = +div n", "-sigma kappa_i |gradC_i| n_i",
                 "from the liquid to the gas", "refsph compare golden/ port/"):
        assert word in text, word
