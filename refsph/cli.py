"""Command line: refsph run [SCENE | scene.toml] [--t-end T | --steps N] [--set FIELD=VALUE ...] [--out DIR]
refsph golden OUT_DIR; refsph compare GOLDEN_DIR PORT_DIR (port conformance kit, see PORTING.md)"""
from __future__ import annotations

import argparse
import signal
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
                        "0: only on SIGINT, SIGTERM or SIGHUP, which always write one)")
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
    if a.cmd == "scenes":
        from .scenes import BUILTIN
        print("built-in scenes: " + ", ".join(BUILTIN))
        print(_scene_help())
        return 0
    old = _startup_signals()
    try:
        return _run_command(a)
    except _Interrupted as e:
        print(f"refsph: interrupted ({e.name}) before the run started: nothing written", file=sys.stderr)
        return 128 + e.signum
    except KeyboardInterrupt:
        print("refsph: interrupted (SIGINT) before the run started or after it ended", file=sys.stderr)
        return 130
    finally:
        for s_, h in old.items():
            signal.signal(s_, h)


class _Interrupted(KeyboardInterrupt):
    """SIGTERM / SIGHUP outside the run loop (start-up): ends the command with one line."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum, self.name = int(signum), signal.Signals(signum).name


def _raise_interrupted(signum, frame):
    raise _Interrupted(signum)


def _startup_signals() -> dict:
    """SIGTERM and SIGHUP raise _Interrupted until the run loop installs its own handlers (run.run)."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {s_: signal.signal(s_, _raise_interrupted) for s_ in (signal.SIGTERM, getattr(signal, "SIGHUP", None))
            if s_ is not None}


MAX_OPTION_COUNT = 2 ** 31 - 1         # --steps, --log-every, --checkpoint-every (rerun stores them as int64)


def _run_command(a) -> int:
    from . import preflight
    try:
        from .scenes import builtin_scene
        if a.resume is not None:
            from .checkpoint import read_checkpoint
            if a.scene is not None or a.set:
                raise SceneError("--resume takes the scene from the checkpoint: give no SCENE and no --set")
            read_checkpoint(a.resume)                     # a clear error now for a missing or broken file
            scene = None                                  # run() takes the scene from the checkpoint
        elif (a.scene or DEFAULT_SCENE).endswith(".toml"):
            scene = preflight.load_scene_file(a.scene)
        else:
            scene = builtin_scene(a.scene or DEFAULT_SCENE)
        if a.resume is None:
            keys = [x.split("=", 1)[0].strip() for x in a.set]
            if "resolution" in keys and "nx" in keys:
                raise SceneError("--set resolution=... and --set nx=... both set nx: give one of them")
            scene = apply_overrides(scene, a.set)
            preflight.check_scene(scene)
        if a.t_end is not None and not 0 < a.t_end < float("inf"):
            raise SceneError(f"--t-end {a.t_end}: must be > 0 s and finite")
        for opt, v, lo in (("--steps", a.steps, 1), ("--log-every", a.log_every, 1),
                           ("--checkpoint-every", a.checkpoint_every, 0)):
            if v is not None and v < lo:
                extra = " (0: only on SIGINT, SIGTERM or SIGHUP)" if opt == "--checkpoint-every" else ""
                raise SceneError(f"{opt} {v}: must be >= {lo}{extra}")
            if v is not None and v > MAX_OPTION_COUNT:
                raise SceneError(f"{opt} {v}: above the limit (allowed range [{lo}, {MAX_OPTION_COUNT}])")
        if a.out:
            out, label = Path(a.out), "--out"
        elif a.resume is not None:
            out, label = Path(a.resume).parent, "--out (the checkpoint's folder)"
        else:
            out, label = Path("logs") / scene.name, "--out (default logs/<scene name>)"
        stages = None
        if a.record_stages is not None:
            from .recording import parse_stages
            stages = parse_stages(a.record_stages)
        from .run import run
        res = run(None if a.resume else scene, out, t_end=a.t_end, steps=a.steps, record=not a.no_record,
                  log_every=a.log_every, progress=not a.quiet, checkpoint_every=a.checkpoint_every, stages=stages,
                  resume=a.resume, out_option=label)
    except (SceneError, CheckpointError) as e:
        print(f"refsph: error: {e}", file=sys.stderr)
        return 2
    problems = list(res.get("write_errors", []))
    rec = res.get("recording") or {}
    if rec.get("status") == "failed":
        problems.append(f"recording {rec['file']} incomplete ({rec.get('error')})")
    if problems:
        print(f"refsph: error: {'; '.join(problems)}", file=sys.stderr)
    if res["status"] == "interrupted":
        return res.get("exit_status", 130)
    return 0 if res["status"] == "completed" and not problems else 1


if __name__ == "__main__":
    sys.exit(main())
