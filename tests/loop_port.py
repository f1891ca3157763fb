"""Run the plain-loop port (tests/loop_reference.py) on every case of a golden directory and write its outputs
in the port layout, so `refsph compare` can be run on it by hand:

    refsph golden logs/golden && python -m tests.loop_port logs/golden logs/loop_port
    refsph compare logs/golden logs/loop_port

On the curved floor (groove-mid) the port takes the contact-line stages from the golden data and does not
write them: compare reports boundary_particles, triple_points and dummy_typing missing there.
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
        contact = None
        if "triple_points" in c["stages"] and not loops.computes_contact(c["scene"]):   # a curved floor: the
            # golden contact points and typing (on a flat floor the loops compute them from input.npz)
            contact = dict(wall_colour=np.load(Path(golden) / case / "dummy_typing.npz")["wall_colour"].tolist(),
                           triple_points={k: v.tolist() for k, v in
                                          np.load(Path(golden) / case / "triple_points.npz").items()})
        loops.write_port(loops.run_step(inp, c["scene"], contact), port, case)
        print(f"wrote {port}/{case}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
