"""Run one corpus case through ``vbgen.cli.main`` and judge what it did.

Each case runs in a *forked copy* of the calling process: ``main(argv)`` is called in-process
there (the heavy imports are already loaded, so a case costs milliseconds when it is refused),
but the copy can be killed. That is what makes the guards real:

* a time limit (default 60 s) that also stops a hang inside compiled code (a Numba loop over
  10¹⁰ steps does not return to Python, so ``signal.alarm`` would never fire);
* an address-space limit (``RLIMIT_AS``, default 3 GB above what the process already has) so
  that a size bomb that does allocate fails with ``MemoryError`` in its copy instead of taking
  the memory of the machine (and of everyone else on it);
* no state leaks from one case into the next (``sys.modules``, ``vbgen.limits.lift``, the
  bridge cache, an imported ``module:``).

The copy runs as ``python -m vbgen`` does: the working directory first on ``sys.path`` (so a
``module:`` in the working directory is importable, as it is for a user), stdin from
/dev/null, an uncaught exception printed as the interpreter prints it ("Traceback (most recent
call last)") with exit status 1.

:func:`judge` turns an :class:`Outcome` into the list of ways it broke the promise of
docs (a bad input gives exit status 2, no traceback, the bad file or argument named, nothing
written); an empty list is a clean error.
"""

from __future__ import annotations

import hashlib
import io
import os
import resource
import signal
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

TRACEBACK = "Traceback (most recent call last)"
#: Default per-case limits.
TIMEOUT_S = 60.0
MEMORY_HEADROOM = 3 * 1024 ** 3


@dataclass
class Outcome:
    """What one run did: exit status (None if killed), its output, its time, how it ended."""

    code: int | None
    stdout: str
    stderr: str
    seconds: float
    killed: str | None = None      # "timeout after 60 s", "signal SIGSEGV", ...


def _vm_size() -> int:
    """This process's address space in bytes (0 if unknown)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def run_in_child(fn: Callable[[], int], *, cwd: str | Path, env: dict[str, str] | None = None,
                 unset: Iterable[str] = (), timeout: float = TIMEOUT_S,
                 memory_headroom: int = MEMORY_HEADROOM) -> Outcome:
    """Call ``fn()`` in a forked child with ``cwd`` as working directory; its return value is
    the exit status. See the module docstring for the guards."""
    cwd = str(cwd)
    with tempfile.TemporaryDirectory(prefix="vbgen-corpus-") as tmp:
        out_path, err_path = os.path.join(tmp, "stdout"), os.path.join(tmp, "stderr")
        limit = _vm_size() + memory_headroom if memory_headroom else 0
        sys.stdout.flush()
        sys.stderr.flush()
        t0 = time.perf_counter()
        pid = os.fork()
        if pid == 0:                                   # the child: never returns
            _child(fn, cwd, env or {}, unset, limit, out_path, err_path)
        try:
            os.setpgid(pid, pid)                       # (the child does it too: no race)
        except OSError:
            pass
        status, killed = _wait(pid, timeout)
        seconds = time.perf_counter() - t0
        code = None
        if killed is None:
            if os.WIFEXITED(status):
                code = os.WEXITSTATUS(status)
            elif os.WIFSIGNALED(status):
                killed = f"signal {signal.Signals(os.WTERMSIG(status)).name}"
        read = lambda p: Path(p).read_bytes().decode("utf-8", "replace")  # noqa: E731
        return Outcome(code, read(out_path), read(err_path), seconds, killed)


def _wait(pid: int, timeout: float) -> tuple[int, str | None]:
    """Wait for the child; kill its process group at ``timeout``. (status, why it was killed)."""
    deadline = time.monotonic() + timeout
    delay = 0.002
    while True:
        # WNOWAIT: the child stays a zombie, so its id (the id of its process group) cannot
        # be reused before the group is cleared and the child reaped
        info = os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
        if info is not None and info.si_pid == pid:
            _kill_group(pid)                           # whatever it started and left behind
            _, status = os.waitpid(pid, 0)
            return status, None
        if time.monotonic() > deadline:
            _kill_group(pid)
            os.waitpid(pid, 0)
            return 0, f"timeout after {timeout:g} s"
        time.sleep(delay)
        delay = min(delay * 2, 0.05)


def _kill_group(pid: int) -> None:
    """SIGKILL the process group the child made for itself (its own id, only members it
    started are in it), if any of it is left."""
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _child(fn, cwd, env, unset, limit, out_path, err_path) -> None:  # pragma: no cover - child
    code = 70
    try:
        os.setpgid(0, 0)
        fd_out = os.open(out_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        fd_err = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        fd_in = os.open(os.devnull, os.O_RDONLY)
        os.dup2(fd_in, 0)
        os.dup2(fd_out, 1)
        os.dup2(fd_err, 2)
        sys.stdin = open(0, "r", closefd=False)
        sys.stdout = io.TextIOWrapper(open(1, "wb", closefd=False), encoding="utf-8",
                                      line_buffering=True)
        sys.stderr = io.TextIOWrapper(open(2, "wb", closefd=False), encoding="utf-8",
                                      errors="backslashreplace", line_buffering=True)
        sys.__stdout__, sys.__stderr__ = sys.stdout, sys.stderr
        for name in unset:
            os.environ.pop(name, None)
        os.environ.update(env)
        os.chdir(cwd)
        sys.path.insert(0, cwd)                        # as `python -m vbgen` run from cwd
        if limit:
            _, hard = resource.getrlimit(resource.RLIMIT_AS)
            if hard == resource.RLIM_INFINITY or limit < hard:
                resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
        try:
            code = fn()
        except SystemExit as exc:                      # argparse, or a sys.exit in vbgen
            c = exc.code
            if c is None:
                code = 0
            elif isinstance(c, int):
                code = c
            else:
                print(c, file=sys.stderr)
                code = 1
        except BaseException:                          # what the interpreter would print
            traceback.print_exc()
            code = 1
        code = int(code) if isinstance(code, int) else 1
    except BaseException:                              # a failure of the harness itself
        try:
            traceback.print_exc()
        except BaseException:
            pass
        code = 70
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except BaseException:
            pass
        os._exit(code & 0xFF)


def run_cli(argv: list[str], **kwargs) -> Outcome:
    """``vbgen.cli.main(argv)`` in a forked child (keyword arguments: :func:`run_in_child`)."""
    def call() -> int:
        from vbgen.cli import main
        return main(list(argv))
    return run_in_child(call, **kwargs)


# ------------------------------------------------------------------------------------------
# what was written
# ------------------------------------------------------------------------------------------

def snapshot(root: str | Path, skip: Iterable[str] = ()) -> dict[str, tuple]:
    """Every file and folder under ``root`` (relative path → kind, size, SHA-1), except the
    top-level entries named in ``skip``."""
    root = Path(root)
    skip = set(skip)
    out: dict[str, tuple] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        rel_dir = os.path.relpath(dirpath, root)
        if rel_dir == ".":
            dirnames[:] = [d for d in dirnames if d not in skip]
            filenames = [f for f in filenames if f not in skip]
        for d in dirnames:
            out[os.path.normpath(os.path.join(rel_dir, d))] = ("dir",)
        for f in filenames:
            p = os.path.join(dirpath, f)
            rel = os.path.normpath(os.path.join(rel_dir, f))
            try:
                data = Path(p).read_bytes()
                out[rel] = ("file", len(data), hashlib.sha1(data).hexdigest())
            except OSError:
                out[rel] = ("unreadable",)
    return out


def changes(before: dict, after: dict) -> list[str]:
    """'new x', 'changed y', 'removed z' for every difference of two snapshots."""
    out = [f"new {k}" for k in sorted(after.keys() - before.keys())]
    out += [f"removed {k}" for k in sorted(before.keys() - after.keys())]
    out += [f"changed {k}" for k in sorted(before.keys() & after.keys()) if before[k] != after[k]]
    return out


# ------------------------------------------------------------------------------------------
# the verdict
# ------------------------------------------------------------------------------------------

def last_traceback_line(text: str) -> str:
    """The exception line that ends the last traceback in ``text``."""
    tail = text[text.rfind(TRACEBACK):].strip().splitlines()
    lines = [ln for ln in tail if ln and not ln.startswith((" ", "\t", TRACEBACK))
             and not set(ln.strip()) <= set("^~ ")]
    return lines[-1][:200] if lines else tail[-1][:200]


def judge(outcome: Outcome, names: Iterable[str], written: list[str],
          forbid: Iterable[str] = ()) -> list[str]:
    """Every way ``outcome`` breaks the promise for a bad input; [] for a clean error.

    ``names``: any one of them must appear in stderr (the bad file, key or argument);
    ``written``: the changes to the working folder (:func:`changes`); ``forbid``: texts that
    must appear in neither stdout nor stderr.
    """
    symptoms = []
    err = outcome.stderr
    if outcome.killed:
        symptoms.append(f"killed: {outcome.killed}")
    elif outcome.code == 0:
        symptoms.append("reported complete (exit 0)")
    elif outcome.code != 2:
        symptoms.append(f"exit {outcome.code}")
    if TRACEBACK in err:
        symptoms.append(f"traceback: {last_traceback_line(err)}")
    names = tuple(names)
    if names and not any(n in err for n in names):
        symptoms.append(f"stderr names none of {', '.join(repr(n) for n in names)}")
    if written:
        shown = ", ".join(written[:4]) + (f" (+{len(written) - 4} more)" if len(written) > 4 else "")
        symptoms.append(f"wrote: {shown}")
    for text in forbid:
        if text in outcome.stdout or text in err:
            symptoms.append(f"printed {text!r}")
    return symptoms
