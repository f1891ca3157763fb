"""Fuzzed scenes (hypothesis): random small scenes over theta_eq 20-160 deg, density ratios 1-1000, viscosity
ratios 1-100, surface tension, gravity on/off, lump sizes and positions, periodic and walled boxes, flat and
sinusoidal floors (Eq. 28: the groove scene with random amplitude and wavelength), small
random position perturbations.  Each must keep every invariant (Simulation.check_invariants every step, the
dt floor) and keep its kinetic energy below KE_FACTOR times the energy it can release,

    E_release = sigma L_interface + E_wetting + sum_i m_i g (y_i - y_floor) + sum_i V_i (P_i - P_b)^2 / (2 rho_i c_i^2)

(surface energy of the initial lump, wetting energy the contact-angle method can release, gravitational
energy above the floor, acoustic energy of the initial density deviations).  E_release is an upper bound of
what the physics can turn into kinetic energy (factor 1); KE_FACTOR = 2 leaves room for the spurious
currents of the h = dx lattice (README, known limitations) and still stops any blow-up.  The report of the
marked group counts the scenes above factor 1.  The default run takes a small sample (few scenes, few
steps); `pytest -m fuzz -s` runs many scenes for thousands of steps and prints the figures."""
import math
import os
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from refsph import LIQUID
from refsph.method import PRESETS, with_override
from refsph.scene import Scene, SceneError, apply_overrides
from refsph.simulation import InstabilityError, Simulation

DX = 1e-4
KE_FACTOR = 2.0
# the method the fuzzing was set up for: h = dx, three dummy layers, Eq. 21 with the line through p
METHOD = {"numerics.h_factor": 1.0, "wall.layers": 3, "contact": "virtual-interface", "contact.adjust": "eq21"}


@st.composite
def scenes(draw, max_cells=36):
    """A valid small Scene (a few hundred to about a thousand fluid particles)."""
    layout = draw(st.sampled_from(["periodic drop", "box drop", "sessile", "groove"]))
    nx = draw(st.integers(16, max_cells))
    ny = draw(st.integers(16, max_cells))
    lx = draw(st.integers(5, nx - 5))
    ly = draw(st.integers(5, ny - (0 if layout in ("sessile", "groove") else 5)))
    free = (nx - lx) // 2
    off = draw(st.integers(-free, free))
    ratio = 10 ** draw(st.floats(0.0, 3.0))
    visc_ratio = 10 ** draw(st.floats(0.0, 2.0))
    gravity = 0.0 if layout == "periodic drop" else draw(st.sampled_from([0.0, 9.81]))
    kw = dict(kind="sessile" if layout == "sessile" else "square-drop", name="fuzz",
              boundary="periodic" if layout == "periodic drop" else "box",
              box_x=nx * DX, box_y=ny * DX, nx=nx, lump_x=lx * DX, lump_y=ly * DX, lump_offset_x=off * DX,
              rho_l=1000.0, rho_g=1000.0 / ratio, mu_l=1e-3, mu_g=1e-3 / visc_ratio,
              sigma=draw(st.floats(0.01, 0.1)), gravity=gravity,
              perturbation=draw(st.sampled_from([0.0, 0.02, 0.05, 0.1])), seed=draw(st.integers(0, 2 ** 16)))
    contact = layout in ("sessile", "groove") and draw(st.sampled_from([True, True, True, False]))  # mostly on
    if layout in ("sessile", "groove"):
        kw.update(theta_eq_deg=draw(st.floats(20.0, 160.0)))
    if layout == "groove":           # sinusoidal floor (Eq. 28): wavelength 12 dx to the box width, amplitude up
        wl = draw(st.integers(12, max(12, nx))) * DX      # to the box's and the dummy layers' limits
        bmax = min(0.25 * ny * DX, 0.9 * wl * wl / (4.0 * math.pi ** 2 * 2.5 * DX))
        b = draw(st.floats(0.1, 1.0)) * bmax
        kw.update(kind="groove", groove_amplitude=b, groove_wavelength=wl,
                  lump_y=min(ny * DX, ly * DX + 2.0 * b))     # the lump top above the crests it may cover
    try:
        m = PRESETS["refsph"]
        no_contact = {**{k: v for k, v in METHOD.items() if not k.startswith("contact")}, "contact": "none"}
        for k, v in (METHOD if contact else no_contact).items():
            m = with_override(m, k, v)
        return Scene(method=m, **kw)
    except SceneError as e:                   # the strategy only builds valid scenes: a rejection is a bug here
        raise AssertionError(f"strategy built an invalid scene: {e}") from None


def interface_length(scene: Scene) -> float:
    """Length per unit depth of the initial liquid-gas interface of the rectangular lump (m); a sessile lump
    has no interface along the floor."""
    return 2 * scene.lump_x + 2 * scene.lump_y - (scene.lump_x if scene.kind in ("sessile", "groove") else 0.0)


def releasable_energy(sim: Simulation) -> float:
    """E_release (J/m) at the initial state: surface + wetting + gravitational (above the floor) + acoustic."""
    s, fp = sim.scene, sim.fluid_props
    e = s.sigma * interface_length(s)
    if sim.contact_on:       # wetting (Young): spreading over the floor (theta < 90) or dewetting it (theta > 90)
        cos_t = math.cos(math.radians(s.theta_eq_deg + s.method.contact.delta_theta_deg))
        arc = math.hypot(1.0, 2 * math.pi * s.groove_amplitude / s.groove_wavelength) if s.kind == "groove" else 1.0
        e += s.sigma * abs(cos_t) * ((s.box_x - s.lump_x) if cos_t > 0 else s.lump_x) * arc   # arc: max slope
    if sim.gravity_vec is not None:
        e += float(np.sum(fp["mass"] * s.gravity * (sim.x[:, 1] - sim.walls.fluid_region[2])))
    ev = sim.evaluate(sim.x, sim.u)
    rho, P = ev.density[:sim.nf], ev.pressure[:sim.nf]
    e += float(np.sum(ev.volume[:sim.nf] * (P - s.p_b) ** 2 / (2 * rho * fp["c"] ** 2)))
    return e


def kinetic_energy(sim: Simulation) -> float:
    ke = sim.kinetic_energy()
    return ke["liquid"] + ke["gas"]


def run_fuzzed(scene: Scene, steps: int) -> dict:
    """Run `steps` steps with every invariant checked each step; raise AssertionError with the scene on any
    violation or once the kinetic energy exceeds E_release."""
    sim = Simulation(scene)
    e_rel = releasable_energy(sim)
    assert e_rel > 0
    ke_max = 0.0
    try:
        for _ in range(steps):
            sim.step()
            ke = kinetic_energy(sim)
            ke_max = max(ke_max, ke)
            assert ke <= KE_FACTOR * e_rel, (f"step {sim.step_count}: kinetic energy {ke:.4g} J/m exceeds "
                                             f"{KE_FACTOR:g} x the releasable energy {e_rel:.4g} J/m; scene {scene}")
    except InstabilityError as e:
        raise AssertionError(f"{e}; scene {scene}") from None
    sim.check_invariants()
    return dict(steps=sim.step_count, ke_ratio=ke_max / e_rel, time=sim.time, nf=sim.nf, scene=describe(scene))


def describe(s: Scene) -> str:
    """One line: layout, size, density and viscosity ratios, sigma, g, contact angle, perturbation."""
    layout = "periodic drop" if s.boundary == "periodic" else ("box drop" if s.kind == "square-drop" else s.kind)
    if s.kind == "groove":
        layout += f" b {s.groove_amplitude / s.dx:.1f}dx L {s.groove_wavelength / s.dx:.0f}dx"
    ca = f", theta_eq {s.theta_eq_deg:.0f}" if s.method.contact is not None else ""
    return (f"{layout} {s.nx}x{s.ny} lump {s.lump_x / s.dx:.0f}x{s.lump_y / s.dx:.0f}, rho {s.rho_l / s.rho_g:.3g}:1, "
            f"mu {s.mu_l / s.mu_g:.3g}:1, sigma {s.sigma:.3g}, g {s.gravity:g}{ca}, pert {s.perturbation:g}")


@pytest.mark.parametrize("wall", ["summation", "adami"])
def test_closed_box_drop_under_gravity_away_from_the_walls(wall):
    """Found by the fuzzer (a tall column pulled off the floor and ceiling by surface tension): a phase without
    any fluid-wall pair made np.bincount return int64 and the gravity term of the wall pressure (Adami 2012)
    raised a NumPy casting error inside the step."""
    sc = Scene(kind="square-drop", name="fuzz", boundary="box", box_x=32 * DX, box_y=32 * DX, nx=32,
               lump_x=8 * DX, lump_y=8 * DX, gravity=9.81).override({**METHOD, "wall": wall})
    sim = Simulation(sc)
    ev = sim.evaluate(sim.x, sim.u)
    fluid_rows = ev.pairs.index.i[sim.fw]
    assert not (sim.fluid_props["phase"][fluid_rows] == LIQUID).any()      # the liquid touches no dummy
    r = run_fuzzed(sc, 5)
    assert r["steps"] == 5


@settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(scenes(max_cells=24))
def test_fuzzed_scene_sample_keeps_invariants(scene):
    """Default run: a small derandomized sample, 20 steps each."""
    r = run_fuzzed(scene, 20)
    assert r["steps"] == 20


FUZZ_EXAMPLES = int(os.environ.get("REFSPH_FUZZ_EXAMPLES", "60"))
FUZZ_STEPS = int(os.environ.get("REFSPH_FUZZ_STEPS", "2000"))
FUZZ_SET = [a for a in os.environ.get("REFSPH_FUZZ_SET", "").split(",") if a]   # e.g. "wall_pressure=adami"
FUZZ_LOG = []


@pytest.mark.fuzz
@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True, phases=[Phase.generate],
          suppress_health_check=list(HealthCheck))
@given(scenes())
def test_fuzzed_scenes_long(scene):
    """Marked group (pytest -m fuzz): REFSPH_FUZZ_EXAMPLES scenes (60), REFSPH_FUZZ_STEPS steps each (2000),
    REFSPH_FUZZ_SET comma-separated FIELD=VALUE overrides applied to every scene.
    Every scene runs; failures are collected and reported by test_fuzz_report (which fails on any)."""
    t0 = time.perf_counter()
    scene = apply_overrides(scene, FUZZ_SET)
    try:
        r = run_fuzzed(scene, FUZZ_STEPS)
        FUZZ_LOG.append(dict(ok=True, **r, wall=time.perf_counter() - t0))
    except AssertionError as e:
        FUZZ_LOG.append(dict(ok=False, reason=f"{describe(scene)}: {str(e).split('; scene')[0]}"))


@pytest.mark.fuzz
def test_fuzz_report():
    """The figures of the marked group; fails if any fuzzed scene failed."""
    if not FUZZ_LOG:
        pytest.fail("test_fuzzed_scenes_long did not run: pytest -m fuzz tests/test_fuzz.py")
    ok = [r for r in FUZZ_LOG if r["ok"]]
    bad = [r["reason"] for r in FUZZ_LOG if not r["ok"]]
    lines = [f"fuzz{' (' + ','.join(FUZZ_SET) + ')' if FUZZ_SET else ''}: {len(FUZZ_LOG)} scenes x {FUZZ_STEPS} steps: {len(ok)} kept every invariant, {len(bad)} failed; "
             f"{sum(r['steps'] for r in ok)} steps in the passing runs ({sum(r['nf'] for r in ok)} fluid particles "
             f"in all), max KE/E_release {max((r['ke_ratio'] for r in ok), default=math.nan):.3g} "
             f"(above 1 in {sum(r['ke_ratio'] > 1 for r in ok)}), wall {sum(r['wall'] for r in ok):.0f} s"]
    lines += [f"  ok  KE/E_release {r['ke_ratio']:.3f}  {r['scene']}" for r in ok]
    lines += [f"  FAILED: {b}" for b in bad]
    print("\n".join(lines))
    assert not bad, "\n".join(lines)
