"""The overlapped step's dense LU: LAPACK's dgetrf (vbgen.solve.solvers._lu_factor and
_lu_solve) against Gaussian elimination by loops (_lu_factor_loops and _lu_solve_loops: what
the step used before, and still uses where numba's helper library has no dgetrf), with the
serial step's dgesv (_dense_solve) beside them (issue 17).

    python benchmarks/dense_lu_bench.py [--sizes 20 50 100 200] [--repeat 200]

For each size k (contacts in the Woodbury system: ten per tractor–trailer), a well-conditioned
non-symmetric matrix; each variant factorises a fresh copy and solves one right-hand side,
``--repeat`` times, in one process after a warm-up call; the three are timed in turn, and the
answers are checked against numpy's. docs/performance.md, "Many vehicles on one deck".
"""

from __future__ import annotations

import argparse
import os
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np                                               # noqa: E402

from vbgen.solve.solvers import (_dense_solve, _lu_factor, _lu_factor_loops,   # noqa: E402
                                 _lu_solve, _lu_solve_loops)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100, 200])
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    print("| k | loops (µs) | LAPACK getrf + solves (µs) | LAPACK gesv (µs) | loops / getrf |")
    print("|---|---|---|---|---|")
    for k in args.sizes:
        A = np.eye(k) + 0.1 * rng.standard_normal((k, k))
        b = rng.standard_normal(k)
        ref = np.linalg.solve(A, b)
        piv = np.empty(k, np.int64)

        def loops():
            LU = A.copy()
            _lu_factor_loops(LU, piv)
            return _lu_solve_loops(LU, piv, b)

        def getrf():
            LU = A.copy()
            _lu_factor(LU, piv)
            return _lu_solve(LU, piv, b)

        def gesv():
            return _dense_solve(A, b)

        times = {}
        for name, f in (("loops", loops), ("getrf", getrf), ("gesv", gesv)):
            x = f()
            assert np.abs(x - ref).max() <= 1e-10 * np.abs(ref).max(), name
            t0 = time.perf_counter()
            for _ in range(args.repeat):
                f()
            times[name] = (time.perf_counter() - t0) / args.repeat
        print(f"| {k} | {1e6 * times['loops']:.1f} | {1e6 * times['getrf']:.1f} | "
              f"{1e6 * times['gesv']:.1f} | {times['loops'] / times['getrf']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
