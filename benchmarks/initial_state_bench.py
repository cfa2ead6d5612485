"""The static start of a run: ``CoupledSystem.initial_state`` on the OpenSees comparison's
deck (benchmarks/opensees_deck_bench.py, 9 976 DOFs) with case (b)'s two tractor–trailers
moved 40 m on, so both stand on the deck and their contact masses enter the mass matrix
(issue 17, "Fixed costs").

    python benchmarks/initial_state_bench.py [--calls 5]

Prints the time of each call (a new coupled system each time; the first call also fills the
fleets' caches) and the largest initial acceleration, so that two versions of the code can be
compared, run after run (docs/performance.md, "The lanes' kinematics joined by one compiled
copy").
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5)
    args = ap.parse_args(argv)
    import opensees_deck_bench as deck
    from vbgen.coupled.coupling import CoupledSystem
    from vbgen.study.scenario import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        deck.deck_yaml_without_opensees(folder)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sc = load_scenario(deck.scenario("b", folder, 10), base_dir=folder)
    for v in sc.vehicles:
        v.start += 40.0
    br = sc.bridge
    times = []
    for _ in range(args.calls):
        system = CoupledSystem(br.M, br.C, br.K, sc.vehicles)
        t0 = time.perf_counter()
        state = system.initial_state(0.0)
        times.append(time.perf_counter() - t0)
    if isinstance(state, tuple):         # the code of before returned (state, blocks)
        state = state[0]
    print("initial_state (ms): " + ", ".join(f"{1e3 * t:.1f}" for t in times)
          + f"; largest |a0| {float(np.abs(state.a).max()):.6g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
