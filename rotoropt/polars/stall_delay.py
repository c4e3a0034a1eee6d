"""Rotational augmentation (3-D stall delay) of 2-D polars, per blade station.

Inboard sections of a rotating blade keep their lift well past the 2-D stall
angle (centrifugal pumping and Coriolis forces thin the separated layer). Two
engineering models are offered as small immutable objects, each with an
``apply(polar, station)`` method (or ``apply(polar, r_over_R=..., chord_over_r=...,
tsr=...)``), plus function forms:

* :class:`Snel` — ΔC_L = 3 (c/r)² (C_L,pot − C_L,2D), lift only.
* :class:`DuSelig` — Du & Selig (1998) lift and drag factors f_L, f_D that depend
  on c/r, r/R and the tip-speed ratio, as in AirfoilPrep / CCBlade's
  ``correction3D``.
* :class:`DuSeligEggers` — Du–Selig's lift with Eggers et al. (2003)'s drag,
  ΔC_D = ΔC_L (sin α − 0.12 cos α)/(cos α + 0.12 sin α) (CCBlade.jl's
  ``DuSeligEggers``).
* :class:`NoStallDelay` — the explicit "no correction" choice.

Two ways to use them:

* **At the operating point** (the default of :mod:`rotoropt.sections`): each
  model splits into a factor f(c/r, λ_r, r/R) and increments ΔC_L(α), ΔC_D(α)
  per unit factor, C_L = C_L,2D(α) + f_L ΔC_L(α), C_D = C_D,2D(α) + f_D ΔC_D(α).
  The increments are fitted once per station (:meth:`increment_table`); the
  factor (:meth:`factors`) is evaluated inside the BEMT residual with the local
  speed ratio λ_r = V_y/V_x of the point being solved and the station's chord,
  on floats and CasADi symbols alike — so analysis, schedules (Ω changes λ_r)
  and design (the chord changes c/r) all see it, with exact derivatives.
  Du & Selig's Λ = ΩR/√(V² + (ΩR)²) is then the local one: with λ = λ_r R/r,
  the exponent d R/(Λ r) = d √(1 + λ²)/λ_r.
* **Preprocessed** (:meth:`apply`, AirfoilPrep's and CCBlade's ``correction3D``):
  the table is corrected once at a fixed tip-speed ratio.

Common rules (documented once here; each class repeats its own formulas):

* **Potential lift.** C_L,pot = m (α − α_0). By default m and α_0 come from a
  least-squares line through the table rows with −5° ≤ α ≤ 5° (the attached
  region; CCBlade's choice). ``lift_slope=2π`` (per radian) uses the thin-aerofoil
  slope instead, with α_0 from the same rows.
* **Where it applies.** Only for α ≥ α_0 (stall delay is a suction-side effect
  of the positive-lift side); rows below α_0 are unchanged. The weight is 1 from
  α_0 up to ``alpha_full_deg`` (30°) and falls with a cubic smoothstep to 0 at
  ``alpha_zero_deg`` (50°); rows beyond are unchanged. (CCBlade instead scales the
  lift increment by ((90° − α)/(90° − 30°))² above 30° on both sides of 0° and does
  not fade the drag; that factor grows again past 90°.)
* **Drag.** Any drag increment is clipped at ΔC_D ≥ 0: the rotation is not
  allowed to lower the 2-D drag.
* **No lift line.** A table whose fitted attached slope is below
  ``MIN_LIFT_SLOPE`` (1 per radian: a cylinder, a root transition) is returned
  unchanged with a note rather than "corrected" toward a meaningless line.

The output table has the same angles as the input, so increments can be read
row by row. The correction is meant for the attached and moderately stalled
range; apply it before a post-stall extrapolation, or to a full-range table
(the fade leaves the deep-stall region alone either way).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.errors import InputError
from rotoropt.polars.poststall import smoothstep
from rotoropt.polars.table import Polar
from rotoropt.symbolic import Expr

#: Angle-of-attack window (deg) of the linear fit for C_L,pot (CCBlade's default).
LINEAR_FIT_DEG = (-5.0, 5.0)
#: Below this fitted slope (per radian; real aerofoils have 5–7) a section is taken
#: to have no attached lift line (a cylinder or a root transition) and is left alone.
MIN_LIFT_SLOPE = 1.0


@dataclass(frozen=True)
class RotatingStation:
    """Where on the rotor a polar is used, for the stall-delay models.

    Parameters
    ----------
    r_over_R
        Local radius over tip radius, in (0, 1].
    chord_over_r
        Local chord over local radius, > 0.
    tsr
        Design tip-speed ratio λ = ΩR/V (Du–Selig only).
    lam
        Du–Selig's Λ = ΩR / sqrt(V² + (ΩR)²) = λ / sqrt(1 + λ²), given directly
        instead of ``tsr`` (Du–Selig only; in (0, 1]).
    """

    r_over_R: float
    chord_over_r: float
    tsr: float | None = None
    lam: float | None = None

    def __post_init__(self) -> None:
        r = float(self.r_over_R)
        if not (np.isfinite(r) and 0.0 < r <= 1.0 + 1e-12):
            raise InputError("r/R must lie in (0, 1]", field="r_over_R", value=self.r_over_R)
        c = float(self.chord_over_r)
        if not (np.isfinite(c) and c > 0.0):
            raise InputError("c/r must be positive", field="chord_over_r", value=self.chord_over_r)
        if self.tsr is not None and self.lam is not None:
            raise InputError("give the tip-speed ratio or Lambda, not both", field="lam",
                             value=(self.tsr, self.lam))
        if self.tsr is not None and not (np.isfinite(self.tsr) and self.tsr > 0.0):
            raise InputError("the tip-speed ratio must be positive", field="tsr", value=self.tsr)
        if self.lam is not None and not (np.isfinite(self.lam) and 0.0 < self.lam <= 1.0):
            raise InputError("Lambda must lie in (0, 1]", field="lam", value=self.lam)
        object.__setattr__(self, "r_over_R", r)
        object.__setattr__(self, "chord_over_r", c)

    @property
    def Lambda(self) -> float:
        """Λ = ΩR / sqrt(V² + (ΩR)²) (needs ``tsr`` or ``lam``)."""
        if self.lam is not None:
            return float(self.lam)
        if self.tsr is None:
            raise InputError("Du-Selig needs the tip-speed ratio (tsr) or Lambda (lam)",
                             field="tsr")
        return float(self.tsr / np.sqrt(1.0 + self.tsr**2))


def _station(
    station: RotatingStation | None,
    r_over_R: float | None,
    chord_over_r: float | None,
    tsr: float | None,
    lam: float | None,
) -> RotatingStation:
    """The station, given as an object or as keywords (not both)."""
    if station is not None:
        if any(v is not None for v in (r_over_R, chord_over_r, tsr, lam)):
            raise InputError("give a RotatingStation or its fields as keywords, not both",
                             field="station")
        return station
    if r_over_R is None or chord_over_r is None:
        raise InputError("the stall-delay models need r_over_R and chord_over_r",
                         field="station")
    return RotatingStation(r_over_R, chord_over_r, tsr=tsr, lam=lam)


def _fit_points(polar: Polar, fit_deg: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(α in rad, C_L) for the attached-lift fit.

    The table rows inside the window; if fewer than two rows lie there (a coarse
    table), the table is sampled linearly at the window's ends instead.
    """
    a = polar.alpha_deg
    lo, hi = float(fit_deg[0]), float(fit_deg[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise InputError("the fit window must be (low, high) in deg", source=polar.source,
                         field="fit_deg", value=fit_deg)
    sel = (a >= lo - 1e-9) & (a <= hi + 1e-9)
    if np.count_nonzero(sel) >= 2:
        return np.radians(a[sel]), polar.cl[sel]
    if a[0] > lo or a[-1] < hi:
        raise InputError(
            f"the table must cover {lo:g}..{hi:g} deg to fit the attached lift line",
            source=polar.source, field="alpha", value=(float(a[0]), float(a[-1])),
        )
    x = np.unique(np.concatenate(([lo, hi], a[sel])))
    return np.radians(x), np.interp(x, a, polar.cl)


def potential_lift_line(
    polar: Polar,
    *,
    fit_deg: tuple[float, float] = LINEAR_FIT_DEG,
    lift_slope: float | None = None,
) -> tuple[float, float]:
    """Slope m (per radian) and zero-lift angle α_0 (rad) of C_L,pot = m (α − α_0).

    Least squares through the rows with ``fit_deg[0] ≤ α ≤ fit_deg[1]`` (CCBlade's
    rule; a table with fewer than two rows there is sampled at the window's ends).
    With ``lift_slope`` given, only α_0 is fitted (α_0 = mean(α) − mean(C_L)/m).

    Raises
    ------
    InputError
        The table does not cover the window, or the slope is not positive.
    """
    x, y = _fit_points(polar, fit_deg)
    if lift_slope is None:
        m, c0 = np.polyfit(x, y, 1)
        m = float(m)
        if not m > 0.0:
            raise InputError("the attached lift slope is not positive", source=polar.source,
                             field="cl", value=m)
        return m, float(-c0 / m)
    m = float(lift_slope)
    if not (np.isfinite(m) and m > 0.0):
        raise InputError("lift_slope must be positive (per radian)", field="lift_slope",
                         value=lift_slope)
    return m, float(np.mean(x) - np.mean(y) / m)


def _lift_line_or_none(polar: Polar, fit_deg: tuple[float, float], lift_slope: float | None):
    """(m, α_0), or None for a section without an attached lift line (a cylinder)."""
    x, y = _fit_points(polar, fit_deg)
    if float(np.polyfit(x, y, 1)[0]) < MIN_LIFT_SLOPE:
        return None
    return potential_lift_line(polar, fit_deg=fit_deg, lift_slope=lift_slope)


def stall_delay_weight(
    alpha_rad: ArrayLike,
    alpha0_rad: float,
    *,
    alpha_full_deg: float = 30.0,
    alpha_zero_deg: float = 50.0,
) -> np.ndarray:
    """Weight of the correction: 0 below α_0, 1 up to α_full, smoothstep to 0 at α_zero."""
    a = np.asarray(alpha_rad, dtype=float)
    full, zero = np.radians(alpha_full_deg), np.radians(alpha_zero_deg)
    w = 1.0 - smoothstep((a - full) / (zero - full))
    return np.where(a >= alpha0_rad, w, 0.0)


def _check_fade(alpha_full_deg: float, alpha_zero_deg: float, alpha0_rad: float,
                source: str) -> None:
    if not (np.isfinite(alpha_full_deg) and np.isfinite(alpha_zero_deg)
            and alpha_full_deg < alpha_zero_deg <= 90.0):
        raise InputError("need alpha_full_deg < alpha_zero_deg <= 90", source=source,
                         field="alpha_zero_deg", value=(alpha_full_deg, alpha_zero_deg))
    if np.degrees(alpha0_rad) >= alpha_full_deg:
        raise InputError("the zero-lift angle lies above alpha_full_deg", source=source,
                         field="alpha_full_deg", value=float(np.degrees(alpha0_rad)))


def _unchanged(polar: Polar, model: str) -> Polar:
    return polar.with_table(polar.alpha_deg, polar.cl, polar.cd, polar.cm,
                            note=f"no attached lift line; {model} stall delay not applied")


@dataclass(frozen=True)
class NoStallDelay:
    """The explicit choice of 2-D data as they are."""

    def apply(self, polar: Polar, station: RotatingStation | None = None, **_: float) -> Polar:
        return polar


class _FadedStallDelay:
    """What Snel and Du-Selig share: the station, the attached lift line (or the polar
    unchanged), the fade's check and weight; a subclass has ``fit_deg``, ``lift_slope``,
    ``alpha_full_deg``, ``alpha_zero_deg``, ``_model`` and ``_corrected``."""

    _model = ""

    def apply(
        self,
        polar: Polar,
        station: RotatingStation | None = None,
        *,
        r_over_R: float | None = None,
        chord_over_r: float | None = None,
        tsr: float | None = None,
        lam: float | None = None,
    ) -> Polar:
        """The corrected polar at ``station`` (an object, or its fields as keywords).

        A section without an attached lift line (fitted slope below
        ``MIN_LIFT_SLOPE``, e.g. a cylinder) is returned unchanged with a note.
        """
        station = _station(station, r_over_R, chord_over_r, tsr, lam)
        line = _lift_line_or_none(polar, self.fit_deg, self.lift_slope)
        if line is None:
            return _unchanged(polar, self._model)
        m, a0 = line
        _check_fade(self.alpha_full_deg, self.alpha_zero_deg, a0, polar.source)
        return self._corrected(polar, station, m, a0)

    def _corrected(self, polar: Polar, station: RotatingStation, m: float, a0: float) -> Polar:
        raise NotImplementedError

    def increment_table(self, polar: Polar, *, line_from: Polar | None = None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Increments per unit factor on the rows of ``polar``: (α deg, ΔC_L, ΔC_D).

        ``polar`` is typically the full-range (extrapolated) 2-D table; the attached
        lift line comes from ``line_from`` (the table as given; default ``polar``).
        ``None`` for a section without an attached lift line (a cylinder).
        """
        line = _lift_line_or_none(line_from or polar, self.fit_deg, self.lift_slope)
        if line is None:
            return None
        m, a0 = line
        _check_fade(self.alpha_full_deg, self.alpha_zero_deg, a0, polar.source)
        a = polar.alpha_rad
        w = self._weight(a, a0) * (a <= np.radians(self.alpha_zero_deg))
        dcl, dcd = self._increments(polar, a, w, m, a0, line_from or polar)
        return polar.alpha_deg.copy(), dcl, dcd

    def _increments(self, polar, a, w, m, a0, base):
        raise NotImplementedError

    def _weight(self, a: np.ndarray, a0: float) -> np.ndarray:
        return stall_delay_weight(a, a0, alpha_full_deg=self.alpha_full_deg,
                                  alpha_zero_deg=self.alpha_zero_deg)


@dataclass(frozen=True)
class Snel(_FadedStallDelay):
    """Snel's stall-delay model (lift only).

    ::

        ΔC_L = w(α) · 3 (c/r)² (C_L,pot − C_L,2D),   ΔC_D = 0

    with C_L,pot = m (α − α_0) (module docstring) and the fade weight w.

    Parameters
    ----------
    coefficient
        The factor 3 of Snel's law.
    fit_deg
        Window (deg) of the attached-lift fit.
    lift_slope
        Fixed slope per radian (e.g. 2π), or ``None`` to fit it.
    alpha_full_deg, alpha_zero_deg
        Full correction up to α_full, smooth fade to zero at α_zero (deg).
    """

    _model = "Snel"

    coefficient: float = 3.0
    fit_deg: tuple[float, float] = LINEAR_FIT_DEG
    lift_slope: float | None = None
    alpha_full_deg: float = 30.0
    alpha_zero_deg: float = 50.0

    def _corrected(self, polar: Polar, station: RotatingStation, m: float, a0: float) -> Polar:
        a = polar.alpha_rad
        w = self._weight(a, a0)
        cr = station.chord_over_r
        dcl = w * self.coefficient * cr**2 * (m * (a - a0) - polar.cl)
        note = f"Snel stall delay c/r={cr:.4g}"
        return polar.with_table(polar.alpha_deg, polar.cl + dcl, polar.cd.copy(),
                                None if polar.cm is None else polar.cm.copy(), note=note)

    def _increments(self, polar, a, w, m, a0, base):
        return w * (m * (a - a0) - polar.cl), np.zeros_like(a)

    def operating_factors(self, *, chord_over_r, lambda_r, r_over_R):
        """(f_L, f_D) = (coefficient (c/r)², 0): Snel et al. (1994) has no λ_r in it."""
        f = self.coefficient * chord_over_r**2
        return f, 0.0 * f


def du_selig_factors(
    chord_over_r: float,
    r_over_R: float,
    Lambda: float,
    *,
    a: float = 1.0,
    b: float = 1.0,
    d: float = 1.0,
    lift_slope: float = 2.0 * np.pi,
) -> tuple[float, float]:
    """Du–Selig lift and drag factors f_L, f_D (raw, unclipped).

    ::

        f_L = 1/m [ 1.6 (c/r)/0.1267 · (a − (c/r)^(d R/(Λ r)))  / (b + (c/r)^(d R/(Λ r)))  − 1 ]
        f_D = 1/m [ 1.6 (c/r)/0.1267 · (a − (c/r)^(d R/(2Λ r))) / (b + (c/r)^(d R/(2Λ r))) − 1 ]

    with m = 2π in Du & Selig's paper; AirfoilPrep/CCBlade put the fitted slope
    of C_L,pot there, which makes f_L · C_L,pot independent of the slope.

    Note that for small c/r (outboard) the bracket tends to −1, so both factors
    are negative: the raw model *reduces* lift there.
    """
    cr = float(chord_over_r)
    e_l = d / (Lambda * r_over_R)
    e_d = d / (2.0 * Lambda * r_over_R)
    scale = 1.6 * cr / 0.1267
    f_l = (scale * (a - cr**e_l) / (b + cr**e_l) - 1.0) / lift_slope
    f_d = (scale * (a - cr**e_d) / (b + cr**e_d) - 1.0) / lift_slope
    return float(f_l), float(f_d)


def du_selig_bracket(chord_over_r: Expr, lambda_r: Expr, r_over_R: Expr, *, a: float = 1.0,
                     b: float = 1.0, d: float = 1.0, clip: bool = True) -> tuple[Expr, Expr]:
    """m f_L and m f_D of :func:`du_selig_factors` at the local speed ratio λ_r (symbolic).

    Works on floats, arrays and CasADi symbols. (c/r)^e is written exp(min(e ln(c/r), 50))
    so that a root section with c/r > 1 at λ_r → 0 stays finite, and λ_r is floored at
    1e-6 (a parked rotor).
    """
    from rotoropt.symbolic import ops

    mm = ops(chord_over_r, lambda_r)
    lam_r = mm.fmax(lambda_r, 1e-6)
    lam = lam_r / r_over_R
    e_l = d * mm.sqrt(1.0 + lam**2) / lam_r
    log_cr = mm.log(chord_over_r)
    scale = 1.6 * chord_over_r / 0.1267
    out = []
    for e in (e_l, 0.5 * e_l):
        q = mm.exp(mm.fmin(e * log_cr, 50.0))
        g = scale * (a - q) / (b + q) - 1.0
        out.append(mm.fmax(g, 0.0) if clip else g)
    return out[0], out[1]


@dataclass(frozen=True)
class DuSelig(_FadedStallDelay):
    """Du & Selig's stall-delay model for lift and drag.

    ::

        ΔC_L = w(α) f_L (C_L,pot − C_L,2D)
        ΔC_D = max(0, w(α) f_D (C_D,2D − C_D0))

    f_L, f_D from :func:`du_selig_factors` with m the slope of C_L,pot (fitted
    by default, so the lift increment does not depend on it — CCBlade's choice);
    C_D0 is the 2-D drag at α = 0 (interpolated; CCBlade's choice); w is the
    fade weight of the module docstring.

    Parameters
    ----------
    a, b, d
        Du–Selig constants (1, 1, 1).
    clip_negative
        Clip f_L, f_D at 0 (default). The raw factors are negative for small
        c/r (outboard, e.g. f_L ≈ −0.06 at c/r = 0.05, r/R = 0.8, Λ = 1), which
        would lower lift below 2-D and make c/r → 0 a change of −(C_L,pot − C_L)/m
        instead of none. ``False`` reproduces AirfoilPrep / CCBlade.
    fit_deg, lift_slope, alpha_full_deg, alpha_zero_deg
        As for :class:`Snel`.
    """

    _model = "Du-Selig"

    a: float = 1.0
    b: float = 1.0
    d: float = 1.0
    clip_negative: bool = True
    fit_deg: tuple[float, float] = LINEAR_FIT_DEG
    lift_slope: float | None = None
    alpha_full_deg: float = 30.0
    alpha_zero_deg: float = 50.0

    def factors(self, polar: Polar, station: RotatingStation) -> tuple[float, float]:
        """(f_L, f_D) for this polar (its fitted slope) at this station, after clipping."""
        m, _ = potential_lift_line(polar, fit_deg=self.fit_deg, lift_slope=self.lift_slope)
        f_l, f_d = du_selig_factors(station.chord_over_r, station.r_over_R, station.Lambda,
                                    a=self.a, b=self.b, d=self.d, lift_slope=m)
        if self.clip_negative:
            f_l, f_d = max(f_l, 0.0), max(f_d, 0.0)
        return f_l, f_d

    def _corrected(self, polar: Polar, station: RotatingStation, m: float, a0: float) -> Polar:
        f_l, f_d = self.factors(polar, station)
        a = polar.alpha_rad
        w = self._weight(a, a0)
        dcl = w * f_l * (m * (a - a0) - polar.cl)
        cd0 = float(np.interp(0.0, a, polar.cd))
        dcd = np.maximum(w * f_d * (polar.cd - cd0), 0.0)
        note = (f"Du-Selig stall delay c/r={station.chord_over_r:.4g}, "
                f"r/R={station.r_over_R:.4g}, Lambda={station.Lambda:.4g}")
        return polar.with_table(polar.alpha_deg, polar.cl + dcl, polar.cd + dcd,
                                None if polar.cm is None else polar.cm.copy(), note=note)

    def _increments(self, polar, a, w, m, a0, base):
        # per unit of the factor g = m f (the bracket of du_selig_factors minus one)
        dcl = w * (m * (a - a0) - polar.cl) / m
        cd0 = float(np.interp(0.0, base.alpha_rad, base.cd))
        d = polar.cd - cd0
        dcd = w * (np.maximum(d, 0.0) if self.clip_negative else d) / m
        return dcl, dcd

    def operating_factors(self, *, chord_over_r, lambda_r, r_over_R):
        """(g_L, g_D) = m (f_L, f_D) at the local speed ratio λ_r = Ω r / V (symbolic).

        Λ = λ/√(1 + λ²) with λ = λ_r R/r, so the exponents are d √(1 + λ²)/λ_r
        (lift) and half of it (drag); clipped at 0 with ``clip_negative``.
        """
        return du_selig_bracket(chord_over_r, lambda_r, r_over_R, a=self.a, b=self.b,
                                d=self.d, clip=self.clip_negative)


def eggers_drag_ratio(alpha: ArrayLike) -> np.ndarray:
    """ΔC_D/ΔC_L = (sin α − 0.12 cos α)/(cos α + 0.12 sin α) (Eggers et al. 2003)."""
    return (np.sin(alpha) - 0.12 * np.cos(alpha)) / (np.cos(alpha) + 0.12 * np.sin(alpha))


@dataclass(frozen=True)
class DuSeligEggers(DuSelig):
    """Du–Selig's lift with Eggers et al. (2003)'s drag (CCBlade.jl's ``DuSeligEggers``).

    ::

        ΔC_L = w(α) f_L (C_L,pot − C_L,2D)        (as :class:`DuSelig`)
        ΔC_D = ΔC_L (sin α − 0.12 cos α) / (cos α + 0.12 sin α)

    Eggers' drag follows from the lift increment turning with the section's
    force direction; it is negative below α = atan 0.12 = 6.84°. CCBlade.jl
    evaluates it at φ instead of α and fades f_L linearly from 30° to
    atan(1/0.12) − 5°; here the fade is the module's (30° → 50°, smoothstep),
    which keeps the ratio's pole at 96.8° out of reach.
    """

    _model = "Du-Selig-Eggers"

    def _corrected(self, polar: Polar, station: RotatingStation, m: float, a0: float) -> Polar:
        f_l, _ = self.factors(polar, station)
        a = polar.alpha_rad
        w = self._weight(a, a0) * (a <= np.radians(self.alpha_zero_deg))
        dcl = w * f_l * (m * (a - a0) - polar.cl)
        dcd = dcl * eggers_drag_ratio(a)
        note = (f"Du-Selig-Eggers stall delay c/r={station.chord_over_r:.4g}, "
                f"r/R={station.r_over_R:.4g}, Lambda={station.Lambda:.4g}")
        return polar.with_table(polar.alpha_deg, polar.cl + dcl, polar.cd + dcd,
                                None if polar.cm is None else polar.cm.copy(), note=note)

    def _increments(self, polar, a, w, m, a0, base):
        dcl = w * (m * (a - a0) - polar.cl) / m
        return dcl, dcl * eggers_drag_ratio(a)

    def operating_factors(self, *, chord_over_r, lambda_r, r_over_R):
        """Du-Selig's lift factor for both increments (the drag follows the lift increment)."""
        g_l, _ = du_selig_bracket(chord_over_r, lambda_r, r_over_R, a=self.a, b=self.b,
                                  d=self.d, clip=self.clip_negative)
        return g_l, g_l


def snel_correction(
    polar: Polar,
    *,
    r_over_R: float,
    chord_over_r: float,
    **options,
) -> Polar:
    """Snel's stall delay on one polar; ``options`` are the fields of :class:`Snel`."""
    return Snel(**options).apply(polar, r_over_R=r_over_R, chord_over_r=chord_over_r)


def du_selig_correction(
    polar: Polar,
    *,
    r_over_R: float,
    chord_over_r: float,
    tsr: float | None = None,
    lam: float | None = None,
    **options,
) -> Polar:
    """Du–Selig's stall delay on one polar; ``options`` are the fields of :class:`DuSelig`."""
    return DuSelig(**options).apply(polar, r_over_R=r_over_R, chord_over_r=chord_over_r,
                                    tsr=tsr, lam=lam)


__all__ = [
    "LINEAR_FIT_DEG",
    "MIN_LIFT_SLOPE",
    "DuSelig",
    "DuSeligEggers",
    "NoStallDelay",
    "RotatingStation",
    "Snel",
    "du_selig_bracket",
    "du_selig_correction",
    "eggers_drag_ratio",
    "du_selig_factors",
    "potential_lift_line",
    "snel_correction",
    "stall_delay_weight",
]
