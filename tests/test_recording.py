import numpy as np
import pytest

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from refsph.recording import Recorder  # noqa: E402
from refsph.scene import Scene  # noqa: E402
from refsph.simulation import Simulation  # noqa: E402


def test_recording_holds_stages_and_solver_values(tmp_path):
    rr.set_strict_mode(True)
    sim = Simulation(Scene(kind="square-drop", name="rec", boundary="periodic", box_x=2.4e-3, box_y=2.4e-3, nx=24,
                           lump_x=1.2e-3, lump_y=1.2e-3, gravity=0.0))
    path = tmp_path / "run.rrd"
    rec = Recorder(path, sim, log_every=5)
    snap = {}
    for _ in range(10):
        sim.step()
        rec.log_step()
        if sim.step_count % 5 == 0:
            order = np.argsort(sim.fluid_props["ids"])
            snap[sim.step_count] = (sim.x[order].copy(), sim.last_eval.pressure[:sim.nf][order].copy())
    rec.close("test done")
    store = RrdReader(str(path)).store()
    chunks = store.stream().filter(content="/particles", is_static=False).to_chunks()
    seen = set()
    for c in chunks:
        rb = c.to_record_batch()
        b = {k: rb.column(k).to_pylist() for k in ("step", "ids", "Points2D:positions", "pressure")}
        for k, step in enumerate(b["step"]):
            if step not in snap:
                continue
            ids = np.asarray(b["ids"][k], dtype=int)
            pos = np.asarray(b["Points2D:positions"][k], dtype=float).reshape(-1, 2)
            pres = np.asarray(b["pressure"][k], dtype=float)
            x, P = snap[step]
            assert np.allclose(pos, x[ids], rtol=1e-6, atol=1e-9)          # float32 storage
            assert np.allclose(pres, P[ids], rtol=1e-6)
            seen.add(step)
    assert seen == {5, 10}
    ents = {str(c.entity_path) for c in store.stream().to_chunks()}
    for e in ("/particles", "/stages/normals", "/stages/surface_tension", "/scalars/dt", "/scene", "/status"):
        assert e in ents
    assert len(RrdReader(str(path)).blueprints()) >= 1
