"""Fork a sessile run at one of its checkpoints with some scene fields changed: a controlled experiment, the
same state continued with and without a change.

    python -m verification.notebook.sessile.fork CKPT.npz HISTORY.csv --set FIELD=VALUE [--set ...] --tag NEW [--out-dir D]

Writes D/NEW_checkpoint.npz (the checkpoint's state, its scene with the fields changed) and D/NEW_history.csv (the
history's rows up to the checkpoint's step), so that `sessile.py ... --tag NEW --resume` continues the fork (the
scene of a resumed run is the checkpoint's; its --set arguments are not read).  The changed scene must build the
same particles (its phases and dummies are checked on restore), and the fork is restored once here to check that.
D defaults to the folder of HISTORY.csv.  A field set to the value it has already is refused: that is no fork.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np



def fork(ckpt, history, overrides, tag, out_dir=None):
    """(new checkpoint path, new history path, {field: (old, new)}); see the module docstring."""
    from refsph.checkpoint import load_checkpoint, read_checkpoint, save_checkpoint
    from refsph.scene import Scene, SceneError, apply_overrides
    arrays, meta = read_checkpoint(ckpt)
    old = Scene.from_dict(meta["scene"])
    new = apply_overrides(old, overrides)
    before = {name: v for name, v, _, _ in Scene.field_table(old)}      # case fields and dotted method fields
    after = {name: v for name, v, _, _ in Scene.field_table(new)}
    changed = {k: (before.get(k), after.get(k)) for k in {**before, **after} if before.get(k) != after.get(k)}
    if not changed:
        raise SceneError(f"--set {' '.join(overrides)}: changes no field of the checkpoint's scene (no fork)")
    out_dir = Path(out_dir) if out_dir is not None else Path(history).parent
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{tag}_checkpoint.npz"
    sim, run_state = load_checkpoint(ckpt)
    sim.scene = new                                   # the restored state under the new settings
    save_checkpoint(path, sim, run_state)
    meta2 = read_checkpoint(path)[1]
    if meta2["scene"] != new.to_dict() or meta2["step"] != meta["step"]:
        raise RuntimeError(f"{path}: the fork's scene or step was not written as asked")
    load_checkpoint(path)                             # restores under the new scene (same particles) or raises
    lines = Path(history).read_text().splitlines()
    head, rows = lines[0], [r for r in lines[1:] if r and int(r.split(",")[8]) <= meta["step"]]
    hist = out_dir / f"{tag}_history.csv"
    hist.write_text(head + "\n" + "".join(r + "\n" for r in rows))
    return path, hist, changed


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoint")
    p.add_argument("history")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", required=True)
    p.add_argument("--tag", required=True)
    p.add_argument("--out-dir", default=None)
    a = p.parse_args(argv)
    from refsph.scene import SceneError
    try:
        path, hist, changed = fork(a.checkpoint, a.history, a.set, a.tag, a.out_dir)
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"forked {a.checkpoint} -> {path} ({', '.join(f'{k} {o!r} -> {n!r}' for k, (o, n) in changed.items())});"
          f" history rows to its step -> {hist}")
    print(json.dumps({k: n for k, (o, n) in changed.items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
