"""Print the bad-input table (docs/limitations.md points here): every case of tests/test_bad_input.py run
through `refsph.cli.main` in-process, with its exit code and the error line it printed.

    python -m tests.bad_input_table > logs/bad_input_table.md
"""
import contextlib
import io
import tempfile
from pathlib import Path

from refsph.cli import main
from tests import test_bad_input as cases


def run(argv, tmp):
    argv = [a.replace("{tmp}", str(tmp)) for a in argv]
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
    lines = [ln for ln in (err.getvalue() + out.getvalue()).splitlines() if "error:" in ln]
    return rc, lines[0] if lines else "(no error line)"


def main_table():
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "in").mkdir()
        tmp = cases.make_bad_files(Path(d) / "in")
        work = Path(d) / "cwd"
        work.mkdir()
        import os
        os.chdir(work)
        print("| # | case | command line | exit | error message |")
        print("|---|---|---|---|---|")
        for k, (name, argv, _) in enumerate(cases.CASES, 1):
            rc, msg = run(argv, tmp)
            msg = msg.replace(str(tmp), "DIR").replace("|", "\\|")
            if len(msg) > 160:
                msg = msg[:157] + "..."
            cmd = " ".join(["refsph"] + [a.replace("{tmp}", "DIR") for a in argv]).replace("|", "\\|")
            print(f"| {k} | {name} | `{cmd}` | {rc} | `{msg}` |")


if __name__ == "__main__":
    main_table()
