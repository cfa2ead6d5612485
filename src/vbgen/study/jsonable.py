"""Plain JSON values from what a run holds (numpy scalars and arrays' items, tuples, NaN/Inf),
for summary.json, the sweep's files and the provenance record: one conversion for all of them.
"""

from __future__ import annotations

import math
from typing import Any


def plain_json(x: Any, *, nonfinite_as_text: bool = False) -> Any:
    """``x`` as plain JSON values: mappings with text keys, lists, numpy scalars → Python.

    A non-finite float becomes None (strict JSON, what summary.json and the sweep tables
    hold), or with ``nonfinite_as_text`` its text ("inf", "-inf", "nan"), so a provenance
    record loses no value; there any other non-JSON object becomes its text too.
    """
    if isinstance(x, dict):
        return {str(k): plain_json(v, nonfinite_as_text=nonfinite_as_text) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain_json(v, nonfinite_as_text=nonfinite_as_text) for v in x]
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):
        try:
            x = x.item()
        except (TypeError, ValueError):
            return str(x) if nonfinite_as_text else x
    if isinstance(x, float) and not math.isfinite(x):
        return str(x) if nonfinite_as_text else None
    if nonfinite_as_text and not (x is None or isinstance(x, (str, int, float, bool))):
        return str(x)
    return x
