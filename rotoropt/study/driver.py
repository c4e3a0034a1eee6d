"""Constraint studies: one problem file solved along a sweep of one or two of its parameters.

A study file names a base problem (:mod:`rotoropt.problem.problemfile`) and the parameter(s) to
sweep; every study point is that problem with the swept value(s) put in. The points
are solved by continuation (each warm-started from its neighbour,
:meth:`SANDProblem.solve(initial=...) <rotoropt.nlp.spec.SANDProblem.solve>`), checked
by the float re-analysis of :func:`rotoropt.runs.verify.verify_design`, stored one by one
as they finish, and tabulated and drawn at the end.

This module reads the study file (:func:`load_study`, :func:`study_from_dict`, the
parameter paths); :func:`rotoropt.study.run.run_study` runs a study, on the point
solvers of :mod:`rotoropt.study.points` and the executors of
:mod:`rotoropt.study.executors`; :mod:`rotoropt.study.report` makes its table, fronts
and summary; ``rotoropt study`` (:mod:`rotoropt.cli.study`) is its command line.

Sweeping the bound of a cap *is* the **ε-constraint method** of multi-objective
optimisation: maximise the objective subject to "capped quantity ≤ ε" for a range of
ε; the optima trace the Pareto front of (objective, capped quantity). Unlike a
weighted sum of the two, it finds the points of a non-convex front too, and each
point's shadow price of the cap is the local slope dJ*/dε of the front (drawn as a
tangent in ``front.png``). ε-constraint is the only method (``[front] method``).

Study file
----------
.. code-block:: toml

    name = "iea15_thrust_cap_study"   # optional, default the file stem; names results/<name>
    description = "..."               # optional
    base = "iea15_max_cp.toml"        # the base problem file, relative to this file

    [set]                             # optional: change the base problem first.
    n_stations = 30                   # Keys are parameter paths (below); a TOML dotted
    model.n_sectors = 1               # key is the path of nested tables, a quoted key
    "points[0].tsr" = 9.0             # may hold indices or names

    [[add_constraints]]               # optional: constraints appended to the base
    kind = "thrust"                   # problem's [[constraints]] (same keys, checked the
    name = "thrust cap"               # same way)
    point = 0
    bound_fraction_of_unconstrained = 1.0

    [[sweep]]                         # one or two tables
    parameter = "constraints.thrust cap.bound_fraction_of_unconstrained"
    label = "thrust cap / unconstrained thrust"   # optional: table column and axis label
    values = [1.0, 0.95, 0.9]         # or: start = 1.0, stop = 0.6, and num = 21
                                      # (stop included) or step = -0.02 (stop included
                                      # when on the grid)

    [front]                           # optional
    constraint = "thrust cap"         # the capped quantity (default: the constraint the
                                      # first sweep's parameter belongs to)
    y = "objective"                   # objective | power (the vertical axis of front.png)
    method = "epsilon-constraint"     # the only method (see above)

    [output]                          # optional
    figures = true

**Parameter paths** lead into the base problem's tables: ``n_stations``,
``model.n_sectors``, ``points[0].tsr``, ``constraints[1].bound``. An element of an
array of tables can be named instead of numbered: ``constraints.thrust cap.bound``,
``constraints["thrust cap"].bound``, ``points.design point.wind`` (its ``name``, or
the default name problem.py gives it: the kind with spaces, ``point k``). Setting
``bound``, ``bound_fraction_of_reference`` or ``bound_fraction_of_unconstrained``
of a constraint replaces whichever of the three the base gives. A path must lead to
a key the base problem has or its table accepts; anything else (a typo, an index
out of range, an unknown constraint name) is an :class:`~rotoropt.errors.InputError`
naming the study file and the key (``sweep[0].parameter``), raised with every other
input error (every point's problem is checked by
:func:`~rotoropt.problem.problemfile.problem_from_dict`) before anything is solved.

A sweep over ``bound_fraction_of_unconstrained`` solves the problem without that
cap once per worker (cold, so every worker finds the same anchor) and sets each
point's cap from it; the table gives the cap in physical units. The first point of
each chunk then starts from that unconstrained optimum rather than from the
reference blade.

How a study runs (order, continuation, parallel executors), its results and its exit
code: :mod:`rotoropt.study.run`.
"""

from __future__ import annotations

import copy
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotoropt.errors import InputError
from rotoropt.files.tomlfile import read_toml
from rotoropt.study.points import POINT_SOLVERS
from rotoropt.study.points import SCHEDULE_FRONTS as _SCHEDULE_FRONTS
from rotoropt.study.store import point_key

__all__ = [
    "EXECUTORS",
    "MAX_POINTS",
    "VOLATILE_COLUMNS",
    "Study",
    "StudyPoint",
    "Sweep",
    "load_study",
    "parse_path",
    "resolve_path",
    "study_from_dict",
]

EXECUTORS = ("serial", "process", "dask")
#: Columns of study.csv that differ between runs of the same study (clock, chunk layout).
VOLATILE_COLUMNS = ("solve_time_s", "build_time_s", "iterations", "warm_start_from",
                    "started_from")
#: The most points a study may have (a typo such as step = 0.0001 is refused).
MAX_POINTS = 20_000

_STUDY_KEYS = ("name", "description", "base", "set", "add_constraints", "sweep", "front",
               "output")
_SWEEP_KEYS = ("parameter", "label", "values", "start", "stop", "num", "step")
_FRONT_KEYS = ("constraint", "y", "method")
_OUTPUT_KEYS = ("figures",)
_BOUND_KEYS = ("bound", "bound_fraction_of_reference", "bound_fraction_of_unconstrained")
_FRONT_METHODS = ("epsilon-constraint",)
_FRONT_Y = ("objective", "power")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


# --------------------------------------------------------------------------- records


@dataclass(frozen=True)
class Sweep:
    """One ``[[sweep]]`` table: a parameter path and its values."""

    parameter: str
    values: tuple
    label: str
    key: str
    canonical: str = ""
    constraint: str | None = None  # the constraint the path leads into (its name)


@dataclass(frozen=True)
class StudyPoint:
    """One point of a study: its place in the grid, the swept values, its problem table."""

    index: int
    ij: tuple[int, ...]
    values: tuple
    doc: dict = field(repr=False, compare=False, hash=False)
    key: str = ""


@dataclass
class Study:
    """A checked study (see the module docstring for the file format)."""

    name: str
    source: str
    description: str
    base: str
    folder: str
    base_doc: dict
    base_source: str
    sweeps: tuple[Sweep, ...]
    points: list[StudyPoint]
    order: list[int]
    kind: str = "design"
    objective: str = "max_cp"
    front_constraint: str | None = None
    front_y: str = "objective"
    front_method: str = "epsilon-constraint"
    front_kind: str | None = None
    figures: bool = True

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(s.values) for s in self.sweeps)

    def chunks(self, n: int) -> list[list[int]]:
        """The solve order cut into ``n`` contiguous pieces (as equal as possible)."""
        n = max(1, min(int(n), len(self.order)))
        bounds = np.linspace(0, len(self.order), n + 1).round().astype(int)
        return [self.order[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]

    def definition(self) -> dict:
        return {"name": self.name, "description": self.description,
                "study_file": Path(self.source).name, "base_problem": self.base,
                "kind": self.kind, "objective": self.objective,
                "sweeps": [{"parameter": s.parameter, "path": s.canonical, "label": s.label,
                            "values": list(s.values), "constraint": s.constraint}
                           for s in self.sweeps],
                "front": {"constraint": self.front_constraint, "y": self.front_y,
                          "method": self.front_method},
                "points": [{"index": p.index, "ij": list(p.ij), "values": list(p.values),
                            "key": p.key} for p in self.points],
                "order": list(self.order)}


# --------------------------------------------------------------------------- paths


def _error(source: str, key: str, message: str, value: Any = None) -> InputError:
    return InputError(message, source=source, field=key, value=value)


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


def _element_names(array_key: str, elements: list, doc: Mapping) -> list[list[str]]:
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
class _Target:
    """Where a path leads: the table holding the final key."""

    table: dict
    key: str
    canonical: str
    array: str | None = None   # the array of tables the table belongs to (e.g. "constraints")
    element: int | None = None
    exists: bool = True


def resolve_path(doc: dict, path: str, *, create: bool = False) -> _Target:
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
                return _Target(node, val, where, array, element, val in node)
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
            names = _element_names(array or "", node, doc)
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


def _assign(target: _Target, value: Any) -> None:
    if target.array == "constraints" and target.key in _BOUND_KEYS:
        for k in _BOUND_KEYS:
            if k != target.key:
                target.table.pop(k, None)
    target.table[target.key] = value


def _flatten(table: Mapping, prefix: str = "") -> list[tuple[str, Any]]:
    """[set] entries as (path, value): nested (dotted-key) tables are followed."""
    out = []
    for k, v in table.items():
        path = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out.extend(_flatten(v, path))
        else:
            out.append((path, v))
    return out


# --------------------------------------------------------------------------- reading


def _clean_number(v: float) -> float:
    """A value off a computed grid without its last-bit noise (12 significant digits)."""
    return float(f"{v:.12g}")


def _sweep_values(src: str, t: Mapping, pre: str) -> tuple:
    given = [k for k in ("values", "start") if k in t]
    if not given:
        raise _error(src, f"{pre}.values", "missing key: give values = [...] or start, stop "
                                           "and num (or step)")
    if "values" in t:
        extra = [k for k in ("start", "stop", "num", "step") if k in t]
        if extra:
            raise _error(src, f"{pre}.{extra[0]}", "give values or start/stop/num (step), "
                                                   "not both")
        vals = t["values"]
        if not isinstance(vals, list) or not vals:
            raise _error(src, f"{pre}.values", "must be a non-empty array", vals)
        for i, v in enumerate(vals):
            if isinstance(v, (dict, list)):
                raise _error(src, f"{pre}.values[{i}]", "must be a number, string or boolean",
                             v)
            if isinstance(v, float) and not math.isfinite(v):
                raise _error(src, f"{pre}.values[{i}]", "must be finite", v)
        if len(vals) > MAX_POINTS:
            raise _error(src, f"{pre}.values", f"more than {MAX_POINTS} values", len(vals))
        seen: dict = {}
        for i, v in enumerate(vals):
            k = (type(v) is bool, v)
            if k in seen:
                raise _error(src, f"{pre}.values[{i}]", f"repeats values[{seen[k]}]", v)
            seen[k] = i
        return tuple(vals)

    def num(key):
        if key not in t:
            raise _error(src, f"{pre}.{key}", "missing key")
        v = t[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _error(src, f"{pre}.{key}", "must be a finite number", v)
        return v

    start, stop = num("start"), num("stop")
    if ("num" in t) == ("step" in t):
        raise _error(src, f"{pre}.num", "give exactly one of num and step")
    if "num" in t:
        n = t["num"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise _error(src, f"{pre}.num", "must be a whole number >= 1", n)
        if n > MAX_POINTS:
            raise _error(src, f"{pre}.num", f"more than {MAX_POINTS} values", n)
        if n == 1:
            return (start,)
        return tuple(_clean_number(v) for v in np.linspace(float(start), float(stop), n))
    step = num("step")
    if step == 0:
        raise _error(src, f"{pre}.step", "must not be zero", step)
    if (stop - start) * step < 0:
        raise _error(src, f"{pre}.step", f"goes away from stop = {stop!r} (start = "
                                         f"{start!r})", step)
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    if count > MAX_POINTS:
        raise _error(src, f"{pre}.step", f"gives {count} values (more than {MAX_POINTS})", step)
    if all(isinstance(v, int) for v in (start, stop, step)):
        return tuple(int(start + k * step) for k in range(count))
    return tuple(_clean_number(start + k * step) for k in range(count))


def _point_key(kind: str, doc: dict) -> str:
    """The key of a point's problem table alone (the store adds its input files)."""
    return point_key(kind, doc)


def _snake(shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    if len(shape) == 1:
        return [(i,) for i in range(shape[0])]
    out = []
    for i in range(shape[0]):
        js = range(shape[1]) if i % 2 == 0 else range(shape[1] - 1, -1, -1)
        out.extend((i, j) for j in js)
    return out


def study_from_dict(doc: Mapping, *, source: str = "<study>", folder: str | os.PathLike = ".",
                    default_name: str = "study") -> Study:
    """Check a parsed study table and every point's problem (as :func:`load_study`)."""
    from rotoropt.problem.problemfile import problem_from_dict

    src = source
    if not isinstance(doc, Mapping):
        raise _error(src, "", "a study must be a table", doc)
    for k in doc:
        if k not in _STUDY_KEYS:
            raise _error(src, k, f"unknown key '{k}'; known: {', '.join(_STUDY_KEYS)}")
    name = doc.get("name", default_name)
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise _error(src, "name", "a study name may hold letters, digits, '_', '-' and '.' "
                                  "only (it names the results folder)", name)
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise _error(src, "description", "must be a string", description)
    if "base" not in doc:
        raise _error(src, "base", "missing key: the base problem file (relative to the study "
                                  "file)")
    base = doc["base"]
    if not isinstance(base, str) or not base.strip():
        raise _error(src, "base", "must be a problem file name", base)
    bpath = Path(base)
    if not bpath.is_absolute():
        bpath = Path(folder) / bpath
    if not bpath.is_file():
        raise _error(src, "base", "base problem file not found (a path is relative to the "
                                  "study file)", base)
    base_doc = read_toml(bpath, what="base problem file")
    base_src = os.fspath(bpath)
    base_folder = os.fspath(bpath.resolve().parent)
    # the base problem alone must be valid
    problem_from_dict(base_doc, source=base_src, folder=base_folder, default_name=bpath.stem)
    base_doc = copy.deepcopy(base_doc)
    base_doc.setdefault("name", bpath.stem)

    if "add_constraints" in doc:
        add = doc["add_constraints"]
        if not isinstance(add, list) or not all(isinstance(t, dict) for t in add):
            raise _error(src, "add_constraints", "must be an array of tables [[add_constraints]]",
                         add)
        base_doc.setdefault("constraints", [])
        n0 = len(base_doc["constraints"])
        base_doc["constraints"].extend(copy.deepcopy(add))
        try:
            problem_from_dict(base_doc, source=src, folder=base_folder, default_name=bpath.stem)
        except InputError as exc:
            f = exc.field or ""
            m = re.match(r"constraints\[(\d+)\](.*)", f)
            if m and int(m.group(1)) >= n0:
                f = f"add_constraints[{int(m.group(1)) - n0}]{m.group(2)}"
            raise _error(src, f, exc.message, exc.value) from None
    if "set" in doc:
        st = doc["set"]
        if not isinstance(st, dict):
            raise _error(src, "set", "must be a table of parameter paths and values", st)
        for path, value in _flatten(st):
            where = f"set.{path}" if "." not in path and "[" not in path else f'set."{path}"'
            if isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
                raise _error(src, where, "[set] changes values; add constraints with "
                                         "[[add_constraints]]")
            try:
                target = resolve_path(base_doc, path, create=True)
            except ValueError as exc:
                raise _error(src, where, f"'{path}' is no parameter of the base problem "
                                         f"({bpath.name}): {exc}") from None
            trial = copy.deepcopy(base_doc)
            _assign(resolve_path(trial, path, create=True), value)
            try:
                problem_from_dict(trial, source=src, folder=base_folder, default_name=bpath.stem)
            except InputError as exc:
                raise _error(src, where, f"with {path} = {value!r}, the base problem is "
                                         f"invalid: {exc.message} [{exc.field}]",
                             exc.value) from None
            _assign(target, value)
    kind = base_doc.get("kind", "design")
    if kind not in POINT_SOLVERS:
        raise _error(src, "base", f"studies of '{kind}' problems are not supported yet (point "
                                  f"solvers: {', '.join(POINT_SOLVERS)})", base)
    if kind == "design" and base_doc.get("objective", {}).get("each_point"):
        raise _error(src, "base", "the base problem has objective.each_point = true (one "
                                  "design per operating point); a study point is one design: "
                                  "sweep points[0].wind or similar instead", base)

    # sweeps
    sweeps_t = doc.get("sweep")
    if sweeps_t is None:
        raise _error(src, "sweep", "missing [[sweep]]: a study sweeps one or two parameters")
    if not isinstance(sweeps_t, list) or not all(isinstance(t, dict) for t in sweeps_t):
        raise _error(src, "sweep", "must be an array of tables [[sweep]]", sweeps_t)
    if not 1 <= len(sweeps_t) <= 2:
        raise _error(src, "sweep", f"a study sweeps one or two parameters, not {len(sweeps_t)}")
    sweeps: list[Sweep] = []
    for s, t in enumerate(sweeps_t):
        pre = f"sweep[{s}]"
        for k in t:
            if k not in _SWEEP_KEYS:
                raise _error(src, f"{pre}.{k}", f"unknown key '{pre}.{k}'; known: "
                                                f"{', '.join(_SWEEP_KEYS)}")
        if "parameter" not in t:
            raise _error(src, f"{pre}.parameter", "missing key: a path into the base problem "
                                                  "(e.g. constraints.thrust cap.bound)")
        param = t["parameter"]
        if not isinstance(param, str):
            raise _error(src, f"{pre}.parameter", "must be a string", param)
        try:
            target = resolve_path(base_doc, param)
        except ValueError as exc:
            raise _error(src, f"{pre}.parameter", f"'{param}' is no parameter of the base "
                                                  f"problem ({bpath.name}): {exc}") from None
        if isinstance(target.table.get(target.key), (dict, list)):
            raise _error(src, f"{pre}.parameter", f"'{param}' is a table, not a value")
        if not target.exists and not (target.array == "constraints"
                                      and target.key in _BOUND_KEYS):
            # an optional key the base does not give: its table must accept it
            trial = copy.deepcopy(base_doc)
            _assign(resolve_path(trial, param), 0)
            try:
                problem_from_dict(trial, source=src, folder=base_folder)
            except InputError as exc:
                if "unknown key" in exc.message:
                    raise _error(src, f"{pre}.parameter",
                                 f"'{param}' is no parameter of the base problem "
                                 f"({bpath.name}): {exc.message}") from None
        if any(s2.canonical == target.canonical for s2 in sweeps):
            raise _error(src, f"{pre}.parameter", f"'{param}' is swept twice", param)
        values = _sweep_values(src, t, pre)
        label = t.get("label", param)
        if not isinstance(label, str) or not label.strip():
            raise _error(src, f"{pre}.label", "must be a non-empty string", label)
        cname = None
        if target.array == "constraints" and target.element is not None:
            el = base_doc["constraints"][target.element]
            cname = _element_names("constraints", [el], base_doc)[0][0]
        sweeps.append(Sweep(parameter=param, values=values, label=label, key=pre,
                            canonical=target.canonical, constraint=cname))
    shape = tuple(len(s.values) for s in sweeps)
    if math.prod(shape) > MAX_POINTS:
        raise _error(src, "sweep", f"{math.prod(shape)} points (more than {MAX_POINTS})")

    # front
    ft = doc.get("front", {})
    if not isinstance(ft, dict):
        raise _error(src, "front", "must be a table", ft)
    for k in ft:
        if k not in _FRONT_KEYS:
            raise _error(src, f"front.{k}", f"unknown key 'front.{k}'; known: "
                                            f"{', '.join(_FRONT_KEYS)}")
    method = ft.get("method", "epsilon-constraint")
    if method not in _FRONT_METHODS:
        raise _error(src, "front.method",
                     "only the epsilon-constraint method is available: the sweep over a cap's "
                     "bound traces the front, non-convex parts included (a weighted sum of "
                     "objective and capped quantity would need a penalised objective and "
                     "misses non-convex parts)", method)
    y = ft.get("y", "objective")
    if y not in _FRONT_Y:
        raise _error(src, "front.y", f"must be one of {', '.join(_FRONT_Y)}", y)
    if y == "power" and (len(base_doc.get("points", [])) != 1
                         or base_doc.get("objective", {}).get("kind") not in ("max_cp",
                                                                              "max_power")):
        raise _error(src, "front.y", "y = \"power\" needs one operating point and a max_cp or "
                                     "max_power objective (the shadow price is then in W of that "
                                     "point's power); use y = \"objective\"", y)
    fcon = ft.get("constraint")
    cons_names = [ns for ns in _element_names("constraints", base_doc.get("constraints", []),
                                              base_doc)]
    front_kind = None
    if fcon is not None:
        if not isinstance(fcon, str):
            raise _error(src, "front.constraint", "must be a constraint name", fcon)
        hits = [i for i, ns in enumerate(cons_names) if fcon in ns]
        sched = {v[0]: v[1] for v in _SCHEDULE_FRONTS.values()} if kind != "design" else {}
        if not hits and fcon in sched:
            hits = None
        elif not hits:
            known = ", ".join([ns[0] for ns in cons_names if ns] + list(sched))
            raise _error(src, "front.constraint", f"the base problem has no constraint named "
                                                  f"'{fcon}' (constraints: {known or 'none'})",
                         fcon)
        if hits is None:
            front_kind = sched[fcon]
        else:
            front_kind = base_doc["constraints"][hits[0]].get("kind")
            fcon = cons_names[hits[0]][0]
    else:
        for sw in sweeps:
            if sw.constraint is not None:
                fcon = sw.constraint
                hits = [i for i, ns in enumerate(cons_names) if fcon in ns]
                front_kind = base_doc["constraints"][hits[0]].get("kind")
                break
            if kind != "design" and sw.canonical in _SCHEDULE_FRONTS:
                fcon, front_kind = _SCHEDULE_FRONTS[sw.canonical]
                break
    out_t = doc.get("output", {})
    if not isinstance(out_t, dict):
        raise _error(src, "output", "must be a table", out_t)
    for k in out_t:
        if k not in _OUTPUT_KEYS:
            raise _error(src, f"output.{k}", f"unknown key 'output.{k}'; known: "
                                             f"{', '.join(_OUTPUT_KEYS)}")
    figures = out_t.get("figures", True)
    if not isinstance(figures, bool):
        raise _error(src, "output.figures", "must be true or false", figures)

    # every point's problem, checked now
    points: list[StudyPoint] = []
    grid = [(i,) for i in range(shape[0])] if len(shape) == 1 else \
        [(i, j) for i in range(shape[0]) for j in range(shape[1])]
    for index, ij in enumerate(grid):
        pdoc = copy.deepcopy(base_doc)
        vals = tuple(sw.values[i] for sw, i in zip(sweeps, ij))
        for sw, v in zip(sweeps, vals):
            _assign(resolve_path(pdoc, sw.parameter, create=True), v)
        try:
            problem_from_dict(pdoc, source=base_src, folder=base_folder,
                              default_name=bpath.stem)
        except InputError as exc:
            which = ", ".join(f"{sw.parameter} = {v!r}" for sw, v in zip(sweeps, vals))
            s_bad = next((k for k, sw in enumerate(sweeps) if exc.field == sw.canonical), None)
            if s_bad is None:
                head = (exc.field or "").split(".")[0]
                s_bad = next((k for k, sw in enumerate(sweeps)
                              if sw.canonical.split(".")[0] == head), 0)
            raise _error(src, f"{sweeps[s_bad].key}.values[{ij[s_bad]}]",
                         f"point {index} ({which}) is not a valid problem: {exc.message} "
                         f"[{exc.field}]", exc.value) from None
        points.append(StudyPoint(index=index, ij=ij, values=vals, doc=pdoc,
                                 key=_point_key(kind, pdoc)))
    objective = base_doc["objective"]["kind"] if kind == "design" else "max_aep"
    index_of = {p.ij: p.index for p in points}
    order = [index_of[ij] for ij in _snake(shape)]
    return Study(name=name, source=src, description=description, base=base,
                 folder=base_folder, base_doc=base_doc, base_source=base_src,
                 sweeps=tuple(sweeps), points=points,
                 order=order, kind=kind, objective=objective,
                 front_constraint=fcon, front_y=y, front_method=method, front_kind=front_kind,
                 figures=figures)


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and check a study file and every point's problem (format: the module docstring)."""
    p = Path(path)
    doc = read_toml(p, what="study file")
    return study_from_dict(doc, source=os.fspath(path), folder=p.resolve().parent,
                           default_name=p.stem)
