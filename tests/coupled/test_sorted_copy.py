"""fleet._sorted_copy (the touched DOFs' sort of the compiled step, a Shell sort) is np.sort."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vbgen.coupled.fleet import _sorted_copy


@settings(max_examples=200, deadline=None)
@given(arrays(np.int64, st.integers(0, 1500), elements=st.integers(-5, 10**6)))
def test_sorted_copy_is_np_sort_and_leaves_its_input(a):
    keep = a.copy()
    out = _sorted_copy(a)
    assert np.array_equal(out, np.sort(a))
    assert np.array_equal(a, keep)


def test_descending_and_constant_runs():
    for a in (np.arange(300, 0, -1), np.full(50, 7), np.tile(np.arange(12), 10)[::-1]):
        a = np.ascontiguousarray(a, dtype=np.int64)
        assert np.array_equal(_sorted_copy(a), np.sort(a))
