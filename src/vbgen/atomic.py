"""Atomic file writes: a file is either fully written or left as it was.

Every file vbgen writes (generated modules, cached modules, results) goes through here, so an
error or an interrupt never leaves a half-written file behind. A file gets the mode a plain
``open()`` would give it, 0666 less the umask (``mkstemp`` alone would leave it 0600, private
whatever the umask says); :func:`folder_mode` is the same for folders (0777 less the umask).
"""

from __future__ import annotations

import os
import tempfile
import threading
from pathlib import Path

_umask: int | None = None
_umask_lock = threading.Lock()


def umask() -> int:
    """The process's umask, read once and remembered.

    ``os.umask`` can only be read by setting it, so it is set and put back at once; for that
    instant it is 077 (not 0, which would let a file another thread creates then be
    world-writable). ``vbgen.cli.main`` reads it first thing, before any thread starts.
    """
    global _umask
    with _umask_lock:
        if _umask is None:
            _umask = os.umask(0o077)
            os.umask(_umask)
        return _umask


def file_mode() -> int:
    """Mode of a new file: 0666 less the umask, as ``open()`` would create it."""
    return 0o666 & ~umask()


def folder_mode() -> int:
    """Mode of a new folder: 0777 less the umask, as ``mkdir`` would create it."""
    return 0o777 & ~umask()


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    The file gets mode 0666 less the umask (:func:`file_mode`), whether it is new or replaced.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file 0600; give it the mode the umask asks for (chmod ignores it)
        if hasattr(os, "fchmod"):
            os.fchmod(fd, file_mode())
        else:  # pragma: no cover - Windows: only the read-only bit exists there
            os.chmod(tmp, file_mode())
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": "\n"})) as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_if_changed(path: str | Path, text: str) -> bool:
    """Atomically write ``text`` unless the file already holds exactly it. True if written."""
    path = Path(path)
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    write_atomic(path, text)
    return True
