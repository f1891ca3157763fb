"""refsph plot RUN_DIR: the picture of a run (final particles over the Young-Laplace drops, history)."""
import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("rerun")

from refsph import LIQUID  # noqa: E402
from refsph.cli import main  # noqa: E402
from refsph.plot import history, load_run, reference_drops  # noqa: E402


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot") / "run"
    assert main(["run", "sessile", "--set", "nx=40", "--steps", "12", "--log-every", "4", "--out", str(out),
                 "--quiet"]) == 0
    return out


def test_plot_writes_png_and_svg(tiny_run, capsys):
    assert main(["plot", str(tiny_run)]) == 0
    out = capsys.readouterr().out
    png, svg = tiny_run / "plot.png", tiny_run / "plot.svg"
    assert f"wrote {png}, {svg}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    text = svg.read_text()
    assert "<svg" in text and "Young-Laplace" in text and "kinetic energy" in text
    assert main(["plot", str(tiny_run), "--out", str(tiny_run / "other" / "pic")]) == 0
    assert (tiny_run / "other" / "pic.png").exists() and (tiny_run / "other" / "pic.svg").exists()


def test_plot_content_reference_drops_and_history(tiny_run):
    run = load_run(tiny_run)
    refs = reference_drops(run)
    assert len(refs) == 2                                  # theta_eq and the measured angle
    th_eq = run["scene"]["theta_eq_deg"]
    ref_eq = [r for r in refs.values() if r["theta"] == th_eq][0]
    dx = run["scene"]["box_x"] / run["scene"]["nx"]
    ph, x = run["state"]["phase"], run["state"]["positions"]
    area = float((ph == LIQUID).sum()) * dx * dx
    # the drop's area (trapezoids under the profile) is the run's liquid area, its contacts on the floor
    y, xs = ref_eq["y"], ref_eq["x"]
    assert abs(float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(xs))) - area) < 1e-3 * area
    assert all(abs(cy) < 1e-12 for _, cy in ref_eq["contacts"])
    assert abs(0.5 * (ref_eq["x"][0] + ref_eq["x"][-1]) - x[ph == LIQUID, 0].mean()) < 1e-12
    h = history(run["recordings"])
    t, ke = h["/scalars/kinetic_energy/liquid"]
    assert len(t) == 12 and np.all(np.diff(t) > 0) and np.all(ke >= 0)
    assert len(h["/scalars/contact_angle/left"][0]) == 3    # steps 4, 8, 12


def test_plot_without_recording(tmp_path, capsys):
    out = tmp_path / "norec"
    assert main(["run", "sessile", "--set", "nx=40", "--steps", "3", "--out", str(out), "--no-record"]) == 0
    assert f"refsph plot {out}" in capsys.readouterr().out          # the run names the command at its end
    assert main(["plot", str(out)]) == 0
    assert "no recording" in (out / "plot.svg").read_text()


@pytest.mark.parametrize("case", ["missing", "file", "empty", "no_state", "bad_summary"])
def test_bad_run_dir_is_a_one_line_error(case, tmp_path, capsys):
    d = tmp_path / "d"
    if case == "file":
        d.write_text("x")
    elif case != "missing":
        d.mkdir()
    if case in ("no_state", "bad_summary"):
        (d / "summary.json").write_text("{not json" if case == "bad_summary" else '{"scene": {}}')
    if case == "bad_summary":
        (d / "state.npz").write_bytes(b"")
    assert main(["plot", str(d)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("refsph: error: ") and "Traceback" not in err
    want = {"missing": "no such directory", "file": "not a directory", "empty": "no summary.json",
            "no_state": "no state.npz", "bad_summary": "summary.json: unreadable"}[case]
    assert want in err
