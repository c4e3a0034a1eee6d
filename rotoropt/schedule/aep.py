"""Wind-speed distributions and annual energy production, integrated as WISDEM does.

WISDEM (``wisdem/rotorse/rotor_power.py``, component ``AEP``) integrates the
power curve against the cumulative distribution of the hub-height wind speed
with the trapezoidal rule, over the power-curve wind speeds, which run from
cut-in to cut-out::

    AEP = lossFactor * 8760 h * sum_i (P_i + P_{i+1}) / 2 * (F(V_{i+1}) - F(V_i))

(``np.trapezoid(P, CDF_V) * lossFactor * 365 * 24``, in kWh there after a
division by 1e3). Below cut-in and above cut-out the turbine produces nothing,
so those wind speeds contribute zero; :func:`annual_energy` returns Wh and
takes WISDEM's ``lossFactor`` as ``availability * (1 - losses)``.

The distributions are those of ``wisdem/commonse/distribution.py``: a Weibull
``F(V) = 1 - exp(-(V/A)^k)`` (``WeibullCDF``), a Weibull given by its mean,
``A = V_mean / Γ(1 + 1/k)`` (``WeibullWithMeanCDF``, what WISDEM's AEP uses), and
the Rayleigh ``F(V) = 1 - exp(-π/4 (V/V_mean)^2)`` (``RayleighCDF``), which is
the Weibull with k = 2. :func:`iec_class` gives the IEC 61400-1 design
distribution: Rayleigh with V_ave = 0.2 V_ref at hub height (10, 8.5, 7.5 m/s
for classes I, II, III; ``wisdem/commonse/turbine_class.py``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.errors import InputError

__all__ = [
    "ENERGY_UNITS",
    "HOURS_PER_YEAR",
    "IEC_REFERENCE_SPEEDS",
    "Rayleigh",
    "Weibull",
    "annual_energy",
    "energy_in",
    "iec_class",
]

#: Hours in a year as WISDEM counts them (365 × 24).
HOURS_PER_YEAR = 8760.0
#: Wh per unit, for :func:`energy_in`.
ENERGY_UNITS = {"Wh": 1.0, "kWh": 1e3, "MWh": 1e6, "GWh": 1e9}
#: Reference wind speed V_ref (m/s) of the IEC 61400-1 wind turbine classes; class IV
#: (30 m/s) is from edition 2, which WISDEM also accepts.
IEC_REFERENCE_SPEEDS = {"I": 50.0, "II": 42.5, "III": 37.5, "IV": 30.0}


def _positive(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number", field=name, value=value) from exc
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"{name} must be a finite number > 0", field=name, value=value)
    return v


def _as_speeds(V):
    try:
        v = np.asarray(V, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError("wind speeds must be numbers", field="wind_speeds") from exc
    return v


def _out(values: np.ndarray):
    return float(values) if values.ndim == 0 else values


@dataclass(frozen=True)
class Weibull:
    """Weibull distribution of the wind speed: F(V) = 1 − exp(−(V/A)^k) for V ≥ 0.

    Parameters
    ----------
    k
        Shape factor (> 0); 2 is the Rayleigh distribution.
    A
        Scale factor (m/s, > 0).
    """

    k: float
    A: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", _positive(self.k, "k"))
        object.__setattr__(self, "A", _positive(self.A, "A"))

    @classmethod
    def from_mean(cls, k: float, mean: float) -> Weibull:
        """The Weibull of shape ``k`` whose mean is ``mean`` (m/s): A = mean / Γ(1 + 1/k)."""
        k = _positive(k, "k")
        mean = _positive(mean, "mean")
        A = mean * math.exp(-math.lgamma(1.0 + 1.0 / k))
        if not (math.isfinite(A) and A > 0):
            raise InputError("no Weibull scale factor for this shape factor and mean",
                             field="k", value=k)
        return Weibull(k, A)

    @property
    def mean(self) -> float:
        """Mean wind speed (m/s): A Γ(1 + 1/k)."""
        return self.A * math.gamma(1.0 + 1.0 / self.k)

    def cdf(self, V: ArrayLike) -> np.ndarray:
        """Probability that the wind speed is below ``V`` (0 for V ≤ 0)."""
        v = _as_speeds(V)
        x = np.maximum(v, 0.0) / self.A
        return _out(-np.expm1(-(x**self.k)))

    def pdf(self, V: ArrayLike) -> np.ndarray:
        """Probability density (per m/s) at ``V``: (k/A)(V/A)^(k−1) exp(−(V/A)^k), 0 for V < 0."""
        v = _as_speeds(V)
        x = np.maximum(v, 0.0) / self.A
        with np.errstate(divide="ignore", invalid="ignore"):
            p = self.k / self.A * x ** (self.k - 1.0) * np.exp(-(x**self.k))
        return _out(np.where(v < 0, 0.0, p))


class Rayleigh(Weibull):
    """Rayleigh distribution of mean ``mean`` (m/s): F(V) = 1 − exp(−π/4 (V/mean)²).

    The Weibull with k = 2 and A = 2 mean / √π.
    """

    def __init__(self, mean: float) -> None:
        mean = _positive(mean, "mean")
        super().__init__(2.0, 2.0 * mean / math.sqrt(math.pi))
        object.__setattr__(self, "_mean", mean)

    def __repr__(self) -> str:
        return f"Rayleigh(mean={self._mean!r})"

    @property
    def mean(self) -> float:
        """Mean wind speed (m/s), as given."""
        return self._mean

    def cdf(self, V: ArrayLike) -> np.ndarray:
        """1 − exp(−π/4 (V/mean)²), WISDEM's ``RayleighCDF_func`` (0 for V ≤ 0)."""
        v = np.maximum(_as_speeds(V), 0.0)
        return _out(-np.expm1(-np.pi / 4.0 * (v / self._mean) ** 2))


_IEC_NAME = re.compile(r"(I{1,3}|IV|S)(A\+|[ABC])?")


def iec_class(name: str, mean: float | None = None) -> Rayleigh:
    """The IEC 61400-1 design wind-speed distribution of a wind turbine class.

    Parameters
    ----------
    name
        ``"I"``, ``"II"``, ``"III"`` (also ``"IV"`` of edition 2) or ``"S"``; a
        turbulence category may follow (``"IIB"``, ``"IA+"``) and is ignored.
    mean
        Annual mean wind speed at hub height (m/s); required for class S, refused
        for the others, whose mean is fixed at 0.2 V_ref (10, 8.5, 7.5, 6 m/s).

    Returns
    -------
    Rayleigh
        The Rayleigh distribution with that mean.
    """
    if not isinstance(name, str):
        raise InputError("IEC class must be text such as 'II'", field="class", value=name)
    m = _IEC_NAME.fullmatch(name.strip().upper())
    if m is None:
        raise InputError("unknown IEC wind turbine class (expected I, II, III, IV or S)",
                         field="class", value=name)
    cls = m.group(1)
    if cls == "S":
        if mean is None:
            raise InputError("class S needs the annual mean wind speed (mean=...)",
                             field="mean")
        return Rayleigh(mean)
    if mean is not None:
        raise InputError(f"class {cls} fixes the mean wind speed at "
                         f"{0.2 * IEC_REFERENCE_SPEEDS[cls]:g} m/s; use class S for another mean",
                         field="mean", value=mean)
    return Rayleigh(0.2 * IEC_REFERENCE_SPEEDS[cls])


def _fraction(value, name: str, *, upper_open: bool) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number", field=name, value=value) from exc
    ok = 0.0 <= v < 1.0 if upper_open else 0.0 <= v <= 1.0
    if not ok:
        rng = "[0, 1)" if upper_open else "[0, 1]"
        raise InputError(f"{name} must lie in {rng}", field=name, value=value)
    return v


def _clip(V: np.ndarray, P: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """The power curve on [lo, hi], linearly interpolated at the ends."""
    inside = (V > lo) & (V < hi)
    Vc = np.concatenate([[lo], V[inside], [hi]])
    Pc = np.concatenate([[np.interp(lo, V, P)], P[inside], [np.interp(hi, V, P)]])
    return Vc, Pc


def annual_energy(
    wind_speeds: ArrayLike,
    power: ArrayLike,
    distribution: Weibull | Rayleigh,
    *,
    availability: float = 1.0,
    losses: float = 0.0,
    cut_in: float | None = None,
    cut_out: float | None = None,
) -> float:
    """Annual energy production (Wh) of a power curve in a wind-speed distribution.

    AEP = availability (1 − losses) × 8760 h × Σ_i ½(P_i + P_{i+1}) (F(V_{i+1}) − F(V_i)),
    WISDEM's ``AEP`` component with ``lossFactor = availability (1 − losses)``.

    Parameters
    ----------
    wind_speeds
        Hub-height wind speeds (m/s) of the power curve, strictly increasing and
        >= 0, at least two. The turbine produces nothing outside
        [``wind_speeds[0]``, ``wind_speeds[-1]``]: give the curve from cut-in to
        cut-out, as WISDEM does.
    power
        Power (W) at those wind speeds, finite.
    distribution
        A wind-speed distribution with a ``cdf(V)`` method (:class:`Weibull`,
        :class:`Rayleigh`, :func:`iec_class`).
    availability
        Fraction of the year the turbine is available, in [0, 1].
    losses
        Fraction of the energy lost (electrical, soiling, wake ...), in [0, 1).
    cut_in, cut_out
        Optional cut-in and cut-out wind speeds within the curve's range: the
        curve is cut there (power interpolated linearly at the cut) and zero
        outside.

    Returns
    -------
    float
        Energy per year in Wh (see :func:`energy_in` for kWh, MWh, GWh).
    """
    V = _as_speeds(wind_speeds)
    try:
        P = np.asarray(power, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError("power must be numbers", field="power") from exc
    if V.ndim != 1 or V.size < 2:
        raise InputError("wind_speeds must be a 1-D sequence of at least two speeds",
                         field="wind_speeds", value=tuple(V.shape))
    if P.shape != V.shape:
        raise InputError(f"power must have one value per wind speed ({V.size})", field="power",
                         value=tuple(P.shape))
    if not np.all(np.isfinite(V)):
        raise InputError("wind speeds must be finite", field="wind_speeds",
                         value=float(V[~np.isfinite(V)][0]))
    if V[0] < 0:
        raise InputError("wind speeds must be >= 0 m/s", field="wind_speeds", value=float(V[0]))
    bad = np.flatnonzero(np.diff(V) <= 0)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"wind speeds must be strictly increasing (entries {i + 1} and {i + 2})",
                         field="wind_speeds", value=(float(V[i]), float(V[i + 1])))
    if not np.all(np.isfinite(P)):
        i = int(np.flatnonzero(~np.isfinite(P))[0])
        raise InputError(f"power must be finite (at {V[i]:g} m/s)", field="power",
                         value=float(P[i]))
    avail = _fraction(availability, "availability", upper_open=False)
    loss = _fraction(losses, "losses", upper_open=True)
    cdf = getattr(distribution, "cdf", None)
    if not callable(cdf):
        raise InputError("distribution must have a cdf(V) method (Weibull, Rayleigh, iec_class)",
                         field="distribution", value=type(distribution).__name__)

    if cut_in is not None or cut_out is not None:
        lo = V[0] if cut_in is None else float(cut_in)
        hi = V[-1] if cut_out is None else float(cut_out)
        if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
            raise InputError("cut-in must be below cut-out", field="cut_in", value=(lo, hi))
        if lo < V[0] or hi > V[-1]:
            raise InputError(f"cut-in and cut-out must lie within the power curve's wind speeds "
                             f"[{V[0]:g}, {V[-1]:g}] m/s", field="cut_in/cut_out",
                             value=(lo, hi))
        V, P = _clip(V, P, lo, hi)

    F = np.asarray(cdf(V), dtype=float)
    if F.shape != V.shape or not np.all(np.isfinite(F)) or np.any(np.diff(F) < 0):
        raise InputError("the distribution's cdf must give finite, non-decreasing values",
                         field="distribution")
    energy = np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(F))
    return float(avail * (1.0 - loss) * HOURS_PER_YEAR * energy)


def energy_in(wh: float, unit: str = "MWh") -> float:
    """Convert an energy in Wh to ``"Wh"``, ``"kWh"``, ``"MWh"`` or ``"GWh"``."""
    try:
        scale = ENERGY_UNITS[unit]
    except KeyError as exc:
        raise InputError(f"unknown energy unit (expected one of {', '.join(ENERGY_UNITS)})",
                         field="unit", value=unit) from exc
    return float(wh) / scale
