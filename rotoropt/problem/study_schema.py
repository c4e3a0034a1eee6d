"""The schema of a study file: a base problem solved along a sweep of one or two of its
parameters (read by :func:`rotoropt.study.spec.load_study`).

The models check the study file's own keys; what a parameter path leads to and every
point's problem are checked by :mod:`rotoropt.study.spec` against the base problem.
``docs/reference/study-file.md`` is written from these declarations.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from rotoropt.files.schema import Int, Invalid, Str, Table, checked, key
from rotoropt.problem.schema import NAME, OutputTable

__all__ = ["FRONT_METHODS", "MAX_POINTS", "FrontTable", "StudyFile", "SweepTable"]

#: The most points a study may have (a typo such as step = 0.0001 is refused).
MAX_POINTS = 20_000
FRONT_METHODS = ("epsilon-constraint",)


def _finite(value: Any) -> int | float:
    """A TOML int or float (kept as given: an int sweep gives ints), finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise Invalid("must be a finite number")
    return value


def _values(value: Any) -> tuple:
    if not isinstance(value, list) or not value:
        raise Invalid("must be a non-empty array")
    for i, v in enumerate(value):
        if isinstance(v, (dict, list)):
            raise Invalid("must be a number, string or boolean", f"[{i}]", v)
        if isinstance(v, float) and not math.isfinite(v):
            raise Invalid("must be finite", f"[{i}]", v)
    if len(value) > MAX_POINTS:
        raise Invalid(f"more than {MAX_POINTS} values", None, len(value))
    seen: dict = {}
    for i, v in enumerate(value):
        k = (type(v) is bool, v)
        if k in seen:
            raise Invalid(f"repeats values[{seen[k]}]", f"[{i}]", v)
        seen[k] = i
    return tuple(value)


def _method(value: Any) -> str:
    if value not in FRONT_METHODS:
        raise Invalid("only the epsilon-constraint method is available: the sweep over a cap's "
                      "bound traces the front, non-convex parts included (a weighted sum of "
                      "objective and capped quantity would need a penalised objective and "
                      "misses non-convex parts)")
    return value


def _name(value: Any) -> str:
    if not isinstance(value, str) or not NAME.fullmatch(value):
        raise Invalid("a study name may hold letters, digits, '_', '-' and '.' only (it "
                      "names the results folder)")
    return value


def _base(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise Invalid("must be a problem file name")
    return value


def _label(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise Invalid("must be a non-empty string")
    return value


Finite = Annotated[Any, checked(_finite)]
Values = Annotated[Any, checked(_values)]


class SweepTable(Table):
    """``[[sweep]]``: one swept parameter and its values (one or two tables)."""

    parameter: Str = key(..., "Path of the parameter in the base problem: n_stations, "
                         "model.n_sectors, points[0].tsr, constraints[1].bound, "
                         "constraints.thrust cap.bound (an element by its name)",
                         missing="a path into the base problem (e.g. constraints.thrust "
                                 "cap.bound)",
                         example="constraints.thrust cap.bound_fraction_of_unconstrained")
    label: Annotated[Any, checked(_label)] | None = key(
        None, "Table column and axis label", kind="string", default_text="the parameter",
        example="thrust cap / unconstrained thrust")
    values: Values | None = key(None, "The values, in solve order (numbers, strings or "
                                "booleans; no repeats)", kind="array",
                                example=[1.0, 0.95, 0.9])
    start: Finite | None = key(None, "First value (with stop and num or step)", kind="number",
                               example=1.0)
    stop: Finite | None = key(None, "Last value (included; with step: when on the grid)",
                              kind="number", example=0.6)
    num: Int | None = key(None, "Number of values from start to stop", example=21, ge=1,
                          le=MAX_POINTS)
    step: Finite | None = key(None, "Step from start toward stop", kind="number",
                              example=-0.02)


class FrontTable(Table):
    """``[front]``: the trade-off front drawn from the sweep."""

    constraint: Str | None = key(None, "The capped quantity: a constraint name of the base "
                                 "problem (schedule studies: thrust cap, tip speed limit)",
                                 default_text="the constraint the first sweep's parameter "
                                 "belongs to", example="thrust cap")
    y: Literal["objective", "power"] = key("objective", "The vertical axis of front.png",
                                           example="power")
    method: Annotated[Any, checked(_method)] = key("epsilon-constraint", "The only method: "
                                                   "maximise the objective with the cap at "
                                                   "each swept bound", kind="string",
                                                   example="epsilon-constraint")


class StudyFile(Table):
    """A study file."""

    name: Annotated[Any, checked(_name)] | None = key(
        None, "Names results/<name> (letters, digits, _ - .)", kind="string",
        default_text="the file stem", example="iea15_thrust_cap_study")
    description: Str = key("", "Free text", example="thrust cap front")
    base: Annotated[Any, checked(_base)] = key(
        ..., "The base problem file, relative to this file", kind="string",
        missing="the base problem file (relative to the study file)",
        example="iea15_max_cp.toml")
    set: dict[str, Any] | None = key(None, "Changes to the base problem first: parameter paths "
                                     "and values (a TOML dotted key is a path; quote paths "
                                     "with indices or names)", kind="table",
                                     example={"n_stations": 30})
    add_constraints: list[dict[str, Any]] | None = key(
        None, "Constraints appended to the base problem's [[constraints]] (same keys)",
        kind="array of tables", example=[{"kind": "thrust", "name": "thrust cap",
                                          "point": 0, "bound_fraction_of_unconstrained": 1.0}])
    sweep: list[SweepTable] = key(..., "One or two [[sweep]] tables", min_length=1,
                                  max_length=2,
                                  missing="a study sweeps one or two parameters")
    front: FrontTable = key(default_factory=FrontTable, doc="[front] below")
    output: OutputTable = key(default_factory=OutputTable, doc="[output]: figures")
