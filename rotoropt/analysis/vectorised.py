"""Operating points over arrays: :func:`solve` broadcasts wind, rotor speed (or TSR) and pitch.

A thin layer over :meth:`BEMTModel.solve_many <rotoropt.analysis.operating.BEMTModel.solve_many>`
(vectorised float Newton, every point verified, failures re-solved by bracketing): the
inputs are broadcast against each other as numpy does, solved as one flat batch and
returned in the broadcast shape, under the same names as a single
:class:`~rotoropt.analysis.results.OperatingPointResult` (and, through :meth:`ArrayResult.columns`,
the same names and units as the files).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.analysis.results import TOTAL_COLUMNS
from rotoropt.errors import InputError

__all__ = ["ArrayResult", "solve"]


@dataclass(frozen=True)
class ArrayResult:
    """Rotor totals of many operating points, each an array of the inputs' broadcast shape.

    SI units (W, N, N m), rotor speed in rpm and pitch in degrees, as in
    :class:`~rotoropt.analysis.results.OperatingPointResult`. ``converged`` is False where a
    station has no BEMT root; ``windmill`` is True where every station is in the
    windmill state.
    """

    wind: np.ndarray
    rotor_speed_rpm: np.ndarray
    pitch_deg: np.ndarray
    tsr: np.ndarray
    power: np.ndarray
    thrust: np.ndarray
    torque: np.ndarray
    cp: np.ndarray
    ct: np.ndarray
    cq: np.ndarray
    root_flap_moment: np.ndarray
    converged: np.ndarray
    windmill: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        return self.power.shape

    @property
    def rpm(self) -> np.ndarray:
        return self.rotor_speed_rpm

    def columns(self) -> dict[str, np.ndarray]:
        """Flattened columns under the files' names (``wind_m_s``, ``power_W``, ``CP``, …)."""
        out = {col: np.asarray(getattr(self, key)).ravel() for key, col in TOTAL_COLUMNS}
        out["converged"] = self.converged.ravel()
        out["windmill_state"] = self.windmill.ravel()
        return out

    def __repr__(self) -> str:
        ok = int(np.count_nonzero(self.converged))
        return (f"ArrayResult(shape={self.shape}, {ok}/{self.converged.size} converged, "
                f"C_P {np.nanmin(self.cp):.4g}…{np.nanmax(self.cp):.4g})")


def solve(model: BEMTModel, wind: ArrayLike, rpm: ArrayLike | None = None,
          pitch_deg: ArrayLike = 0.0, *, tsr: ArrayLike | None = None,
          progress: Callable[[int, int], None] | None = None) -> ArrayResult:
    """Solve every operating point of broadcast arrays of V, Ω (or λ) and θ.

    Parameters
    ----------
    model
        A :class:`~rotoropt.analysis.operating.BEMTModel`.
    wind
        Hub-height wind speed V (m/s).
    rpm
        Rotor speed Ω (rpm); give this or ``tsr``.
    pitch_deg
        Blade pitch θ (deg).
    tsr
        Tip-speed ratio λ = Ω R / V instead of ``rpm`` (R the rotor-plane radius).
    progress
        Optional ``progress(done, total)``.

    Example: a C_P grid over λ × θ at 10 m/s is
    ``solve(model, 10.0, tsr=lam[:, None], pitch_deg=theta[None, :]).cp``; three
    tip-speed ratios of the IEA-15 at 8 m/s:

    >>> import rotoropt as ro
    >>> model = ro.BEMTModel(ro.load_turbine("IEA-15-240-RWT"))
    >>> ro.solve(model, 8.0, tsr=[7.0, 9.0, 11.0], pitch_deg=0.0).cp.round(3)
    array([0.425, 0.465, 0.422])
    """
    if (rpm is None) == (tsr is None):
        raise InputError("give the rotor speed (rpm) or the tip-speed ratio (tsr), not both",
                         field="rpm/tsr")
    try:
        arrays = [np.asarray(x, float) for x in (wind, rpm if tsr is None else tsr, pitch_deg)]
        V, x, th = np.broadcast_arrays(*arrays)
    except (TypeError, ValueError) as exc:
        raise InputError(f"wind, rotor speed and pitch must be numbers of broadcastable "
                         f"shapes ({exc})", field="points") from exc
    shape = V.shape
    V, x, th = (a.ravel() for a in (V, x, th))
    if np.any(~np.isfinite(V) | (V <= 0)):
        raise InputError("wind speed must be > 0 m/s", field="wind",
                         value=float(V[~np.isfinite(V) | (V <= 0)][0]))
    om_rpm = x if tsr is None else x * V / model.rotor_radius / RPM
    out = model.solve_many(V, om_rpm, th, progress=progress)
    vals = {
        "wind": out.wind, "rotor_speed_rpm": out.rpm, "pitch_deg": out.pitch_deg,
        "tsr": out.rpm * RPM * model.rotor_radius / out.wind,
        "power": out.power, "thrust": out.thrust, "torque": out.torque, "cp": out.cp,
        "ct": out.ct, "cq": out.cq, "root_flap_moment": out.root_flap_moment,
        "converged": out.converged, "windmill": out.windmill,
    }
    return ArrayResult(**{f.name: np.asarray(vals[f.name]).reshape(shape)
                          for f in fields(ArrayResult)})
