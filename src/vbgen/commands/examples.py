"""Copy the shipped examples and vehicle files into a folder, to run and edit them.

    vbgen examples DIR [--overwrite]

Writes DIR/examples/<name>/ (bridges, scenarios, sweeps, the case study) and DIR/vehicles/
(the vehicle files the scenarios name), side by side as in the vbgen repository, so the
relative paths inside them (a scenario's ``vehicle: ../../vehicles/x.yaml``) still resolve.
Then, from DIR:

    vbgen simulate examples/sprung_mass_beam/scenario.yaml -o out/sprung_mass_beam

An existing file is never replaced unless --overwrite is given (other files in DIR are left as
they are). Every file written is listed.

Exit status: 0 copied; 2 bad input (DIR unusable, or files there already; nothing written);
130 interrupted.
"""

from __future__ import annotations

import argparse

#: Files the shipped folders may hold that are not examples (left by running one in a clone).
_SKIPPED_PARTS = ("__pycache__",)
_SKIPPED_SUFFIXES = (".pyc", ".nbi", ".nbc")
#: At most this many existing files are named in the refusal (then their count).
_NAMED = 10


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbgen examples``."""
    parser.add_argument("dir", metavar="DIR",
                        help="folder to copy into (created; DIR/examples and DIR/vehicles)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace files of the same name already in DIR")


def shipped_files() -> list[tuple[str, object]]:
    """``(relative path, source path)`` of every shipped example and vehicle file, sorted; the
    relative path (``examples/ting_kau/study.yaml``) is where it goes under DIR."""
    from ..paths import SHIPPED_FOLDERS, shipped_folder

    out = []
    for name in SHIPPED_FOLDERS:
        root = shipped_folder(name)
        for path in sorted(root.rglob("*")):
            rel = path.relative_to(root)
            if (not path.is_file() or path.suffix in _SKIPPED_SUFFIXES
                    or any(p in _SKIPPED_PARTS for p in rel.parts)):
                continue
            out.append((f"{name}/{rel.as_posix()}", path))
    return out


def _blocked(target, relatives: list[str]) -> list[str]:
    """The places under ``target`` that stop a copy even with --overwrite: a folder (or other
    non-file) where a file goes, a file where a folder goes (sorted, each once)."""
    from pathlib import PurePosixPath

    out = set()
    for rel in relatives:
        path = target / rel
        if path.exists() and not path.is_file():
            out.add(rel)
        for parent in list(PurePosixPath(rel).parents)[:-1]:   # the folders on the way
            if (target / parent).exists() and not (target / parent).is_dir():
                out.add(str(parent))
    return sorted(out)


def run(args: argparse.Namespace) -> int:
    """Copy every shipped file into DIR; return 0."""
    from pathlib import Path

    from ..atomic import write_atomic
    from ..errors import InputError, Problem
    from ..outdir import check_writable

    target = check_writable(args.dir, "DIR")
    files = shipped_files()
    taken = [rel for rel, _ in files if (target / rel).exists() or (target / rel).is_symlink()]
    if taken and not args.overwrite:
        named = ", ".join(taken[:_NAMED]) + (f" and {len(taken) - _NAMED} more"
                                             if len(taken) > _NAMED else "")
        raise InputError(Problem(str(args.dir), None, "", f"{len(taken)} of the files to copy "
                                 f"exist there already: {named}",
                                 "give another DIR, or --overwrite to replace them"))
    blocked = _blocked(target, [rel for rel, _ in files])
    if blocked:
        raise InputError(Problem(str(args.dir), None, "", "not a file where one is to be "
                                 f"copied, or not a folder where one is to be made: "
                                 f"{', '.join(blocked[:_NAMED])}",
                                 "give another DIR, or move those away"))
    for rel, source in files:
        # atomic per file: an interrupt leaves each file whole, either old or new
        write_atomic(target / rel, Path(source).read_bytes())
    print(f"vbgen examples: wrote {len(files)} files to {args.dir}"
          + (f" ({len(taken)} replaced)" if taken else ""))
    for rel, _ in files:
        print(f"  {rel}")
    print(f"run one from there, e.g.: cd {args.dir} && vbgen simulate "
          "examples/sprung_mass_beam/scenario.yaml -o out/sprung_mass_beam")
    return 0
