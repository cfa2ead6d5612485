"""Telling the user that numba is compiling: the first run on a machine.

vbgen's time loop is compiled by numba the first time a kernel is used and kept in numba's
on-disk cache (docs/performance.md, "Cold start"). On a fresh install a command that runs a
scenario spends most of a minute compiling before its first step, with nothing on the screen
to say why. :func:`compile_notice` listens to numba's compile events while a command runs:
once the compiling has taken :data:`AFTER_SECONDS`, it says on the given stream what is
happening, and when the command ends, how many kernels took how long. A run whose kernels are
all cached compiles nothing and prints nothing.
"""

from __future__ import annotations

import contextlib
import time

__all__ = ["AFTER_SECONDS", "compile_notice"]

#: Compile time (s) after which the notice is shown: a new vehicle's few small kernels take
#: about a second and are not worth a line.
AFTER_SECONDS = 2.0


class _Listener:
    """numba compile events → the time spent compiling (outermost compilations only, so a
    kernel compiled while its caller is being compiled is not counted twice)."""

    def __init__(self, stream, after: float):
        self.stream, self.after = stream, after
        self.depth, self.started, self.seconds, self.kernels = 0, 0.0, 0.0, 0
        self.told = False

    def on_start(self) -> None:
        if self.depth == 0:
            self.started = time.perf_counter()
        self.depth += 1

    def on_end(self) -> None:
        self.depth -= 1
        self.kernels += 1
        now = time.perf_counter()
        if self.depth == 0:
            self.seconds += now - self.started
        # inside an outer compilation its time so far counts too
        so_far = self.seconds + (now - self.started if self.depth else 0.0)
        if not self.told and so_far >= self.after:
            self.told = True
            self._say("numba is compiling vbgen's kernels for this machine (a first run: a "
                      "minute or two; later runs load them from numba's cache) ...")

    def finish(self) -> None:
        if self.told:
            self._say(f"numba compiled {self.kernels} kernel{'s' if self.kernels != 1 else ''} "
                      f"in {self.seconds:.1f} s; later runs load them from its cache")

    def _say(self, text: str) -> None:
        # on a terminal a progress bar may hold the line: clear it (the bar redraws itself)
        tty = getattr(self.stream, "isatty", lambda: False)()
        self.stream.write(("\r\033[K" if tty else "") + f"vbgen: {text}\n")
        self.stream.flush()


@contextlib.contextmanager
def compile_notice(stream, after: float | None = None):
    """While the block runs, tell ``stream`` once that numba is compiling when compilation has
    taken ``after`` seconds (default :data:`AFTER_SECONDS`), and at the end how many kernels
    it compiled in how long; nothing if it compiled less."""
    from numba.core import event

    state = _Listener(stream, AFTER_SECONDS if after is None else after)

    class Listener(event.Listener):
        def on_start(self, ev):
            state.on_start()

        def on_end(self, ev):
            state.on_end()

    listener = Listener()
    event.register("numba:compile", listener)
    try:
        yield state
    finally:
        event.unregister("numba:compile", listener)
        state.finish()
