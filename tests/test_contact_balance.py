"""The contact-angle force-balance instrument (verification/contact_balance): its bookkeeping on an ideal force
field, the mirror symmetry of centred caps, the committed reference subset, and the cap geometry."""
import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

from verification.contact_balance import compare  # noqa: E402
from verification.contact_balance.balance import fit_rows  # noqa: E402
from verification.contact_balance.states import (AREA, cap_scene, flat_cap_geometry, groove_cap_geometry,  # noqa: E402
                                                 make_cap)


def test_ideal_model_reads_back_theta_eq_and_slope_one():
    f = compare.ideal_model_check(theta_eq=60.0)
    assert abs(f["static_deg"]) < 1e-6 and abs(f["slope"] - 1.0) < 1e-9 and f["spread"] < 1e-12


def test_fit_finds_a_known_offset():
    """F_Y = sigma (cos(theta_eq + 2 deg) - cos theta_act): a model resting 2 deg above theta_eq, half as stiff."""
    rows = []
    for d in (-6, -3, 0, 3, 6):
        t = 60.0 + d
        rows.append(dict(dtheta=d, theta_act=t, F_Y=0.5 * 0.072 * (math.cos(math.radians(62.0)) - math.cos(math.radians(t)))))
    f = fit_rows(rows, 60.0)
    assert abs(f["static_deg"] - 2.0) < 1e-6 and abs(f["slope"] - 0.5) < 1e-9


@pytest.fixture(scope="module")
def subset():
    return compare.compute()


def test_reference_subset_within_tolerance(subset):
    ref = json.loads(compare.REFERENCE.read_text())
    assert compare.check(subset, ref, ref["tolerance"]) == []


def test_check_fails_on_a_changed_figure_or_broken_symmetry(subset):
    ref = json.loads(compare.REFERENCE.read_text())
    bad = copy.deepcopy(subset)
    k = next(iter(bad["flat"]))
    bad["flat"][k] += 1e-4
    assert any(k in b for b in compare.check(bad, ref, ref["tolerance"]))
    bad = copy.deepcopy(subset)
    bad["mirror"]["wall_normal d+0"] = 1e-3
    assert any("mirror" in b for b in compare.check(bad, ref, ref["tolerance"]))
    bad = copy.deepcopy(subset)
    bad["ideal"]["static_deg"] = 0.5
    assert any("ideal" in b for b in compare.check(bad, ref, ref["tolerance"]))


def test_centred_caps_mirror(subset):
    assert subset["mirror"] and max(subset["mirror"].values()) < 1e-9


@pytest.mark.parametrize("theta", [30.0, 60.0, 90.0, 120.0, 150.0])
def test_cap_geometry(theta):
    R, yc, a = flat_cap_geometry(AREA, theta)
    th = math.radians(theta)
    assert abs(R * R * (th - math.sin(th) * math.cos(th)) - AREA) < 1e-12 * AREA
    assert abs(math.hypot(a, yc) - R) < 1e-12 and abs(-yc / R - math.cos(th)) < 1e-12
    # the groove cap meets the sinusoid at theta to the local tangent, with the right area (grid count of the
    # region above the floor and inside the circle; outside it and below its centre for a concave meniscus)
    a, R, yc, alpha = groove_cap_geometry(AREA, theta)
    b, L = 1e-3, 8e-3
    q = 2 * math.pi / L
    phi = math.atan(b * q * math.sin(q * a))
    assert abs(math.degrees(alpha + phi) - theta) < 1e-9
    n = 1500
    xs = np.linspace(-L / 2, L / 2, n)
    ys = np.linspace(0.0, 2 * b + 2.5e-3, n)
    X, Y = np.meshgrid(xs, ys)
    above = Y > b * (1 - np.cos(q * X))
    inside = X ** 2 + (Y - yc) ** 2 < R * R
    liquid = above & (inside if R > 0 else (~inside & (Y < yc)))
    area = liquid.sum() * (xs[1] - xs[0]) * (ys[1] - ys[0])
    assert abs(area / AREA - 1.0) < 5e-3


@pytest.mark.parametrize("floor", ["flat", "groove"])
def test_lattice_cap_samples_the_area(floor):
    sc = cap_scene(100, 1.5, kind="groove" if floor == "groove" else "sessile", theta_eq_deg=90.0)
    for theta in (60.0, 120.0):
        cap = make_cap(sc, floor, theta, 0.3)
        assert abs((cap.phase == 1).sum() * sc.dx ** 2 / AREA - 1.0) < 0.03


def test_models_are_refsph_models_by_override():
    """Each name selects its refsph model (a mis-routed override would make two models read the same)."""
    from verification.contact_balance.models import MODELS, model_scene
    sc = cap_scene(50, 1.5, theta_eq_deg=90.0)
    kinds = {m: (None if model_scene(m, sc).method.contact is None else model_scene(m, sc).method.contact.kind)
             for m in MODELS}
    assert kinds["none"] is None and kinds["wall_normal"] == "wall-normal"
    assert kinds["eq21_p"] == kinds["vi_only"] == "virtual-interface" and kinds["cvi"] == "continuous-virtual-interface"
    assert model_scene("eq21_pwall", sc).method.contact.anchor == "p_wall"
    assert model_scene("vi_only", sc).method.contact.adjust is None


def test_stock_models_reproduce_the_study_figures(subset):
    ref = json.loads(compare.REFERENCE.read_text())
    assert ref["study_flat"]
    for k, v in ref["study_flat"].items():
        assert abs(subset["flat"][k] - v) < ref["tolerance"]["F_Y"], k


def test_a_model_of_ones_own_by_overrides(tmp_path):
    """--model NAME=OVERRIDES measures a variant without editing models.py: with the overrides of the stock
    wall-normal model it reads exactly what that model reads; a malformed spec is a usage error."""
    from verification.contact_balance import balance
    from verification.contact_balance.models import MODELS
    out = tmp_path / "table.json"
    args = ["--res", "50", "--h", "1.5", "--floors", "flat", "--thetas", "90", "--dthetas=-6,0,6", "--shifts", "1",
            "--models", "wall_normal", "--model", "mine=" + ",".join(MODELS["wall_normal"]),
            "--sigma-cache", str(tmp_path / "sigma.json"), "--records", str(tmp_path / "rec.csv"), "--out", str(out)]
    try:
        balance.main(args)
    finally:
        MODELS.pop("mine", None)
    rows = {r["model"]: r for r in json.loads(out.read_text())["table"]}
    assert set(rows) == {"wall_normal", "mine"}
    assert {k: v for k, v in rows["mine"].items() if k != "model"} == \
        {k: v for k, v in rows["wall_normal"].items() if k != "model"}
    with pytest.raises(SystemExit):
        balance.main(["--model", "mine"])


def test_at_rest_reads_the_final_states_line_force_as_eq19_of_the_sensor_angle(tmp_path):
    """verification/contact_balance/at_rest.py on a short default run (the Fig. 9 lump, 200 steps): per contact
    point, left then right, F / sigma = cos theta_eq - cos theta_sensor (Eq. 19, the force the stage applied),
    the pinning angle theta_sensor - theta_eq and the sensor bias theta_sensor - Young angle; the symmetric lump's
    two lines read the same."""
    from refsph.run import run
    from refsph.scene import apply_overrides
    from refsph.scenes import builtin_scene
    from verification.contact_balance.at_rest import at_rest, main
    res = run(apply_overrides(builtin_scene("fig9"), []), tmp_path, steps=200, record=False, progress=False,
              checkpoint_every=200)
    assert res["status"] == "completed"
    r = at_rest(tmp_path)
    assert [c["side"] for c in r["contacts"]] == ["left", "right"]
    te = math.radians(r["theta_eq_deg"])
    for c in r["contacts"]:
        ts = math.radians(c["sensor_deg"])
        assert math.isfinite(ts)
        assert c["force_per_sigma"] == pytest.approx(math.cos(te) - math.cos(ts), abs=1e-12)
        assert c["pinning_deg"] == pytest.approx(c["sensor_deg"] - r["theta_eq_deg"], abs=1e-12)
        assert c["sensor_bias_deg"] == pytest.approx(c["sensor_deg"] - r["young_deg"], abs=1e-12)
    left, right = r["contacts"]
    assert abs(left["sensor_deg"] - right["sensor_deg"]) < 1e-6
    assert main([str(tmp_path), "--json", str(tmp_path / "rows.json")]) == 0
    assert json.loads((tmp_path / "rows.json").read_text())[0]["contacts"][0]["side"] == "left"


def test_at_rest_json_is_strict_a_nan_reading_is_null():
    """at_rest.py --json: a nan sensor reading (too few interface points) is written as null, never as NaN, which
    strict JSON readers reject."""
    import json
    from verification.contact_balance.at_rest import _strict
    rows = [dict(young_deg=116.6, contacts=[dict(theta_s=float("nan"), force=0.0), dict(theta_s=117.8, force=-0.03)])]
    text = json.dumps(_strict(rows), allow_nan=False)
    back = json.loads(text)
    assert back[0]["contacts"][0]["theta_s"] is None and back[0]["contacts"][1]["theta_s"] == 117.8
    assert back[0]["young_deg"] == 116.6 and "NaN" not in text


def test_foot_reads_a_circle_as_no_foot_and_a_near_wall_bulge_as_one():
    """verification/contact_balance/foot.py: on an exact circular cap the bulk circle's angle is the cap's and every
    band's deviation is 0; pushing the points below 6 dx outwards by 0.3 dx shows +0.3 there and leaves the bulk
    circle (fitted above 9 dx) and its angle unchanged."""
    import math
    import numpy as np
    from verification.contact_balance.foot import foot
    dx, R, theta = 1e-4, 20e-4, math.radians(110.0)
    yc = -R * math.cos(theta)                          # centre height: cos(theta) = -yc / R
    phi = np.linspace(-math.pi / 2 + 1e-3, 3 * math.pi / 2 - 1e-3, 4000)
    pts = np.stack([R * np.cos(phi), yc + R * np.sin(phi)], 1)
    pts = pts[pts[:, 1] > 0.0]
    r = foot(pts, dx)
    assert r["angle_deg"] == pytest.approx(110.0, abs=1e-6) and r["radius_dx"] == pytest.approx(20.0, rel=1e-9)
    assert np.allclose(r["deviation_dx"], 0.0, atol=1e-9)
    bulged = pts.copy()
    low = bulged[:, 1] < 6 * dx
    radial = (bulged[low] - [0.0, yc]) / R
    bulged[low] += 0.3 * dx * radial
    b = foot(bulged, dx)
    assert b["angle_deg"] == pytest.approx(110.0, abs=1e-6)
    assert b["deviation_dx"][:3] == pytest.approx([0.3, 0.3, 0.3], abs=0.02) and abs(b["deviation_dx"][3]) < 1e-9
