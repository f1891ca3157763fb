"""Command line: refsph run [SCENE | scene.toml] [--preset NAME] [--set FIELD=VALUE ...] [--t-end T | --steps N]
[--out DIR] [--show]; refsph sweep SWEEP.toml [--workers N | --scheduler ADDRESS]; refsph presets; refsph scenes; refsph check / replay RUN.rrd; refsph golden OUT_DIR;
refsph compare GOLDEN_DIR PORT_DIR (port conformance kit, docs/porting.md)"""
from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from .checkpoint import CheckpointError
from .scene import Scene, SceneError, apply_overrides


def _scene_help(scene: Scene | None = None, title: str = "the default scene"):
    scene = scene or _default_scene()
    rows = [f"  {n:<32} {d!r:<14} [{u}] {doc}" for n, d, u, doc in Scene.field_table(scene)]
    return (f"fields of {title} with its values (--set FIELD=VALUE; method fields by dotted path; model slots "
            f"'wall', 'contact', 'contact.adjust' take a model name; also 'resolution=NXxNY' (the paper's spacing dx = 10 mm / NX, nx = box_x/dx), 'preset=NAME'):\n"
            + "\n".join(rows))


def _default_scene():
    from .scenes import builtin_scene
    return builtin_scene(DEFAULT_SCENE)


def _help_scene(argv):
    """The scene `refsph run ... --help` is about: the SCENE argument, --preset and --set of argv (best effort;
    the default scene if they do not resolve)."""
    from .scenes import builtin_scene
    args = list(sys.argv[1:] if argv is None else argv)
    if "run" not in args:
        return None, "the default scene"
    rest = args[args.index("run") + 1:]
    name, preset_name, sets = None, None, []
    k = 0
    while k < len(rest):
        t = rest[k]
        if t in ("--preset", "--set") and k + 1 < len(rest):
            (sets.append(rest[k + 1]) if t == "--set" else None)
            preset_name = rest[k + 1] if t == "--preset" else preset_name
            k += 2
            continue
        if not t.startswith("-") and name is None:
            name = t
        k += 1
    try:
        from .preflight import load_scene_file          # the file checks first: a pipe or huge file is not read
        scene = (load_scene_file(name) if name and name.endswith(".toml")
                 else builtin_scene(name or DEFAULT_SCENE, preset_name))
        return apply_overrides(scene, sets), f"scene {name or DEFAULT_SCENE!r}"
    except (SceneError, OSError):
        return None, "the default scene"


def _presets_text():
    from .method import PAPER_FIXES, PRESETS
    out = []
    for name, m in PRESETS.items():
        out.append(f"preset {name!r}" + (" (the default of refsph run)" if name == "refsph" else "") + ":")
        out += ["  " + line for line in m.describe().split("\n")]
    out.append("the 'paper' preset's fixes (the printed method cannot run without them):")
    out += [f"  - {f}" for f in PAPER_FIXES]
    return "\n".join(out)


def _record_stages():
    from .recording import STAGES
    return list(STAGES)


DEFAULT_SCENE = "fig9"          # `refsph run` with no scene


def main(argv=None):
    p = argparse.ArgumentParser(prog="refsph", description="Reference 2D multiphase SPH with contact angles")
    sub = p.add_subparsers(dest="cmd", required=True)
    help_scene, help_title = _help_scene(argv)
    r = sub.add_parser("run", help="run a scene", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog=_scene_help(help_scene, help_title))
    r.add_argument("scene", nargs="?", default=None,
                   help="built-in scene (fig9, square-drop, sessile, groove) or a .toml file (default: fig9, the "
                        "paper's Fig. 9 case run to rest)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--t-end", type=float, help="physical end time in s (default: the scene's t_end)")
    g.add_argument("--steps", type=int, help="number of time steps")
    r.add_argument("--preset", metavar="NAME", help="method preset: paper (as printed) or refsph (recommended, the "
                   "default); `refsph presets` shows both")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a case field (theta_eq_deg=90) or a method field (numerics.h_factor=1.5, wall=adami, "
                        "contact.adjust=eq21)")
    r.add_argument("--show", action="store_true", help="print the resolved scene, method and stage list; do not run")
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
    sub.add_parser("presets", help="show the method presets (paper, refsph) and what each resolves to")
    sp = sub.add_parser("stages", help="the stage list of a step for a scene (the one the solver runs), as text or "
                        "a Markdown table (docs/porting.md)")
    sp.add_argument("scene", nargs="?", default=None, help="built-in scene or .toml (default: fig9)")
    sp.add_argument("--preset", metavar="NAME", help="method preset (paper, refsph)")
    sp.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a field")
    sp.add_argument("--markdown", action="store_true", help="a Markdown table with each stage's output arrays")
    sw = sub.add_parser("sweep", help="run a grid of scenes / method settings (SWEEP.toml) as independent tasks on "
                        "Dask distributed; a re-run skips finished tasks and resumes interrupted ones")
    sw.add_argument("sweep", help="the sweep file (scene, [fixed], [grid], [[cases]], out; refsph.sweep)")
    sw.add_argument("--workers", type=int, metavar="N", help="local cluster of N worker processes, one thread each "
                    "(default: all cores)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="use the existing Dask cluster at ADDRESS "
                    "(tcp://host:8786); its workers must import refsph and see the output folder")
    sw.add_argument("--out", help="the sweep's folder (default: the file's `out`, else logs/sweeps/<file stem>)")
    sw.add_argument("--retry-failed", action="store_true", help="run unstable tasks again (by default a re-run "
                    "skips them as it skips completed ones)")
    sw.add_argument("--show", action="store_true", help="list the tasks (folder and overrides); do not run")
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
    ck.add_argument("--quiet", action="store_true", help="no progress lines")
    pl = sub.add_parser("plot", help="picture of a run: final particles over the Young-Laplace drop, kinetic "
                        "energy and contact angles against time (PNG and SVG)")
    pl.add_argument("run_dir", metavar="RUN_DIR", help="a folder written by refsph run (summary.json, state.npz, run.rrd)")
    pl.add_argument("--out", help="output path without extension (default RUN_DIR/plot: plot.png and plot.svg)")
    a = p.parse_args(argv)
    if a.cmd == "plot":
        from .plot import command as plot_command
        return plot_command(a)
    if a.cmd in ("golden", "compare"):
        return golden_main(a) if a.cmd == "golden" else compare_main(a)
    if a.cmd == "sweep":
        from .sweep import main as sweep_main
        return sweep_main(a)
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
        if a.cmd == "presets":
            print(_presets_text())
            return 0
        if a.cmd == "stages":
            from .scenes import builtin_scene
            name = a.scene or DEFAULT_SCENE
            scene = preflight.load_scene_file(name) if name.endswith(".toml") else builtin_scene(name, a.preset)
            if a.preset and name.endswith(".toml"):
                scene = apply_overrides(scene, [f"preset={a.preset}"])
            scene = apply_overrides(scene, a.set)
            from .pipeline import stage_table
            print(stage_table(scene, markdown=a.markdown))
            return 0
        from .scenes import builtin_scene
        if a.resume is not None:
            from .checkpoint import read_checkpoint
            if a.scene is not None or a.set:
                raise SceneError("--resume takes the scene from the checkpoint: give no SCENE and no --set")
            read_checkpoint(a.resume)                     # a clear error now for a missing or broken file
            scene = None                                  # run() takes the scene from the checkpoint
        elif (a.scene or DEFAULT_SCENE).endswith(".toml"):
            scene = preflight.load_scene_file(a.scene)
            if a.preset is not None:
                scene = apply_overrides(scene, [f"preset={a.preset}"])
        else:
            scene = builtin_scene(a.scene or DEFAULT_SCENE, a.preset)
        if a.resume is None:
            keys = [x.split("=", 1)[0].strip() for x in a.set]
            if "resolution" in keys and "nx" in keys:
                raise SceneError("--set resolution=... and --set nx=... both set nx: give one of them")
            scene = apply_overrides(scene, a.set)
        if a.show:
            if a.resume is not None:
                raise SceneError("--show prints a scene given by SCENE / --set, not a checkpoint's")
            from .pipeline import build_step
            print(scene.describe())
            print("method:\n  " + scene.method.describe().replace("\n", "\n  "))
            print("stages:\n  " + "\n  ".join(f"{st.name:<20} {st.implementation:<40} {st.equation}"
                                                for st in build_step(scene, scene.boundary == "box")))
            return 0
        if a.resume is None:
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
    if not a.quiet:
        print(f"picture of the run: refsph plot {out}", flush=True)
    if res["status"] == "interrupted":
        return res.get("exit_status", 130)
    return 0 if res["status"] == "completed" and not problems else 1


def entry(argv=None):
    """The `refsph` command: main(), then the process exit. If a recording's writer died, rerun's own clean-up
    at exit (disconnect, orphan sweep) waits without a bound for that writer, so the process ends with
    os._exit once every file refsph writes is closed and the streams are flushed."""
    code = main(argv)
    from refsph.recording import writer_abandoned
    if writer_abandoned():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


if __name__ == "__main__":
    sys.exit(entry())
