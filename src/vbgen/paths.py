"""Where the shipped example files are found.

The examples (bridges, scenarios, studies) and the vehicle files ship inside the package as
data: an installed wheel holds them as ``vbgen/examples/`` and ``vbgen/vehicles/`` (pyproject.toml
maps the repository's ``examples/`` and ``vehicles/`` there, side by side as in the repository,
so an example's ``../../vehicles/x.yaml`` resolves in both). ``vbgen verify``, ``vbgen
casestudy`` and ``vbgen examples`` read them through :func:`find_shipped` and
:func:`shipped_folder`, which look in the installed package first
(``importlib.resources.files("vbgen")``) and in the source tree second (a clone, or an editable
install, where the package folder is ``src/vbgen`` and the data lie at the top of the
repository). The working directory is never searched: a folder of a user's own edited copies
(``vbgen examples DIR``) does not change what ``vbgen verify`` checks against.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from .errors import InputError, Problem

#: The shipped data folders, named as in the repository and in the installed package.
SHIPPED_FOLDERS = ("examples", "vehicles")


def shipped_roots() -> list[Path]:
    """The folders that may hold the shipped data, in the order they are searched.

    First the installed package folder (``.../site-packages/vbgen``; skipped when the package
    is not a plain folder, e.g. imported from a zip file), then the root of the source tree
    (two levels above ``src/vbgen``).
    """
    roots = []
    package = importlib.resources.files("vbgen")
    if isinstance(package, Path):
        roots.append(package)
    source_root = Path(__file__).resolve().parents[2]
    if source_root not in roots:
        roots.append(source_root)
    return roots


def find_shipped(relative: str) -> Path:
    """Path of a shipped file such as ``examples/sprung_mass_beam/bridge.yaml``.

    Raises :class:`InputError` naming the places searched when it is not found.
    """
    return _find(relative, Path.is_file, "file")


def shipped_folder(relative: str) -> Path:
    """Path of a shipped folder such as ``examples`` or ``vehicles``.

    Raises :class:`InputError` naming the places searched when it is not found.
    """
    return _find(relative, Path.is_dir, "folder")


def _find(relative: str, exists, what: str) -> Path:
    roots = shipped_roots()
    for root in roots:
        path = root / relative
        if exists(path):
            return path
    raise InputError(Problem(relative, None, "", f"shipped {what} not found (searched "
                             f"{' and '.join(str(r) for r in roots)})",
                             "reinstall vbgen (pip install vbgen, or pip install . in a clone): "
                             "the installation lacks its example files"))
