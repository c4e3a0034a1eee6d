"""Reading a problem file: the schema's checks (:mod:`rotoropt.problem.schema`), then those
that tie tables together, then the records (:mod:`rotoropt.problem.records`).

Every refusal is one :class:`~rotoropt.errors.InputError` naming the problem file, the
key (``constraints[1].bound``) and the value, raised before anything is solved. The keys
are documented in ``docs/reference/problem-file.md`` (generated from the schema by
``python -m rotoropt.problem.docs``).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from rotoropt.analysis import limits
from rotoropt.errors import InputError
from rotoropt.files.schema import validate
from rotoropt.files.tomlfile import read_toml
from rotoropt.nlp.records import CONSTRAINT_KINDS, DesignVariables, OperatingSpec, SolverSettings
from rotoropt.problem.records import (
    BOUND_UNITS,
    CODESIGN_CONSTRAINT_KINDS,
    CODESIGN_REFERENCE_KINDS,
    KINDS,
    POINT_KINDS,
    REFERENCE_KINDS,
    UNBOUNDED_KINDS,
    UNCONSTRAINED_KINDS,
    ConstraintSpec,
    ControlInput,
    EnergySpec,
    ModelSpec,
    Problem,
    SurfaceSpec,
    WindSpec,
)
from rotoropt.problem.schema import (
    NAME,
    ConstraintTable,
    ControlTable,
    DesignTable,
    ProblemFile,
    SurfaceTable,
    WindTable,
    problem_model,
)
from rotoropt.sections import polar_options_from_table

__all__ = ["load_problem", "problem_from_dict"]


def _error(source: str, message: str, key: str, value=None) -> InputError:
    return InputError(message, source=source, field=key, value=value)


def _design(t: DesignTable) -> DesignVariables:
    return DesignVariables(chord_points=t.chord_points, twist_points=t.twist_points,
                           chord_bounds=tuple(t.chord_bounds),
                           twist_bounds_deg=tuple(t.twist_bounds_deg),
                           freeze_root_chord=t.freeze_root_chord,
                           freeze_root_twist=t.freeze_root_twist)


def _check_bound(src: str, kind: str, bound: float, where: str, design: DesignVariables) -> None:
    unit = BOUND_UNITS.get(kind, "-")
    if kind in ("thrust", "root_flap_moment", "ct", "tip_speed", "max_chord", "min_chord",
                "chord_slope", "twist_slope", "solidity_max", "power_max") and not bound > 0:
        raise _error(src, f"a {kind} bound must be > 0 ({unit})", where, bound)
    if kind in ("power_min", "solidity_min") and not bound >= 0:
        raise _error(src, f"a {kind} bound must be >= 0 ({unit})", where, bound)
    if kind == "max_induction" and not 0.0 < bound < 1.0:
        raise _error(src, "a max_induction bound must lie in (0, 1)", where, bound)
    if kind in ("solidity_max", "solidity_min") and bound > 1.0:
        raise _error(src, "a solidity bound must be <= 1", where, bound)
    if kind == "stall_margin" and not -30.0 <= bound <= 30.0:
        raise _error(src, "a stall margin must lie within ±30 deg", where, bound)
    lo, hi = design.chord_bounds
    if kind == "max_chord" and bound <= lo:
        raise _error(src, f"max_chord {bound:g} m is not above the lower chord bound {lo:g} m "
                          "(design.chord_bounds): no blade satisfies both", where, bound)
    if kind == "min_chord" and bound >= hi:
        raise _error(src, f"min_chord {bound:g} m is not below the upper chord bound {hi:g} m "
                          "(design.chord_bounds): no blade satisfies both", where, bound)


_BOUND_KEYS = ("bound", "bound_fraction_of_reference", "bound_fraction_of_unconstrained")


def _constraints(src: str, tables: list[ConstraintTable], n_points: int,
                 design: DesignVariables, each_point: bool) -> list[ConstraintSpec]:
    out: list[ConstraintSpec] = []
    names: dict[str, str] = {}
    for i, t in enumerate(tables):
        pre = f"constraints[{i}]"
        kind, point = t.kind, t.point
        if point is not None:
            if kind not in POINT_KINDS:
                raise _error(src, f"a {kind} constraint is a blade property and applies to no "
                                  "operating point: remove 'point'", f"{pre}.point", point)
            if not 0 <= point < n_points:
                raise _error(src, f"names operating point {point}, but the problem has "
                                  f"{n_points} (points[0]..points[{n_points - 1}])",
                             f"{pre}.point", point)
        given = [k for k in _BOUND_KEYS if getattr(t, k) is not None]
        if kind == "pitch_monotonic" and each_point:
            raise _error(src, "pitch_monotonic links several operating points; with "
                              "objective.each_point every design has one", f"{pre}.kind", kind)
        if kind in UNBOUNDED_KINDS:
            if given:
                raise _error(src, f"{kind} takes no bound", f"{pre}.{given[0]}")
        elif not given:
            raise _error(src, "missing key: give bound, bound_fraction_of_reference or "
                              "bound_fraction_of_unconstrained", f"{pre}.bound")
        elif len(given) > 1:
            raise _error(src, f"give one of bound, bound_fraction_of_reference, "
                              f"bound_fraction_of_unconstrained (got {', '.join(given)})",
                         f"{pre}.{given[1]}")
        bound = fraction = None
        bound_from = "value"
        if given:
            key = given[0]
            where = f"{pre}.{key}"
            value = getattr(t, key)
            if key == "bound":
                _check_bound(src, kind, value, where, design)
                bound = value
            else:
                bound_from = "reference" if key.endswith("reference") else "unconstrained"
                allowed = REFERENCE_KINDS if bound_from == "reference" else UNCONSTRAINED_KINDS
                if kind not in allowed:
                    raise _error(src, f"{key} is available for {', '.join(allowed)}, not "
                                      f"{kind}", where, value)
                if not value > 0:
                    raise _error(src, "the fraction must be > 0", where, value)
                fraction = value
                if kind in POINT_KINDS and point is None and n_points > 1 and not each_point:
                    raise _error(src, f"{key} of a load needs the operating point it is taken "
                                      "at: add 'point'", f"{pre}.point")
        name = t.name
        if name is None:
            name = kind.replace("_", " ")
            if point is not None and n_points > 1:
                name += f" (point {point})"
        if not name.strip():
            raise _error(src, "must not be empty", f"{pre}.name", name)
        if name in names:
            raise _error(src, f"two constraints are named '{name}' ({names[name]} and {pre}); "
                              "give each a distinct name", f"{pre}.name", name)
        names[name] = pre
        out.append(ConstraintSpec(kind=kind, name=name, bound=bound, bound_from=bound_from,
                                  fraction=fraction, point=point, key=pre))
    return out


def _codesign_constraints(src: str, tables: list[ConstraintTable],
                          design: DesignVariables) -> list[ConstraintSpec]:
    """[[constraints]] of a design+schedule problem: blade properties and loads at every
    wind speed."""
    for i, t in enumerate(tables):
        pre = f"constraints[{i}]"
        if t.point is not None:
            raise _error(src, "a design+schedule problem has no operating points: its load "
                              "constraints hold at every wind speed; remove 'point'",
                         f"{pre}.point", t.point)
        if t.kind in CONSTRAINT_KINDS and t.kind not in CODESIGN_CONSTRAINT_KINDS:
            hint = {"thrust": "use [control] thrust_cap or peak_shaving",
                    "tip_speed": "use [control] max_tip_speed",
                    "power_max": "the rated power is [control] rated_power",
                    "pitch_monotonic": "the regulation branch is [control] branch"}.get(
                        t.kind, "the schedule sets it")
            raise _error(src, f"not a constraint of a design+schedule problem ({hint}); known: "
                              f"{', '.join(CODESIGN_CONSTRAINT_KINDS)}", f"{pre}.kind", t.kind)
        if t.bound_fraction_of_unconstrained is not None:
            raise _error(src, "bound_fraction_of_unconstrained is for design problems",
                         f"{pre}.bound_fraction_of_unconstrained")
        if t.bound_fraction_of_reference is not None and \
                t.kind not in CODESIGN_REFERENCE_KINDS:
            raise _error(src, f"bound_fraction_of_reference is available for "
                              f"{', '.join(CODESIGN_REFERENCE_KINDS)}, not {t.kind}",
                         f"{pre}.bound_fraction_of_reference")
    return _constraints(src, tables, 1, design, False)


def _compile_switch(compile_: bool) -> None:
    """``[solver] compile = false``: CasADi's VM instead of compiled functions, for this process.

    A problem is run one per process (the CLI), so the switch is process-wide
    (:func:`rotoropt.compiled.set_enabled`).
    """
    if not compile_:
        from rotoropt import compiled

        compiled.set_enabled(False)


def _resolve_turbine(src: str, spec: str, folder: Path) -> str | None:
    """A path for a file spec (relative to the problem file); None for a bundled name."""
    looks_like_file = (Path(spec).suffix.lower() in (".yaml", ".yml", ".toml")
                       or "/" in spec or os.sep in spec)
    if looks_like_file:
        p = Path(spec)
        if not p.is_absolute():
            p = folder / p
        if not p.is_file():
            raise _error(src, "turbine file not found (a path is relative to the problem file)",
                         "turbine", spec)
        return os.fspath(p)
    try:
        _check_turbine_name(spec)
    except InputError as exc:
        raise _error(src, exc.message, "turbine", spec) from None
    return None


@functools.lru_cache(maxsize=64)
def _check_turbine_name(spec: str) -> None:
    """Refuse an unknown turbine name (a known one is remembered for the process: a
    study reads the same name once per point, and looking for the windIO package costs
    about a millisecond; the files themselves are read, and hashed, when loaded)."""
    from rotoropt.formats.turbine import resolve_turbine

    resolve_turbine(spec)


def _control(src: str, t: ControlTable) -> ControlInput:
    ctl = ControlInput(from_turbine=t.from_turbine, values=tuple(t.values().items()))
    if not t.from_turbine:
        ctl.spec(None, src)  # every combination with the defaults, checked now
    return ctl


def _wind(src: str, t: WindTable, control: ControlInput) -> WindSpec:
    w = WindSpec(speeds=t.speeds) if t.speeds is not None else \
        WindSpec(start=t.start, stop=t.stop, step=t.step)
    if not control.from_turbine:
        spec = control.spec(None, src)
        w.grid(spec.cut_in, spec.cut_out, src)
    return w


def _surface(src: str, t: SurfaceTable) -> SurfaceSpec:
    d = SurfaceSpec()
    grids = {}
    for list_key, range_key, default in (("tsr", "tsr_range", d.tsr),
                                         ("pitch_deg", "pitch_range", d.pitch_deg)):
        lst, rng = getattr(t, list_key), getattr(t, range_key)
        if lst is not None and rng is not None:
            raise _error(src, f"give {list_key} or {range_key}, not both", f"surface.{range_key}")
        if lst is not None:
            g, key = lst, list_key
        elif rng is not None:
            g, key = rng, range_key
        else:
            g, key = default, list_key
        where = f"surface.{key}"
        if list_key == "tsr" and g[0] <= 0:
            raise _error(src, "tip-speed ratios must be > 0", where, g[0])
        if list_key == "tsr" and g[-1] > limits.MAX_TSR:
            raise _error(src, f"must be at most {limits.MAX_TSR:g} (rotoropt.analysis.limits)",
                         where, g[-1])
        if list_key == "pitch_deg" and (g[0] < -90 or g[-1] > 90):
            raise _error(src, "pitch must lie within ±90 deg", where, [g[0], g[-1]])
        # the ROSCO file keeps four significant digits of each grid value
        written = [float(f"{v:0.4}") for v in g]
        if np.any(np.diff(written) <= 0):
            raise _error(src, "values that agree to four significant digits (the ROSCO file "
                              "keeps four)", where, list(g))
        grids[list_key] = tuple(g)
    return SurfaceSpec(enabled=t.enabled, wind=t.wind, tsr=grids["tsr"],
                       pitch_deg=grids["pitch_deg"])


def _energy(src: str, t) -> EnergySpec:
    kind = t.kind()
    e = EnergySpec(distribution=kind, k=t.k, A=t.A, mean=t.mean, iec_class=t.iec_class,
                   availability=t.availability, losses=t.losses)
    if kind != "turbine":
        try:
            e.build()
        except InputError as exc:
            raise _error(src, exc.message, f"energy.{exc.field or 'distribution'}",
                         exc.value) from None
    return e


def _kind(src: str, doc: Mapping) -> str:
    kind = doc.get("kind", "design")
    if not isinstance(kind, str):
        raise _error(src, "must be a string", "kind", kind)
    if kind not in KINDS:
        raise _error(src, f"must be one of {', '.join(KINDS)}", "kind", kind)
    known = problem_model(kind).model_fields
    for key in doc:
        if key not in known:
            others = [k for k in KINDS if key in problem_model(k).model_fields]
            if others:
                raise _error(src, f"[{key}] is not part of a kind = \"{kind}\" problem (it "
                                  f"belongs to kind = {' or '.join(repr(k) for k in others)})",
                             key)
    solver = doc.get("solver")
    if kind != "design" and isinstance(solver, Mapping):
        for key in solver:
            if key in ("a_max", "tie_break"):
                why = ("a_max is a control limit here: [control] a_max" if key == "a_max" else
                       "the schedule's tie-break is fixed (rotoropt.schedule.optimal.TIE_BREAK)")
                raise _error(src, f"not a [solver] key of a {kind} problem: {why}",
                             f"solver.{key}")
    return kind


def _common(src: str, m: ProblemFile, default_name: str):
    if m.polars:
        polar_options_from_table(m.polars, source=src, prefix="polars")
    return m.name if m.name is not None else default_name


def problem_from_dict(doc: Mapping, *, source: str = "<problem>", folder: str | os.PathLike = ".",
                      default_name: str = "problem") -> Problem:
    """Check a parsed problem table (as :func:`load_problem` does for a file)."""
    src = source
    if not isinstance(doc, Mapping):
        raise _error(src, "a problem must be a table", "", doc)
    kind = _kind(src, doc)
    m = validate(problem_model(kind), doc, source=src)
    name = _common(src, m, default_name)
    if not NAME.fullmatch(name):
        raise _error(src, "a problem name may hold letters, digits, '_', '-' and '.' only (it "
                          "names the results folder)", "name", name)
    _compile_switch(m.solver.compile)
    if kind != "design":
        return _schedule_problem(src, m, kind, folder, name)
    points, point_names = [], []
    for i, t in enumerate(m.points):
        point_names.append(t.name if t.name is not None else f"point {i}")
        points.append(OperatingSpec(wind=t.wind, tsr=t.tsr, rpm=t.rpm, pitch_deg=t.pitch_deg,
                                    tsr_bounds=t.tsr_bounds, pitch_bounds=t.pitch_bounds,
                                    weight=t.weight))
    design = _design(m.design)
    objective, each_point = m.objective.kind, m.objective.each_point
    if not each_point and sum(p.weight for p in points) <= 0:
        raise _error(src, "the operating-point weights sum to zero", "points[0].weight", 0.0)
    constraints = _constraints(src, m.constraints, len(points), design, each_point)
    if objective in ("min_thrust", "min_root_flap_moment"):
        designs = [[k] for k in range(len(points))] if each_point else [list(range(len(points)))]
        for pts in designs:
            has = any(c.kind == "power_min" and (c.point is None or c.point in pts)
                      for c in constraints)
            if not has:
                where = "" if len(designs) == 1 else f" (operating point {pts[0]})"
                raise _error(src, f"{objective} needs a power_min constraint{where}: without a "
                                  "required power the least thrust is no power at all",
                             "objective.kind", objective)
    s = m.solver
    turbine_path = _resolve_turbine(src, m.turbine, Path(folder))
    return Problem(
        name=name, source=src, turbine=m.turbine, points=tuple(points), objective=objective,
        design=design, constraints=tuple(constraints),
        solver=SolverSettings(max_iter=s.max_iter, tol=s.tol, print_level=s.print_level,
                              a_max=s.a_max, tie_break=s.tie_break),
        model=_model_spec(m), polars=tuple(m.polars.items()), each_point=each_point,
        figures=m.output.figures, description=m.description, n_stations=m.n_stations,
        turbine_path=turbine_path, point_names=tuple(point_names),
        given=_given_paths(m),
    )


def _model_spec(m: ProblemFile) -> ModelSpec:
    return ModelSpec(**m.model.model_dump())


def _given_paths(m: ProblemFile) -> frozenset[str]:
    """Every ``table.key`` (and top-level key) the file gave, for the defaults report."""
    out = set(m.model_fields_set)
    for name in m.model_fields_set:
        sub = getattr(m, name)
        if hasattr(sub, "model_fields_set"):
            out.update(f"{name}.{k}" for k in sub.model_fields_set)
    return frozenset(out)


def _schedule_problem(src: str, m, kind: str, folder, name: str) -> Problem:
    """The checked schedule or design+schedule problem."""
    control = _control(src, m.control)
    wind = _wind(src, m.wind, control)
    energy = _energy(src, m.energy)
    surface = _surface(src, m.surface)
    s = m.solver
    solver = SolverSettings(max_iter=s.max_iter, tol=s.tol,
                            print_level=getattr(s, "print_level", 0))
    given = control.given()
    constraints: list[ConstraintSpec] = []
    if kind == "schedule":
        mode = m.schedule.mode
        design = DesignVariables(chord_points=0, twist_points=0)
    else:
        mode = "joint"
        design = _design(m.design)
        if "freeze_root_twist" not in m.design.model_fields_set:
            design = replace(design, freeze_root_twist=True)
        elif not design.freeze_root_twist and design.twist_points:
            raise _error(src, "pitch and twist share a gauge (a constant added to the twist "
                              "and taken from every pitch leaves the rotor unchanged): with "
                              "the twist free the root twist must be held",
                         "design.freeze_root_twist", False)
        if not (design.chord_points or design.twist_points):
            raise _error(src, "a design+schedule problem needs chord or twist control points "
                              "(for the schedule alone: kind = \"schedule\", mode = \"joint\")",
                         "design.chord_points", 0)
        constraints = _codesign_constraints(src, m.constraints, design)
    if mode == "joint" and given.get("branch") == "stall":
        raise _error(src, "the joint NLP keeps the feather branch only "
                          "(rotoropt.schedule.codesign); use [schedule] mode = \"continuation\" "
                          "for the stall branch", "control.branch", "stall")
    turbine_path = _resolve_turbine(src, m.turbine, Path(folder))
    return Problem(
        name=name, source=src, turbine=m.turbine, points=(), objective="max_energy",
        design=design, constraints=tuple(constraints), solver=solver, model=_model_spec(m),
        polars=tuple(m.polars.items()), figures=m.output.figures, description=m.description,
        n_stations=m.n_stations, turbine_path=turbine_path, kind=kind, control=control,
        wind=wind, energy=energy, schedule_mode=mode, surface=surface, given=_given_paths(m),
    )


def load_problem(path: str | os.PathLike[str]) -> Problem:
    """Read and check a problem file (keys: ``docs/reference/problem-file.md``).

    Raises
    ------
    InputError
        Naming the file and the key, for an unreadable file, invalid TOML, an
        unknown key, a wrong type or unit, or an impossible combination.
    """
    p = Path(path)
    src = os.fspath(path)
    doc = read_toml(p, src, what="problem file")
    return problem_from_dict(doc, source=src, folder=p.resolve().parent, default_name=p.stem)
