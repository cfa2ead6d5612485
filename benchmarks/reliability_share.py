"""The share of clean errors over the bad-input corpus (tests/corpus/).

    python benchmarks/reliability_share.py [-k TEXT] [--failures] [--json FILE]

Runs every case of tests/corpus/cases.py as tests/test_bad_input_corpus.py does (a forked copy
of this process per case, 60 s and an address-space limit each) and prints, by input kind and
by class of mistake, the number of cases, the number that gave a clean error (exit status 2,
no traceback, the bad file or argument named, nothing written) and their share. ``-k`` keeps
the cases whose id contains TEXT; ``--failures`` lists every other case with its symptoms;
``--json`` writes every case's verdict to FILE.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from corpus.harness import CASES, prepare, run_case, share_table  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-k", dest="only", action="append", default=[],
                        help="run only the cases whose id contains this text (repeatable)")
    parser.add_argument("--failures", action="store_true",
                        help="list every case that did not give a clean error, with its symptoms")
    parser.add_argument("--json", metavar="FILE", help="write each case's verdict to FILE")
    parser.add_argument("--progress", action="store_true", help="one line per case on stderr")
    args = parser.parse_args(argv)
    cases = [c for c in CASES if not args.only or any(k in c.id for k in args.only)]
    t0 = time.perf_counter()
    results = []
    with tempfile.TemporaryDirectory(prefix="vbgen-reliability-") as tmp:
        root = Path(tmp)
        prepared = prepare(root)
        t_prep = time.perf_counter() - t0
        for i, case in enumerate(cases):
            res = run_case(case, prepared, root / f"case{i:04d}")
            results.append(res)
            if args.progress:
                verdict = "clean" if res.clean else "; ".join(res.symptoms)
                print(f"[{i + 1}/{len(cases)}] {case.id} ({res.outcome.seconds:.1f} s): {verdict}",
                      file=sys.stderr, flush=True)
    wall = time.perf_counter() - t0
    print(share_table(results))
    print(f"\n{len(results)} cases in {wall:.0f} s (preparation {t_prep:.0f} s)")
    if args.failures:
        bad = [r for r in results if not r.clean]
        print(f"\n{len(bad)} case(s) without a clean error:")
        by_cls: dict[str, list] = {}
        for r in bad:
            by_cls.setdefault(r.case.cls, []).append(r)
        for cls in sorted(by_cls):
            print(f"\n[{cls}]")
            for r in by_cls[cls]:
                print(f"  {r.case.id}: {'; '.join(r.symptoms)}")
    if args.json:
        Path(args.json).write_text(json.dumps([
            {"id": r.case.id, "kind": r.case.kind, "class": r.case.cls, "clean": r.clean,
             "symptoms": r.symptoms, "exit": r.outcome.code, "killed": r.outcome.killed,
             "seconds": round(r.outcome.seconds, 2), "stderr_tail": r.outcome.stderr[-1500:]}
            for r in results], indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
