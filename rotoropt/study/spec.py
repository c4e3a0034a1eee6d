"""Study files: the records of a checked study and its reader.

A study file (keys: ``docs/reference/study-file.md``, schema
:mod:`rotoropt.problem.study_schema`) names a base problem and one or two parameters to
sweep (:mod:`rotoropt.study.paths`); every study point is the base problem with the
swept value(s) put in, and every point's problem is checked by
:func:`~rotoropt.problem.reader.problem_from_dict` before anything is solved.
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
from rotoropt.files.schema import validate
from rotoropt.files.tomlfile import read_toml
from rotoropt.problem.reader import problem_from_dict
from rotoropt.problem.study_schema import MAX_POINTS, StudyFile, SweepTable
from rotoropt.study.paths import BOUND_KEYS, assign, element_names, flatten, resolve_path
from rotoropt.study.points import POINT_SOLVERS, SCHEDULE_FRONTS
from rotoropt.study.store import point_key

__all__ = [
    "EXECUTORS",
    "MAX_POINTS",
    "SCHEDULE_FRONTS",
    "STUDY_KINDS",
    "VOLATILE_COLUMNS",
    "Study",
    "StudyPoint",
    "Sweep",
    "load_study",
    "study_from_dict",
    "sweep_values",
]

EXECUTORS = ("serial", "process", "dask")
#: Columns of study.csv that differ between runs of the same study (clock, chunk layout).
VOLATILE_COLUMNS = ("solve_time_s", "build_time_s", "iterations", "warm_start_from",
                    "started_from")
#: The problem kinds a study point can be solved for (the point solvers of the driver).
STUDY_KINDS = tuple(POINT_SOLVERS)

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

# --------------------------------------------------------------------------- reading


def _error(source: str, key: str, message: str, value: Any = None) -> InputError:
    return InputError(message, source=source, field=key, value=value)


def _clean_number(v: float) -> float:
    """A value off a computed grid without its last-bit noise (12 significant digits)."""
    return float(f"{v:.12g}")


def sweep_values(src: str, t: SweepTable, pre: str) -> tuple:
    """The values of a checked ``[[sweep]]`` table: ``values``, or start..stop by num or step."""
    given = t.given()
    if "values" not in given and "start" not in given:
        raise _error(src, f"{pre}.values", "missing key: give values = [...] or start, stop "
                                           "and num (or step)")
    if "values" in given:
        extra = [k for k in ("start", "stop", "num", "step") if k in given]
        if extra:
            raise _error(src, f"{pre}.{extra[0]}", "give values or start/stop/num (step), "
                                                   "not both")
        return t.values
    for k in ("start", "stop"):
        if k not in given:
            raise _error(src, f"{pre}.{k}", "missing key")
    start, stop = t.start, t.stop
    if ("num" in given) == ("step" in given):
        raise _error(src, f"{pre}.num", "give exactly one of num and step")
    if "num" in given:
        n = t.num
        if n == 1:
            return (start,)
        return tuple(_clean_number(v) for v in np.linspace(float(start), float(stop), n))
    step = t.step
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
    src = source
    if not isinstance(doc, Mapping):
        raise _error(src, "", "a study must be a table", doc)
    m = validate(StudyFile, doc, source=src)
    name = m.name if m.name is not None else default_name
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        raise _error(src, "name", "a study name may hold letters, digits, '_', '-' and '.' "
                                  "only (it names the results folder)", name)
    description = m.description
    base = m.base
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

    if m.add_constraints is not None:
        add = doc["add_constraints"]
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
    if m.set is not None:
        for path, value in flatten(doc["set"]):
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
            assign(resolve_path(trial, path, create=True), value)
            try:
                problem_from_dict(trial, source=src, folder=base_folder, default_name=bpath.stem)
            except InputError as exc:
                raise _error(src, where, f"with {path} = {value!r}, the base problem is "
                                         f"invalid: {exc.message} [{exc.field}]",
                             exc.value) from None
            assign(target, value)
    kind = base_doc.get("kind", "design")
    if kind not in STUDY_KINDS:
        raise _error(src, "base", f"studies of '{kind}' problems are not supported yet (point "
                                  f"solvers: {', '.join(STUDY_KINDS)})", base)
    if kind == "design" and base_doc.get("objective", {}).get("each_point"):
        raise _error(src, "base", "the base problem has objective.each_point = true (one "
                                  "design per operating point); a study point is one design: "
                                  "sweep points[0].wind or similar instead", base)

    # sweeps
    sweeps: list[Sweep] = []
    for s, t in enumerate(m.sweep):
        pre = f"sweep[{s}]"
        param = t.parameter
        try:
            target = resolve_path(base_doc, param)
        except ValueError as exc:
            raise _error(src, f"{pre}.parameter", f"'{param}' is no parameter of the base "
                                                  f"problem ({bpath.name}): {exc}") from None
        if isinstance(target.table.get(target.key), (dict, list)):
            raise _error(src, f"{pre}.parameter", f"'{param}' is a table, not a value")
        if not target.exists and not (target.array == "constraints"
                                      and target.key in BOUND_KEYS):
            # an optional key the base does not give: its table must accept it
            trial = copy.deepcopy(base_doc)
            assign(resolve_path(trial, param), 0)
            try:
                problem_from_dict(trial, source=src, folder=base_folder)
            except InputError as exc:
                if "unknown key" in exc.message:
                    raise _error(src, f"{pre}.parameter",
                                 f"'{param}' is no parameter of the base problem "
                                 f"({bpath.name}): {exc.message}") from None
        if any(s2.canonical == target.canonical for s2 in sweeps):
            raise _error(src, f"{pre}.parameter", f"'{param}' is swept twice", param)
        values = sweep_values(src, t, pre)
        label = t.label if t.label is not None else param
        cname = None
        if target.array == "constraints" and target.element is not None:
            el = base_doc["constraints"][target.element]
            cname = element_names("constraints", [el], base_doc)[0][0]
        sweeps.append(Sweep(parameter=param, values=values, label=label, key=pre,
                            canonical=target.canonical, constraint=cname))
    shape = tuple(len(s.values) for s in sweeps)
    if math.prod(shape) > MAX_POINTS:
        raise _error(src, "sweep", f"{math.prod(shape)} points (more than {MAX_POINTS})")

    # front
    method, y = m.front.method, m.front.y
    if y == "power" and (len(base_doc.get("points", [])) != 1
                         or base_doc.get("objective", {}).get("kind") not in ("max_cp",
                                                                              "max_power")):
        raise _error(src, "front.y", "y = \"power\" needs one operating point and a max_cp or "
                                     "max_power objective (the shadow price is then in W of that "
                                     "point's power); use y = \"objective\"", y)
    fcon = m.front.constraint
    cons_names = [ns for ns in element_names("constraints", base_doc.get("constraints", []),
                                              base_doc)]
    front_kind = None
    if fcon is not None:
        hits = [i for i, ns in enumerate(cons_names) if fcon in ns]
        sched = {v[0]: v[1] for v in SCHEDULE_FRONTS.values()} if kind != "design" else {}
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
            if kind != "design" and sw.canonical in SCHEDULE_FRONTS:
                fcon, front_kind = SCHEDULE_FRONTS[sw.canonical]
                break
    figures = m.output.figures

    # every point's problem, checked now
    points: list[StudyPoint] = []
    grid = [(i,) for i in range(shape[0])] if len(shape) == 1 else \
        [(i, j) for i in range(shape[0]) for j in range(shape[1])]
    for index, ij in enumerate(grid):
        pdoc = copy.deepcopy(base_doc)
        vals = tuple(sw.values[i] for sw, i in zip(sweeps, ij))
        for sw, v in zip(sweeps, vals):
            assign(resolve_path(pdoc, sw.parameter, create=True), v)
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
                                 key=point_key(kind, pdoc)))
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
