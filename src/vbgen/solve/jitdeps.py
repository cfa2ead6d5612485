"""Safe numba caching for a compiled function that calls compiled functions of other files.

numba's cache of a function is keyed by its own source file only (its modification time and
size). A cached function that calls a kernel of *another* file keeps the old kernel's code
after that file changes (docs/architecture.md). A module whose kernels call other
files' kernels therefore records the sha256 of those files' sources (``DEPENDENCIES_SHA256``)
and asks :func:`cache_allowed` before compiling with ``cache=True``:

* the recorded digest matches the sources → cached (an installed vbgen always matches, and
  the recorded digest changes the module's own file whenever it is refreshed, so numba
  recompiles it against the new kernels);
* it does not match (a callee was edited since) → compiled without the cache, so the results
  are never stale, only slower to start; ``tests/solve/test_jitdeps.py`` fails until the
  digest is refreshed with ``python -m vbgen.solve.jitdeps --write``.

The generated vehicle modules do not need this: nothing cached outside them calls their kernels.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import re
import sys
from pathlib import Path

__all__ = ["sources_digest", "cache_allowed", "CALLERS"]

#: Modules whose kernels call other files' kernels, each with the modules it calls into.
CALLERS = {
    "vbgen.coupled.contact": ("vbgen.coupled.fleet", "vbgen.solve.integrators"),
    "vbgen.coupled.coupling": ("vbgen.coupled.fleet",),
    "vbgen.coupled.fused": ("vbgen.coupled.fleet", "vbgen.solve.integrators",
                            "vbgen.road.lanes", "vbgen.road.roughness",
                            "vbgen.solve.solvers", "vbgen.solve.sparse_lu",
                            "vbgen.solve.krylov"),
    "vbgen.solve.krylov": ("vbgen.solve.solvers", "vbgen.solve.sparse_lu"),
}

_RECORD = re.compile(r'^DEPENDENCIES_SHA256 = "([0-9a-f]*)"$', re.M)


def _source(module: str) -> Path:
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError(module)
    return Path(spec.origin)


def sources_digest(modules) -> str:
    """sha256 over the source bytes of ``modules`` (dotted names), in the given order."""
    h = hashlib.sha256()
    for name in modules:
        h.update(name.encode() + b"\0")
        h.update(_source(name).read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def cache_allowed(caller: str, recorded: str) -> bool:
    """True if ``caller`` (a key of :data:`CALLERS`) may compile with ``cache=True``: the
    digest it recorded equals the current sources of the modules it calls into."""
    try:
        return recorded == sources_digest(CALLERS[caller])
    except OSError:         # sources not readable (a frozen install): never risk a stale cache
        return False


def _main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Check or refresh the recorded digests of "
                                 "the modules in CALLERS.")
    ap.add_argument("--write", action="store_true", help="rewrite stale digests in place")
    args = ap.parse_args(argv)
    stale = 0
    for caller, deps in CALLERS.items():
        path = _source(caller)
        text = path.read_text(encoding="utf-8")
        m = _RECORD.search(text)
        if m is None:
            print(f"{path}: no DEPENDENCIES_SHA256 line", file=sys.stderr)
            return 2
        want = sources_digest(deps)
        if m.group(1) == want:
            print(f"{caller}: current")
            continue
        stale += 1
        if args.write:
            from vbgen.atomic import write_atomic
            write_atomic(path, text[: m.start(1)] + want + text[m.end(1):])
            print(f"{caller}: refreshed")
        else:
            print(f"{caller}: stale (run python -m vbgen.solve.jitdeps --write)")
    return 1 if stale and not args.write else 0


if __name__ == "__main__":
    sys.exit(_main())
