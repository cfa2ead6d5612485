"""fleet._join_part (a lane's kinematics copied into the fleet over several lanes, one compiled
call per lane and slot) against the fancy-index assignments it replaced, written out here; a
lane narrower than the fleet's shape width fills the first columns, the rest empty slots."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.coupled.fleet import _join_part


def _buffers(rng, nct: int, nveh: int, w: int):
    """The contact buffers of Fleet._init_contact_buffers (two slots of nct rows), random."""
    return (rng.integers(-1, 50, (2 * nct, w)), rng.integers(-1, 50, (2 * nct, w)),
            rng.standard_normal((3, 2 * nct, w)), rng.standard_normal((3, 2 * nct)),
            rng.standard_normal(2 * nct), rng.standard_normal((2, 2, nveh)))


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), nveh=st.integers(1, 8), w=st.integers(1, 12),
       narrower=st.integers(0, 6), data=st.data())
def test_join_part_is_the_fancy_index_copy(seed, nveh, w, narrower, data):
    rng = np.random.default_rng(seed)
    ncs = rng.integers(0, 6, nveh)                  # contacts per vehicle (a moving force: 0)
    coff = np.concatenate([[0], np.cumsum(ncs)]).astype(np.int64)
    nct = int(coff[-1])
    # the part: some of the fleet's vehicles, in the fleet's order
    where = np.sort(data.draw(st.lists(st.integers(0, nveh - 1), min_size=1, max_size=nveh,
                                       unique=True)))
    vidx = np.asarray(where, np.int64)
    cidx = np.concatenate([np.arange(coff[i], coff[i + 1]) for i in where]).astype(np.int64)
    pw = max(w - narrower, 1)                       # the part's lane: at most as wide
    part = _buffers(rng, len(cidx), len(vidx), pw)
    whole = _buffers(rng, nct, nveh, w)
    for k in (0, 1):
        got = tuple(x.copy() for x in whole)
        _join_part(k, cidx, vidx, *part, *got)
        # the assignments of before: every slot array, s, speed and acceleration
        want = tuple(x.copy() for x in whole)
        pn = len(cidx)
        for src, dst in zip(part[:2], want[:2]):
            dst[k * nct + cidx, :pw] = src[k * pn: (k + 1) * pn]
            dst[k * nct + cidx, pw:] = -1               # empty slots
        for q in range(3):
            want[2][q, k * nct + cidx, :pw] = part[2][q, k * pn: (k + 1) * pn]
            want[2][q, k * nct + cidx, pw:] = 0.0
            want[3][q, k * nct + cidx] = part[3][q, k * pn: (k + 1) * pn]
        want[4][k * nct + cidx] = part[4][k * pn: (k + 1) * pn]
        want[5][:, k, vidx] = part[5][:, k, :]
        for g, x in zip(got, want):
            assert np.array_equal(g, x)
        whole = got                                  # slot 1 on top of slot 0's copy
