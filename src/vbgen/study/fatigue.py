"""What a traffic run's response histories say for design and fatigue: their distribution,
their rainflow cycles and the damage-equivalent stress or force ranges.

Rainflow counting is the ``rainflow`` package's (ASTM E1049-85 four-point counting, half
cycles for the residue), a small, well-kept library; it is checked against the standard's own
example in tests/study/test_fatigue.py. The damage-equivalent range of an S–N curve of slope m
is the constant range that does the same Miner damage in the same number of cycles:
S_eq = (Σ nᵢ Sᵢᵐ / Σ nᵢ)^(1/m).
"""

from __future__ import annotations

import numpy as np

#: The percentiles of a response's distribution reported in the summary.
PERCENTILES = (0.1, 1.0, 5.0, 25.0, 50.0, 75.0, 95.0, 99.0, 99.9)
#: S–N slopes of the damage-equivalent ranges (3: steel details, 5: the knee's second slope).
SLOPES = (3.0, 5.0)


def distribution(x) -> dict:
    """Mean, standard deviation, min, max and :data:`PERCENTILES` of the finite values of
    ``x`` (a response history sampled at every step, so each value is a time share)."""
    v = np.asarray(x, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"samples": 0}
    pct = np.percentile(v, PERCENTILES)
    return {"samples": int(v.size), "mean": float(v.mean()), "std": float(v.std()),
            "min": float(v.min()), "max": float(v.max()),
            "percentiles": {f"p{p:g}": float(q) for p, q in zip(PERCENTILES, pct)}}


def rainflow_cycles(x) -> tuple[np.ndarray, np.ndarray]:
    """(ranges, counts) of every rainflow cycle of ``x`` (counts 1 or 0.5), ranges ascending
    (not binned: equal ranges merged)."""
    import rainflow

    v = np.asarray(x, float)
    v = v[np.isfinite(v)]
    if v.size < 3:
        return np.zeros(0), np.zeros(0)
    pairs = rainflow.count_cycles(v)
    if not pairs:
        return np.zeros(0), np.zeros(0)
    rng, cnt = (np.array(c, float) for c in zip(*pairs))
    return rng, cnt


def binned(ranges: np.ndarray, counts: np.ndarray, nbins: int) -> tuple[np.ndarray, np.ndarray]:
    """(bin upper edges, counts) of ``nbins`` equal bins from 0 to the largest range: a
    cycle counts in the bin whose upper edge is the first ≥ its range."""
    if not len(ranges):
        return np.zeros(0), np.zeros(0)
    top = float(ranges.max())
    edges = np.linspace(top / nbins, top, nbins)
    k = np.clip(np.searchsorted(edges, ranges, side="left"), 0, nbins - 1)
    return edges, np.bincount(k, weights=counts, minlength=nbins)


def equivalent_range(ranges: np.ndarray, counts: np.ndarray, m: float) -> float:
    """The damage-equivalent constant range for S–N slope ``m``: (Σ n S^m / Σ n)^(1/m)."""
    n = float(np.sum(counts))
    if n == 0.0:
        return 0.0
    return float((np.sum(counts * ranges ** m) / n) ** (1.0 / m))


def fatigue_summary(x) -> dict:
    """Rainflow figures of one response: cycles counted, largest range, equivalent ranges."""
    ranges, counts = rainflow_cycles(x)
    return {"cycles": float(np.sum(counts)),
            "max_range": float(ranges.max()) if len(ranges) else 0.0,
            **{f"equivalent_range_m{m:g}": equivalent_range(ranges, counts, m) for m in SLOPES}}
