"""Run the plain-loop port (tests/loop_reference.py) on every case of a golden directory and write its outputs
in the port layout, so `refsph compare` can be run on it by hand:

    refsph golden logs/golden && python -m tests.loop_port logs/golden logs/loop_port
    refsph compare logs/golden logs/loop_port

It reads only each case's input.npz and the scene of the manifest, and writes every stage of every case,
the contact-line stages included (flat floors and the curved floor of groove-mid).
"""
import json
import sys
from pathlib import Path

import numpy as np

try:
    from tests import loop_reference as loops
except ImportError:                      # run as a file: python tests/loop_port.py
    import loop_reference as loops


def main(golden, port):
    m = json.loads((Path(golden) / "manifest.json").read_text())
    for case, c in m["cases"].items():
        inp = dict(np.load(Path(golden) / case / "input.npz"))
        loops.write_port(loops.run_step(inp, c["scene"]), port, case)
        print(f"wrote {port}/{case}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
