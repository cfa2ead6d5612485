"""The ``vbgen`` console script ends its process without the interpreter's teardown
(``vbgen.cli.console_main``): the exit status is the command's, what it printed arrives
whole, the ``atexit`` handlers run, and a thread still running is waited for as a normal exit
would.

Each case runs ``console_main`` in a new Python process with ``vbgen.cli.main`` replaced by a
small stand-in (what it does is the case), so what is checked is the exit path alone; the
installed console script itself runs real commands in tests/commands/test_packaging.py.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

#: Run in the child: ``body`` becomes the stand-in ``main``'s body; then the console script.
#: ``kept`` is freed only by the interpreter's teardown, which then writes "torn down" into
#: the file TORN_DOWN (in the child's folder): the file tells whether the teardown ran.
CHILD = """\
import atexit, builtins, os, sys, threading, time
import vbgen.cli as cli

class Freed:
    def __del__(self, open=builtins.open, where=os.path.abspath("TORN_DOWN")):
        open(where, "w").write("torn down")

kept = Freed()

def stand_in():
{body}

cli.main = stand_in
cli.console_main()
"""


def _run(body: str, tmp_path) -> subprocess.CompletedProcess:
    return _run_code(CHILD.format(body=textwrap.indent(textwrap.dedent(body), "    ")),
                     tmp_path)


def _run_code(code: str, tmp_path) -> subprocess.CompletedProcess:
    # stdout buffered as a user's shell has it, so the final flush is what delivers it
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=120)


@pytest.mark.parametrize("status", [0, 1, 2, 130])
def test_the_exit_status_is_the_commands(tmp_path, status):
    done = _run(f"return {status}", tmp_path)
    assert done.returncode == status, done.stderr
    assert not (tmp_path / "TORN_DOWN").exists()      # the teardown was skipped


def test_a_normal_exit_would_have_torn_down(tmp_path):
    """The stand-in's check of the teardown works: Python's own exit (``sys.exit``, what
    ``console_main`` does with a thread still running) runs ``Freed.__del__``."""
    done = _run("sys.exit(0)", tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "TORN_DOWN").read_text() == "torn down"


def test_everything_printed_arrives_and_atexit_handlers_run(tmp_path):
    """Half a megabyte to a pipe on each stream, unflushed, and two atexit handlers, one
    registered before the command and one by it: all of it arrives, in order."""
    flag = tmp_path / "atexit.txt"
    done = _run(f"""
        atexit.register(lambda: open({str(flag)!r}, "a").write("early\\n"))
        for i in range(20000):
            print(f"out line {{i:05d}} " + "x" * 10)
            print(f"err line {{i:05d}}", file=sys.stderr)
        atexit.register(lambda: open({str(flag)!r}, "a").write("late\\n"))
        return 0
    """, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    out = done.stdout.splitlines()
    err = done.stderr.splitlines()
    assert out == [f"out line {i:05d} " + "x" * 10 for i in range(20000)]
    assert err == [f"err line {i:05d}" for i in range(20000)]
    # atexit runs the last registered first, as at a normal exit
    assert flag.read_text() == "late\nearly\n"


def test_a_thread_still_running_is_waited_for(tmp_path):
    """A non-daemon thread that outlives the command finishes its work before the process
    ends (a quick exit would cut it off)."""
    done = _run("""
        def late():
            time.sleep(0.5)
            print("the thread finished", flush=True)
        threading.Thread(target=late).start()
        return 3
    """, tmp_path)
    assert done.returncode == 3, done.stderr
    assert done.stdout.splitlines() == ["the thread finished"]


def test_a_daemon_thread_does_not_hold_the_quick_exit(tmp_path):
    """A daemon thread (which a normal exit does not wait for either) leaves the exit quick."""
    done = _run("""
        threading.Thread(target=time.sleep, args=(600,), daemon=True).start()
        print("returned")
        return 0
    """, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "returned\n"
    assert not (tmp_path / "TORN_DOWN").exists()


def test_a_closed_stdout_is_a_failed_exit(tmp_path):
    """stdout closed by its reader before the final flush: status 120 as at Python's own exit
    when that flush fails, not 0, and no traceback."""
    code = CHILD.format(body=textwrap.indent(textwrap.dedent("""
        import os
        sys.stdout.write("x" * 100)       # buffered: the flush at the exit writes it
        os.close(1)                       # the reader is gone
        return 0
    """), "    "))
    done = _run_code(code, tmp_path)
    assert done.returncode == 120, done.stderr
    assert "Traceback" not in done.stderr


def test_a_system_exit_of_the_command_exits_as_before(tmp_path):
    """``vbgen --help`` and argparse's errors end by SystemExit inside main: that exit is
    Python's own, with its status."""
    done = _run("""
        print("usage: ...")
        sys.exit(2)
    """, tmp_path)
    assert done.returncode == 2
    assert done.stdout == "usage: ...\n"


def test_the_console_script_and_python_m_call_console_main():
    """The entry point and ``python -m vbgen`` both go through the quick exit."""
    import importlib.metadata
    from pathlib import Path

    (script,) = [e for e in importlib.metadata.entry_points(group="console_scripts")
                 if e.name == "vbgen"]
    assert script.value == "vbgen.cli:console_main"
    import vbgen
    main_py = (Path(vbgen.__file__).parent / "__main__.py").read_text(encoding="utf-8")
    assert "console_main()" in main_py and "sys.exit(main())" not in main_py
