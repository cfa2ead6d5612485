"""Compile vehicle files into generated Numba modules, or check that those are current.

    vbgen compile VEHICLE.yaml... [-o/--outdir DIR] [--check] [--allow-tensile]

For each vehicle: prints its DOFs, contacts and parameters, the undamped natural frequencies
on rigid ground, the static contact forces and the time of each compiler stage, and writes
``<DIR>/<name>.py`` (default DIR: ``generated/`` under the current folder) atomically and only
if it changed. Every input file is validated and compiled before anything is written: with a
bad file, every problem of every file is reported (exit 2) and nothing is written.

After writing, every module is imported in a child process and each function of its API is
called once with the default parameters (stage 7, :mod:`vbgen.vehicle.selfcheck`). A failure
there is a bug of the compiler, not of the vehicle file: the modules of this call are put back
as they were (or removed if they were new), the failing function is named, and the exit status
is 1.

A vehicle whose static tyre force on level ground is tensile or zero is refused (exit 2) unless
the file says ``allow_tensile: true`` or ``--allow-tensile`` is given.

--check writes nothing: exit 1 with a unified diff if a generated file is stale or missing,
0 if all are current.
"""

from __future__ import annotations

from pathlib import Path


def add_arguments(parser) -> None:
    """Arguments of ``vbgen compile``."""
    parser.add_argument("vehicles", nargs="+", metavar="VEHICLE.yaml", help="vehicle files")
    parser.add_argument("-o", "--outdir", default="generated", metavar="DIR",
                        help="folder of the generated modules (default: generated/)")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 with a diff if a generated file is stale")
    parser.add_argument("--allow-tensile", action="store_true",
                        help="keep a vehicle whose static tyre force is tensile or zero "
                             "(as the file key allow_tensile: true)")


def run(args) -> int:
    """Compile every vehicle, then write (or check) every module."""
    import sys

    from ..errors import InputError, Problem
    from ..outdir import check_writable

    if not args.check:   # before compiling: a DIR that cannot be written is known at once
        check_writable(args.outdir, "-o")
    from ..vehicle.compiler import compile_file, write_result

    results, problems = [], []
    for path in args.vehicles:
        try:
            results.append(compile_file(path, allow_tensile=args.allow_tensile))
        except InputError as exc:  # collect every file's problems before reporting
            problems.extend(exc.problems)
    names = {}
    for r in results:
        if r.blocks.name in names:
            from ..errors import Problem
            problems.append(Problem(r.source, None, "name",
                                    f"vehicle name '{r.blocks.name}' is also used by "
                                    f"{names[r.blocks.name]}; both would write {r.blocks.name}.py",
                                    "give each vehicle file a different 'name'"))
        names[r.blocks.name] = r.source
    if problems:
        raise InputError(problems)

    drift = 0
    before: dict[Path, str | None] = {}
    for r in results:
        target = Path(args.outdir) / f"{r.blocks.name}.py"
        if target.exists() and not target.is_file():
            raise InputError(Problem("command line", None, "-o", f"{target} is not a file "
                                     "(a folder or a device), so the module cannot be written there",
                                     "remove it, or give another -o"))
        before[target] = target.read_text(encoding="utf-8") if target.exists() else None
        res = write_result(r, args.outdir, check=args.check)
        print(r.summary())
        if res.drift:
            drift += 1
            sys.stdout.write(res.diff)
            print(f"{res.path} is {res.status}; refresh with: {res.refresh}")
        print()
    if not args.check and not _selfcheck(results, args.outdir, before):
        return 1
    if args.check:
        print(f"vbgen compile --check: {drift} of {len(results)} generated modules stale or "
              "missing" if drift else f"vbgen compile --check: all {len(results)} generated "
              "modules are current")
    return 1 if drift else 0


def _selfcheck(results, out_dir, before: dict) -> bool:
    """Stage 7 on every module just written; on a failure, restore what was there before."""
    import sys

    from ..atomic import write_atomic
    from ..vehicle.selfcheck import check_written

    failures = check_written(out_dir, [r.blocks.name for r in results])
    if not failures:
        print(f"self-check: every function of {len(results)} generated module"
              f"{'s' if len(results) != 1 else ''} ran with the default parameters")
        return True
    source = {r.blocks.name: r.source for r in results}
    for f in failures:
        print(f"error: {source.get(f.module, f.module)}: the generated module {f.module}.py "
              f"failed its self-check in {f.function}(): {f.error}", file=sys.stderr)
    for path, old in before.items():  # nothing half-good is left behind
        if old is None:
            path.unlink(missing_ok=True)
        elif path.read_text(encoding="utf-8") != old:
            write_atomic(path, old)
    print("vbgen compile: this is a bug in vbgen's compiler, not in the vehicle file; please "
          "report it with the vehicle file. The generated modules were put back as they were.",
          file=sys.stderr)
    return False
