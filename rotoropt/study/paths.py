"""The parameter-path language of study files: ``points[0].tsr``,
``constraints["thrust cap"].bound``, ``constraints.thrust cap.bound``.

A path leads into a problem table (the parsed TOML of the base problem): bare
segments are keys, ``[k]`` an index into an array of tables, ``["name"]`` (or a bare
segment after an array) an element by its ``name`` or the default name the problem
reader gives it (the kind with spaces, ``point k``).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["BOUND_KEYS", "Target", "assign", "element_names", "flatten", "parse_path",
           "resolve_path"]

#: The three ways of giving a constraint's bound: setting one replaces the others.
BOUND_KEYS = ("bound", "bound_fraction_of_reference", "bound_fraction_of_unconstrained")


def parse_path(text: str) -> list[tuple[str, Any]]:
    """Tokens of a parameter path: ("key", str), ("index", int) or ("name", str).

    ``a.b[2].c``, ``constraints["thrust cap"].bound``; bare segments are keys (after an
    array of tables they are matched against the elements' names). Raises ValueError.
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError("an empty path")
    toks: list[tuple[str, Any]] = []
    buf = ""
    i = 0
    expect_segment = True
    while i < len(text):
        ch = text[i]
        if ch == ".":
            if buf.strip():
                toks.append(("key", buf.strip()))
            elif expect_segment:
                raise ValueError("an empty segment")
            buf = ""
            expect_segment = True
            i += 1
        elif ch == "[":
            if buf.strip():
                toks.append(("key", buf.strip()))
            elif not toks:
                raise ValueError("a path starts with a key, not '['")
            buf = ""
            j = i + 1
            while j < len(text) and text[j] == " ":
                j += 1
            if j < len(text) and text[j] in "\"'":
                q = text[j]
                end = text.find(q, j + 1)
                if end < 0:
                    raise ValueError("an unclosed quote")
                name = text[j + 1:end]
                close = text.find("]", end)
                if close < 0 or text[end + 1:close].strip():
                    raise ValueError("a quoted name must be followed by ']'")
                toks.append(("name", name))
            else:
                close = text.find("]", j)
                if close < 0:
                    raise ValueError("an unclosed '['")
                inner = text[j:close].strip()
                if not re.fullmatch(r"\d+", inner):
                    raise ValueError(f"'[{inner}]' is neither an index nor a quoted name")
                toks.append(("index", int(inner)))
            i = close + 1
            expect_segment = False
            if i < len(text) and text[i] not in ".[":
                raise ValueError("']' must be followed by '.' or '['")
        else:
            buf += ch
            expect_segment = False
            i += 1
    if buf.strip():
        toks.append(("key", buf.strip()))
    elif expect_segment:
        raise ValueError("a path ends with '.'")
    return toks


def element_names(array_key: str, elements: list, doc: Mapping) -> list[list[str]]:
    """Names an array element answers to: its name, then the default problem.py gives it."""
    n_points = len(doc.get("points", []) or [])
    out = []
    for i, el in enumerate(elements):
        names = []
        if isinstance(el, dict) and isinstance(el.get("name"), str):
            names.append(el["name"])
        if array_key == "constraints" and isinstance(el, dict) and isinstance(el.get("kind"), str):
            default = el["kind"].replace("_", " ")
            if el.get("point") is not None and n_points > 1:
                default += f" (point {el['point']})"
            names.append(default)
        elif array_key == "points":
            names.append(f"point {i}")
        out.append(names)
    return out


@dataclass
class Target:
    """Where a path leads: the table holding the final key."""

    table: dict
    key: str
    canonical: str
    array: str | None = None   # the array of tables the table belongs to (e.g. "constraints")
    element: int | None = None
    exists: bool = True


def resolve_path(doc: dict, path: str, *, create: bool = False) -> Target:
    """Follow a parameter path into a problem table (raises ValueError with the reason)."""
    toks = parse_path(path)
    node: Any = doc
    canon = ""
    array = None
    element = None
    k = 0
    while k < len(toks):
        kind, val = toks[k]
        last = k == len(toks) - 1
        if isinstance(node, dict):
            if kind != "key":
                raise ValueError(f"'{canon or '<top>'}' is a table: give a key, not "
                                 f"[{val!r}]")
            where = f"{canon}.{val}" if canon else val
            if last:
                return Target(node, val, where, array, element, val in node)
            if val not in node:
                if not create:
                    raise ValueError(f"the base problem has no '{where}'")
                node[val] = {}
            nxt = node[val]
            if isinstance(nxt, list):
                array, element = val, None
            canon = where
            node = nxt
            k += 1
            continue
        if isinstance(node, list):
            if not all(isinstance(el, dict) for el in node):
                raise ValueError(f"'{canon}' is a value, not an array of tables")
            names = element_names(array or "", node, doc)
            if kind == "index":
                if not 0 <= val < len(node):
                    raise ValueError(f"'{canon}' has {len(node)} element(s) "
                                     f"({canon}[0]..{canon}[{len(node) - 1}]): no [{val}]")
                idx, used = val, 1
            else:
                idx = used = None
                if kind == "name":
                    cands = [(i, 1) for i, ns in enumerate(names) if val in ns]
                else:  # bare segments: the longest run of them that names an element
                    cands = []
                    for j in range(len(toks), k, -1):
                        if all(t[0] == "key" for t in toks[k:j]):
                            name = ".".join(str(t[1]) for t in toks[k:j])
                            cands = [(i, j - k) for i, ns in enumerate(names) if name in ns]
                            if cands:
                                break
                if not cands:
                    known = sorted({n for ns in names for n in ns[:1]})
                    raise ValueError(f"'{canon}' has no element named {val!r} (named: "
                                     f"{', '.join(known) if known else 'none'})")
                explicit = [c for c in cands if names[c[0]] and names[c[0]][0] == (
                    val if kind == "name" else ".".join(str(t[1]) for t in toks[k:k + c[1]]))]
                pick = explicit or cands
                if len({c[0] for c in pick}) > 1:
                    raise ValueError(f"several elements of '{canon}' are named {val!r}: use "
                                     f"an index, {canon}[i]")
                idx, used = pick[0]
            canon = f"{canon}[{idx}]"
            element = idx
            node = node[idx]
            k += used
            if k >= len(toks):
                raise ValueError(f"'{canon}' is a table: the path must name one of its keys")
            continue
        raise ValueError(f"'{canon}' is a value, not a table")
    raise ValueError("the path leads nowhere")  # pragma: no cover - loop returns


def assign(target: Target, value: Any) -> None:
    if target.array == "constraints" and target.key in BOUND_KEYS:
        for k in BOUND_KEYS:
            if k != target.key:
                target.table.pop(k, None)
    target.table[target.key] = value


def flatten(table: Mapping, prefix: str = "") -> list[tuple[str, Any]]:
    """[set] entries as (path, value): nested (dotted-key) tables are followed."""
    out = []
    for k, v in table.items():
        path = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out.extend(flatten(v, path))
        else:
            out.append((path, v))
    return out
