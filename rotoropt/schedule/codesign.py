"""Blade design and operating schedule in one NLP: maximise annual energy.

The chord and twist control points of :mod:`rotoropt.nlp.spec` and, for every wind
speed of the power curve, the rotor speed, the pitch and the inflow angles of
every station are variables of *one* IPOPT problem. The BEMT residuals are
equality constraints at every wind speed; the control specification
(:class:`rotoropt.schedule.optimal.ControlSpec`) becomes bounds (Ω_min ≤ Ω ≤ Ω_max,
tip speed, pitch limits) and constraints (P ≤ P_rated/η and an optional thrust
cap at every wind speed, any blade constraint such as the root flap moment at
every wind speed). The objective is the AEP itself: Σ w_i P_i with w_i = ∂AEP/∂P_i
of the distribution's trapezoid rule (:mod:`rotoropt.schedule.aep`), so its value is energy.

The start is the reference blade on its own optimal schedule
(:class:`rotoropt.schedule.optimal.ScheduleOptimizer`); the feather branch is kept by
θ_{i+1} ≥ θ_i from the reference rated wind speed on, and the rated-power
degeneracy by the same tie-break as the schedule (prefer the highest Ω). Pitch and
twist share a gauge (a constant added to the twist and taken from every pitch
leaves the rotor unchanged); the default design variables hold the root twist.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.analysis.operating import BEMTModel
from rotoropt.errors import InputError
from rotoropt.nlp.records import (
    Constraint,
    DesignResult,
    DesignVariables,
    OperatingSpec,
    SolverSettings,
)
from rotoropt.nlp.spec import SANDProblem
from rotoropt.schedule.aep import Rayleigh, Weibull
from rotoropt.schedule.optimal import (
    TIE_BREAK,
    ControlSpec,
    Schedule,
    ScheduleOptimizer,
    omega_limits,
)


def energy_weights(winds: ArrayLike, distribution: Weibull | Rayleigh,
                   annual_energy: Callable) -> np.ndarray:
    """∂AEP/∂P_i (hours) of ``annual_energy`` (linear in P) at these wind speeds."""
    winds = np.asarray(winds, float)
    w = np.empty(winds.size)
    for i in range(winds.size):
        e = np.zeros(winds.size)
        e[i] = 1.0
        w[i] = annual_energy(winds, e, distribution)
    return w


@dataclass
class CodesignResult:
    design: DesignResult
    reference: Schedule
    winds: np.ndarray
    weights: np.ndarray
    aep_Wh: float
    reference_aep_Wh: float

    @property
    def gain(self) -> float:
        return self.aep_Wh / self.reference_aep_Wh - 1.0


def design_with_schedule(model: BEMTModel, spec: ControlSpec, winds: ArrayLike,
                         distribution: Weibull | Rayleigh, *,
                         variables: DesignVariables | None = None,
                         constraints: list[Constraint] = (),
                         settings: SolverSettings | None = None) -> CodesignResult:
    """Chord/twist and the whole schedule at once, maximising AEP (see module docstring)."""
    from rotoropt.schedule.aep import annual_energy

    winds = np.asarray(winds, float)
    if winds.ndim != 1 or winds.size < 2 or np.any(np.diff(winds) <= 0):
        raise InputError("wind speeds must be an increasing list of at least two", field="winds")
    weights = energy_weights(winds, distribution, annual_energy)
    # the reference blade on the same schedule problem: the schedule optimiser with this
    # problem's solver settings (as a kind = "schedule" problem runs it)
    opt_kw = {} if settings is None else dict(tol=settings.tol, max_iter=settings.max_iter)
    ref = ScheduleOptimizer(model, spec, **opt_kw).run(winds, thrust_cap=spec.thrust_cap)
    if not ref.ok:
        bad = [p.wind for p in ref.points if p.status != "optimal"]
        raise InputError("the reference blade has no optimal schedule at some wind speeds",
                         field="winds", value=bad)
    ref_aep = float(annual_energy(winds, ref.column("power"), distribution))
    R = model.rotor_radius
    om_lo, om_hi, _ = omega_limits(model, spec)
    points = []
    for p, w in zip(ref.points, weights):
        V = p.wind
        lo, hi = om_lo * R / V, om_hi * R / V
        # IPOPT returns the reference schedule up to its bound tolerance (1e-8) outside them
        points.append(OperatingSpec(
            wind=V, tsr=float(np.clip(p.tsr, lo, hi)),
            pitch_deg=float(np.clip(p.pitch_deg, spec.pitch_min_deg, spec.pitch_max_deg)),
            weight=float(w), tsr_bounds=(lo, hi),
            pitch_bounds=(spec.pitch_min_deg, spec.pitch_max_deg)))
    cons = [Constraint("power_max", spec.rated_power / spec.efficiency, name="rated power")]
    if spec.thrust_cap is not None:
        cons.append(Constraint("thrust", spec.thrust_cap, name="thrust cap"))
    rated = ref.rated_wind
    if rated is not None:
        k = int(np.flatnonzero(ref.wind == rated)[0])
        if spec.branch == "feather":
            cons.append(Constraint("pitch_monotonic", point=k, name="feather branch"))
    cons.extend(constraints)
    settings = settings or SolverSettings()
    if settings.tie_break == 0.0:
        settings = SolverSettings(max_iter=settings.max_iter, tol=settings.tol,
                                  print_level=settings.print_level, a_max=settings.a_max,
                                  tie_break=TIE_BREAK)
    # pitch and twist share a gauge (adding to one and subtracting from the other leaves the
    # rotor unchanged): holding the root twist fixes it
    variables = variables or DesignVariables(freeze_root_twist=True)
    prob = SANDProblem(model, points, variables, "max_energy", cons, settings)
    res = prob.solve()
    aep = float(annual_energy(winds, res.power, distribution)) if res.power.size else float("nan")
    return CodesignResult(design=res, reference=ref, winds=winds, weights=weights, aep_Wh=aep,
                          reference_aep_Wh=ref_aep)
