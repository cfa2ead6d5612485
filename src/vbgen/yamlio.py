"""Reading YAML with line numbers, for error messages that name the file, line and key.

:func:`load_yaml` returns a :class:`Node` cursor over the document: it gives plain Python
values and, for any place in the tree, its dotted key path (``bodies[2].mass``) and its 1-based
line number. Every YAML file vbgen reads (vehicles, bridges, scenarios, sweeps) comes through
here, so the two guarantees below hold for all of them.

**One reading.** ruamel.yaml's round-trip loader (YAML 1.2: ``no`` and ``on`` are text, not
booleans) parses the document and keeps the line of every key and list item; duplicate keys are
refused. Its containers are copied into :class:`LineMap` / :class:`LineList` (plain ``dict`` /
``list`` that also hold those lines); its scalars are kept as it gives them.

ruamel.yaml parses about 1 ms per line in pure Python, which made a 200 000-node bridge file
take minutes. Big models are long runs of one-line flow items (``- [12, 0.0, 2.5, 0.0]``,
``- {id: 7, nodes: [3, 4], section: deck}``), so such runs are taken out before ruamel sees the
text: a run is lines at one indentation, each ``- `` and one flow collection on that line, of a
grammar for which YAML 1.2 and JSON give the same values (numbers in JSON syntax; names made of
letters, digits and ``_ . / -``, starting with a letter or ``_``; no quotes, anchors, tags or
aliases; ``key: value`` with the colon right after the key; a comment only after the item), so
it is read by :func:`json.loads`. ruamel reads the rest with one placeholder line per run, and
each run's items are put back in its place, with their own lines. A run that does not fit the
grammar, or repeats a key, stays in the text for ruamel (which reports a repeated key with its
line); any other doubt (a placeholder not found where it was put, a syntax error) reads the
whole text again with ruamel alone, so values and error messages are exactly ruamel's (the
tests compare both on every shipped file and on generated lines). ``VBGEN_YAML_READER=ruamel``
turns the runs off.

**No size bombs.** Before anything is constructed, the number of values the document has once
its aliases are expanded is counted on the composed node graph, each shared node once
(``a: &x [..]`` then ``b: [*x, *x, ...]``): a "billion laughs" of a few hundred bytes is refused
by :mod:`vbgen.limits` (``yaml_nodes``) without being expanded, and a recursive alias (a value
that contains itself) is refused outright, as no reader could walk it. Flow collections nested
deeper than :data:`MAX_FLOW_DEPTH` are refused before ruamel sees the text (it would take
seconds to reach its recursion limit), at the line where they get that deep.
"""

from __future__ import annotations

import bisect
import contextlib
import gc
import hashlib
import json
import os
import re
import secrets
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.constructor import RoundTripConstructor
from ruamel.yaml.error import MarkedYAMLError
from ruamel.yaml.nodes import MappingNode, ScalarNode, SequenceNode

from . import limits
from .errors import InputError, Problem, suggest


class LineMap(dict):
    """A mapping read from YAML: a ``dict`` that also holds the 1-based line of each key."""

    __slots__ = ("key_lines",)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.key_lines: dict | None = None

    def copy_attributes(self, target: Any) -> None:
        """Give ``target`` (a LineMap, or a ruamel CommentedMap) the key lines of this mapping,
        for the keys both have (a merged mapping keeps the lines of the file's keys)."""
        lines = self.key_lines or {}
        if isinstance(target, LineMap):
            target.key_lines = {k: v for k, v in lines.items() if k in target}
        elif hasattr(target, "lc"):
            target.lc.data = {k: [v - 1, 0, v - 1, 0] for k, v in lines.items() if k in target}


class LineList(list):
    """A sequence read from YAML: a ``list`` that also holds the 1-based line of each item."""

    __slots__ = ("item_lines",)

    def __init__(self, *args):
        super().__init__(*args)
        self.item_lines: list | None = None


@dataclass(frozen=True)
class Node:
    """A place in a YAML document: its value, its key path and its line (1-based)."""

    file: str
    value: Any
    path: str
    line: int | None

    # -- navigation -------------------------------------------------------------------------
    def is_map(self) -> bool:
        """True if this node is a mapping."""
        return isinstance(self.value, dict)

    def is_list(self) -> bool:
        """True if this node is a sequence."""
        return isinstance(self.value, list)

    def keys(self) -> list[str]:
        """The keys of a mapping node, in file order."""
        return list(self.value.keys()) if self.is_map() else []

    def has(self, key: str) -> bool:
        """True if a mapping node has ``key``."""
        return self.is_map() and key in self.value

    def key_line(self, key: str) -> int | None:
        """Line of ``key`` inside this mapping, or this node's line if unknown."""
        value = self.value
        lines = getattr(value, "key_lines", None)
        if lines is not None:
            return lines.get(key, self.line)
        if isinstance(value, CommentedMap) and key in value:
            try:
                return value.lc.key(key)[0] + 1
            except (KeyError, TypeError, AttributeError):
                pass
        return self.line

    def item_line(self, index: int) -> int | None:
        """Line of item ``index`` of this sequence, or this node's line if unknown (a flow
        item on one line: its parts are all on that line)."""
        value = self.value
        lines = getattr(value, "item_lines", None)
        if lines is not None:
            return lines[index]
        if isinstance(value, CommentedSeq):
            return _ruamel_item_line(value, index, self.line)
        return self.line

    def child_path(self, key: str | int) -> str:
        """Key path of a child: ``a.b`` for a key, ``a[3]`` for an index."""
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else str(key)

    def get(self, key: str, default: Any = None) -> "Node | None":
        """Child node under ``key`` of a mapping, or ``default`` if absent."""
        if not self.has(key):
            return default
        return Node(self.file, self.value[key], self.child_path(key), self.key_line(key))

    def __getitem__(self, key: str) -> "Node":
        node = self.get(key)
        if node is None:
            raise KeyError(key)
        return node

    def items(self) -> Iterator[tuple[str, "Node"]]:
        """(key, child node) pairs of a mapping, in file order."""
        for key in self.keys():
            yield key, self[key]

    def elements(self) -> Iterator["Node"]:
        """Child nodes of a sequence, in order."""
        if not self.is_list():
            return
        for i, item in enumerate(self.value):
            yield Node(self.file, item, self.child_path(i), self.item_line(i))

    def problem(self, message: str, fix: str, key: str | None = None) -> Problem:
        """A :class:`Problem` located at this node (or at its child ``key``)."""
        if key is not None:
            return Problem(self.file, self.key_line(key), self.child_path(key), message, fix)
        return Problem(self.file, self.line, self.path, message, fix)

    def unknown_keys(self, allowed: Iterable[str], what: str) -> list[Problem]:
        """One problem per key of this mapping that is not in ``allowed``, each naming the
        nearest allowed key (every reader of vbgen's YAML files reports unknown keys this way)."""
        allowed = sorted(str(a) for a in allowed)
        return [self.problem(f"unknown key '{key}' in {what}",
                             f"{suggest(str(key), allowed)}remove it or use one of: "
                             f"{', '.join(allowed)}", key=str(key))
                for key in self.keys() if str(key) not in allowed]

    def plain(self) -> Any:
        """The value as plain dicts, lists and scalars."""
        return to_plain(self.value)


def _ruamel_item_line(seq: CommentedSeq, index: int, default: int | None) -> int | None:
    """Line of item ``index`` of a ruamel sequence: a container item's own first line, else
    the line ruamel recorded for the item."""
    line = default
    try:
        line = seq.lc.item(index)[0] + 1
    except (KeyError, TypeError, AttributeError, IndexError):
        pass
    item = seq[index]
    if isinstance(item, (CommentedMap, CommentedSeq)) and getattr(item, "lc", None):
        try:
            line = item.lc.line + 1
        except (TypeError, AttributeError):
            pass
    return line


def to_plain(value: Any) -> Any:
    """Convert containers read from YAML to plain dict/list recursively."""
    if isinstance(value, dict):
        return {str(k): to_plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [to_plain(v) for v in value]
    return value


def file_hash(path: str | Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_yaml(path: str | Path) -> Node:
    """Load a YAML file into a :class:`Node` cursor.

    A missing file, an unreadable file, a YAML syntax error, a duplicate key or a document
    beyond the ``yaml_nodes`` limit is an :class:`InputError` naming the file and line.
    """
    path = Path(path)
    name = str(path)
    try:
        # a device, a pipe or a socket would be read until the memory is gone (/dev/zero) or
        # forever (a pipe without a writer): only a regular file is a YAML file
        if path.exists() and not path.is_dir() and not stat.S_ISREG(path.stat().st_mode):
            raise InputError(Problem(name, None, "", "is not a regular file (a device, a pipe or "
                                     "a socket)", "give a YAML file"))
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(Problem(name, None, "", "file not found", "check the path")) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(Problem(name, None, "", f"cannot read file ({exc})",
                                 "give a readable UTF-8 text file")) from None
    return load_yaml_text(text, name)


def load_yaml_text(text: str, name: str = "<string>") -> Node:
    """Load YAML from a string; ``name`` is used in error messages (see :func:`load_yaml`)."""
    _check_flow_depth(text, name)
    with gc_paused():
        data = _read_with_runs(text, name) if _runs_wanted(text) else None
        if data is None:
            data = _read_ruamel(text, name, None)
    if data is None:
        data = LineMap()
        data.key_lines = {}
    return Node(name, data, "", 1)


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause Python's cyclic garbage collector for the block (restored after it, also on an
    error). Reading a big file creates millions of containers and no cycles: the collector's
    passes over them found nothing and took a third of the reading time."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


#: Flow collections (``[...]``, ``{...}``) nested deeper than this are refused before parsing.
#: vbgen's files nest a few levels. ruamel's parser recurses once per level and its scanner
#: checks every token against every open level, so 10 000 levels took it 8 s to reach Python's
#: recursion limit (at about 250 levels) and say so.
MAX_FLOW_DEPTH = 100


def _check_flow_depth(text: str, name: str) -> None:
    """Refuse ``text`` if its flow collections nest deeper than :data:`MAX_FLOW_DEPTH`, naming
    the line where they do. A count of every bracket in the text (numpy, linear) finds the
    candidates; brackets in quoted scalars and comments are then left out by
    :func:`_flow_depth_line` before anything is refused."""
    if text.count("[") + text.count("{") <= MAX_FLOW_DEPTH:
        return                                   # cannot be that deep: most files stop here
    import numpy as np     # here: the readers that stop above need not import it

    raw = np.frombuffer(text.encode("utf-8"), np.uint8)
    opens = (raw == ord("[")) | (raw == ord("{"))
    at = np.flatnonzero(opens | (raw == ord("]")) | (raw == ord("}")))
    if not len(at) or int(np.cumsum(np.where(opens[at], 1, -1)).max()) <= MAX_FLOW_DEPTH:
        return
    line = _flow_depth_line(text, MAX_FLOW_DEPTH)
    if line is not None:
        raise InputError(Problem(name, line, "", "YAML nested too deeply: more than "
                                 f"{MAX_FLOW_DEPTH} levels of [ ] or {{ }} from this line on",
                                 "flatten the structure"))


def _flow_depth_line(text: str, limit: int) -> int | None:
    """The line where flow collections first nest deeper than ``limit``, counting brackets
    outside quoted scalars and comments (a quote or ``#`` starts one only after a space, a
    line start or a flow indicator, as in YAML); None if they never do."""
    depth, line, i, n = 0, 1, 0, len(text)
    prev = "\n"
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == "#" and prev in " \t\n":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue                            # the newline is counted at the loop's top
        elif c in "\"'" and prev in " \t\n[{,:-?":
            end = _quote_end(text, i)
            line += text.count("\n", i, end)
            i, prev = end, c
            continue
        elif c in "[{":
            depth += 1
            if depth > limit:
                return line
        elif c in "]}":
            depth = max(depth - 1, 0)
        prev = c
        i += 1
    return None


def _quote_end(text: str, start: int) -> int:
    """The index after the quoted scalar that starts at ``start`` ("..." with backslash
    escapes, '...' with '' for a quote); the text's end if it is not closed."""
    quote, i = text[start], start + 1
    while True:
        i = text.find(quote, i)
        if i < 0:
            return len(text)
        if quote == '"':
            j = i
            while text[j - 1] == "\\":
                j -= 1
            if (i - j) % 2 == 0:               # not escaped: an even run of backslashes
                return i + 1
            i += 1
        elif text.startswith("''", i):
            i += 2
        else:
            return i + 1


def _runs_wanted(text: str) -> bool:
    """False where the run reader must stay out: asked to (``VBGEN_YAML_READER=ruamel``), a
    ``%YAML`` directive (a YAML 1.1 document reads ``no`` as false), or ``\\r`` line ends."""
    if os.environ.get("VBGEN_YAML_READER", "").strip().lower() == "ruamel":
        return False
    return "\r" not in text and not _DIRECTIVE.search(text)


_DIRECTIVE = re.compile(r"^%", re.M)


# -- the ruamel reading: size check on the composed graph, then construction -------------------

class _Fallback(Exception):
    """The run reader cannot vouch for its result: read the whole text with ruamel alone."""


class _CheckedConstructor(RoundTripConstructor):
    """ruamel's round-trip constructor, which first hands the composed document to the
    loader's ``vbgen_check`` (the size count), so nothing is built for a refused document."""

    def construct_document(self, node: Any) -> Any:
        check = getattr(self.loader, "vbgen_check", None)
        if check is not None:
            check(node)
        return super().construct_document(node)


def _read_ruamel(text: str, name: str, runs: "_Runs | None") -> Any:
    """Parse ``text`` with ruamel (with ``runs``: the reduced text, placeholders resolved)
    into LineMap/LineList containers; YAML errors as :class:`InputError`."""
    yaml = YAML(typ="rt")
    yaml.allow_duplicate_keys = False
    yaml.Constructor = _CheckedConstructor
    to_line = runs.original_line if runs is not None else (lambda r: r + 1)
    sizes = runs.sizes if runs is not None else {}
    yaml.vbgen_check = lambda root: _check_size(root, name, to_line, sizes)
    try:
        data = yaml.load(runs.text if runs is not None else text)
    except InputError:
        raise
    except MarkedYAMLError as exc:
        if runs is not None:
            raise _Fallback() from None
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        msg = (exc.problem or str(exc)).strip()
        raise InputError(Problem(name, line, "", f"YAML syntax error: {msg}",
                                 "correct the YAML syntax at that line")) from None
    except RecursionError:
        if runs is not None:
            raise _Fallback() from None
        raise InputError(Problem(name, None, "", "YAML nested too deeply",
                                 "flatten the structure")) from None
    except Exception as exc:  # ruamel raises a few non-Marked errors
        if runs is not None:
            raise _Fallback() from None
        raise InputError(Problem(name, None, "", f"YAML error: {exc}",
                                 "correct the YAML syntax")) from None
    try:
        return _Converter(to_line, runs).convert(data)
    except RecursionError:   # ruamel itself stops at about 250 levels, before this does
        raise InputError(Problem(name, None, "", "YAML nested too deeply",
                                 "flatten the structure")) from None


def _children(node: Any) -> list:
    if isinstance(node, MappingNode):
        return [part for pair in node.value for part in pair]
    if isinstance(node, SequenceNode):
        return node.value
    return []


def _expanded_sizes(root: Any, scalar_size: Callable[[Any], int], name: str,
                    to_line: Callable[[int], int]) -> dict[int, int]:
    """id(composed node) → number of values under it with every alias expanded, counted
    once per shared node (so a bomb costs its text, not its expansion); a node that contains
    itself is refused."""
    size: dict[int, int] = {}
    active: set[int] = set()
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        nid = id(node)
        if done:
            active.discard(nid)
            size[nid] = 1 + sum(size[id(c)] for c in _children(node))
            continue
        if nid in size:
            continue
        if nid in active:
            raise InputError(Problem(
                name, to_line(node.start_mark.line), "",
                "a YAML alias refers to a value that contains it (an endless structure)",
                "refer only to anchors of values that do not contain the alias"))
        if isinstance(node, ScalarNode):
            size[nid] = scalar_size(node)
            continue
        active.add(nid)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in size)
    return size


def _check_size(root: Any, name: str, to_line: Callable[[int], int], runs: dict) -> None:
    """Refuse a document whose expanded size is beyond the ``yaml_nodes`` limit, naming the
    top-level key that holds most of it (placeholders of runs count their items)."""
    if root is None:
        return
    size = _expanded_sizes(root, lambda n: runs.get(n.value, 1), name, to_line)
    total = size[id(root)]
    if not total > limits.limit("yaml_nodes"):
        return
    line, key, what = to_line(root.start_mark.line), "", "counted through its aliases"
    if isinstance(root, MappingNode) and root.value:
        k, v = max(root.value, key=lambda kv: size[id(kv[0])] + size[id(kv[1])])
        line, key = to_line(k.start_mark.line), str(k.value)
        what = f"'{key}' alone expands to {size[id(v)]:.4g} through its aliases"
    limits.check("yaml_nodes", total, file=name, line=line, key=key, what=what)


class _Converter:
    """ruamel's containers → LineMap/LineList with 1-based lines of the original text; each
    shared (aliased) container converted once; placeholders replaced by their runs."""

    def __init__(self, to_line: Callable[[int], int], runs: "_Runs | None"):
        self.to_line = to_line
        self.runs = runs
        self.memo: dict[int, Any] = {}

    def convert(self, value: Any) -> Any:
        """The converted value (scalars as ruamel gives them)."""
        if not isinstance(value, (CommentedMap, CommentedSeq)):
            return value
        done = self.memo.get(id(value))
        if done is not None:
            return done
        if isinstance(value, CommentedMap):
            out = LineMap()
            self.memo[id(value)] = out
            lines = {}
            for key, item in value.items():
                out[key] = self.convert(item)
                try:
                    lines[key] = self.to_line(value.lc.key(key)[0])
                except (KeyError, TypeError, AttributeError):
                    pass
            out.key_lines = lines
            return out
        out = LineList()
        self.memo[id(value)] = out
        out.item_lines = self._items(value, out)
        return out

    def _items(self, seq: CommentedSeq, out: LineList) -> list:
        """Fill ``out`` with the converted items of ``seq`` (runs spliced in); their lines."""
        lines: list = []
        runs = self.runs
        for i, item in enumerate(seq):
            if runs is not None and type(item) is str and item in runs.sizes:
                start = runs.splice(item, seq, i)
                out.extend(runs.values[item])
                lines.extend(range(start, start + len(runs.values[item])))
                continue
            out.append(self.convert(item))
            line = _ruamel_item_line(seq, i, None)
            lines.append(self.to_line(line - 1) if line is not None else None)
        return lines


# -- runs of one-line flow items, read as JSON --------------------------------------------------

# A run: consecutive lines at one indentation, each "- " and one flow collection of the
# characters below (then a comment or nothing). Whether the lines really are one collection
# each, and its scalars JSON numbers or names, is checked when the run is read (_Runs._parse).
_LINE = r"[\[{][A-Za-z0-9_./+\-,:\[\]{} ]*[\]}](?: +#[^\n]*| *)(?:\n|\Z)"
_RUN = re.compile(rf"^( *)- +{_LINE}(?:\1- +{_LINE})*", re.M)
_PREFIX = re.compile(r"^ *- +|(?: +#[^\n]*| +)$", re.M)
# A name: text starting with a letter or '_' (never a YAML 1.2 number); quoted for JSON. The
# look-behind after the first letter (so the search can skip to letters) keeps the 'e' of 1e5
# and names already quoted out; the ones at the end leave true, false and null as they are
# (JSON's spelling of YAML's booleans and null). Their capitalised forms are quoted like any
# name and unquoted in lower case (_RESERVED).
_NAME = re.compile(r"([A-Za-z_](?<![A-Za-z0-9_./+\"-].)[A-Za-z0-9_./-]*+"
                   r"(?<![^A-Za-z0-9_./-]true)(?<![^A-Za-z0-9_./-]false)(?<![^A-Za-z0-9_./-]null))")
_RESERVED = {f'"{w}"': w.lower() for w in ("True", "TRUE", "False", "FALSE", "Null", "NULL")}
_KEYWORDS = frozenset(("true", "True", "TRUE", "false", "False", "FALSE", "null", "Null", "NULL"))
_EMPTY = re.compile(r"\[ *\]|\{ *\}")
_BRACKETS = str.maketrans("", "", "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                          "0123456789_./+-,: ")
#: runs shorter than this stay with ruamel (a run costs a placeholder and a splice)
MIN_RUN = 4


def _keys(items: list, maps: int) -> int:
    """Number of keys in the dicts of ``items`` (``maps`` of them): JSON keeps the last of a
    repeated key, so fewer keys than colons means a repeated key."""
    if not maps:
        return 0
    tops = [item for item in items if type(item) is dict]
    if len(tops) == maps:     # no dict inside another (the usual element line)
        return sum(map(len, tops))
    count, stack = 0, list(items)
    while stack:
        value = stack.pop()
        if type(value) is dict:
            count += len(value)
            stack.extend(value.values())
        elif type(value) is list:
            stack.extend(value)
    return count


def _not_yaml(word: str):
    """``json.loads``'s hook for NaN, Infinity and -Infinity: refused (ValueError)."""
    raise ValueError(f"{word} is not a YAML number")


class _Runs:
    """The runs of a text: the reduced text ruamel reads, the line map back to the original,
    and per placeholder its expanded size, its values and where it must be found."""

    def __init__(self, text: str):
        self.nonce = secrets.token_hex(6)
        self.sizes: dict[str, int] = {}
        self.values: dict[str, list] = {}
        self.where: dict[str, tuple[int, int, int]] = {}   # reduced line, column, original line
        self.found: set[str] = set()
        self._starts: list[int] = []                        # reduced line of each placeholder
        self._shift: list[int] = []                         # lines removed up to and with it
        parts: list[str] = []
        pos = line = removed = 0
        for m in _RUN.finditer(text):
            block, indent = m.group(), m.group(1)
            count = block.count("\n") + (0 if block.endswith("\n") else 1)
            read = self._parse(block, count, indent) if count >= MIN_RUN else None
            if read is None:      # left in the text, for ruamel
                continue
            line += text.count("\n", pos, m.start())
            token = f"__vbgen_run_{self.nonce}_{len(self.sizes)}"
            parts += [text[pos:m.start()], f"{indent}- {token}\n"]
            self.where[token] = (line - removed, len(indent) + 2, line + 1)
            self.sizes[token], self.values[token] = read
            removed += count - 1
            self._starts.append(line - removed + count - 1)
            self._shift.append(removed)
            line += count
            pos = m.end()
        parts.append(text[pos:])
        self.text = "".join(parts)

    @staticmethod
    def _parse(block: str, count: int, indent: str) -> tuple[int, list] | None:
        """(values in the run, its items) of the ``count`` lines of one run, or None if they
        are not one JSON-compatible flow collection each (then ruamel reads them)."""
        if "#" in block:
            lines = _PREFIX.sub("", block)
            body = lines.strip("\n").replace("\n", ",")
        else:   # the usual export: no comments, so only the "- " prefixes go
            lines = block
            body = block[len(indent) + 2:].rstrip("\n").replace(f"\n{indent}- ", ",")
        # YAML reads "a:1" as one text and JSON as a pair, so every colon must be ": "
        colons = body.count(":")
        if colons != body.count(": ") or " :" in body:
            return None
        brackets = lines.translate(_BRACKETS)    # the brackets and line ends alone
        if not _one_collection_per_line(brackets):
            return None
        js = '"'.join(_NAME.split(_quote_common_names(body)))
        for quoted, word in _RESERVED.items():
            if quoted in js:
                js = js.replace(quoted, word)
        try:
            # JSON's extensions NaN, Infinity and -Infinity are no YAML 1.2 numbers: "-Infinity"
            # (the "-" keeps it unquoted above) is a string to YAML, so such a run is ruamel's
            items = json.loads(f"[{js}]", parse_constant=_not_yaml)
        except ValueError:
            return None
        maps = brackets.count("{")
        if len(items) != count or _keys(items, maps) != colons:
            return None   # not one value per line, or a repeated key (ruamel reports it)
        # every value but the line's own is an item of a non-empty collection: one more than
        # its commas (a sequence), or its commas and colons plus one (a mapping)
        empty = body.count("[]") + body.count("{}")
        if "[ " in body or "{ " in body:
            empty = len(_EMPTY.findall(body))
        nonempty = brackets.count("[") + maps - empty
        return count + body.count(",") - (count - 1) + nonempty + colons, items

    def original_line(self, reduced: int) -> int:
        """1-based line in the original text of 0-based line ``reduced`` of the reduced one."""
        k = bisect.bisect_left(self._starts, reduced)
        return reduced + 1 + (self._shift[k - 1] if k else 0)

    def splice(self, token: str, seq: CommentedSeq, index: int) -> int:
        """Check that the placeholder ``token`` is item ``index`` of ``seq`` where it was put
        (else it is text inside some other value: read the whole file with ruamel); the
        original line of its first item."""
        want_line, want_col, start = self.where[token]
        try:
            at = tuple(seq.lc.item(index)[:2])
        except (KeyError, TypeError, AttributeError, IndexError):
            raise _Fallback() from None
        if at != (want_line, want_col) or token in self.found:
            raise _Fallback()
        self.found.add(token)
        return start


def _quote_common_names(body: str) -> str:
    """``body`` with the names of its first items quoted where they are keys or values of a
    mapping (``{id: …, type: beam, …}`` on every line of an element list): str.replace is
    many times quicker than the regular expression that quotes the rest. Each pattern holds
    the characters on both sides of the name, so it matches whole names only."""
    first = body[:300]
    for name in set(_NAME.findall(first)) - _KEYWORDS:
        for left, right in (("{", ": "), (", ", ": "), (": ", ","), (": ", "}")):
            if f"{left}{name}{right}" in first:
                body = body.replace(f"{left}{name}{right}", f'{left}"{name}"{right}')
    return body


def _one_collection_per_line(brackets: str) -> bool:
    """True if the brackets of every line (``brackets``: the lines' brackets and line ends
    alone) pair up within the line, so no line continues another's collection (two
    collections on one line are caught by the item count)."""
    for _ in range(16):
        fewer = brackets.replace("[]", "").replace("{}", "")
        if fewer == brackets:
            break
        brackets = fewer
    return not brackets.strip("\n")


def _read_with_runs(text: str, name: str) -> Any:
    """The document read with its runs taken out (None: read it with ruamel alone)."""
    try:
        runs = _Runs(text)
        if not runs.sizes:
            return None
        data = _read_ruamel(text, name, runs)
        if runs.found != set(runs.sizes):
            return None
    except _Fallback:
        return None
    return data
