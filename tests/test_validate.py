"""The shared field checks (vbgen.validate): one message per kind of mistake, at the key."""

from __future__ import annotations

from vbgen.validate import number, unknown_keys, vector
from vbgen.yamlio import Node


def node(value):
    return Node("f.yaml", value, "item", 3)


def test_number_accepts_finite_numbers_and_defaults():
    probs = []
    assert number(node({"k": 2}), "k", probs) == 2.0
    assert number(node({}), "k", probs, default=1.5) == 1.5
    assert number(node({"n": 4.0}), "n", probs, integer=True) == 4
    assert probs == []


def test_number_refuses_each_mistake_with_the_same_words():
    cases = [({"k": True}, {}, "'k' must be a number, got True"),
             ({"k": "abc"}, {}, "'k' must be a number, got 'abc'"),
             ({"k": float("nan")}, {}, "'k' must be a number, got nan"),
             ({"k": 2.5}, {"integer": True}, "'k' must be a whole number, got 2.5"),
             ({"k": 0}, {"positive": True}, "'k' must be > 0, got 0"),
             ({"k": -1}, {"nonneg": True}, "'k' must be ≥ 0, got -1"),
             ({}, {"required": True}, "missing key 'k'")]
    for value, opts, message in cases:
        probs = []
        assert number(node(value), "k", probs, default=None, **opts) is None
        assert [p.message for p in probs] == [message]
        assert probs[0].file == "f.yaml" and "Fix" in str(probs[0])


def test_unknown_keys_name_the_nearest():
    probs = []
    assert not unknown_keys(node({"mas": 1, "name": "a"}), {"mass", "name"}, probs, "a body")
    assert len(probs) == 1 and "unknown key 'mas' in a body" in probs[0].message
    assert "did you mean 'mass'?" in probs[0].fix


def test_vector():
    probs = []
    assert vector(Node("f.yaml", [1, 2, 3], "at", 1), 3, probs, "'at'") == (1.0, 2.0, 3.0)
    assert vector(Node("f.yaml", [1, 2], "at", 1), 3, probs, "'at'") is None
    assert "must be a list of 3 numbers" in probs[0].message


def test_boolean_refuses_text_that_python_would_read_as_true():
    from vbgen.validate import boolean

    probs = []
    assert boolean(node({"flag": False}), "flag", probs, default=True) is False
    assert boolean(node({}), "flag", probs, default=True) is True
    assert probs == []
    for bad in ("no", "false", 0, None):
        probs = []
        assert boolean(node({"flag": bad}), "flag", probs, default=True) is True
        assert [p.message for p in probs] == [f"'flag' must be true or false, got {bad!r}"]


def test_an_integer_beyond_the_float_range_is_a_problem_not_a_crash():
    from vbgen.validate import is_number

    assert not is_number(10 ** 400) and is_number(10 ** 300)
    probs = []
    assert number(node({"seed": 10 ** 400}), "seed", probs, integer=True, default=7) == 7
    assert len(probs) == 1 and "seed" in probs[0].message
