"""The reference pages of the input files, written from their schemas.

``python -m rotoropt.problem.docs`` (re)writes ``docs/reference/problem-file.md``,
``turbine-file.md`` and ``study-file.md`` from :mod:`rotoropt.problem.schema`,
:mod:`rotoropt.formats.turbine_schema` and :mod:`rotoropt.problem.study_schema`;
``--check`` only compares (exit status 1 when a page is out of date). A test compares
the committed pages with :func:`pages`, so a key added without regenerating fails it.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

from pydantic import BaseModel

from rotoropt.files.schema import field_rows, reference_markdown
from rotoropt.formats import turbine_schema as ts
from rotoropt.nlp.records import CONSTRAINT_KINDS
from rotoropt.polars.options import PolarOptions
from rotoropt.problem import schema as ps
from rotoropt.problem import study_schema as ss
from rotoropt.problem.records import (
    BOUND_UNITS,
    CODESIGN_CONSTRAINT_KINDS,
    POINT_KINDS,
    REFERENCE_KINDS,
    UNBOUNDED_KINDS,
    UNCONSTRAINED_KINDS,
)

__all__ = ["PAGES", "main", "models", "pages", "polar_rows"]

HEADER = ("<!-- Generated from the schema by `python -m rotoropt.problem.docs`; "
          "do not edit by hand. -->")

#: Descriptions of PolarOptions fields its docstring does not give.
_POLAR_EXTRA = {
    "design_tsr": "Tip-speed ratio at which the station Reynolds numbers (and preprocessed "
                  "stall delay) are estimated",
    "design_wind": "Wind speed (m/s) at which the station Reynolds numbers are estimated",
}


def polar_rows() -> list[dict[str, str]]:
    """The keys of a ``[polars]`` table: the fields of :class:`~rotoropt.sections.PolarOptions`
    with the meaning its docstring gives."""
    doc = PolarOptions.__doc__ or ""
    meaning: dict[str, str] = {}
    for m in re.finditer(r"^    (\w+)\n((?:        .*\n?)+)", doc, flags=re.M):
        meaning[m.group(1)] = " ".join(line.strip() for line in m.group(2).splitlines())
    rows = []
    for f in dataclasses.fields(PolarOptions):
        default = f.default
        if f.name == "stall_delay":
            kind, default_text = '"none" | "snel" | "du-selig" | "du-selig-eggers"', '`"none"`'
        elif f.name == "stall_angle_deg":
            kind, default_text = "table {airfoil = deg}", "none"
        elif f.name == "stall_search_deg":
            kind, default_text = "[number, number]", f"`{list(default)}`"
        else:
            kind = str(f.type).replace(" | None", " or none")
            default_text = "none" if default is None else (
                f'`"{default}"`' if isinstance(default, str) else
                f"`{str(default).lower() if isinstance(default, bool) else default}`")
        rows.append({"key": f.name, "type": kind, "default": default_text,
                     "meaning": meaning.get(f.name) or _POLAR_EXTRA.get(f.name, "")})
    return rows


def _polar_table() -> str:
    out = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for r in polar_rows():
        out.append("| " + " | ".join(str(r[c]).replace("|", "\\|") for c in (
            "key", "type", "default", "meaning")) + " |")
    return "\n".join(out) + "\n"


def _constraint_kinds() -> str:
    out = ["| kind | bound unit | at a point | takes a bound | bound_fraction_of_reference "
           "| bound_fraction_of_unconstrained | design+schedule |",
           "|---|---|---|---|---|---|---|"]
    yes = {True: "yes", False: ""}
    for k in CONSTRAINT_KINDS:
        out.append(f"| {k} | {BOUND_UNITS.get(k, '-')} | {yes[k in POINT_KINDS]} | "
                   f"{yes[k not in UNBOUNDED_KINDS]} | {yes[k in REFERENCE_KINDS]} | "
                   f"{yes[k in UNCONSTRAINED_KINDS]} | {yes[k in CODESIGN_CONSTRAINT_KINDS]} |")
    return "\n".join(out) + "\n"


def _intro(model: type[BaseModel]) -> str:
    """A model's docstring as Markdown (RST literals become code spans)."""
    text = " ".join((model.__doc__ or "").split())
    return text.replace("``", "`")


def _only(model: type[BaseModel], base: type[BaseModel]) -> type[BaseModel]:
    """A model with the fields ``model`` adds to ``base`` (for the per-kind tables)."""
    fields = {k: (v.annotation, v) for k, v in model.model_fields.items()
              if k not in base.model_fields}
    from pydantic import create_model

    return create_model(model.__name__, __base__=ps.Table, **fields)


_COLUMNS = ("**Columns**: *type* as written in TOML (a number may be written as an integer; "
            "a boolean or a quoted number is refused), *unit* SI unless named, *default* the "
            "value when the key is absent, *allowed* the range checked. An unknown key, a "
            "wrong type, a value out of range or a missing required key is an error naming "
            "the file, the key and the value, before anything is solved.")


def problem_page() -> str:
    return "\n".join([
        HEADER, "", "# Problem file reference", "",
        "A problem file is a TOML file that states one run: `rotoropt run PROBLEM.toml`. "
        "`kind` chooses what is solved: `design` (chord and twist at operating points), "
        "`schedule` (rotor speed and pitch over the wind speeds of the given blade) or "
        "`design+schedule` (both, maximum AEP). The bundled examples are in `problems/`.", "",
        _COLUMNS, "",
        "## Keys of every problem", "",
        reference_markdown([("top level", ps.ProblemFile, ""),
                            ("[model]", ps.ModelTable, _intro(ps.ModelTable))]),
        "### [polars]", "",
        "The keys of a turbine file's `[polars]` table "
        "([turbine-file.md](turbine-file.md#polars)), applied on top of the turbine's own.", "",
        reference_markdown([("[output]", ps.OutputTable, "")]),
        '## kind = "design"', "",
        reference_markdown([
            ("top level", _only(ps.DesignProblemFile, ps.ProblemFile), ""),
            ("[[points]]", ps.PointTable, _intro(ps.PointTable)),
            ("[design]", ps.DesignTable, _intro(ps.DesignTable)),
            ("[objective]", ps.ObjectiveTable, _intro(ps.ObjectiveTable)),
            ("[[constraints]]", ps.ConstraintTable, _intro(ps.ConstraintTable)),
        ]),
        "#### Constraint kinds", "",
        "`bound_fraction_of_reference`: the reference blade's value at the constraint's point "
        "(max_chord / min_chord: its largest / smallest chord). "
        "`bound_fraction_of_unconstrained`: the problem is first solved without such "
        "constraints, then with the cap at the fraction of that optimum's value.", "",
        _constraint_kinds(),
        reference_markdown([("[solver]", ps.SolverTable, _intro(ps.SolverTable))]),
        '## kind = "schedule"', "",
        reference_markdown([
            ("top level", _only(ps.ScheduleProblemFile, ps.ProblemFile), ""),
            ("[control]", ps.ControlTable, _intro(ps.ControlTable)),
            ("[wind]", ps.WindTable, _intro(ps.WindTable)),
            ("[energy]", ps.EnergyTable, _intro(ps.EnergyTable)),
            ("[schedule]", ps.ScheduleTable, _intro(ps.ScheduleTable)),
            ("[surface]", ps.SurfaceTable, _intro(ps.SurfaceTable)),
            ("[solver]", ps.ScheduleSolverTable, _intro(ps.ScheduleSolverTable)),
        ]),
        '## kind = "design+schedule"', "",
        "`[control]`, `[wind]`, `[energy]` and `[surface]` as for a schedule; `[design]` and "
        "`[[constraints]]` as for a design, except that the root twist is held by default "
        "(pitch and twist share a gauge) and the constraints take no `point` (loads hold at "
        "every wind speed; the kinds marked in the table above).", "",
        reference_markdown([
            ("top level", _only(ps.CodesignProblemFile, ps.ProblemFile), ""),
            ("[solver]", ps.CodesignSolverTable, _intro(ps.CodesignSolverTable)),
        ]),
    ]).rstrip() + "\n"


def turbine_page() -> str:
    return "\n".join([
        HEADER, "", "# Turbine file reference", "",
        "rotoropt's own turbine file (`format_version = 1`): a TOML file with what a BEMT "
        "analysis needs. Paths are relative to the TOML file. The bundled turbines are in "
        "`problems/turbines/`; a windIO `.yaml` file is read as well.", "",
        _COLUMNS, "",
        "**Signs**: `precone_deg` and `tilt_deg` follow CCBlade (the NREL 5-MW is "
        "`precone_deg = 2.5`; its ElastoDyn file has `PreCone = -2.5`, `ShftTilt = -5`); "
        "the `openfast_*` keys take the ElastoDyn numbers and negate them.", "",
        reference_markdown([
            ("top level", ts.TurbineFile, ""),
            ("[rotor]", ts.RotorTable, _intro(ts.RotorTable)),
            ("[environment]", ts.EnvironmentTable, _intro(ts.EnvironmentTable)),
            ("[blade]", ts.BladeTable, _intro(ts.BladeTable)),
            ("[[airfoils]]", ts.AirfoilTable, _intro(ts.AirfoilTable)),
        ]),
        "### [polars]", "",
        "How the airfoil tables become the solver's polars (the fields of "
        "`rotoropt.sections.PolarOptions`).", "",
        _polar_table(),
        "### [info]", "",
        "Free-form; copied into `Rotor.info`.",
    ]).rstrip() + "\n"


def study_page() -> str:
    return "\n".join([
        HEADER, "", "# Study file reference", "",
        "A study solves a base problem along a sweep of one or two of its parameters: "
        "`rotoropt study STUDY.toml`. Sweeping the bound of a cap traces the Pareto front "
        "(the epsilon-constraint method).", "",
        _COLUMNS, "",
        "**Parameter paths** lead into the base problem's tables: `n_stations`, "
        "`model.n_sectors`, `points[0].tsr`, `constraints[1].bound`; an element of an array "
        "of tables may be named instead of numbered: `constraints.thrust cap.bound`, "
        "`constraints[\"thrust cap\"].bound` (its `name`, or the default name: the kind with "
        "spaces, `point k`). Setting one of `bound`, `bound_fraction_of_reference`, "
        "`bound_fraction_of_unconstrained` replaces whichever the base gives.", "",
        reference_markdown([
            ("top level", ss.StudyFile, ""),
            ("[[sweep]]", ss.SweepTable, _intro(ss.SweepTable)),
            ("[front]", ss.FrontTable, _intro(ss.FrontTable)),
            ("[output]", ps.OutputTable, ""),
        ]),
    ]).rstrip() + "\n"


#: file name -> page builder
PAGES = {"problem-file.md": problem_page, "turbine-file.md": turbine_page,
         "study-file.md": study_page}


def pages() -> dict[str, str]:
    return {name: build() for name, build in PAGES.items()}


def models() -> Iterator[type[BaseModel]]:
    """Every table model of the three file kinds (for the completeness test)."""
    for module in (ps, ts, ss):
        for obj in vars(module).values():
            if isinstance(obj, type) and issubclass(obj, BaseModel) and \
                    obj.__module__ == module.__name__:
                yield obj


def undocumented() -> list[str]:
    """``Model.key`` of every key without a meaning (or, for a value, without an example),
    plus [polars] keys without a meaning."""
    out = [f"{m.__name__}.{r['key']}" for m in models() for r in field_rows(m)
           if not r["meaning"].strip()
           or (not r["example"] and r["type"] not in ("table", "array of tables"))]
    out += [f"PolarOptions.{r['key']}" for r in polar_rows() if not r["meaning"].strip()]
    return out


def _default_folder() -> Path:
    return Path(__file__).resolve().parents[2] / "docs" / "reference"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rotoropt.problem.docs",
                                 description="Write the input-file reference pages.")
    ap.add_argument("--out", type=Path, default=_default_folder(),
                    help="folder of the pages (default: the checkout's docs/reference)")
    ap.add_argument("--check", action="store_true",
                    help="compare only; exit status 1 when a page is out of date")
    args = ap.parse_args(argv)
    stale = []
    for name, text in pages().items():
        path = args.out / name
        old = path.read_text(encoding="utf-8") if path.is_file() else None
        if old == text:
            continue
        stale.append(name)
        if not args.check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    if args.check and stale:
        print(f"out of date: {', '.join(stale)} (run python -m rotoropt.problem.docs)",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
