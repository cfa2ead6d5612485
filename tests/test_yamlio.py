"""vbgen.yamlio: the same values and lines as ruamel.yaml's round-trip reading, and no size bombs.

The reference is ruamel.yaml read directly, walked with the line rules vbgen always used (a
key's line, an item's line, a container item's own first line). The reader under test takes
long runs of one-line flow items out of the text and reads them as JSON (module text of
vbgen.yamlio); every test here must give what ruamel gives, or refuse what ruamel refuses.
"""

from __future__ import annotations

import math
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq

from vbgen import limits, yamlio
from vbgen.errors import InputError
from vbgen.yamlio import Node, load_yaml, load_yaml_text

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p for d in ("vehicles", "examples") for p in (ROOT / d).rglob("*.yaml"))


def _category(value):
    for kind in (bool, int, float, str):
        if isinstance(value, kind):
            return kind.__name__
    return "null" if value is None else type(value).__name__


def ruamel_walk(text: str) -> list:
    """(path, category, value, line) of every place, read by ruamel.yaml alone."""
    yaml = YAML(typ="rt")
    yaml.allow_duplicate_keys = False
    out: list = []

    def walk(value, path, line):
        if isinstance(value, CommentedMap):
            out.append((path, "map", None, line))
            for key in value:
                try:
                    key_line = value.lc.key(key)[0] + 1
                except (KeyError, TypeError, AttributeError):
                    key_line = line
                # Node's key paths: a.b, and a[1] for a key YAML reads as a number
                sub = f"{path}[{key}]" if isinstance(key, int) else (f"{path}.{key}" if path else str(key))
                walk(value[key], sub, key_line)
        elif isinstance(value, CommentedSeq):
            out.append((path, "list", None, line))
            for i, item in enumerate(value):
                item_line = value.lc.item(i)[0] + 1
                if isinstance(item, (CommentedMap, CommentedSeq)):
                    item_line = item.lc.line + 1
                walk(item, f"{path}[{i}]", item_line)
        else:
            out.append((path, _category(value), value, line))

    walk(yaml.load(text), "", 1)
    return out


def node_walk(node: Node) -> list:
    """The same list, through vbgen's Node cursors."""
    out: list = []

    def walk(n):
        if n.is_map():
            out.append((n.path, "map", None, n.line))
            for _, child in n.items():
                walk(child)
        elif n.is_list():
            out.append((n.path, "list", None, n.line))
            for child in n.elements():
                walk(child)
        else:
            out.append((n.path, _category(n.value), n.value, n.line))

    walk(node)
    return out


@pytest.fixture
def every_run(monkeypatch):
    """Take out runs of any length, so small texts go through the run reader too."""
    monkeypatch.setattr(yamlio, "MIN_RUN", 1)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
@pytest.mark.parametrize("min_run", [yamlio.MIN_RUN, 1])
def test_shipped_files_read_as_ruamel_reads_them(path, min_run, monkeypatch):
    monkeypatch.setattr(yamlio, "MIN_RUN", min_run)
    text = path.read_text(encoding="utf-8")
    assert node_walk(load_yaml(path)) == ruamel_walk(text)


def test_the_run_reader_takes_part_in_the_shipped_files():
    # the comparison above proves something only if some shipped file has runs
    text = (ROOT / "examples/ting_kau/bridge.yaml").read_text(encoding="utf-8")
    runs = yamlio._Runs(text)
    assert sum(len(v) for v in runs.values.values()) > 1000
    assert len(runs.text.splitlines()) < len(text.splitlines()) / 2


def test_ruamel_alone_gives_the_same(monkeypatch):
    path = ROOT / "examples/ting_kau/bridge.yaml"
    fast = node_walk(load_yaml(path))
    monkeypatch.setenv("VBGEN_YAML_READER", "ruamel")
    assert node_walk(load_yaml(path)) == fast


# -- the run grammar against ruamel, on generated lines ----------------------------------------

_TOKENS = ["0", "-0", "7", "-12", "3.5", "-0.25", "1e5", "1E5", "2.5e-3", "1.0E+5", "1e400",
           "007", "1.", ".5", "+1", "0x1F", "1_000", "0o17", ".inf", ".nan", "1:20",
           "a", "b7", "beam", "T0_01", "a.b", "a-b", "a/b", "x-", "_", "e5", "-x", "-",
           "true", "True", "TRUE", "false", "FALSE", "null", "Null", "NULL", "~",
           "no", "yes", "on", "off", "y", "n", "NaN", "Infinity", "inf",
           "-Infinity", "+Infinity", "-NaN", "-inf",
           "'q'", '"q"', "a b", "2024-01-01", "!tag", "&a", "*a"]
_token = st.sampled_from(_TOKENS)
_sep = st.sampled_from([", ", ",", " , ", ",  "])
_colon = st.sampled_from([": ", ":", " : ", ":  "])


@st.composite
def _flow(draw, depth=0):
    if depth < 2 and draw(st.booleans()):
        items = draw(st.lists(_flow(depth + 1) if depth < 1 else _token, max_size=3))
    else:
        items = draw(st.lists(_token, max_size=4))
    if draw(st.booleans()):
        return "[" + draw(_sep).join(items) + "]"
    keys = draw(st.lists(st.sampled_from(["id", "k", "nodes", "x.y", "true", "1", "k"]),
                         min_size=len(items), max_size=len(items)))
    return "{" + draw(_sep).join(f"{k}{draw(_colon)}{v}" for k, v in zip(keys, items)) + "}"


@st.composite
def _document(draw):
    lines = draw(st.lists(_flow(), min_size=1, max_size=6))
    tail = draw(st.sampled_from(["", "  ", "  # note: [x]", " #c"]))
    body = "".join(f"  - {line}{tail}\n" for line in lines)
    return f"name: x\nitems:\n{body}after: 1\n"


@pytest.mark.filterwarnings("ignore::ruamel.yaml.error.ReusedAnchorWarning")
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=_document())
def test_runs_read_as_ruamel_reads_them(text, every_run):
    try:
        want = ruamel_walk(text)
    except Exception:   # ruamel refuses it: so must vbgen
        with pytest.raises(InputError):
            load_yaml_text(text, "t.yaml")
        return
    got = node_walk(load_yaml_text(text, "t.yaml"))
    assert [w[:2] + (w[3],) for w in got] == [w[:2] + (w[3],) for w in want]
    for (_, kind, a, _), (_, _, b, _) in zip(got, want):
        if kind not in ("bool", "int", "float", "str", "null", "map", "list"):
            a, b = str(a), str(b)     # ruamel's own objects (a tagged scalar) have no ==
        assert a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def test_no_and_on_stay_text(every_run):
    text = "flags:\n" + "".join(f"  - {{f: {w}}}\n" for w in ("no", "yes", "on", "off", "y", "n"))
    items = load_yaml_text(text, "t.yaml")["flags"].value
    assert [i["f"] for i in items] == ["no", "yes", "on", "off", "y", "n"]
    assert load_yaml_text("a: no\n", "t.yaml")["a"].value == "no"


@pytest.mark.parametrize("word", ["-Infinity", "Infinity", "NaN", "-NaN"])
@pytest.mark.parametrize("line", ["[{w}, {i}]", "{{k: {w}, i: {i}}}"])
def test_json_constants_stay_text(every_run, word, line):
    """JSON readers take NaN, Infinity and -Infinity for numbers; YAML 1.2 has .nan and .inf
    and reads those words as text, in a run of flow lines as anywhere (the run reader reads
    JSON, and "-Infinity" is not quoted as a name)."""
    text = "rows:\n" + "".join("  - " + line.format(w=word, i=i) + "\n" for i in range(4))
    node = load_yaml_text(text, "t.yaml")
    assert node_walk(node) == ruamel_walk(text)
    rows = node.plain()["rows"]
    assert [r[0] if isinstance(r, list) else r["k"] for r in rows] == [word] * 4


def test_a_yaml_1_1_directive_is_read_by_ruamel(every_run):
    # under %YAML 1.1 ruamel reads 'no' as false; the run reader stays out of such a file
    text = "%YAML 1.1\n---\nflags:\n" + "".join("  - [no, 1]\n" for _ in range(5))
    assert node_walk(load_yaml_text(text, "t.yaml")) == ruamel_walk(text)


def test_a_duplicate_key_inside_a_run_is_refused_at_its_line(every_run):
    text = "items:\n" + "".join(f"  - {{id: {i}, k: 1}}\n" for i in range(6)) + "  - {id: 9, id: 10}\n"
    with pytest.raises(InputError) as info:
        load_yaml_text(text, "t.yaml")
    (p,) = info.value.problems
    assert p.file == "t.yaml" and p.line == 8 and "duplicate" in p.message


def test_a_syntax_error_after_a_run_names_its_line(every_run):
    text = "items:\n" + "".join(f"  - [{i}, 1.0]\n" for i in range(10)) + "bad: [1, 2\nnext: 3\n"
    with pytest.raises(InputError) as info:
        load_yaml_text(text, "t.yaml")
    (p,) = info.value.problems
    assert p.line in (12, 13) and "syntax" in p.message


def test_lines_after_runs_are_the_file_lines(every_run):
    text = ("a: 1\nitems:\n" + "".join(f"  - [{i}, 2.0]\n" for i in range(50))
            + "more:\n" + "".join(f"  - {{id: n{i}}}\n" for i in range(30)) + "last: {x: 1}\n")
    root = load_yaml_text(text, "t.yaml")
    assert root["items"].item_line(0) == 3 and root["items"].item_line(49) == 52
    assert root.key_line("more") == 53 and root["more"].item_line(29) == 83
    assert root["last"]["x"].line == 84
    assert node_walk(root) == ruamel_walk(text)


def test_run_lines_inside_a_block_text_stay_text(every_run):
    text = "description: |\n" + "".join(f"  - [{i}, 1.0]\n" for i in range(6)) + "n: 1\n"
    root = load_yaml_text(text, "t.yaml")
    assert root["description"].value == "".join(f"- [{i}, 1.0]\n" for i in range(6))
    assert root["n"].line == 8


def test_windows_line_ends(every_run):
    text = "items:\r\n" + "".join(f"  - [{i}, 1.0]\r\n" for i in range(6))
    assert load_yaml_text(text, "t.yaml")["items"].value[5] == [5, 1.0]


# -- size bombs ---------------------------------------------------------------------------------

def _laughs(levels: int = 9, key: str = "description") -> str:
    rows = ['a0: &a0 "lol"']
    rows += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, levels)]
    rows.append(f"{key}: [" + ", ".join([f"*a{levels - 1}"] * 10) + "]")
    return "\n".join(rows) + "\n"


def test_billion_laughs_is_refused_without_being_expanded():
    text = _laughs()                       # 10⁹ values in 700 bytes
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as info:
            load_yaml_text(text, "bomb.yaml")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6        # not expanded: 10⁹ values would take tens of GB
    (p,) = info.value.problems
    assert p.file == "bomb.yaml" and p.key == "description" and p.line == 10
    assert "--lift-limits" in p.fix and "alias" in p.message


@pytest.mark.parametrize("loader", ["vehicle", "bridge", "scenario"])
def test_every_reader_refuses_the_bomb(loader, tmp_path):
    path = tmp_path / "x.yaml"
    path.write_text(_laughs(key="name"), encoding="utf-8")
    if loader == "vehicle":
        from vbgen.vehicle.spec import load_vehicle as load
    elif loader == "bridge":
        from vbgen.bridge.spec import load_spec as load
    else:
        from vbgen.study.scenario import load_scenario as load
    with pytest.raises(InputError) as info:
        load(path)
    assert any(p.key == "name" and "beyond the limit" in p.message for p in info.value.problems)


def test_a_bomb_hidden_in_a_run_is_counted(every_run, monkeypatch):
    monkeypatch.setitem(limits.LIMITS, "yaml_nodes", (500, "values", "test"))
    rows = "".join(f"  - [{i}, 1.0, 2.0]\n" for i in range(40))      # 40 × 4 values
    text = f"base: &b\n{rows}copies: [*b, *b, *b, *b]\n"            # 800 once expanded
    with pytest.raises(InputError) as info:
        load_yaml_text(text, "t.yaml")
    assert info.value.problems[0].key == "copies"


def test_a_recursive_alias_is_refused():
    with pytest.raises(InputError) as info:
        load_yaml_text("a: 1\nb: &x [1, *x]\n", "r.yaml")
    (p,) = info.value.problems
    assert p.file == "r.yaml" and p.line == 2 and "contains it" in p.message


def test_a_lifted_limit_lets_the_document_through(monkeypatch):
    monkeypatch.setitem(limits.LIMITS, "yaml_nodes", (1000, "values", "test"))
    text = _laughs(levels=3)               # about 1 100 values
    with pytest.raises(InputError):
        load_yaml_text(text, "t.yaml")
    monkeypatch.setattr(limits, "_lifted", True)
    root = load_yaml_text(text, "t.yaml")
    assert len(root["description"].plain()) == 10
    assert root["description"].value[0] is root["description"].value[1]   # shared, not copied


def test_the_count_is_the_expanded_count(monkeypatch):
    text = _laughs(levels=3)
    # the mapping; a0 and "lol"; a1 and its 10 + 1; a2 and 10 × 11 + 1; description and 10 × 111 + 1
    total = 1 + 2 + (1 + 11) + (1 + 111) + (1 + 1111)
    monkeypatch.setitem(limits.LIMITS, "yaml_nodes", (total, "values", "test"))
    load_yaml_text(text, "t.yaml")       # exactly at the limit: read
    monkeypatch.setitem(limits.LIMITS, "yaml_nodes", (total - 1, "values", "test"))
    with pytest.raises(InputError):
        load_yaml_text(text, "t.yaml")


def test_merged_mapping_keeps_the_lines_of_the_file_keys():
    # the roughness command merges command-line values into a block read from a file
    block = load_yaml_text("a: 1\nroughness:\n  class: A\n  length: 100.0\n", "r.yaml")["roughness"]
    merged = CommentedMap({**block.value, "seed": 3})
    block.value.copy_attributes(merged)
    node = Node("r.yaml", merged, "roughness", block.line)
    assert node.key_line("class") == 3 and node.key_line("length") == 4
    assert node.key_line("seed") == block.line


# -- deep flow nesting: refused before ruamel parses it ----------------------------------------

#: decoys: scalars and comments full of brackets, which are not collections
_DECOYS = ["'[[[['", '"{{[ \\" ["', "'it''s [['", "plain", "1.5"]


@st.composite
def _nested_document(draw):
    """(text, depth, line of the first bracket that goes deeper than yamlio.MAX_FLOW_DEPTH or
    None): a flow value of seqs and maps ``depth`` levels deep, spread over lines, with
    quoted scalars and comments holding brackets beside it. The depth and the line are
    counted here, while the text is made, not read back from it."""
    depth = draw(st.one_of(st.integers(1, 12), st.integers(yamlio.MAX_FLOW_DEPTH - 2,
                                                           yamlio.MAX_FLOW_DEPTH + 40)))
    kinds = draw(st.lists(st.sampled_from("[{"), min_size=depth, max_size=depth))
    breaks = draw(st.lists(st.booleans(), min_size=depth, max_size=depth))
    lines, line, first_deep = ["# a comment [[[[[[[[", "name: deep", "value: "], 3, None
    for level, (kind, brk) in enumerate(zip(kinds, breaks), start=1):
        piece = (f"{draw(st.sampled_from(_DECOYS))}, " if kind == "[" else
                 f"k{level}: {draw(st.sampled_from(_DECOYS))}, n: ") if draw(st.booleans()) \
            else ("" if kind == "[" else "n: ")
        lines[-1] += kind + piece
        if level == yamlio.MAX_FLOW_DEPTH + 1:
            first_deep = line
        if brk:                     # go on on the next line (inside a flow collection)
            lines.append("  ")
            line += 1
    lines[-1] += "1" + "".join("]" if k == "[" else "}" for k in reversed(kinds))
    lines.append("after: '[[[[' # ]]]] {{{{")
    return "\n".join(lines) + "\n", depth, first_deep


@settings(max_examples=150, deadline=None)
@given(doc=_nested_document())
def test_deep_flow_nesting_is_refused_at_its_line_and_the_rest_read(doc):
    text, depth, first_deep = doc
    if depth <= yamlio.MAX_FLOW_DEPTH:
        value = load_yaml_text(text, "d.yaml")["value"].plain()
        levels = 0
        while isinstance(value, (list, dict)):      # down the nesting, counted
            levels += 1
            value = value[-1] if isinstance(value, list) else value["n"]
        assert levels == depth and value == 1
        return
    with pytest.raises(InputError) as err:
        load_yaml_text(text, "d.yaml")
    problem = err.value.problems[0]
    assert (problem.file, problem.line) == ("d.yaml", first_deep)
    assert "nested too deeply" in problem.message


def test_ten_thousand_levels_are_refused_before_ruamel_sees_them(monkeypatch):
    """The reason for the check: ruamel's scanner is quadratic in the depth (seconds for
    10 000 levels). Here ruamel must not be called at all."""
    monkeypatch.setattr(yamlio, "_read_ruamel", lambda *a: pytest.fail("ruamel was called"))
    monkeypatch.setattr(yamlio, "_read_with_runs", lambda *a: pytest.fail("runs were read"))
    for text in ("a: " + "[" * 10_000 + "]" * 10_000, "a: " + "{a: " * 10_000 + "1" + "}" * 10_000):
        with pytest.raises(InputError, match="nested too deeply"):
            load_yaml_text(text, "d.yaml")
