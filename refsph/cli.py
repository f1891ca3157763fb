"""Command line: refsph run [SCENE | scene.toml] [--t-end T | --steps N] [--set FIELD=VALUE ...] [--out DIR]
refsph golden OUT_DIR; refsph compare GOLDEN_DIR PORT_DIR (port conformance kit, see PORTING.md)"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .checkpoint import CheckpointError
from .scene import Scene, SceneError, apply_overrides, load_toml


def _scene_help():
    rows = [f"  {n:<22} {d!r:<12} [{u}] {doc}" for n, d, u, doc in Scene.field_table()]
    return "scene fields (--set FIELD=VALUE; also 'resolution=NXxNY'):\n" + "\n".join(rows)


def _record_stages():
    from .recording import STAGES
    return list(STAGES)


DEFAULT_SCENE = "fig9"          # `refsph run` with no scene


def main(argv=None):
    p = argparse.ArgumentParser(prog="refsph", description="Reference 2D multiphase SPH with contact angles")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a scene", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog=_scene_help())
    r.add_argument("scene", nargs="?", default=None,
                   help="built-in scene (fig9, square-drop, sessile, groove) or a .toml file (default: fig9, the "
                        "paper's Fig. 9 case run to rest)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--t-end", type=float, help="physical end time in s (default: the scene's t_end)")
    g.add_argument("--steps", type=int, help="number of time steps")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a scene field")
    r.add_argument("--out", help="output folder (default: logs/<scene name>)")
    r.add_argument("--no-record", action="store_true", help="do not write the rerun recording")
    r.add_argument("--log-every", type=int, help="particle fields in the recording every K steps (default: ~200 frames)")
    r.add_argument("--quiet", action="store_true", help="no progress lines")
    r.add_argument("--record-stages", metavar="LIST",
                   help="comma-separated stages to record (default all): " + ", ".join(_record_stages()))
    r.add_argument("--checkpoint-every", type=int, metavar="N",
                   help="write OUT/checkpoint.npz every N steps (default: about 10%% of the run, 100-10000 steps; "
                        "0: only on SIGINT, which always writes one)")
    r.add_argument("--resume", metavar="CHECKPOINT",
                   help="continue the run saved in CHECKPOINT (its scene; bit for bit the uninterrupted run); "
                        "default --out: the checkpoint's folder, default end: the saved run's")
    sub.add_parser("scenes", help="list the built-in scenes and the scene fields")
    from .golden import add_subcommands, compare_main, golden_main
    add_subcommands(sub)                      # refsph golden / refsph compare (port conformance kit)
    rp = sub.add_parser("replay", help="open a recording (run.rrd) in the rerun viewer (web viewer without a display)")
    rp.add_argument("recording", help="a .rrd file written by refsph run")
    rp.add_argument("--web", action="store_true", help="serve the web viewer even with a display")
    rp.add_argument("--web-port", type=int, default=9090, help="web viewer HTTP port (default 9090)")
    rp.add_argument("--grpc-port", type=int, default=9876, help="viewer data port (default 9876)")
    rp.add_argument("--dry-run", action="store_true", help="print the viewer command, do not start it")
    ck = sub.add_parser("check", help="re-simulate a recording from its stored scene and initial state and compare "
                        "every logged stage at every logged step")
    ck.add_argument("recording", help="a .rrd file written by refsph run")
    ck.add_argument("--tol", type=float, default=1e-9, help="largest allowed relative deviation (default 1e-9)")
    ck.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="re-simulate with a changed scene field (the check then shows its effect)")
    a = p.parse_args(argv)
    if a.cmd in ("golden", "compare"):
        return golden_main(a) if a.cmd == "golden" else compare_main(a)
    if a.cmd in ("replay", "check"):
        from .replay import command
        return command(a)
    try:
        if a.cmd == "scenes":
            from .scenes import BUILTIN
            print("built-in scenes: " + ", ".join(BUILTIN))
            print(_scene_help())
            return 0
        from .scenes import builtin_scene
        if a.resume is not None:
            from .checkpoint import read_checkpoint
            if a.scene is not None or a.set:
                raise SceneError("--resume takes the scene from the checkpoint: give no SCENE and no --set")
            read_checkpoint(a.resume)                     # a clear error now for a missing or broken file
            scene = None                                  # run() takes the scene from the checkpoint
        elif (a.scene or DEFAULT_SCENE).endswith(".toml"):
            scene = load_toml(a.scene)
        else:
            scene = builtin_scene(a.scene or DEFAULT_SCENE)
        if a.resume is None:
            scene = apply_overrides(scene, a.set)
        if a.t_end is not None and not 0 < a.t_end < float("inf"):
            raise SceneError(f"--t-end {a.t_end}: must be > 0 s and finite")
        if a.steps is not None and a.steps < 1:
            raise SceneError(f"--steps {a.steps}: must be >= 1")
        if a.log_every is not None and a.log_every < 1:
            raise SceneError(f"--log-every {a.log_every}: must be >= 1")
        if a.checkpoint_every is not None and a.checkpoint_every < 0:
            raise SceneError(f"--checkpoint-every {a.checkpoint_every}: must be >= 0 (0: only on SIGINT)")
        if a.out:
            out = Path(a.out)
        elif a.resume is not None:
            out = Path(a.resume).parent
        else:
            out = Path("logs") / scene.name
        if out.exists() and not out.is_dir():
            raise SceneError(f"--out {str(out)!r}: exists and is not a directory")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SceneError(f"--out {str(out)!r}: cannot be created ({e.strerror})") from None
        stages = None
        if a.record_stages is not None:
            from .recording import parse_stages
            stages = parse_stages(a.record_stages)
    except (SceneError, CheckpointError) as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
    from .run import run
    try:
        res = run(None if a.resume else scene, out, t_end=a.t_end, steps=a.steps, record=not a.no_record,
                  log_every=a.log_every, progress=not a.quiet, checkpoint_every=a.checkpoint_every, stages=stages,
                  resume=a.resume)
    except CheckpointError as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
    return 0 if res["status"] == "completed" else (130 if res["status"] == "interrupted" else 1)


if __name__ == "__main__":
    sys.exit(main())
