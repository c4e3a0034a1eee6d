"""Exact derivatives of the rotor totals: CCBlade's ``evaluate(..., derivatives=True)``.

:func:`evaluate` returns power, thrust, torque, root flap moment and C_P of one
operating point, and their derivatives with respect to the wind speed V, the rotor
speed Ω, the pitch θ and the chord and twist of every station strictly between hub
and tip (the end nodes carry no load, so nothing depends on their chord, and their
twist is not a variable of the model).

The derivatives are those of the converged BEMT solution, not of the residual: the
inflow angles φ(p) are defined implicitly by R(φ, p) = 0 (A.71/A.72 with the
momentum balance), so dF/dp = ∂F/∂p − ∂F/∂φ (∂R/∂φ)⁻¹ ∂R/∂p (implicit-function
theorem). CasADi applies it through the Newton rootfinder of
:attr:`BEMTModel.sensitivity_function <rotoropt.analysis.operating.BEMTModel.sensitivity_function>`;
no finite difference is involved.

Units: SI and radians inside (:class:`Derivatives` ``jacobian_si``); the
:attr:`Derivatives.d` table uses the units engineers write at the edges, degrees for
pitch and twist and rpm for the rotor speed, and says so in its keys' doc.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.errors import InputError, SolverError

__all__ = ["INPUTS", "OUTPUTS", "Derivatives", "evaluate"]

#: Outputs in the order of the Jacobian rows, with their SI units.
OUTPUTS = (("power", "W"), ("thrust", "N"), ("torque", "N m"), ("root_flap_moment", "N m"),
           ("cp", "-"))
#: Inputs of :attr:`Derivatives.d`: name, unit at the edge, factor (edge unit → SI/rad).
INPUTS = (("wind", "m/s", 1.0), ("rpm", "rpm", RPM), ("pitch_deg", "deg", np.pi / 180.0),
          ("chord", "m", 1.0), ("twist_deg", "deg", np.pi / 180.0))
# rows of the model's totals: thrust, torque, power, root flap moment
_MODEL_ROWS = {"thrust": 0, "torque": 1, "power": 2, "root_flap_moment": 3}


@dataclass(frozen=True)
class Derivatives:
    """Totals of one operating point and their exact derivatives.

    ``span`` are the stations (m) the chord and twist derivatives refer to (those
    strictly between hub and tip). ``d[output][input]`` is the derivative in edge
    units: per m/s, per rpm, per degree of pitch, and arrays per m of chord and per
    degree of twist at each station. ``jacobian_si`` is the full matrix in SI and
    radians, rows :data:`OUTPUTS`, columns ``[V, Ω, θ, chord…, twist…]``.
    """

    wind: float
    rpm: float
    pitch_deg: float
    span: np.ndarray
    chord: np.ndarray
    twist_deg: np.ndarray
    power: float
    thrust: float
    torque: float
    root_flap_moment: float
    cp: float
    jacobian_si: np.ndarray = field(repr=False)
    phi_points: np.ndarray = field(repr=False)

    @property
    def d(self) -> dict[str, dict[str, float | np.ndarray]]:
        n = self.span.size
        out = {}
        for i, (name, _) in enumerate(OUTPUTS):
            row = self.jacobian_si[i]
            out[name] = {
                "wind": float(row[0]), "rpm": float(row[1] * RPM),
                "pitch_deg": float(row[2] * np.pi / 180.0),
                "chord": row[3:3 + n].copy(), "twist_deg": row[3 + n:3 + 2 * n] * np.pi / 180.0,
            }
        return out

    def to_dict(self) -> dict:
        """JSON-ready: values and derivatives with units in the names (``dpower_W_dpitch_deg``)."""
        units = dict(OUTPUTS)
        col = {"power": "power_W", "thrust": "thrust_N", "torque": "torque_Nm",
               "root_flap_moment": "root_flap_moment_Nm", "cp": "CP"}
        rec = {"wind_m_s": self.wind, "rotor_speed_rpm": self.rpm, "pitch_deg": self.pitch_deg,
               "span_m": self.span.tolist()}
        for name in units:
            rec[col[name]] = float(getattr(self, name))
        edge = {"wind": "wind_m_s", "rpm": "rpm", "pitch_deg": "pitch_deg", "chord": "chord_m",
                "twist_deg": "twist_deg"}
        for name, ds in self.d.items():
            for inp, v in ds.items():
                key = f"d{col[name]}_d{edge[inp]}"
                rec[key] = v.tolist() if isinstance(v, np.ndarray) else v
        return rec


def _station_values(model: BEMTModel, values, name: str, scale: float) -> np.ndarray:
    n = int(np.count_nonzero(model.interior))
    arr = np.asarray(values, float).ravel()
    if arr.size == model.rotor.blade.n_stations and arr.size != n:
        arr = arr[model.interior]  # all stations given: the end nodes are not variables
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} needs {n} finite values (the stations strictly between hub "
                         f"and tip) or one per blade station", field=name, value=arr.size)
    return arr * scale


def evaluate(model: BEMTModel, wind: float, rpm: float, pitch_deg: float, *,
             chord: ArrayLike | None = None, twist_deg: ArrayLike | None = None,
             warm_start: np.ndarray | None = None) -> Derivatives:
    """Totals and their exact derivatives at one operating point.

    Parameters
    ----------
    model
        A :class:`~rotoropt.analysis.operating.BEMTModel`.
    wind, rpm, pitch_deg
        V (m/s), Ω (rpm), θ (deg).
    chord, twist_deg
        Optional blade geometry (m, deg): one value per station strictly between hub
        and tip, or one per blade station (the end values are then ignored); default
        the model's blade. The polars stay those fitted for the model's blade (as in
        the design NLP).
    warm_start
        φ of a nearby solution (``phi_points`` of a result or of a previous call).

    Raises
    ------
    SolverError
        No verified windmill solution was found (the derivatives of a station without
        a root, or on a spurious root, would mean nothing).

    Example: dP/dV of the IEA-15 at 8 m/s, 6 rpm, 0° (W per m/s) and its C_P:

    >>> import rotoropt as ro
    >>> model = ro.BEMTModel(ro.load_turbine("IEA-15-240-RWT"))
    >>> d = ro.evaluate(model, 8.0, 6.0, 0.0)
    >>> round(d.cp, 3), round(d.d["power"]["wind"] / 1e6, 2)
    (0.462, 2.68)
    """
    b = model.rotor.blade
    interior = model.interior
    c = b.chord[interior] if chord is None else _station_values(model, chord, "chord", 1.0)
    t = (np.radians(b.twist_deg[interior]) if twist_deg is None
         else _station_values(model, twist_deg, "twist_deg", np.pi / 180.0))
    if np.any(c <= 0):
        raise InputError("chord must be > 0", field="chord", value=float(c.min()))
    same_blade = chord is None and twist_deg is None
    if warm_start is None or same_blade:
        # the verified solve (Newton, then bracketing where needed) of the model's blade
        res = model.solve(wind, rpm, pitch_deg, warm_start=warm_start)
        if not (res.converged and res.windmill):
            raise SolverError(f"no windmill-state solution at V = {wind:g} m/s, {rpm:g} rpm, "
                              f"pitch {pitch_deg:g} deg: derivatives are not defined there")
        guess = np.asarray(res.phi_points, float)
    else:
        guess = np.asarray(warm_start, float)
    omega = float(rpm) * RPM
    pitch = np.radians(float(pitch_deg))
    p = model.parameters(float(wind), omega, pitch, c, t)
    phi = np.array(model.rootfinder(guess, p)).ravel()
    _check_root(model, phi, p, wind, rpm, pitch_deg)
    out = model.sensitivity_function.call({"phi0": phi, "p": p})
    totals, jac = out["totals"], out["jacobian"]
    totals = np.array(totals).ravel()
    jac = np.array(jac)
    q_va = 0.5 * model.rho * wind**3 * model.area
    cp = totals[2] / q_va
    # C_P = P / (½ ρ V³ A): the V column picks up −3 C_P / V
    dcp = jac[2] / q_va
    dcp[0] -= 3.0 * cp / wind
    rows = [jac[_MODEL_ROWS[name]] for name, _ in OUTPUTS[:4]] + [dcp]
    return Derivatives(
        wind=float(wind), rpm=float(rpm), pitch_deg=float(pitch_deg),
        span=b.span[interior].copy(), chord=c, twist_deg=np.degrees(t),
        power=float(totals[2]), thrust=float(totals[0]), torque=float(totals[1]),
        root_flap_moment=float(totals[3]), cp=float(cp), jacobian_si=np.vstack(rows),
        phi_points=phi)


def _check_root(model: BEMTModel, phi, p, wind, rpm, pitch_deg) -> None:
    """Newton's φ is a windmill root: finite, in (0, π/2], residual ≈ 0, a < 1."""
    where = f"V = {wind:g} m/s, {rpm:g} rpm, pitch {pitch_deg:g} deg"
    if not np.all(np.isfinite(phi)) or np.any(phi <= 0) or np.any(phi > np.pi / 2):
        raise SolverError(f"Newton left the windmill range of φ at {where}; start closer "
                          "(warm_start) or move the geometry less")
    outs = model.outputs_function.call({"phi": phi, "p": p})
    res, a = np.array(outs["residual"]).ravel(), np.array(outs["a"]).ravel()
    tol = 10 * model.options.residual_tol
    if np.any(np.abs(res) > tol) or np.any(a >= 1.0):
        raise SolverError(f"no converged windmill root at {where} (largest residual "
                          f"{np.max(np.abs(res)):.3g}, largest a {np.max(a):.3g})")
