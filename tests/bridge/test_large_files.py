"""Big bridge files: read quickly, checked exactly as an entry-by-entry reading, no size bombs.

The fast reading has three parts (vbgen.yamlio's runs of one-line items, spec._node_rows_fast
and spec._Batch for repeated element entries). Each test compares the result, or the
messages with their lines, with the entry-by-entry reading (the fast parts switched off), or
checks that a tiny file asking for a huge model is refused before anything of that size is
made. No timings here: benchmarks/bridge_read_bench.py measures them.
"""

from __future__ import annotations

import textwrap
import tracemalloc

import numpy as np
import pytest

from vbgen import limits, yamlio
from vbgen.bridge import load_bridge
from vbgen.bridge import spec as bspec
from vbgen.bridge.spec import load_spec
from vbgen.errors import InputError

HEAD = """\
name: big
materials:
  steel: {E: 2.05e11, nu: 0.3, density: 7850.0}
  strand: {E: 1.95e11, nu: 0.3, density: 9812.5}
sections:
  g: {material: steel, A: 0.12, Iy: 0.08, Iz: 0.4, J: 0.02, mass_per_length: 2400.0}
  x: {material: steel, A: 0.03, Iy: 0.004, Iz: 0.004, J: 0.001, Ay: 0.02, Az: 0.02}
  c: {material: strand, A: 0.004}
"""


def grid_text(n: int = 60, extra_elements: str = "", extra_nodes: str = "") -> str:
    """Two girders of ``n`` nodes, beams between stations, cross beams, a pylon with cables,
    springs, chains, every element form the batch and the entry-by-entry reading share."""
    rows = [f"  - [{g * 1000 + s}, {2.5 * s:.2f}, {3.0 * g:.1f}, 0.0]\n" for g in (0, 1) for s in range(n)]
    rows += ["  - [top, 50.0, 1.5, 30.0]\n", "  - {id_range: [5000, 5010], from: [0, 9, 0], to: [10, 9, 0]}\n"]
    els = [f"  - {{id: {s}, type: beam, nodes: [{s}, {s + 1}], section: g, deck: true}}\n" for s in range(n - 1)]
    els += [f"  - {{nodes: [{1000 + s}, {1001 + s}], section: g, deck: true}}\n" for s in range(n - 1)]
    els += [f"  - {{id: x{s}, nodes: [{s}, {1000 + s}], section: x, theory: timoshenko, "
            f"orientation: [1, 0, 0]}}\n" for s in range(0, n, 5)]
    els += [f"  - {{id: c{s}, type: cable, nodes: [top, {s}], section: c, tension: 2.0e5}}\n"
            for s in range(0, n, 10)]
    els += ["  - {id: sp, type: spring, nodes: [5000, 5001], k: {uz: 1.0e9}}\n",
            "  - {id: ch, chain: [5001, 5010], section: g, mass: lumped}\n",
            "  - {id: multi, nodes: [0, 1000, 1, 1001], section: x, theory: timoshenko}\n",
            "  - {id: tr, type: truss, nodes: [top, 1000], section: c, ernst: true, stress: 4.0e8}\n"]
    sup = f"supports:\n  - {{nodes: [0, 1000, {n - 1}, {1000 + n - 1}], fix: all}}\n  - {{node: 5000, fix: all}}\n  - {{node: top, fix: all}}\n"
    return (HEAD + "nodes:\n" + "".join(rows) + extra_nodes + "elements:\n" + "".join(els)
            + extra_elements + sup)


def item_by_item(monkeypatch):
    """Switch the fast parts of the bridge reader off (the YAML runs stay: tested in
    tests/test_yamlio.py)."""
    monkeypatch.setattr(bspec, "_entry_kind", lambda item, getters: None)
    monkeypatch.setattr(bspec, "_node_rows_fast", lambda values, dim: None)


def read(path):
    try:
        return load_spec(path), []
    except InputError as exc:
        return None, [str(p) for p in exc.problems]


def test_the_fast_reading_gives_the_same_spec(write_yaml, monkeypatch):
    path = write_yaml(grid_text())
    fast, _ = read(path)
    assert len(fast.elements) == 150 and len(fast.node_keys) == 2 * 60 + 1 + 11
    with monkeypatch.context() as m:
        item_by_item(m)
        slow, _ = read(path)
    assert fast.elements == slow.elements
    assert fast.node_keys == slow.node_keys and np.array_equal(fast.xyz, slow.xyz)
    assert dict(fast.node_where) == dict(slow.node_where)
    assert fast.restraints == slow.restraints and fast.ground_springs == slow.ground_springs


# each first of its kind without a problem, so the ones after it go through _Batch
CLEAN = [
    "  - {id: 899, nodes: [12, 13], section: g, deck: true}\n",
    "  - {id: 909, nodes: [2, 3], section: x, theory: timoshenko, orientation: [0, 1, 0]}\n",
]
MISTAKES = [
    "  - {id: 900, nodes: [3, 77777], section: g, deck: true}\n",      # node not defined
    "  - {id: 901, nodes: [4, 4], section: g, deck: true}\n",          # zero length
    "  - {id: 3, nodes: [5, 6], section: g, deck: true}\n",            # id used twice
    "  - {id: 902, nodes: [7], section: g, deck: true}\n",             # one node
    "  - {id: 903, nodes: [7, 8.5], section: g, deck: true}\n",        # not an id
    "  - {id: 904, nodes: [1, 1001], section: x, theory: timoshenko, orientation: [0, 1, 0]}\n",
    "  - {id: 905, nodes: [8, 9], section: g, deck: no}\n",            # 'no' is no flag
    "  - {id: 906, nodes: [9, 10], section: q, deck: true}\n",         # unknown section
    "  - {id: 907, nodes: [], section: g, deck: true}\n",
    "  - {id: 908, nodes: [10, 11, 11, 12], section: g, deck: true}\n",
    "  - {id: 910, nodes: [79, 1], section: g, deck: true}\n",        # 79 is where 1 is
]
BAD_NODES = "  - [77, 1.0, 2.0]\n  - [0, 9.0, 9.0, 9.0]\n  - [78, 1e400, 0.0, 0.0]\n  - [79, 2.5, 0.0, 0.0]\n"


@pytest.mark.parametrize("reader", ["runs", "ruamel"])
def test_mistakes_are_reported_as_entry_by_entry(write_yaml, monkeypatch, reader):
    if reader == "ruamel":
        monkeypatch.setenv("VBGEN_YAML_READER", "ruamel")
    text = grid_text(extra_elements="".join(CLEAN + MISTAKES), extra_nodes=BAD_NODES)
    path = write_yaml(text)
    batched = []
    add = bspec._Batch.add
    monkeypatch.setattr(bspec._Batch, "add", lambda self, n, item, c: (batched.append(n), add(self, n, item, c)))
    _, fast = read(path)
    assert len(batched) > 100 + len(MISTAKES) - 3    # the mistakes too, but the first of a kind
    with monkeypatch.context() as m:
        item_by_item(m)
        _, slow = read(path)
    assert fast == slow and len(fast) >= len(MISTAKES)


def test_lines_of_mistakes_in_a_big_file(write_yaml):
    text = grid_text(extra_elements="".join(CLEAN + MISTAKES), extra_nodes=BAD_NODES)
    lines = text.splitlines()
    path = write_yaml(text)
    with pytest.raises(InputError) as info:
        load_spec(path)
    found = {(p.line, p.key) for p in info.value.problems}
    for mistake in MISTAKES[:5] + MISTAKES[6:8]:
        line = lines.index(mistake.rstrip("\n")) + 1
        n_item = line - lines.index("elements:") - 2
        assert any(at == line and key.startswith(f"elements[{n_item}]") for at, key in found), mistake
    bad_row = lines.index("  - [77, 1.0, 2.0]") + 1
    assert any(at == bad_row for at, _ in found)
    twice = lines.index("  - [0, 9.0, 9.0, 9.0]") + 1
    assert any(at == twice and "more than once" in p.message
               for p in info.value.problems for at in [p.line])
    orient = lines.index(MISTAKES[5].rstrip("\n")) + 1
    assert any(p.line == orient and "parallel" in p.message for p in info.value.problems)


def test_no_is_refused_as_a_flag_in_a_run(write_yaml):
    text = grid_text(extra_elements="".join(
        f"  - {{id: f{i}, nodes: [{i}, {i + 1}], section: g, deck: no}}\n" for i in range(8)))
    with pytest.raises(InputError) as info:
        load_spec(write_yaml(text))
    refused = [p for p in info.value.problems if "must be true or false" in p.message]
    assert len(refused) == 8 and all(p.key.endswith(".deck") for p in refused)


def test_the_big_model_builds(write_yaml):
    model = load_bridge(write_yaml(grid_text()))
    assert model.ndof > 0 and len(model.elements.ids) == 150


# -- size limits ----------------------------------------------------------------------------

def bridge(nodes: str, elements: str = "") -> str:
    return HEAD + "nodes:\n" + textwrap.indent(nodes, "  ") + ("elements:\n" + textwrap.indent(elements, "  ") if elements else "")


def refused(write_yaml, text):
    path = write_yaml(text)
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as info:
            load_spec(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 200e6             # nothing of the asked size was made (it would be GBs)
    problems = [p for p in info.value.problems if "beyond the limit" in p.message]
    assert problems and all(p.file == str(path) and "--lift-limits" in p.fix for p in problems)
    return problems[0]


def test_a_huge_node_range_is_refused(write_yaml):
    p = refused(write_yaml, bridge("- {id_range: [1, 200000000], from: [0, 0, 0], to: [1, 0, 0]}\n"))
    assert p.line == 10 and p.key == "nodes[0].id_range" and "2e+08 nodes" in p.message


def test_ranges_that_add_up_are_refused(write_yaml, monkeypatch):
    monkeypatch.setitem(limits.LIMITS, "nodes", (1000, "nodes", "test"))
    gens = "".join(f"- {{id_range: [{k * 1000}, {k * 1000 + 400}], from: [0, 0, 0], to: [1, 0, {k}]}}\n"
                   for k in range(1, 4))
    p = refused(write_yaml, bridge(gens))
    assert p.key == "nodes[2].id_range" and "after 802 nodes" in p.message


def test_a_huge_chain_is_refused(write_yaml):
    p = refused(write_yaml, bridge("- [1, 0.0, 0.0, 0.0]\n", "- {chain: [1, 100000000], section: g}\n"))
    assert p.key == "elements[0].chain" and p.line == 12


def test_many_chains_over_the_same_nodes_are_refused(write_yaml, monkeypatch):
    monkeypatch.setitem(limits.LIMITS, "elements", (1000, "elements", "test"))
    chains = "".join(f"- {{id: c{k}, chain: [1, 300], section: g}}\n" for k in range(5))
    p = refused(write_yaml, bridge("- {id_range: [1, 300], from: [0, 0, 0], to: [100, 0, 0]}\n", chains))
    assert p.key == "elements[3].chain"


def test_an_aliased_node_list_counts_each_use(write_yaml, monkeypatch):
    monkeypatch.setitem(limits.LIMITS, "elements", (1000, "elements", "test"))
    ids = ", ".join(str(i) for i in range(1, 301))
    els = f"- {{id: a, nodes: &all [{ids}], section: g}}\n" + "".join(
        f"- {{id: b{k}, nodes: *all, section: g}}\n" for k in range(4))
    refused(write_yaml, bridge("- {id_range: [1, 300], from: [0, 0, 0], to: [100, 0, 0]}\n", els))


@pytest.mark.parametrize("block", [
    "rigid_links:\n" + "".join(f"  - {{master: {k}, slaves: *all}}\n" for k in range(301, 305)),
    "supports:\n" + "".join("  - {nodes: *all, fix: all}\n" for _ in range(4)),
])
def test_aliased_id_lists_elsewhere_are_counted(write_yaml, monkeypatch, block):
    monkeypatch.setitem(limits.LIMITS, "nodes", (1000, "nodes", "test"))
    ids = ", ".join(str(i) for i in range(1, 301))
    text = bridge("- {id_range: [1, 310], from: [0, 0, 0], to: [100, 0, 0]}\n",
                  f"- {{id: a, nodes: &all [{ids}], section: g}}\n") + block
    p = refused(write_yaml, text)
    assert p.key.endswith("[3]")


def test_a_lifted_limit_is_lifted(write_yaml, monkeypatch):
    monkeypatch.setitem(limits.LIMITS, "nodes", (100, "nodes", "test"))
    text = bridge("- {id_range: [1, 150], from: [0, 0, 0], to: [100, 0, 0]}\n",
                  "- {chain: [1, 150], section: g}\n")
    refused(write_yaml, text)
    monkeypatch.setattr(limits, "_lifted", True)
    spec = load_spec(write_yaml(text))
    assert len(spec.node_keys) == 150 and len(spec.elements) == 149


def test_the_run_reader_took_part(write_yaml):
    # the comparisons above test the fast reading only if the file's lists were runs
    runs = yamlio._Runs(grid_text())
    assert sum(len(v) for v in runs.values.values()) > 250
