"""The defaults a problem file left to rotoropt that change its result.

A value the file does not give is filled in by the schema (:mod:`rotoropt.problem.schema`)
or taken from the turbine file. Some of those change the numbers a user compares with
another code -- the induction bound ``a_max`` moved the region-2 pitch of a user's
schedule by 1.5 deg -- so the run summary prints them (:func:`defaults_used`).
"""

from __future__ import annotations

from typing import Any

from rotoropt.problem.records import Problem

__all__ = ["defaults_used"]


def _fmt(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return f"{value:g}" if isinstance(value, float) else str(value)


def defaults_used(problem: Problem, rotor=None) -> list[str]:
    """One line per result-changing key the problem file did not give: its value and where
    the value came from (rotoropt's default or the turbine file).

    The keys: ``[model] preset`` (the closure), ``rho``, ``shear_exponent`` (when shear is
    on), the induction bound ``a_max`` (``[solver]`` of a design, ``[control]`` of a
    schedule), and for schedules the drivetrain ``efficiency`` and ``max_tip_speed``.
    ``rotor`` (the loaded turbine) gives the turbine file's values; without it they are
    named only.
    """
    given = problem.given
    out: list[str] = []

    def line(key: str, value: Any, origin: str, meaning: str) -> None:
        out.append(f"{key} = {_fmt(value)} ({origin}: {meaning})")

    if "model.preset" not in given:
        cl = problem.model.closure()
        line("[model] preset", problem.model.preset, "default",
             f"closure used: precone closure {cl.precone_closure}, {cl.integration} rule, "
             f"drag in induction {'on' if cl.drag_in_induction else 'off'}")
    env = getattr(rotor, "environment", None)
    if "model.rho" not in given:
        line("[model] rho", None if env is None else env.rho, "the turbine file's" if env
             else "the turbine file's, not given in the problem", "air density, kg/m^3")
    if problem.model.shear and "model.shear_exponent" not in given:
        line("[model] shear_exponent", None if env is None else env.shear_exponent,
             "the turbine file's", "power-law wind shear")
    if problem.kind == "design":
        if "solver.a_max" not in given:
            line("[solver] a_max", problem.solver.a_max, "default",
                 "axial induction bound at every station")
        return out
    control = problem.control
    values = control.given() if control is not None else {}
    if "a_max" not in values:
        line("[control] a_max", 0.5, "default", "axial induction bound at every station")
    resolved: dict = {}
    origin: dict = {}
    if control is not None and control.from_turbine and rotor is not None:
        try:
            resolved, origin = control.resolve(getattr(rotor, "info", None), problem.source)
        except Exception:  # noqa: BLE001 - the run reports a bad control section itself
            resolved, origin = {}, {}
    for key, default, meaning in (("efficiency", 1.0, "drivetrain efficiency, "
                                   "P_aero x efficiency <= rated power"),
                                  ("max_tip_speed", None, "tip-speed limit, m/s")):
        if key in values:
            continue
        if origin.get(key) == "turbine file":
            line(f"[control] {key}", resolved[key], "the turbine file's", meaning)
        elif control is not None and control.from_turbine and rotor is None:
            line(f"[control] {key}", None, "the turbine file's or the default", meaning)
        else:
            line(f"[control] {key}", default, "default", meaning)
    return out
