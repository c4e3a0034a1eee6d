"""The rotor and BEMT model of a problem, and the reference blade's analyses.

What every run of a problem file does first (:class:`rotoropt.runs.design.DesignRun`,
:class:`rotoropt.runs.schedule.ScheduleRun`, the study's point solvers): load the
turbine, resolve the polar options, build the
:class:`~rotoropt.analysis.operating.BEMTModel` and raise every input error the design
variables can give, before anything is solved.
"""

from __future__ import annotations

from dataclasses import replace

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.analysis.results import OperatingPointResult
from rotoropt.errors import InputError
from rotoropt.formats.turbine import load_turbine
from rotoropt.nlp.records import GAUGE_MESSAGE, OperatingSpec, has_pitch_twist_gauge
from rotoropt.polars.options import PolarOptions
from rotoropt.problem.records import Problem
from rotoropt.rotor import Rotor
from rotoropt.sections import blade_aspect_ratio

__all__ = ["build_model", "reference_analyses", "reference_speed"]


def reference_speed(sp: OperatingSpec, R: float) -> float:
    """The point's rotor speed (rpm) for the reference analysis (free tsr: the start)."""
    if sp.rpm is not None:
        return float(sp.rpm)
    lam = sp.tsr if sp.tsr is not None else 0.5 * (sp.tsr_bounds[0] + sp.tsr_bounds[1])
    return float(lam) * sp.wind / R / RPM


def build_model(problem: Problem, rotor: Rotor | None = None) -> tuple[Rotor, BEMTModel]:
    """The problem's rotor and BEMT model; every input error of the design before a solve.

    The turbine is loaded (an error names the problem file's ``turbine``; ``rotor``: the
    problem's turbine already loaded, e.g. by a study that hashed its files), the polar
    options resolved (Viterna's aspect ratio pinned to the reference blade's, so that
    a fresh model of the optimised blade extrapolates exactly as the NLP's did), the
    control-point counts and the pitch/twist gauge checked.
    """
    try:
        if rotor is None:
            rotor = load_turbine(problem.turbine_spec, n_stations=problem.n_stations)
    except InputError as exc:
        if exc.source is None:
            raise InputError(exc.message, source=problem.source, field="turbine",
                             value=exc.value) from None
        raise
    base = rotor.polar_options
    polars = problem.polar_options(base if isinstance(base, PolarOptions) else None)
    polars = polars or PolarOptions()
    # Pin Viterna's aspect ratio to the reference blade's, so that the fresh model of
    # the optimised blade extrapolates its polars exactly as the NLP's model did.
    if polars.aspect_ratio is None:
        polars = replace(polars, aspect_ratio=blade_aspect_ratio(rotor))
    options = problem.model.analysis_options(polars)
    model = BEMTModel(rotor, options)
    n_int = int(model.interior.sum())
    d = problem.design
    for key, n in (("chord_points", d.chord_points), ("twist_points", d.twist_points)):
        if 0 < n < 1_000_000 and n > n_int:
            raise InputError(f"{n} control points but the blade has only {n_int} design "
                             "(interior) stations; use at most that many or \"per-station\"",
                             source=problem.source, field=f"design.{key}", value=n)
    if (d.chord_points or d.twist_points) and n_int < 4:
        raise InputError(f"the blade has {n_int} interior stations; a design needs >= 4",
                         source=problem.source, field="turbine", value=problem.turbine)
    if has_pitch_twist_gauge(problem.points, d):
        raise InputError(GAUGE_MESSAGE, source=problem.source, field="design.freeze_root_twist",
                         value=False)
    return rotor, model


def reference_analyses(problem: Problem, model: BEMTModel) -> list[OperatingPointResult]:
    """The reference blade analysed at every operating point (free tsr: its start)."""
    R = model.rotor_radius
    return [model.solve(sp.wind, reference_speed(sp, R), sp.pitch_deg) for sp in problem.points]
