"""Print the bad-input table (docs/limitations.md points here): every case of tests/test_bad_input.py run
through `refsph.cli.main` in-process, with its exit code and the error line it printed.

    python -m tests.bad_input_table > logs/bad_input_table.md
"""
import contextlib
import io
import sys
import tempfile
from pathlib import Path

from refsph.cli import main
from tests import test_bad_input as cases


def run(argv, tmp):
    """(exit code, the error line, whether a traceback escaped or was printed)."""
    argv = [a.replace("{tmp}", str(tmp)) for a in argv]
    err, out = io.StringIO(), io.StringIO()
    tb = False
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
        except BaseException as e:                  # noqa: BLE001  (counted: the table must show none)
            rc, tb = f"traceback ({type(e).__name__})", True
            print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
    text = err.getvalue() + out.getvalue()
    tb = tb or "Traceback" in text
    lines = [ln for ln in text.splitlines() if "error:" in ln]
    return rc, lines[0] if lines else "(no error line)", tb


def _plain(text):
    """Printable text (a non-UTF-8 argument is shown with backslash escapes)."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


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
        codes, tracebacks = {}, []
        for k, (name, argv, _) in enumerate(cases.CASES, 1):
            rc, msg, tb = run(argv, tmp)
            codes[rc] = codes.get(rc, 0) + 1
            if tb:
                tracebacks.append(name)
            msg = _plain(msg.replace(str(tmp), "DIR").replace("|", "\\|"))
            if len(msg) > 160:
                msg = msg[:157] + "..."
            cmd = " ".join(["refsph"] + [a.replace("{tmp}", "DIR") if len(a) < 120 else a[:40].replace("{tmp}", "DIR")
                                         + f"...({len(a)} characters)" for a in argv])
            cmd = _plain(cmd).replace("|", "\\|")
            print(f"| {k} | {name} | `{cmd}` | {rc} | `{msg}` |")
        print()
        print(f"{len(cases.CASES)} cases; exit codes " + ", ".join(f"{c}: {n}" for c, n in codes.items()) +
              f"; {len(tracebacks)} tracebacks" + (f" ({', '.join(tracebacks)})" if tracebacks else ""))


if __name__ == "__main__":
    main_table()
