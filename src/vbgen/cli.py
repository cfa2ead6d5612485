"""The ``vbgen`` command line: ``main(argv) -> int``.

Each sub-command lives in its own module ``vbgen.commands.<name>`` with two functions:
``add_arguments(parser)`` and ``run(args) -> int``. Command modules import only the standard
library at import time and their heavy dependencies inside ``run``, so ``vbgen --help`` is fast.

Exit status: 0 success; 1 a ``--check`` found drift (or a verification failed); 2 bad input
(every problem printed, no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .errors import InputError, VbgenError

#: Sub-commands in the order ``vbgen --help`` lists them.
COMMANDS = ("compile", "modes", "roughness", "simulate", "verify", "sweep", "casestudy")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available sub-command."""
    parser = argparse.ArgumentParser(prog="vbgen", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"vbgen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"vbgen.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"vbgen.commands.{name}":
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


def main(argv: list[str] | None = None) -> int:
    """Run vbgen with ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    if getattr(args, "lift_limits", False):
        from . import limits
        limits.lift()
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        for problem in exc.problems:
            print(f"error: {problem}", file=sys.stderr)
        count = len(exc.problems)
        print(f"vbgen {args.command}: {count} problem{'s' if count != 1 else ''} found; "
              "nothing was written.", file=sys.stderr)
        return 2
    except VbgenError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
