"""Output folders: checked before any work, written whole, replaced only on purpose.

Every command that writes a folder goes through here (docs/scenario-format.md, "Output
folders"):

* :func:`check` runs before anything is computed: the place must be a folder (new, empty, or
  one vbgen wrote) that can be written, else an :class:`~vbgen.errors.InputError` names the
  option (``-o``) and the path and says what to do.
* :func:`write_run` writes a folder that holds one run (``vbgen simulate``, ``roughness``,
  ``modes --export``): into a new folder beside the target, which then takes the target's
  place by a rename. An old run is replaced only when asked (``--overwrite``): it is renamed
  aside, the new one renamed in, then the old one deleted. So the folder holds exactly one
  run at every moment, and an error or an interrupt while writing leaves it as it was.
* :func:`open_resumable` opens the folder a sweep or a study fills run by run
  (``vbgen sweep``, ``casestudy``), each run in it through :func:`staged`, so a killed sweep
  resumes where it stopped; ``--overwrite`` starts it afresh.

A folder is vbgen's when it holds the marker file :data:`MARKER` (JSON: the vbgen version, the
command, the input file, the time, and for a one-run folder the names it holds), written last.
Folders of an earlier vbgen, which had no marker, are recognised by their files
(:data:`SIGNATURES`). A non-empty folder without either is never written into nor replaced.

The temporary folders are ``.<name>.vbgen-tmp-<pid>-<random>`` (new) and
``.<name>.vbgen-old-<pid>-<random>`` (old, renamed aside) in the target's parent (the new one
inside the target when that is an empty folder, which is filled rather than replaced); they are
removed in a ``finally``, and one left by a process that no longer runs (killed with SIGKILL,
a power cut) is removed by the next write to the same place, or renamed back if it is the old
run and the target is missing.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from . import __version__
from .atomic import folder_mode, write_atomic
from .errors import InputError, Problem, VbgenError

#: The file that marks a folder as written by vbgen.
MARKER = ".vbgen-output.json"
#: Commands whose folder is filled run by run and resumed, rather than replaced whole.
RESUMABLE = ("sweep", "casestudy")
_STAGE = re.compile(r"^\.(?P<stem>.*)\.vbgen-(?P<what>tmp|old)-(?P<pid>\d+)-[A-Za-z0-9_]+$")


def _names_within(allowed: str, required: tuple[str, ...]):
    pattern = re.compile(allowed)
    return lambda names: (all(r in names for r in required)
                          and all(pattern.fullmatch(n) for n in names))


#: How a folder written by vbgen before the marker existed is recognised: a test of the names
#: of its entries, per command.
SIGNATURES: dict[str, Callable[[set[str]], bool]] = {
    "simulate": _names_within(r"summary\.json|response\.nc|[\w.-]+\.png",
                              ("summary.json", "response.nc")),
    "roughness": _names_within(r"roughness\.(csv|nc|png)", ("roughness.png",)),
    "modes": _names_within(r"[MKT]\.mtx|dofs\.csv|nodes\.csv|deck_nodes\.txt|bridge\.yaml",
                           ("M.mtx", "K.mtx")),
    "sweep": lambda names: "sweep.json" in names,
    "casestudy": lambda names: "runs" in names and "sweep.json" not in names,
}


@dataclass(frozen=True)
class Found:
    """What an existing folder holds according to its marker (or its files)."""

    command: str
    source: str | None = None
    written: str = ""
    files: tuple[str, ...] | None = None   # None: not listed (a resumable or an older folder)

    def describe(self) -> str:
        """E.g. "a vbgen simulate run of scenario.yaml (written 2024-05-01 10:00:00)"."""
        what = {"simulate": "a vbgen simulate run", "sweep": "a vbgen sweep",
                "casestudy": "a vbgen case study", "roughness": "a vbgen roughness profile",
                "modes": "a vbgen modes export"}.get(self.command,
                                                     f"a vbgen {self.command} output")
        of = f" of {self.source}" if self.source else ""
        when = f" (written {self.written})" if self.written else ""
        return what + of + when


# ----------------------------------------------------------------------------------------------
# checking a place
# ----------------------------------------------------------------------------------------------
def check(text, option: str, command: str, *, source=None, overwrite: bool = False) -> Path:
    """Check an output folder before any work and return its absolute path.

    ``option`` names it in the messages (``"-o"`` on the command line, else the argument's
    name); ``command`` is the writer (``simulate``, ``sweep``, ...); ``source`` its input file.
    Refused, as an InputError: '' or a blank name, an existing file, a path under a file, a
    place that cannot be written, a non-empty folder vbgen did not write, and (without
    ``overwrite``) a folder of another vbgen output; with ``overwrite``, a folder that holds
    files vbgen did not write, or that holds the current folder or the input file.
    """
    refuse = _refuser(text, option)
    shown = f"'{text}'"
    target, _ = _place(text, option)
    _clean_stale(target.parent, target.name)   # may put back a folder a killed run set aside
    target, ancestor = _place(text, option)
    if ancestor != target:             # a new folder: its nearest existing parent is written
        _probe(ancestor, refuse)
        return target
    _clean_stale(target, target.name, inside=True)
    names = set(os.listdir(target))
    if not names:                      # filled from inside (:func:`staged`)
        _probe(target, refuse)
        return target
    found = read_marker(target, names)
    if found is None:
        refuse(f"the output folder {shown} is not empty and holds no vbgen output (no "
               f"{MARKER} in it)", "give a new or an empty folder; vbgen replaces only a "
               "folder it wrote itself, and only with --overwrite")
    same = _same_source(found.source, source)
    if command in RESUMABLE and found.command == command and same and not overwrite:
        _probe(target, refuse)      # resume: the runs so far are kept, the others added
        return target
    if not overwrite:
        other = (f"; {command} {source} would mix with it" if command in RESUMABLE and
                 found.command == command else "")
        refuse(f"the output folder {shown} holds {found.describe()}{other}",
               "add --overwrite to replace it, or give another folder")
    _check_replaceable(target, names, found, source, shown, refuse)
    _probe(target.parent, refuse)
    return target


def check_writable(text, option: str) -> Path:
    """Check a folder whose files are updated one by one (``vbgen compile -o DIR``, which
    holds other files too) before any work: a folder, or one that can be made, that can be
    written. Returns its absolute path; refused as :func:`check` refuses."""
    target, ancestor = _place(text, option)
    _probe(ancestor, _refuser(text, option))
    return target


def _refuser(text, option: str):
    """``refuse(message, fix)``: raise the InputError that names the option (or the path)."""
    file = "command line" if option.startswith("-") else str(text)

    def refuse(message: str, fix: str):
        raise InputError(Problem(file, None, option, message, fix))
    return refuse


def _place(text, option: str) -> tuple[Path, Path]:
    """(absolute target, its nearest existing ancestor or itself); the name's own mistakes
    (empty, NUL, too long, an existing file, a file on the way) are refused here."""
    refuse = _refuser(text, option)
    raw = "" if text is None else os.fspath(text)
    if not str(raw).strip():
        refuse(f"the output folder is empty ({raw!r})", f"give a folder, e.g. {option} out/run1"
               if option.startswith("-") else "give a folder, e.g. 'out/run1'")
    if "\0" in str(raw):
        refuse(f"the output folder {raw!r} contains a NUL character",
               "give a folder name without control characters")
    try:
        target = Path(raw).resolve()
    except (OSError, RuntimeError) as exc:   # a symbolic-link loop
        refuse(f"the output folder '{raw}' cannot be resolved ({exc})",
               "give a folder that is not behind a looping symbolic link")
    ancestor = target
    while not os.path.lexists(ancestor):
        ancestor = ancestor.parent
    if ancestor == target and not target.is_dir():
        refuse(f"the output folder '{raw}' is an existing file, not a folder",
               "give the name of a folder (new, empty, or one vbgen wrote); vbgen does not "
               "replace a file with a folder")
    if ancestor != target and not ancestor.is_dir():
        refuse(f"the output folder '{raw}' cannot be made: {ancestor} is a file, not a folder",
               "give a path whose parents are folders")
    try:
        name_max = os.pathconf(ancestor if ancestor.is_dir() else ancestor.parent,
                               "PC_NAME_MAX")
    except (AttributeError, OSError, ValueError):
        name_max = 255
    long = [p for p in target.relative_to(ancestor).parts if len(os.fsencode(p)) > name_max]
    if long:
        refuse(f"the output folder '{raw}' has a name longer than {name_max} bytes "
               f"('{long[0][:40]}...')", "give a shorter folder name")
    return target, ancestor


def _probe(folder: Path, refuse) -> None:
    """Refuse a folder nothing can be created in: make and remove a folder there (honest also
    as root and on a read-only file system, where permission bits say nothing)."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".vbgen-probe-", dir=folder))
    except OSError as exc:
        refuse(f"vbgen cannot write in {folder} ({exc.strerror or exc})",
               "give an output folder in a place you may write to")


def _same_source(old: str | None, new) -> bool:
    """True unless both input files are known and differ (a folder of an earlier vbgen, or
    one written from Python without a file, has none)."""
    if not old or new is None or isinstance(new, dict):
        return True
    try:
        return Path(old).resolve() == Path(os.fspath(new)).resolve()
    except (OSError, RuntimeError, TypeError):
        return False


def _check_replaceable(target: Path, names: set[str], found: Found, source, shown: str,
                       refuse) -> None:
    """With --overwrite: refuse to delete what vbgen did not write, the current folder, or
    the input file."""
    if found.files is not None:
        extra = sorted(names - set(found.files) - {MARKER})
        if extra:
            refuse(f"the output folder {shown} holds {found.describe()} and also files vbgen "
                   f"did not write there ({', '.join(extra[:5])})",
                   "move those files out of the folder first, or give another folder")
    try:
        cwd = Path.cwd()
    except OSError:          # the current folder was deleted: it cannot be in the way
        cwd = None
    inside = [p for p in (cwd, source) if p is not None and not isinstance(p, dict)]
    for p in inside:
        try:
            resolved = Path(os.fspath(p)).resolve()
        except (OSError, RuntimeError, TypeError):
            continue
        if resolved == target or target in resolved.parents:
            what = "the current folder" if p is cwd else f"the input file {p}"
            refuse(f"--overwrite would delete {what}: it is in the output folder {shown}",
                   "give an output folder that holds neither, or move the input out of it")


def read_marker(folder: Path, names: set[str] | None = None) -> Found | None:
    """What ``folder`` holds according to its marker, or its files if it was written by an
    earlier vbgen without one; None if it is not a vbgen output folder."""
    names = set(os.listdir(folder)) if names is None else names
    if MARKER in names:
        try:
            data = json.loads((Path(folder) / MARKER).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            data = None
        if isinstance(data, dict) and isinstance(data.get("command"), str):
            files = data.get("files")
            return Found(data["command"], data.get("source") or None, str(data.get("written", "")),
                         tuple(files) if isinstance(files, list) else None)
    for command, matches in SIGNATURES.items():
        if matches(names - {MARKER}):
            return Found(command)
    return None


def _write_marker(folder: Path, command: str, source, files: list[str] | None) -> None:
    src = None
    if source is not None and not isinstance(source, dict):
        try:
            path = Path(os.fspath(source)).resolve()
            src = str(path) if path.is_file() else None   # not "<scenario>" of a dict
        except (OSError, RuntimeError, TypeError):
            src = None
    data = {"vbgen": __version__, "command": command, "source": src,
            "written": time.strftime("%Y-%m-%d %H:%M:%S")}
    if files is not None:
        data["files"] = sorted(files)
    write_atomic(Path(folder) / MARKER, json.dumps(data, indent=2) + "\n")


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------
def write_run(target, command: str, write: Callable[[Path], list[Path]], *, source=None,
              overwrite: bool = False, option: str = "outdir") -> list[Path]:
    """Write one run as the folder ``target``: ``write(folder)`` fills a new folder, which then
    takes target's place (:func:`staged`); returns write's paths as they are in ``target`` (as
    given, not resolved). ``target`` is checked again (:func:`check`) first.

    A KeyboardInterrupt (Ctrl-C, or SIGTERM under ``vbgen``) or an error while writing leaves
    ``target`` as it was and no temporary folder behind. An OSError is raised as a VbgenError.
    """
    given = Path(os.fspath(target))
    target = check(target, option, command, source=source, overwrite=overwrite)
    try:
        with staged(target) as folder:
            paths = write(folder)
            _write_marker(folder, command, source, os.listdir(folder))
    except OSError as exc:
        raise VbgenError(f"could not write the output folder {target}: {exc}; it was left as "
                         "it was") from exc
    return [given / Path(p).relative_to(folder) for p in paths]


def open_resumable(target, command: str, *, source=None, overwrite: bool = False,
                   option: str = "outdir") -> Path:
    """Open (make) the folder a sweep or a study fills run by run, and return it.

    The folder is checked (:func:`check`); one of the same command and input file is kept as
    it is (its complete runs are reused); with ``overwrite`` an old one is renamed aside and
    deleted first, so the new sweep starts from an empty folder.
    """
    target = check(target, option, command, source=source, overwrite=overwrite)
    if overwrite and target.is_dir() and os.listdir(target):
        aside = _aside(target)
        with held_signals():
            os.rename(target, aside)
            target.mkdir()
        # not held (a big sweep takes a while): if interrupted, the next call removes the
        # rest, as the target exists (it never puts a half-deleted sweep back)
        shutil.rmtree(aside, ignore_errors=True)
    target.mkdir(parents=True, exist_ok=True)
    if not (target / MARKER).exists():   # first, so a killed sweep leaves a folder it knows
        _write_marker(target, command, source, None)
    _clean_stale(target / "runs", None)
    return target


@contextmanager
def staged(target) -> Iterator[Path]:
    """A new, empty folder to fill for ``target``; on a normal exit it takes target's place, on
    an exception it is deleted and target is left as it was.

    The new folder is made beside target, and renamed to it (an existing target is renamed
    aside first and deleted after). An empty existing target is filled instead, from a new
    folder made inside it: it may be the current folder, a mount point, or a folder made for
    the user in a place only it may be written in. The caller decides whether target may be
    replaced (:func:`check`).
    """
    target = Path(target)
    fill = target.is_dir() and not os.listdir(target)
    where = target if fill else target.parent
    where.mkdir(parents=True, exist_ok=True)
    folder = Path(tempfile.mkdtemp(prefix=f".{_stem(target.name)}.vbgen-tmp-{os.getpid()}-",
                                   dir=where))
    try:
        os.chmod(folder, folder_mode())     # mkdtemp makes it 0700 whatever the umask
        yield folder
        if fill:
            _fill(folder, target)
        else:
            _swap_in(folder, target)
    finally:
        with held_signals():
            if os.path.lexists(folder):
                shutil.rmtree(folder, ignore_errors=True)


def _fill(folder: Path, target: Path) -> None:
    """Move the entries of ``folder`` into the (otherwise empty) ``target``, signals held; the
    marker goes last, so an unfinished move (SIGKILL, a power cut) is not taken for a run."""
    with held_signals():
        names = sorted(os.listdir(folder), key=lambda n: n == MARKER)
        moved = []
        try:
            for name in names:
                os.rename(folder / name, target / name)
                moved.append(name)
        except BaseException:
            for name in moved:
                os.rename(target / name, folder / name)
            raise


def _swap_in(folder: Path, target: Path) -> None:
    """Put the filled ``folder`` in the place of ``target``, signals held throughout."""
    with held_signals():
        if not os.path.lexists(target):
            os.rename(folder, target)
            return
        aside = _aside(target)
        os.rename(target, aside)
        try:
            os.rename(folder, target)
        except BaseException:
            os.rename(aside, target)
            raise
        shutil.rmtree(aside, ignore_errors=True)


def _stem(name: str) -> str:
    """The part of a folder's name its temporary folders carry (short enough for NAME_MAX)."""
    return name[:100]


def _aside(target: Path) -> Path:
    """A free name beside ``target`` for the old folder while the new one is renamed in."""
    while True:
        aside = target.parent / (f".{_stem(target.name)}.vbgen-old-{os.getpid()}-"
                                 f"{secrets.token_hex(4)}")
        if not os.path.lexists(aside):
            return aside


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (True when it cannot be told: a folder is kept then)."""
    if pid == os.getpid():
        return True
    if os.name != "posix":   # os.kill(pid, 0) would stop the process on Windows
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:          # another user's process: it runs
        return True
    return True


def _clean_stale(parent: Path, name: str | None, *, inside: bool = False) -> None:
    """Remove the temporary folders a dead process left in ``parent`` (for the target
    ``name``, or for any target; ``inside``: ``parent`` is the target, filled from inside);
    an old run renamed aside whose target is missing (the process died between the two
    renames) is renamed back instead."""
    try:
        entries = os.listdir(parent)
    except OSError:
        return
    for entry in entries:
        m = _STAGE.match(entry)
        if not m or (name is not None and m["stem"] != _stem(name)) or _alive(int(m["pid"])):
            continue
        path = Path(parent) / entry
        with held_signals():
            if m["what"] == "old" and name is not None and not inside:
                original = Path(parent) / name
                if not os.path.lexists(original):
                    try:
                        os.rename(path, original)
                        continue
                    except OSError:
                        pass
            shutil.rmtree(path, ignore_errors=True)


@contextmanager
def held_signals() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done, then take effect as usual.

    For the few renames that swap a folder in: an interrupt between them would leave the
    target missing. Only the main thread receives signals, so elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    saved = {}
    try:
        for sig in (signal.SIGINT, getattr(signal, "SIGTERM", None)):
            old = signal.getsignal(sig) if sig is not None else None
            # an ignored signal stays ignored; None: a handler not set from Python, left alone
            if old is None or old == signal.SIG_IGN:
                continue
            saved[sig] = signal.signal(sig, lambda signum, frame: caught.append(signum))
        yield
    finally:
        for sig, old in saved.items():
            signal.signal(sig, old)
        for sig in dict.fromkeys(caught):
            signal.raise_signal(sig)    # now, with the handler it had
