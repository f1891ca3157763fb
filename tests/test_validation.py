"""The validation tree (verification/<case>/): every case's compare passes on its committed reference, fails on a
perturbed or incomplete result and on one case's own run output moved beyond the tolerance; RESULTS.md is the
generated one and stays small."""
import copy
import importlib
import json
import re
from pathlib import Path

import pytest

from verification import reference, results

ROOT = Path(__file__).resolve().parents[1]
VER = ROOT / "verification"
CASES = results.CASES


def compare(case):
    return importlib.import_module(f"verification.{case}.compare")


def judged(ref):
    """(row id, metric, tolerance) of every judged value of a reference."""
    tol = ref["tolerance"]
    return [(rid, m, tol[m]) for rid, row in ref["rows"].items() for m in row if m in tol]


@pytest.mark.parametrize("case", CASES)
def test_case_folder_holds_script_reference_compare_plot_and_readme(case):
    d = VER / case
    assert (d / "__init__.py").is_file() and (d / "compare.py").is_file()
    ref = json.loads((d / "reference.json").read_text())
    assert ref["case"] == case and ref["rows"] and ref["tolerance"] and ref["command"] and ref["what"]
    assert judged(ref), "a reference must judge at least one value"
    assert list(d.glob("*.png")), f"{case}: no plot"
    runs = [p for p in d.glob("*.py") if p.name not in ("__init__.py", "compare.py")]
    assert runs, f"{case}: no run script"
    text = (d / "README.md").read_text()
    for section in ("## Results", "## Provenance"):
        assert section in text
    assert (d / "reference.json").stat().st_size < 100_000


@pytest.mark.parametrize("case", CASES)
def test_compare_passes_on_the_committed_reference(case, capsys):
    assert compare(case).main([str(VER / case / "reference.json")]) == 0
    assert "(pass)" in capsys.readouterr().out


def perturbed(value, tol):
    if tol == "exact" or isinstance(value, (str, bool)):
        return "something else" if not isinstance(value, bool) else not value
    w = float(tol.get("abs", 0.0)) + float(tol.get("rel", 0.0)) * abs(value)
    return value + 1.5 * w + 1e-12


@pytest.mark.parametrize("case", CASES)
def test_compare_fails_on_each_value_moved_beyond_its_tolerance(case, tmp_path, capsys):
    ref = json.loads((VER / case / "reference.json").read_text())
    items = judged(ref)
    metrics = sorted({m for _, m, _ in items})
    picks = sorted({0, len(items) - 1} | {next(k for k, i in enumerate(items) if i[1] == m) for m in metrics})
    for rid, metric, tol in (items[k] for k in picks):
        bad = copy.deepcopy(ref)
        bad["rows"][rid][metric] = perturbed(ref["rows"][rid][metric], tol)
        f = tmp_path / "bad.json"
        f.write_text(json.dumps({"rows": bad["rows"]}))
        assert compare(case).main([str(f), "-q"]) == 1, (rid, metric)
        out = capsys.readouterr().out
        assert f"FAIL  {rid}: {metric}" in out
        # inside the tolerance it passes again
        if tol != "exact" and not isinstance(ref["rows"][rid][metric], (str, bool)):
            w = float(tol.get("abs", 0.0)) + float(tol.get("rel", 0.0)) * abs(ref["rows"][rid][metric])
            bad["rows"][rid][metric] = ref["rows"][rid][metric] + 0.5 * w
            f.write_text(json.dumps({"rows": bad["rows"]}))
            assert compare(case).main([str(f), "-q"]) == 0


@pytest.mark.parametrize("case", CASES)
def test_compare_fails_on_a_missing_row_or_metric_and_an_unreadable_file(case, tmp_path, capsys):
    ref = json.loads((VER / case / "reference.json").read_text())
    rid, metric, _ = judged(ref)[0]
    rows = copy.deepcopy(ref["rows"])
    del rows[rid]
    f = tmp_path / "r.json"
    f.write_text(json.dumps({"rows": rows}))
    assert compare(case).main([str(f)]) == 1
    rows = copy.deepcopy(ref["rows"])
    del rows[rid][metric]
    f.write_text(json.dumps({"rows": rows}))
    assert compare(case).main([str(f)]) == 1
    f.write_text("{not json")
    assert compare(case).main([str(f)]) == 2
    assert compare(case).main([str(tmp_path / "missing.json")]) == 2
    capsys.readouterr()


# one native run output per case with an extractor: the record the run script writes, for one reference row


def laplace_records():
    return [dict(ratio=1000.0, R_over_dx=29.902, h_factor=1.5, background_pressure=0.02, c_l=10.0, mu_l=0.3,
                 scheme="renormalised", correction=True, rel_error=-0.0329, steps=75435, ke_end_over_peak=6.8e-6)]


def stability_records():
    return [dict(ratio=1000, cfl=1.0, c_l=10.0, p_b=0.1, nx=50, t_end=0.01, status="stable", ke_max_over_es=0.076,
                 u_max=1.5, steps=7105)]


def walls_records():
    return [dict(layout="floor", wall="summation", ratio=1000.0, nx=50, h_factor=1.0, gravity=9.81,
                 perturbation=0.0, status="completed", t=0.01, t_end=0.01, u_max_liquid=0.040, u_max_gas=0.041,
                 steps=7079)]


def pareto_records():
    return [dict(name="base 50x25", status="completed", steps=28295, angle_err_deg=3.36, rms_um=23.8,
                 n_particles=2100)]


NATIVE = {"laplace": (laplace_records, "rel_error", -0.06), "stability": (stability_records, "status", "unstable: x"),
          "walls": (walls_records, "u_max_liquid", 1.5), "pareto": (pareto_records, "rms_um", 30.0)}


@pytest.mark.parametrize("case", sorted(NATIVE))
def test_compare_reads_the_run_scripts_own_output(case, tmp_path, capsys):
    """The extractor turns a run's JSON lines into the reference's row ids: a matching record passes its row,
    the same record moved beyond the tolerance fails it (other rows are missing, so the verdict is 1 either way:
    the row's own line decides)."""
    make, key, bad = NATIVE[case]
    rec = make()
    f = tmp_path / "run.jsonl"
    f.write_text("\n".join(json.dumps(r) for r in rec) + "\n")
    rows = compare(case).extract(f)
    ref = json.loads((VER / case / "reference.json").read_text())
    (rid,) = rows
    assert rid in ref["rows"]
    lines, failures = reference.compare_rows(rows, {"rows": {rid: ref["rows"][rid]}, "tolerance": ref["tolerance"]})
    assert failures == 0 and lines
    rec[0][key] = bad
    f.write_text("\n".join(json.dumps(r) for r in rec) + "\n")
    lines, failures = reference.compare_rows(compare(case).extract(f),
                                             {"rows": {rid: ref["rows"][rid]}, "tolerance": ref["tolerance"]})
    assert failures >= 1


def test_integrators_compare_reads_the_scripts_json(tmp_path):
    out = {"rows": [dict(case="floor lump 50x25", integrator="pc", status="stable", steps=7102, evaluations=14204,
                         ke_end_over_peak=0.40, wall_time=1.0)]}
    f = tmp_path / "integrators.json"
    f.write_text(json.dumps(out))
    rows = compare("integrators").extract(f)
    assert rows["floor lump 50x25 pc"]["evaluations_per_step"] == 2.0
    ref = reference.load_reference("integrators")
    one = {"rows": {"floor lump 50x25 pc": ref["rows"]["floor lump 50x25 pc"]}, "tolerance": ref["tolerance"]}
    assert reference.compare_rows(rows, one)[1] == 0
    out["rows"][0]["evaluations"] = 7102                           # one evaluation a step: not the pc integrator
    f.write_text(json.dumps(out))
    assert reference.compare_rows(compare("integrators").extract(f), one)[1] == 1


def test_results_md_is_generated_from_the_case_readmes_and_small():
    text = (VER / "RESULTS.md").read_text()
    assert text == results.render(), "run: python -m verification.results"
    assert len(text.encode()) < 40_000
    for case in CASES:
        assert f"({case}/README.md)" in text


def test_no_dated_headings_or_path_hacks_in_the_tree():
    docs = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted(VER.glob("*.md")),
            *sorted(VER.glob("*/README.md"))]
    for p in docs:
        assert not re.search(r"\bround \d+", p.read_text(), re.I), p
    for p in [*VER.rglob("*.py"), *(ROOT / "tests").glob("*.py")]:
        if p.name == Path(__file__).name:
            continue
        src = p.read_text()
        assert "sys.path.insert" not in src, p
        if p.is_relative_to(VER):
            assert not re.search(r"^\s*(from|import) tests\b", src, re.M), p
        else:
            assert not re.search(r"verification\.notebook", src), p


def test_readme_opens_with_the_two_commands_and_ci_runs_the_test_command():
    readme = (ROOT / "README.md").read_text()
    block = readme.split("```bash\n", 1)[1].split("```", 1)[0].splitlines()
    run_cmd, test_cmd = (line.split("  #", 1)[0].strip() for line in block[:2])
    assert run_cmd == "pip install -e . && refsph run"
    assert test_cmd == "pip install -e '.[dev]' && python -m pytest -q"
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_cmd in ci
    assert len(readme.encode()) < 10_000
