"""The bridge YAML that the OpenSees import writes (``bridge_yaml_text``): read back by vbgen's
reader it is the document it was written from, for random documents with hostile strings, and
its lists of bare items are one item per line (the form the reader takes in its fast pass)."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.bridge.openseespy import bridge_yaml_text
from vbgen.yamlio import load_yaml_text

words = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True)
strings = st.one_of(words, st.text(max_size=12),
                    st.sampled_from(["true", "No", "null", "on", "1e3", "0x1F", ".inf", "~", "- x",
                                     "a: b", "#c", "é", "x\ny", "'q", "-Infinity", "NaN"]))
floats = st.floats(allow_nan=False, allow_infinity=False)
scalars = st.one_of(st.integers(-2 ** 62, 2 ** 62), floats, st.booleans(), strings)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(words, inner, max_size=4)), max_leaves=12)
items = st.one_of(st.lists(scalars, max_size=5), st.dictionaries(words, values, max_size=5))
docs = st.dictionaries(words, st.one_of(scalars, st.lists(items, max_size=6),
                                        st.dictionaries(words, values, max_size=4)),
                       min_size=1, max_size=6)


def _kind(x):
    """bool, int, float or str (the reader gives subclasses of int and float)."""
    for kind in (bool, int, float, str):
        if isinstance(x, kind):
            return kind
    return type(x)


def _same(a, b) -> bool:
    """Equal, of the same kind, with floats equal bit for bit (0.0 and -0.0 told apart)."""
    if isinstance(a, dict):
        return (isinstance(b, dict) and list(a) == list(b)
                and all(_same(a[k], b[k]) for k in a))
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b))
    if _kind(a) is not _kind(b) or a != b:
        return False
    return _kind(a) is not float or math.copysign(1.0, a) == math.copysign(1.0, b)


@settings(max_examples=300, deadline=None)
@given(doc=docs)
def test_written_documents_read_back_exactly(doc):
    text = bridge_yaml_text(doc)
    back = load_yaml_text(text, "<test>").plain()
    assert _same(back, doc), text


def test_lists_of_bare_items_are_one_item_per_line():
    doc = {"name": "deck: x\n#y", "dimension": 3,
           "nodes": [[1, 0.0, -3.0, 1e-300], [2, 0.5, -3.0, 1.5e300]],
           "elements": [{"id": 1, "nodes": [1, 2], "section": "s1", "mass": "consistent",
                         "orientation": [0.0, 1.0, -0.0]}],
           "supports": [{"node": 1, "fix": ["ux", "uy"]}, {"node": 2, "fix": ["uz"]}],
           "labels": [{"id": 1, "text": "no"}]}          # "no" is not bare: the dumper writes it
    lines = bridge_yaml_text(doc).splitlines()
    at = lines.index("elements:")
    assert lines[at + 1] == ("- {id: 1, nodes: [1, 2], section: s1, mass: consistent, "
                             "orientation: [0.0, 1.0, -0.0]}")
    at = lines.index("supports:")
    assert lines[at + 1: at + 3] == ["- {node: 1, fix: [ux, uy]}", "- {node: 2, fix: [uz]}"]
    assert lines[lines.index("nodes:") + 1] == "- [1, 0.0, -3.0, 1e-300]"
    assert _same(load_yaml_text("\n".join(lines), "<test>").plain(), doc)


def test_the_reader_takes_the_written_lists_in_its_fast_pass():
    """What the one-item-per-line form is for: vbgen's reader cuts the written node and
    element lists out of the text and reads them without ruamel (vbgen.yamlio's runs)."""
    from vbgen.yamlio import _Runs

    doc = {"name": "deck", "nodes": [[i, 0.5 * i, -3.0, 0.0] for i in range(50)],
           "elements": [{"id": i, "nodes": [i, i + 1], "section": "s1", "mass": "consistent",
                         "orientation": [0.0, 1.0, 0.0]} for i in range(49)]}
    runs = _Runs(bridge_yaml_text(doc))
    assert sorted(len(v) for v in runs.values.values()) == [49, 50]
