"""What numba takes to compile one construct: the cold start's building blocks (issue 17).

    python benchmarks/numba_construct_bench.py [--repeat N]
    python benchmarks/numba_construct_bench.py --wrapper [--repeat N]

Each construct is the body of a small kernel compiled in a new process of its own (so nothing
numba compiled for another construct is reused), after a trivial kernel has been compiled
there (numba's own start-up is not counted). It prints the first compile of each, minimum over
the rounds, and the difference from the trivial kernel's. docs/performance.md ("Cold start")
uses the table to say which constructs vbgen's kernels avoid: on the 2-core machine a slice
assignment of an array (``x[a:b] = y``) costs seconds, a loop that does the same nothing.

``--wrapper``: the Python wrapper numba compiles with a kernel. A kernel of n array arguments
(1-D, 2-D and 3-D in turn) with an empty body is compiled as the callee of a kernel of three
arguments, with its wrapper and without (``no_cpython_wrapper=True``), alternated; the
difference is what the wrapper costs a kernel that only other kernels call
(docs/architecture.md, "Kernels only kernels call").
"""

from __future__ import annotations

import argparse
import subprocess
import sys

#: construct → the kernel body (arguments: A a 4×4 float array, b a float vector of 4)
CONSTRUCTS = {
    "a trivial kernel (the baseline)": "return b[0]",
    "b.copy()": "x = b.copy(); return x[0]",
    "b[1:3] (a view)": "y = b[1:3]; return y[0]",
    "A[1:3, :] (a view)": "y = A[1:3, :]; return y[0, 0]",
    "b.reshape((2, 2))": "y = b.reshape((2, 2)); return y[0, 0]",
    "A.ravel()": "y = A.ravel(); return y[0]",
    "np.zeros((3, 3))": "y = np.zeros((3, 3)); return y[0, 0]",
    "np.eye(3)": "y = np.eye(3); return y[0, 0]",
    "np.full(3, -1, np.int64)": "y = np.full(3, -1, np.int64); return y[0]",
    "np.sort(b)": "y = np.sort(b); return y[0]",
    "np.concatenate((b, b))": "y = np.concatenate((b, b)); return y[0]",
    "np.all(np.isfinite(b))": "return np.all(np.isfinite(b))",
    "np.abs(b).max()": "return np.abs(b).max()",
    "b[idx] (fancy indexing)": "i = np.arange(2); y = b[i]; return y[0]",
    "b[1:3] = 0.0 (a slice set to a scalar)": "b[1:3] = 0.0; return b[0]",
    "b[1:3] = b[0:2].copy() (a slice set to an array)": "b[1:3] = b[0:2].copy(); return b[0]",
    "the same by a loop": "c = b[0:2].copy()\n    for i in range(2):\n        b[1 + i] = c[i]\n    return b[0]",
    "A[:, :] = B (2-D slice set to an array)": "B = A.copy(); A[:, :] = B; return A[0, 0]",
    "A @ A": "y = A @ A; return y[0, 0]",
    "np.linalg.solve(A, b)": "y = np.linalg.solve(A, b); return y[0]",
}


def _child(name: str) -> None:
    import time

    import numba
    import numpy as np

    A, b = np.eye(4), np.ones(4)
    numba.njit(lambda A, b: b[0])(A, b)          # numba's own start-up, not counted
    ns = {"np": np, "numba": numba}
    exec(f"@numba.njit\ndef f(A, b):\n    {CONSTRUCTS[name]}\n", ns)   # noqa: S102 - our text
    t0 = time.perf_counter()
    ns["f"](A.copy(), b.copy())
    print(f"{time.perf_counter() - t0:.4f}")


#: Argument counts of the ``--wrapper`` kernels.
WRAPPER_ARGS = (3, 13, 39)


def _wrapper_child(n: int, wrapper: bool) -> None:
    import time

    import numba
    import numpy as np

    arrays = (np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3, 3)))
    numba.njit(lambda a: a[0])(arrays[0])        # numba's own start-up, not counted
    names = [f"a{i}" for i in range(n)]
    ns = {"numba": numba}
    exec(f"def callee({', '.join(names)}):\n    return a0[0]\n", ns)  # noqa: S102 - our text
    ns["callee"] = numba.njit(no_cpython_wrapper=not wrapper)(ns["callee"])
    args = ", ".join("xyz"[i % 3] for i in range(n))
    exec(f"def caller(x, y, z):\n    return callee({args})\n", ns)  # noqa: S102 - our text
    caller = numba.njit(ns["caller"])
    t0 = time.perf_counter()
    caller(*arrays)
    print(f"{time.perf_counter() - t0:.4f}")


def _least_times(child_args: dict, repeat: int) -> dict:
    """{key: least time over ``repeat`` rounds} of this script run as a child with
    ``child_args[key]`` (each child prints its compile time last); the rounds alternate the
    keys, so the host's drift falls on all of them alike."""
    best = {key: float("inf") for key in child_args}
    for _ in range(repeat):
        for key, extra in child_args.items():
            out = subprocess.run([sys.executable, __file__, *extra], check=True,
                                 capture_output=True, text=True).stdout
            best[key] = min(best[key], float(out.strip().splitlines()[-1]))
    return best


def _wrapper_table(repeat: int) -> None:
    best = _least_times({(n, w): ["--wrapper-child", str(n), str(int(w))]
                         for n in WRAPPER_ARGS for w in (True, False)}, repeat)
    print("| callee's array arguments | with its wrapper (s) | without (s) | the wrapper (s) |")
    print("|---|---|---|---|")
    for n in WRAPPER_ARGS:
        print(f"| {n} | {best[n, True]:.2f} | {best[n, False]:.2f} | "
              f"{best[n, True] - best[n, False]:+.2f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="rounds (default 2)")
    ap.add_argument("--wrapper", action="store_true",
                    help="what the Python wrapper costs a kernel's compile")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--wrapper-child", nargs=2, type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child)
        return 0
    if args.wrapper_child:
        _wrapper_child(args.wrapper_child[0], bool(args.wrapper_child[1]))
        return 0
    if args.wrapper:
        _wrapper_table(args.repeat)
        return 0
    best = _least_times({name: ["--child", name] for name in CONSTRUCTS}, args.repeat)
    base = best["a trivial kernel (the baseline)"]
    print("| construct | first compile (s) | over the trivial kernel (s) |")
    print("|---|---|---|")
    for name, t in best.items():
        print(f"| `{name}` | {t:.2f} | {t - base:+.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
