"""vbgen.study.jsonable.plain_json: the one conversion of summary.json, the sweep's files and
the provenance record, against values written out here."""

import json

import numpy as np

from vbgen.study.jsonable import plain_json

VALUE = {"a": [1, 2.5, float("nan"), np.float64("inf"), np.int32(3), np.bool_(True), None, "s",
               (1, np.float32(2.0))], 3: {"b": -np.inf}}


def test_strict_json_turns_non_finite_values_into_null():
    got = plain_json(VALUE)
    assert got == {"a": [1, 2.5, None, None, 3, True, None, "s", [1, 2.0]], "3": {"b": None}}
    assert type(got["a"][4]) is int and type(got["a"][5]) is bool
    json.dumps(got, allow_nan=False)       # strict JSON


def test_provenance_keeps_non_finite_values_and_odd_objects_as_text():
    got = plain_json({**VALUE, "obj": object}, nonfinite_as_text=True)
    assert got["a"][2:4] == ["nan", "inf"] and got["3"] == {"b": "-inf"}
    assert got["obj"] == str(object)
    json.dumps(got, allow_nan=False)
