"""Distribution and rainflow figures of a response (vbgen.study.fatigue).

References: the ASTM E1049-85 example (its published cycle table), a rainflow count written in
this test straight from the standard's three-point algorithm (section 5.4.4) for random series,
and the equivalent range and percentiles computed here by hand.
"""

import numpy as np
from hypothesis import given, settings, strategies as st

from vbgen.study.fatigue import (binned, distribution, equivalent_range, fatigue_summary,
                                 rainflow_cycles)


def _reversals(x):
    """Peaks and valleys of x, its first and last points included, repeats removed."""
    pts = [x[0]]
    for v in x[1:]:
        if v == pts[-1]:
            continue
        if len(pts) >= 2 and (pts[-1] - pts[-2]) * (v - pts[-1]) > 0:
            pts[-1] = v        # still rising (or falling): the reversal moves on
        else:
            pts.append(v)
    return pts


def _astm_count(x):
    """ASTM E1049-85 5.4.4: {range: count}."""
    counts = {}
    stack = []
    for point in _reversals(list(x)):
        stack.append(point)
        while len(stack) >= 3:
            X = abs(stack[-1] - stack[-2])
            Y = abs(stack[-2] - stack[-3])
            if X < Y:
                break
            if len(stack) == 3:            # Y contains the starting point: half a cycle
                counts[Y] = counts.get(Y, 0.0) + 0.5
                stack.pop(0)
            else:                          # a full cycle: drop both points of Y
                counts[Y] = counts.get(Y, 0.0) + 1.0
                last = stack.pop()
                stack.pop()
                stack.pop()
                stack.append(last)
    for a, b in zip(stack[:-1], stack[1:]):
        r = abs(b - a)
        counts[r] = counts.get(r, 0.0) + 0.5
    return counts


def test_the_standards_example():
    x = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
    ranges, counts = rainflow_cycles(x)
    assert dict(zip(ranges, counts)) == {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}
    assert _astm_count(x) == {3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5}


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(-50, 50), min_size=3, max_size=60))
def test_random_series_count_as_the_standard_says(values):
    ranges, counts = rainflow_cycles(np.array(values, float))
    got = {float(r): float(c) for r, c in zip(ranges, counts) if r > 0}
    want = {float(r): c for r, c in _astm_count(values).items() if r > 0}
    assert got == want


def test_equivalent_range_and_bins_by_hand():
    ranges, counts = np.array([1.0, 2.0, 4.0]), np.array([2.0, 1.0, 0.5])
    assert equivalent_range(ranges, counts, 3.0) == np.float64(
        ((2 * 1 + 1 * 8 + 0.5 * 64) / 3.5) ** (1 / 3))
    edges, n = binned(ranges, counts, 4)
    np.testing.assert_array_equal(edges, [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(n, [2.0, 1.0, 0.0, 0.5])
    s = fatigue_summary([0.0, 1.0, 0.0, 2.0, 0.0])
    assert s["max_range"] == 2.0 and s["cycles"] == 2.0


def test_distribution_of_a_known_series():
    x = np.concatenate([np.arange(1001.0), [np.nan]])
    d = distribution(x)
    assert d["samples"] == 1001 and d["mean"] == 500.0 and d["max"] == 1000.0
    assert d["percentiles"]["p50"] == 500.0 and d["percentiles"]["p99"] == 990.0
    assert distribution([np.nan]) == {"samples": 0}
