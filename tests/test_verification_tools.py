"""Helpers of the verification scripts: the Pareto front of the run-time-against-error table and the
groove report's time to equilibrium."""
import numpy as np
import pytest

from verification.groove.report import equilibrium_time
from verification.pareto.pareto import pareto_front


def test_pareto_front_keeps_exactly_the_non_dominated_points():
    cost = [1.0, 2.0, 3.0, 4.0, 2.0, 5.0]
    err = [5.0, 3.0, 3.5, 1.0, 3.0, 1.0]
    # 2 is dominated by 1 (cheaper and better); 5 by 3 (same error, cheaper); 1 and 4 tie (both kept)
    assert pareto_front(cost, err) == [0, 1, 3, 4]
    rng = np.random.default_rng(1)
    c, e = rng.uniform(size=40), rng.uniform(size=40)
    front = set(pareto_front(c, e))
    for k in range(40):
        dominated = np.any((c <= c[k]) & (e <= e[k]) & ((c < c[k]) | (e < e[k])))
        assert (k in front) == (not dominated)


def test_groove_equilibrium_time_needs_low_energy_and_still_contact_points():
    dx = 1e-4
    t = np.linspace(0, 0.03, 301)
    ke = 1e-5 * np.exp(-t / 2e-3)                      # below 1e-3 of the peak from t = 13.8 ms
    xl = 1e-3 + 0.5 * dx * np.exp(-t / 4e-3)           # moving less than 0.5 dx over 5 ms from about 0
    h = np.stack([t, ke, t * 0, t * 0, xl, 3e-3 - (xl - 1e-3), t * 0, t * 0, t * 0], 1)
    te = equilibrium_time(h, dx)
    assert te is not None and abs(te - 2e-3 * np.log(1e3)) < 2e-4
    h2 = h.copy()
    h2[:, 4] += 0.6 * dx * (t > 0.016)                 # a slip 2 ms after that: rest only once it is over
    assert abs(equilibrium_time(h2, dx) - 0.016) < 2e-4
    h3 = h.copy()
    h3[:, 5] += 0.2 * dx * t / 1e-3                    # a creeping right contact, 1 dx per 5 ms: never at rest
    assert equilibrium_time(h3, dx) is None


def test_groove_script_resume_continues_the_run_and_its_history_bit_for_bit(tmp_path):
    """groove.py --resume: 6 steps, then resumed to 12, ends in the state of a straight 12-step run, and the
    history holds the rows of both parts."""
    from verification.groove.groove import main
    small = ["--set", "box_x=8e-3", "--set", "box_y=3e-3", "--set", "nx=80", "--set", "lump_x=2.4e-3",
             "--set", "lump_y=1.4e-3", "--set", "groove_amplitude=0.5e-3", "--set", "groove_wavelength=4e-3"]
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["groove", "--steps", "12", "--samples", "4", "--out", str(a)] + small) == 0
    assert main(["groove", "--steps", "6", "--samples", "4", "--out", str(b)] + small) == 0
    rows_first = len((b / "history.csv").read_text().splitlines())
    assert main(["groove", "--resume", str(b / "checkpoint.npz"), "--steps", "12", "--samples", "4",
                 "--out", str(b)]) == 0
    sa, sb = np.load(a / "state.npz"), np.load(b / "state.npz")
    assert float(sa["time"]) == float(sb["time"])
    assert np.array_equal(sa["positions"], sb["positions"])
    assert len((b / "history.csv").read_text().splitlines()) > rows_first
    h = np.loadtxt(b / "history.csv", delimiter=",", skiprows=1, ndmin=2)
    assert np.all(np.diff(h[:, 7]) > 0) and np.all(np.diff(h[:, 8]) >= 0)   # steps and wall clock continue
    # rows at steps 1, 2, 3, 5, 6 (fractions 0, 1/4, 2/4, 3/4, 1 of 6 steps), then resumed over 12 steps: the
    # resumed step 7 and the next quarters 9, 12 (no catch-up rows at 8 and 10 for the quarters already passed)
    assert list(h[:, 7].astype(int)) == [1, 2, 3, 5, 6, 7, 9, 12]
    with pytest.raises(SystemExit):
        main(["groove", "--resume", str(b / "checkpoint.npz"), "--set", "nx=60", "--steps", "14"])


def test_groove_report_versus_prints_the_row_minus_a_committed_entry(tmp_path, capsys):
    """report.py --versus KEY: a run compared with its own committed row differs by exactly zero in every
    drift column, a run in a 8 mm box carries the box in its key, and the keys must match the folders."""
    import json
    from verification.groove import report
    from verification.groove.groove import main
    small = ["--set", "box_x=8e-3", "--set", "box_y=3e-3", "--set", "nx=80", "--set", "lump_x=2.4e-3",
             "--set", "lump_y=1.4e-3", "--set", "groove_amplitude=0.5e-3", "--set", "groove_wavelength=4e-3"]
    a, ref = tmp_path / "a", tmp_path / "ref.json"
    assert main(["groove", "--steps", "4", "--samples", "2", "--out", str(a)] + small) == 0
    assert report.main([str(a), "--json", str(ref)]) == 0
    key = next(iter(json.loads(ref.read_text())["rows"]))
    assert key.endswith(" box 8 x 3 mm")
    capsys.readouterr()
    assert report.main([str(a), "--reference", str(ref), "--versus", key]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if " minus " in ln]
    assert len(line) == 1
    diffs = [float(v.split()[-1]) for v in line[0].split(": ", 1)[1].split(", ")]
    finite = [d for d in diffs if np.isfinite(d)]
    assert len(finite) >= 6 and all(d == 0.0 for d in finite)
    with pytest.raises(SystemExit):
        report.main([str(a), "--reference", str(ref), "--versus", key, key])


def test_sessile_equilibrium_time_ignores_a_failed_fit_frame_but_not_a_moving_cap():
    from verification.sessile.sessile import equilibrium_time as sessile_teq
    t = np.linspace(0, 0.03, 301)
    ke = 1e-5 * np.exp(-t / 2e-3)
    cap = 60.0 + 0.2 * np.cos(t / 1e-3)                # within 0.4 deg: at rest once the energy is low
    h = np.stack([t, ke, t * 0, t * 0, cap], 1)
    te = sessile_teq(h)
    assert te is not None and abs(te - 2e-3 * np.log(1e3)) < 2e-4
    h[150, 4] = np.nan                                  # one frame without a fit: still at rest
    assert sessile_teq(h) == te
    h[:, 4] = 60.0 + 200.0 * t                          # creeping 1 deg per 5 ms: never at rest
    assert sessile_teq(h) is None


def test_sessile_run_case_resumes_bit_for_bit_with_its_history(tmp_path):
    """verification/sessile/sessile.py run_case with a running checkpoint: stopped (here: a shorter t_end)
    and resumed, it ends in the state and history of the uninterrupted run."""
    from verification.sessile.sessile import run_case, sessile_scene
    sc = sessile_scene(60.0, 0.0, 50, 9.81).replace(box_x=4e-3, box_y=2e-3, nx=20, lump_x=1.2e-3, lump_y=0.8e-3)
    t_end = 30 * 2e-6
    ra, sa = run_case(sc, t_end, samples=6, history_csv=str(tmp_path / "a.csv"))
    ck, hb = str(tmp_path / "b.npz"), str(tmp_path / "b.csv")
    rb, sb = run_case(sc, t_end / 2, samples=3, history_csv=hb, checkpoint=ck, checkpoint_every=7)  # same grid
    rc, sc_ = run_case(sc, t_end, samples=6, history_csv=hb, checkpoint=ck, checkpoint_every=7, resume=True)
    assert sc_.step_count == sa.step_count and np.array_equal(sc_.x, sa.x) and np.array_equal(sc_.u, sa.u)
    ha = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=1, ndmin=2)
    hc = np.loadtxt(hb, delimiter=",", skiprows=1, ndmin=2)
    assert ha.shape[1] == 11 and np.all(np.isfinite(ha[:, 10]))       # the cap angle from the interface's apex
    wall = [9]
    assert np.array_equal(np.delete(ha, wall, 1), np.delete(hc, wall, 1))          # every column but the clock
    # a history begun before the apex column (10 columns) keeps its layout when resumed
    old, ck2 = tmp_path / "old.csv", str(tmp_path / "b2.npz")
    half = run_case(sc, t_end / 2, samples=3, checkpoint=ck2, checkpoint_every=7)[1].step_count
    lines = (tmp_path / "b.csv").read_text().splitlines()
    keep = [ln for ln in lines[1:] if int(ln.split(",")[8]) <= half]
    old.write_text(lines[0].rsplit(",", 1)[0] + "\n" + "".join(ln.rsplit(",", 1)[0] + "\n" for ln in keep))
    run_case(sc, t_end, samples=6, history_csv=str(old), checkpoint=ck2, checkpoint_every=7, resume=True)
    ho = np.loadtxt(old, delimiter=",", skiprows=1, ndmin=2)
    assert ho.shape == (len(ha), 10) and np.array_equal(ho[:, :9], ha[:, :9])
    assert old.read_text().splitlines()[0].endswith(",wall_s")


def test_laplace_half_box_balance_crossing_pairs_equal_the_pressure_force_on_the_half():
    """balance.py's cut decomposition: the Eq. 7 pairs crossing the two cuts sum to the total pressure force on
    the upper half box (pairs inside it cancel), and the surface-tension integral over the upper half is of
    the order of -2 sigma."""
    from refsph.golden import capture_step
    from refsph.simulation import Simulation
    from verification.laplace.balance import half_box_balance
    from verification.laplace.laplace import laplace_scene
    sc = laplace_scene(1000.0, 8.0)
    sim = Simulation(sc)
    for _ in range(3):
        sim.step()
    arrays, _ = capture_step(sim)
    b = half_box_balance(arrays, sc)
    # the same force from the per-particle sums: -s_ij r_ij on i, +s_ij r_ij on j, summed over the upper half
    pf, nb, inp = arrays["pair_forces"], arrays["neighbours"], arrays["input"]
    nf = len(inp["mass"])
    x = arrays["integrator_drift"]["x_new"]
    liq = inp["phase"][:nf] == 1
    L = np.array([sc.box_x, sc.box_y])
    d = x - x[liq].mean(axis=0)
    d -= L * np.round(d / L)
    up = d[:, 1] > 0
    i, j, s, ry = pf["pair_i"], pf["pair_j"], pf["pressure_coefficient"], nb["ry"]
    fy = np.bincount(i, -s * ry, nf) + np.bincount(j, s * ry, nf)
    assert b["F_P_total_y"] == pytest.approx(fy[up].sum(), rel=1e-9, abs=1e-12)
    assert abs(b["F_P"]["liquid-liquid"]) > 1e-3      # the chord term: not a trivially empty sum
    # the lump is still square after 3 steps: its upper half's tension is still that of the square's corners
    assert 0.8 < b["st_factor"] < 1.2


def test_sessile_cli_checkpoint_options_need_a_tag_and_valid_samples(capsys):
    from verification.sessile.sessile import main
    for argv, text in ((["--resume"], "need --tag"), (["--checkpoint-every", "100"], "need --tag"),
                       (["--samples", "0"], "--samples must be >= 1")):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2 and text in capsys.readouterr().err


def test_long_run_analyse_reads_the_window_after_rest_and_the_interface_cap_column(tmp_path):
    """long_run.analyse on a made history: kinetic energy falls to rest at t = 0.01 s, then the cap swings by
    +-0.3 deg and the circle and the apex cap by +-0.1 / +-0.2: the ranges over [t_eq, t_end] are those swings;
    a history without the apex column (older files) gives nan for it, not an error."""
    from verification.sessile.long_run import analyse
    t = np.arange(1, 201) * 5e-4
    ke = np.where(t < 0.01, 1e-5, 1e-10)
    sw = np.where(np.arange(200) % 2 == 0, 1.0, -1.0) * (t >= 0.01)
    cols = [t, ke, 60 + 0 * t, 60 + 0 * t, 59 + 0.3 * sw, 60 + 0.1 * sw, 1e-3 + 0 * t, 1e-3 + 0 * t,
            np.arange(200), t]
    head = ("t_s,kinetic_energy_J_per_m,theta_left_deg,theta_right_deg,theta_cap_deg,theta_circle_deg,"
            "umax_m_per_s,umax_liquid_m_per_s,steps,wall_s")
    np.savetxt(tmp_path / "new.csv", np.stack(cols + [61 + 0.2 * sw], 1), delimiter=",",
               header=head + ",theta_cap_interface_deg", comments="")
    np.savetxt(tmp_path / "old.csv", np.stack(cols, 1), delimiter=",", header=head, comments="")
    r = analyse(tmp_path / "new.csv", dtheta=1.0, window=2e-3)
    assert r["t_eq"] == pytest.approx(0.01, abs=6e-4) and r["hold"] == pytest.approx(10.0, rel=0.07)
    assert r["cap_range"] == pytest.approx(0.6) and r["circle_range"] == pytest.approx(0.2)
    assert r["cap_interface_range"] == pytest.approx(0.4)
    assert r["blocks"]["cap (interface apex)"][0] == pytest.approx(0.4)
    o = analyse(tmp_path / "old.csv", dtheta=1.0, window=2e-3)
    assert o["cap_range"] == r["cap_range"] and np.isnan(o["cap_interface_range"])
    assert np.isnan(o["blocks"]["cap (interface apex)"][0])


def test_long_run_block_drift_separates_a_drift_from_sample_jitter():
    """verification/sessile/long_run.py block_drift: alternating +-0.4 deg jitter on a 0.3 deg linear drift gives a
    sample range of about 1.1 deg but a block-mean range and a last - first change of about the drift."""
    from verification.sessile.long_run import block_drift
    t = np.arange(0.0, 1.0, 1e-3)
    v = 55.0 + 0.3 * t + 0.4 * np.where(np.arange(len(t)) % 2 == 0, 1.0, -1.0)
    raw, blocks, change = block_drift(t, v, 0.1)
    assert abs(raw - 1.1) < 0.01
    assert abs(blocks - 0.27) < 0.01 and abs(change - 0.27) < 0.01      # block means 0.05 ... 0.95 s apart
    v[100:200] = np.nan                                                  # a block without a fit is skipped
    assert abs(block_drift(t, v, 0.1)[1] - 0.27) < 0.01


def _fig21_analytic_profile(x0, step):
    """(scene, curve, groove centre x, analytic Fig. 21 profile (M, 2), its points every `step` m of arc) for the
    60 deg drop with contact half-width x0 in the 7.3 mm groove box."""
    from refsph.scenes import builtin_scene, groove_walls
    from verification.analytic.young_laplace import groove_drop_for_x0
    scene = builtin_scene("groove").replace(groove_amplitude=1e-3, groove_wavelength=3.63e-3, theta_eq_deg=60.0,
                                            box_x=7.3e-3, box_y=4.5e-3, nx=73)
    xc = 0.5 * scene.box_x
    ana = groove_drop_for_x0(x0, 60.0, scene.sigma, scene.rho_l - scene.rho_g, scene.gravity, 1e-3, 3.63e-3)
    prof = np.stack([ana["x"] + xc, ana["y"]], 1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(prof, axis=0), axis=1))])
    u = np.arange(0.0, arc[-1], step)
    pts = np.stack([np.interp(u, arc, prof[:, 0]), np.interp(u, arc, prof[:, 1])], 1)
    return scene, groove_walls(scene).curve, xc, prof, pts


@pytest.mark.parametrize("x0", [1.5e-3, 1.8e-3])
def test_groove_profile_relative_angle_reads_a_known_rotation_and_offset(x0):
    """groove.py profile_relative (near line): points on the analytic Fig. 21 drop (dx/4 apart), rotated about the
    right contact point by 2 deg towards a larger angle and shifted 0.2 dx outwards along the interface normal
    there, read d = +2 deg and a = +0.2 dx on the right, and 0 / 0 on the untouched left; a theta model of
    theta_eq + d - kappa_w a / sin(theta_eq) uses the wall's convex curvature (on the crest about 17 deg/dx)."""
    from verification.groove.groove import convex_curvature, profile_relative
    dx = 1e-4
    scene, curve, xc, prof, pts = _fig21_analytic_profile(x0, 0.25 * dx)
    P = prof[-1]
    right = pts[:, 0] > xc
    t = prof[-2] - prof[-1]
    t /= np.linalg.norm(t)                                   # up the interface from the right contact point
    n_out = np.array([t[1], -t[0]])                          # its outward normal (the liquid on the left)
    a = np.radians(-2.0)                                     # clockwise: the right angle grows
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    moved = pts.copy()
    moved[right] = P + (pts[right] - P) @ R.T + 0.2 * dx * n_out
    (dl, al, nl), (dr, ar, nr) = profile_relative(moved, prof, dx, curve)
    assert nl >= 10 and nr >= 10
    assert abs(dl) < 0.05 and abs(al) < 0.01
    assert abs(dr - 2.0) < 0.15 and abs(ar - 0.2) < 0.03
    kap = convex_curvature(scene, xc + x0)
    if x0 == 1.8e-3:
        assert 16.0 < np.degrees(kap * dx) < 18.0             # the crest: radius 3.3 dx
    else:
        assert 4.0 < np.degrees(kap * dx) < 8.0


def test_groove_theta_model_wall_turn_matches_the_fit_of_a_displaced_exact_profile():
    """The near-line theta model's wall term, -kappa_w a / sin(theta): the analytic crest drop (x0 = 1.8 mm,
    wall turn 17 deg/dx) displaced along its normal by a = -0.3 / +0.3 dx (extended straight into the wall)
    and read by the local fit changes its angle by +5.1 / -5.3 deg against the undisplaced one; the model gives
    +5.9 / -5.9 (linear in a; the crossing moves by 0.32 / 0.40 dx, not 0.35). Within 25% and of the same sign."""
    from refsph.contact.measure import contact_angle_local_fit_curved
    from refsph.walls import project_on_curve
    from verification.groove.groove import convex_curvature
    dx, x0 = 1e-4, 1.8e-3
    scene, curve, xc, prof, pts = _fig21_analytic_profile(x0, 0.05 * dx)
    t = np.gradient(pts, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    n_out = np.stack([t[:, 1], -t[:, 0]], 1)
    n_out *= np.sign(n_out[len(n_out) // 2, 1])                      # outwards: up at the apex
    te = (prof[-1] - prof[-2]) / np.linalg.norm(prof[-1] - prof[-2])
    ext = prof[-1] + np.outer(np.arange(0.05, 3.0, 0.05) * dx, te)
    allp = np.concatenate([pts, ext])
    alln = np.concatenate([n_out, np.repeat(n_out[-1:], len(ext), 0)])
    s_mid = float(project_on_curve(np.array([[xc, 0.0]]), curve)["s"][0])

    def fit(a):
        q = allp + a * dx * alln
        return contact_angle_local_fit_curved(q[project_on_curve(q, curve)["distance"] > 0], 1, curve, s_mid, dx)[0]
    kap = convex_curvature(scene, xc + x0)
    base = fit(0.0)
    for a in (-0.3, 0.3):
        model = -np.degrees(kap * a * dx / np.sin(np.radians(60.0)))
        change = fit(a) - base
        assert np.sign(change) == np.sign(model) and abs(change - model) < 0.25 * abs(model)


def _layered_particles(prof_pts, curve, dx):
    """Particles on layers parallel to a drop profile (points every 0.01 dx), at offsets (m + 1/2) dx (liquid
    inside, gas outside), each layer sampled every dx along its arc, kept more than 0.5 dx from the wall: an
    interface that lies exactly on the profile, as a relaxed SPH interface lies between two particle layers."""
    from refsph import GAS, LIQUID
    from refsph.walls import project_on_curve
    t = np.gradient(prof_pts, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    n_out = np.stack([t[:, 1], -t[:, 0]], 1)
    n_out *= np.sign(n_out[len(n_out) // 2, 1])
    x, ph = [], []
    for m in range(-12, 8):
        lay = prof_pts + (m + 0.5) * dx * n_out
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(lay, axis=0), axis=1))])
        u = np.arange(0.5 * dx, arc[-1], dx)
        x.append(np.stack([np.interp(u, arc, lay[:, 0]), np.interp(u, arc, lay[:, 1])], 1))
        ph.append(np.full(len(u), LIQUID if m < 0 else GAS, np.int8))
    x, ph = np.concatenate(x), np.concatenate(ph)
    keep = project_on_curve(x, curve)["distance"] > 0.5 * dx
    return x[keep], ph[keep]


@pytest.mark.parametrize("x0", [1.8e-3, 1.5e-3, 0.9e-3])
def test_groove_readings_on_particle_layers_that_follow_the_analytic_profile(x0):
    """Which interface points the near-line model should use, and the D22 reading's own bias: on particle layers
    that follow the analytic Fig. 21 drop, the model on the pairs < 1.5 dx (the lattice's axis and diagonal
    neighbours, contact.measure's points) reads theta_eq within 0.3 deg; on the pairs < 2.25 dx (1.5 h at
    h = 1.5 dx) it is biased, by about -4 deg at the crest (measured 56.0) and -1.8 / -2.9 on the 1.5 mm flank. The
    D22 reading is within 2.5 deg (measured: -1.8 crest, -0.9 flank, 0.0 at 0.9 mm)."""
    from refsph.contact.measure import interface_points, measure_contact_angles_curved
    from refsph.neighbours import find_pairs
    from verification.groove.groove import convex_curvature, near_line_theta, profile_relative
    dx = 1e-4
    scene, curve, xc, prof, pts = _fig21_analytic_profile(x0, 0.01 * dx)
    x, ph = _layered_particles(pts, curve, dx)
    kap = [convex_curvature(scene, xc + s * x0) for s in (-1, 1)]
    models = {}
    for r in (1.5, 2.25):
        pl = find_pairs(x, r * dx)
        rel = profile_relative(interface_points(x, ph, pl.i, pl.j, dx, radius=r), prof, dx, curve)
        models[r] = near_line_theta(60.0, rel, kap, dx)
    assert np.allclose(models[1.5], 60.0, atol=0.3)
    if x0 == 1.8e-3:
        assert all(m < 57.0 for m in models[2.25])
    m = measure_contact_angles_curved(x, ph, curve, dx, dx, curvature_band=12.0)
    assert abs(m["left_deg"] - 60.0) < 2.5 and abs(m["right_deg"] - 60.0) < 2.5


def test_groove_report_arc_readings_average_the_kept_states_of_the_last_fifth_only(tmp_path):
    """report.arc_readings (the D22 columns): over <folder>/states/ it reads only the states at t >= 0.8 t_end,
    and its mean, min and max are those of measure_contact_angles_curved on each of them. The early states here
    hold the drop rotated by 8 deg about its centre, so taking one of them in would move the mean by degrees."""
    from refsph.contact.measure import measure_contact_angles_curved
    from verification.groove.report import arc_readings
    dx = 1e-4
    scene, curve, xc, prof, pts = _fig21_analytic_profile(0.9e-3, 0.01 * dx)
    x, ph = _layered_particles(pts, curve, dx)
    c = np.array([xc, 1.0e-3])
    a = np.radians(8.0)
    rot = c + (x - c) @ np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    shifted = x + np.array([0.3 * dx, 0.0])
    band = scene.method.contact.adjust.curvature_band            # the measured-angle force's (refsph preset)
    (tmp_path / "states").mkdir()
    kept = {}
    for t_ms, pos in ((20.0, rot), (60.0, rot), (80.0, x), (100.0, shifted)):
        np.savez(tmp_path / "states" / f"state_{t_ms:08.4f}ms.npz", positions=pos, phase=ph)
        if t_ms >= 80.0:
            m = measure_contact_angles_curved(pos, ph, curve, scene.h, dx, curvature_band=band)
            kept[t_ms] = (m["left_deg"], m["right_deg"])
    r = {}
    arc_readings(tmp_path, scene, r, 0.1)
    v = np.array(list(kept.values()))
    assert np.isfinite(v).all() and r["arc_states"] == 2
    assert np.isclose(r["theta_arc_left_mean_deg"], v[:, 0].mean())
    assert np.isclose(r["theta_arc_right_mean_deg"], v[:, 1].mean())
    assert r["theta_arc_min_deg"] == v.min() and r["theta_arc_max_deg"] == v.max()
    early = measure_contact_angles_curved(rot, ph, curve, scene.h, dx, curvature_band=band)
    assert abs(early["left_deg"] - v[0, 0]) > 3.0 and abs(early["right_deg"] - v[0, 1]) > 3.0
    assert "targets_near_met" not in r                  # no comparison in r: no verdict


def test_bench_best_of_picks_the_least_median_run_and_reports_the_spread():
    from verification.bench_step import best_of
    runs = [dict(n=10, us=1.3, us_mean=2.0, pairs=17.0, rebuilds=29.0),
            dict(n=10, us=0.9, us_mean=1.7, pairs=17.5, rebuilds=28.0),
            dict(n=10, us=1.1, us_mean=1.9, pairs=17.2, rebuilds=30.0)]
    b = best_of(runs)
    assert b["us"] == 0.9 and b["us_mean"] == 1.7 and b["rebuilds"] == 28.0     # the best run's own figures
    assert b["us_median_of_runs"] == 1.1 and (b["us_min"], b["us_max"]) == (0.9, 1.3)
    assert b["us_runs"] == [1.3, 0.9, 1.1]
    assert runs[1] == dict(n=10, us=0.9, us_mean=1.7, pairs=17.5, rebuilds=28.0)   # inputs untouched


def test_bench_repeat_table_interleaves_the_repeats_of_every_case(capsys, monkeypatch):
    import types
    import verification.bench_step as bs
    calls = []

    def fake_bench(scene, steps, warmup):
        calls.append(scene)
        return dict(n=100, us=float(len(calls)), us_mean=1.0, pairs=10.0, rebuilds=0.0)

    monkeypatch.setattr(bs, "bench", fake_bench)
    cases = [("floor lump A", lambda i: ("A", i)), ("floor lump B", lambda i: ("B", i)),
             ("default 100x50", lambda i: ("F", i)), ("periodic square droplet", lambda i: ("D", i))]
    rows = bs.repeat_table(types.SimpleNamespace(repeat=3, steps=5, warmup=1), cases)
    order = [("A", "kdk"), ("A", "pc"), ("B", "kdk"), ("B", "pc"), ("F", "kdk"), ("F", "pc"), ("D", "kdk"), ("D", "pc")]
    assert calls == order * 3                     # round after round, every case once per round
    best = {(n, i): r for n, i, r in rows}
    assert best[("floor lump A", "kdk")]["us_runs"] == [1.0, 9.0, 17.0]
    assert best[("floor lump A", "kdk")]["us"] == 1.0 and best[("periodic square droplet", "pc")]["us"] == 8.0
    out = capsys.readouterr().out
    assert "kdk: per-particle cost, largest / smallest floor lump = 3.00" in out     # B's 3 over A's 1
    assert "pc: floor lump 100x50 / periodic square droplet = 0.50" in out         # B's 4 over D's 8
    assert "pc: default 100x50 (measured-angle contact force) / periodic square droplet = 0.75" in out   # 6 / 8


def test_laplace_table_reads_h_over_dx_from_the_record_or_its_override():
    from verification.laplace.table import h_over_dx
    assert h_over_dx(dict(h_factor=1.5, overrides=["h_factor=2"])) == 1.5     # the recorded field wins
    assert h_over_dx(dict(overrides=["background_pressure=0.02", "h_factor=1.5"])) == 1.5
    assert h_over_dx(dict(overrides=["background_pressure=0.02"])) == 1.0 and h_over_dx({}) == 1.0




def test_old_flat_scene_records_are_read_with_the_method_they_ran():
    """verification/methods.py: overrides and scene dicts of the flat scene (before the case + method split) map
    to the dotted method fields; a removed option at its old default is dropped, set otherwise an error; a flat
    scene's method starts from OLD_DEFAULT (Eq. 21, h = dx, 3 layers, line through p)."""
    from refsph.method import Eq21, MeasuredAngleForce
    from refsph.scene import SceneError
    from verification.groove.report import method_fields
    from verification.methods import new_assignments, old_default, scene_from_dict
    assert new_assignments(["h_factor=1.5", "wall_layers=5", "young_sensor=arc", "adjust_variant=young", "mu_l=0.1",
                            "typing_samples=1", "curvature_scheme=paper"]) == [
        "contact.adjust=measured-angle", "numerics.h_factor=1.5", "wall.layers=5", "contact.adjust.sensor=arc",
        "mu_l=0.1", "numerics.curvature=printed"]
    assert new_assignments(["numerics.h_factor=1.5"]) == ["numerics.h_factor=1.5"]
    for bad in ("young_gain=4", "adjust_variant=kink"):
        with pytest.raises(SceneError):
            new_assignments([bad])
    old = dict(kind="groove", name="g", boundary="box", box_x=7.3e-3, box_y=4.5e-3, nx=73, lump_x=3e-3, lump_y=2e-3,
               groove_amplitude=1e-3, groove_wavelength=3.63e-3, theta_eq_deg=60.0, mu_l=0.3, h_factor=1.5,
               wall_layers=5, contact_angle=True, adjust_variant="young", young_sensor="arc",
               young_integral_time=0.02, adjust_delta=1.0, young_gain=1.0, curvature_correction=True,
               wall_pressure="summation", virtual_line_anchor="p")
    sc = scene_from_dict(old)
    a = sc.method.contact.adjust
    assert isinstance(a, MeasuredAngleForce) and a.sensor == "arc" and a.integral_time == 0.02
    assert (sc.numerics.h_factor, sc.method.wall.layers, sc.method.contact.anchor) == (1.5, 5, "p")
    assert scene_from_dict(sc.to_dict()) == sc
    assert method_fields(sc) == dict(adjust="measured-angle", delta=1.0, anchor="p", delta_theta_deg=0.0,
                                     integral_time=0.02, integral_deadband=1.0, sensor="arc")
    none = scene_from_dict(dict(old, adjust_variant="paper", adjust_delta=0.0, delta_theta_deg=-2.0))
    assert isinstance(none.method.contact.adjust, Eq21) and method_fields(none)["adjust"] == "none"
    assert none.method.contact.delta_theta_deg == -2.0
    assert scene_from_dict(dict(old, contact_angle=False, young_integral_time=0.5)).method.contact is None
    od = old_default(sc).method
    assert (od.numerics.h_factor, od.wall.layers, type(od.contact.adjust)) == (1.0, 3, Eq21)


def test_contact_balance_sweep_table_reads_sweep_folders(tmp_path, capsys):
    """verification/contact_balance/sweep_table.py: one row per sweep folder and resolution, the Young angle and
    CPU time per theta_eq, the largest |error| over 60-150 deg and the narrow/wide spread of a model."""
    import json
    from verification.contact_balance.sweep_table import main
    for lump, angles in (("narrow", {60: 61.0, 150: 152.5}), ("wide", {60: 58.0, 150: 149.0})):
        rows = [dict(overrides=dict(theta_eq_deg=t, resolution="50x25"), status="completed", contact_angle_deg=a,
                     error_deg=a - t, cpu_time=10.0) for t, a in angles.items()]
        rows.append(dict(overrides=dict(theta_eq_deg=90, resolution="50x25"), status="unstable",
                         contact_angle_deg=None, error_deg=None, cpu_time=1.0))
        if lump == "wide":           # a finished run that wrote no angle; a task without its CPU time
            rows.append(dict(overrides=dict(theta_eq_deg=30, resolution="50x25"), status="completed",
                             contact_angle_deg=None, error_deg=None, cpu_time=7.0))
            rows.append(dict(overrides=dict(theta_eq_deg=120, resolution="50x25"), status="completed",
                             contact_angle_deg=110.0, error_deg=-10.0, cpu_time=None, wall_time=12.0))
        (tmp_path / f"m_{lump}").mkdir()
        (tmp_path / f"m_{lump}" / "table.json").write_text(json.dumps(rows))
    main([str(tmp_path / "m_narrow"), str(tmp_path / "m_wide")])
    out = capsys.readouterr().out
    assert "| m_narrow | - | 61.00, 10 s | - | - | 152.50, 10 s | 2.50 |" in out
    assert "| m_wide | null, 7 s | 58.00, 10 s | - | 110.00, 12 s wall | 149.00, 10 s | 10.00 |" in out
    assert "m: narrow - wide differ by up to 3.50 deg (2 angles)" in out
    # both lumps in one folder (lump_x / lump_y overrides): one row per lump, narrow first, and their spread
    rows = [dict(overrides=dict(theta_eq_deg=60, resolution="100x50", lump_x=lx, lump_y=ly), status="completed",
                 contact_angle_deg=a, error_deg=a - 60, cpu_time=5.0)
            for lx, ly, a in ((3.8e-3, 0.9e-3, 58.35), (1.3e-3, 2.6e-3, 60.99))]
    (tmp_path / "g0").mkdir()
    (tmp_path / "g0" / "table.json").write_text(json.dumps(rows))
    main([str(tmp_path / "g0")])
    out = capsys.readouterr().out
    assert out.index("| g0 (narrow) | - | 60.99, 5 s |") < out.index("| g0 (wide) | - | 58.35, 5 s |")
    assert "g0: narrow - wide differ by up to 2.64 deg (1 angles)" in out


def test_pareto_front_marks_the_points_no_other_beats_on_both_axes():
    from verification.pareto.front import lever, pareto_front
    cost = [10.0, 20.0, 15.0, 40.0, None, 20.0]
    err = [3.0, 1.0, 3.5, 0.5, 0.1, 1.0]
    # 15 s / 3.5 deg is beaten by 10 s / 3 deg; the two equal points do not beat each other; no cost: never
    assert pareto_front(cost, err) == [True, True, False, True, False, True]
    assert lever({"resolution": "50x25", "numerics.cfl_c": 0.5, "numerics.cfl_s": 0.25,
                  "numerics.cfl_mu": 0.0625}) == "50x25, CFL x0.5"
    assert lever({"box_x": 6e-3, "box_y": 3e-3, "nx": 60}) == "box 6 x 3 mm, nx 60"
    assert lever({"resolution": "50x25", "numerics.c_l": 5.0}) == "50x25, c_l 5.0"


def test_hold_report_measures_the_drift_after_the_rest_time(tmp_path):
    from verification.sessile.hold import report
    p = tmp_path / "hold.csv"
    t = np.arange(0, 0.2001, 0.001)
    theta = np.where(t < 0.02, 70.0 - 500 * t, 60.0 + 1.0 * (t - 0.02))     # settles, then creeps 1 deg/s
    with open(p, "w") as f:
        f.write("t_s,step,young_angle_deg,kinetic_energy_J_per_m,t_rest_s\n")
        for k, (tk, th) in enumerate(zip(t, theta)):
            f.write(f"{tk:.6e},{k},{th:.6f},{1e-9 if tk >= 0.02 else 1e-6:.3e},{'0.02' if tk >= 0.025 else ''}\n")
    r = report(p)
    assert r["t_rest"] == 0.02 and abs(r["holds"] - 10.0) < 1e-9
    assert abs(r["range_deg"] - 0.18) < 1e-6                       # 1 deg/s over 0.18 s
    # the window's 181 samples: means of the first and last 18, 0.163 s apart at 1 deg/s
    assert abs(r["change_deg"] - 0.163) < 0.002 and r["ke_max_after_rest"] == 1e-9
    assert report(p, t_rest=0.1)["range_deg"] < 0.11                # a later t_rest: a shorter window


def test_convergence_order_and_verdict_of_the_finest_error(tmp_path):
    import json as _json
    from verification.contact_balance.convergence import observed_order, read, table
    assert abs(observed_order(4.0, 1.0, 2.0) - 2.0) < 1e-12 and abs(observed_order(-4.0, 2.0, 4.0) - 0.5) < 1e-12
    assert observed_order(None, 1.0) is None and observed_order(1.0, 0.0) is None
    rows = []
    for nx, ang, st in ((50, 62.0, "completed"), (100, 61.0, "completed"), (200, 61.5, "completed"),
                        (200, 60.0, "interrupted")):
        d = tmp_path / f"r{nx}{st}"
        d.mkdir()
        (d / "summary.json").write_text(_json.dumps(dict(scene=dict(theta_eq_deg=60.0, nx=nx, box_x=0.01),
                                                        status=st, contact_angle_deg=ang, steps=1)))
        rows.append(read(d))
    out = table(rows[:3])
    assert "| 60 | 100x50 | completed | 61.00 | +1.00 | 1.00 |" in out        # 2 -> 1 deg as dx halves
    assert "finest |error| 1.50 > 1.00 (missed)" in out
    assert "(met)" in table(rows[:2]) and "interrupted | 60.00 | - |" in table(rows[:2] + rows[3:])
