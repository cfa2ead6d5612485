"""The ``vbgen`` command line: ``main(argv) -> int``.

Each sub-command lives in its own module ``vbgen.commands.<name>`` with two functions:
``add_arguments(parser)`` and ``run(args) -> int``. Command modules import only the standard
library at import time and their heavy dependencies inside ``run``, so ``vbgen --help`` is fast.

Exit status: 0 success; 1 a ``--check`` found drift (or a verification failed); 2 bad input
(every problem printed, no traceback); 130 interrupted (Ctrl-C, or SIGTERM, which ``main`` turns
into the same KeyboardInterrupt while it runs, so a run killed either way keeps its results so
far, marked incomplete, as each command's help says).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
import threading

from . import __version__
from .errors import InputError, VbgenError

#: At most this many problems are printed (then their count).
MAX_PRINTED_PROBLEMS = 200

#: Sub-commands in the order ``vbgen --help`` lists them. A name with '-' lives in the module
#: with '_' (``export-vtk`` in ``vbgen.commands.export_vtk``).
COMMANDS = ("examples", "compile", "simulate", "rerun", "sweep", "casestudy", "modes",
            "influence", "roughness", "export-vtk", "verify")

#: Commands that run the time loop: they say on stderr when numba compiles for long (a first
#: run, :mod:`vbgen.jitnotice`).
COMPILING = frozenset({"simulate", "rerun", "sweep", "casestudy", "influence", "verify"})

#: The top of ``vbgen --help``: what the tool does, for a user (the module docstring above is
#: for developers).
DESCRIPTION = """\
vbgen simulates vehicles crossing bridges: a vehicle described in YAML is derived symbolically
and compiled to fast code, then run over a finite-element bridge on a rough road; the response
(deflections, section forces, contact forces, accelerations, impact factors) is written to a
folder. Start with `vbgen examples DIR` and run a copied scenario with `vbgen simulate`."""

#: The bottom of ``vbgen --help``: exit status of every command, and where to read more.
EPILOG = """\
Run `vbgen COMMAND --help` for a command's options. Every command that writes a folder takes
it as -o/--outdir OUTDIR.

exit status:
  0    success
  1    the command ran but a result is not good: a check found drift (compile --check: a
       generated module is stale; compile: a generated module failed its self-check; rerun:
       the new results differ from the folder's), a verification case is outside its
       tolerance (verify), or a run stopped early or failed (simulate, rerun, sweep,
       casestudy; what was computed is written, marked incomplete)
  2    bad input: every problem is printed with its file, line, key and a fix, and nothing
       is written
  130  interrupted (Ctrl-C or SIGTERM): the results so far are kept and marked incomplete;
       sweep and casestudy resume where they stopped when run again

documentation: README.md and the docs/ folder of the vbgen repository (scenario format:
docs/scenario-format.md; vehicles: docs/vehicle-format.md; bridges: docs/bridge-format.md)."""


def _formatter(prog: str) -> argparse.HelpFormatter:
    """Descriptions and the epilog as written (their lists and line breaks kept); room for the
    longest command name before its help."""
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=20)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available sub-command."""
    parser = argparse.ArgumentParser(prog="vbgen", description=DESCRIPTION, epilog=EPILOG,
                                     formatter_class=_formatter)
    parser.add_argument("--version", action="version", version=f"vbgen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"vbgen.commands.{name.replace('-', '_')}")
        except ModuleNotFoundError as exc:
            if exc.name == f"vbgen.commands.{name.replace('-', '_')}":
                continue  # command not built yet
            raise
        doc = (module.__doc__ or name).strip().splitlines()[0]
        cmd = sub.add_parser(name, help=doc, description=module.__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(cmd)
        cmd.add_argument("--lift-limits", action="store_true",
                         help="run on purpose beyond the size limits that guard against a "
                              "typo in a size, a time or a range (docs/reliability.md)")
        cmd.set_defaults(_run=module.run)
    return parser


#: Modules whose Python functions compiled (Numba) code calls back while it runs. An exception
#: raised there does not reach Python as itself: Numba reports "SystemError: ... returned a
#: result with an exception set", which no ``except KeyboardInterrupt`` catches.
_CALLED_FROM_COMPILED = ("numba.core.serialize",)


def _raise_interrupt(signum, frame):
    """SIGINT and SIGTERM handler: stop as Ctrl-C does, by KeyboardInterrupt.

    Not inside a function compiled code calls back (see ``_CALLED_FROM_COMPILED``): there the
    signal is sent again a moment later, when Python code of the run is executing again.
    """
    if frame is not None and frame.f_globals.get("__name__") in _CALLED_FROM_COMPILED:
        timer = threading.Timer(0.005, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()
        return
    raise KeyboardInterrupt


@contextlib.contextmanager
def _signals_as_interrupt():
    """SIGTERM, and SIGINT, raise KeyboardInterrupt inside the block, through
    :func:`_raise_interrupt` (main thread only; the handlers before are put back after), so
    ``kill`` stops a run as Ctrl-C does: the results so far written and marked incomplete,
    not lost to the default handler's immediate exit. A signal ignored on purpose (SIG_IGN)
    or handled by someone else's handler is left as it is."""
    wanted = {getattr(signal, "SIGTERM", None): (signal.SIG_DFL,),
              signal.SIGINT: (signal.default_int_handler,)}
    saved = {}
    if threading.current_thread() is threading.main_thread():
        for sig, replaceable in wanted.items():
            if sig is not None and signal.getsignal(sig) in replaceable:
                saved[sig] = signal.signal(sig, _raise_interrupt)
    try:
        yield
    finally:
        for sig, previous in saved.items():
            signal.signal(sig, previous)


def main(argv: list[str] | None = None) -> int:
    """Run vbgen with ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    from .atomic import umask

    umask()   # read once now, before any thread starts (reading it sets it for an instant)
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    if getattr(args, "lift_limits", False):
        from . import limits
        limits.lift()
    with _signals_as_interrupt():
        return _run(args)


def _run(args) -> int:
    """The command's exit status; its errors printed without a traceback."""
    try:
        if args.command in COMPILING:
            from .jitnotice import compile_notice
            with compile_notice(sys.stderr):
                return int(args._run(args) or 0)
        return int(args._run(args) or 0)
    except InputError as exc:
        # a hostile file can hold millions of mistakes: the first ones say what is wrong
        for problem in exc.problems[:MAX_PRINTED_PROBLEMS]:
            print(f"error: {problem}", file=sys.stderr)
        count = len(exc.problems)
        if count > MAX_PRINTED_PROBLEMS:
            print(f"error: ... and {count - MAX_PRINTED_PROBLEMS} more problems of the same "
                  "input (fix these first)", file=sys.stderr)
        print(f"vbgen {args.command}: {count} problem{'s' if count != 1 else ''} found; "
              "nothing was written.", file=sys.stderr)
        return 2
    except VbgenError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"vbgen {args.command}: interrupted", file=sys.stderr)
        return 130


def console_main() -> None:
    """The ``vbgen`` console script and ``python -m vbgen``: :func:`main`, then the process
    ends with its exit status without the interpreter's teardown.

    When a command returns, everything it wrote is closed: files are written whole and renamed
    into place, the NetCDF file is closed by xarray. What a normal exit does after that is tear
    down every module and free the heap (numba's compiled code, matplotlib, xarray): about 1 s
    after a run of the time loop (docs/performance.md, "Fixed costs of a run"), longer than
    some runs. So the ``atexit`` handlers run (logging's flush among them), stdout and stderr
    are flushed, and ``os._exit`` ends the process. With a thread other than daemons still
    running, the exit is the normal one, which waits for it.
    ``main`` itself, which tests and scripts call in their own process, never exits.
    """
    status = main()
    if any(t.is_alive() and not t.daemon for t in threading.enumerate()
           if t is not threading.main_thread()):
        sys.exit(status)
    import atexit

    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):   # a closed pipe (``vbgen ... | head``) or stream
            status = status or 120        # what Python's own exit gives a failed flush
    os._exit(status)


if __name__ == "__main__":  # pragma: no cover
    console_main()
