"""How raw airfoil tables become the solver's polars: the options record.

:class:`PolarOptions` holds every choice of :func:`rotoropt.sections.station_polars`
(extrapolation, 3-D corrections, Reynolds selection, smoothing, blending). It lives
below :mod:`rotoropt.rotor` so that a rotor read from a turbine file can carry the file's
own options (``Rotor.polar_options``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotoropt.errors import InputError
from rotoropt.polars.fit import STALL_SEARCH_DEG

EXTRAPOLATIONS = ("viterna", "flat-plate", "none")
REYNOLDS_MODES = ("nearest", "interpolate")
STALL_DELAY_FORMS = ("operating-point", "preprocessed")


@dataclass(frozen=True)
class PolarOptions:
    """How raw tables become the smooth polars the solver uses.

    extrapolation
        ``"viterna"`` (default), ``"flat-plate"`` or ``"none"`` (tables must then
        cover −180…180°).
    aspect_ratio
        Blade aspect ratio for Viterna's C_D,max (A.67) and the pre-stall
        correction; default (R − R_hub)² / planform area of the blade.
    cd_max
        Override C_D,max.
    aspect_ratio_correction
        Apply A.60–A.62 (default False: 2-D data with a tip-loss factor, not both).
    stall_delay
        ``None`` or a stall-delay object (``rotoropt.polars.stall_delay``) applied per station.
    stall_delay_form
        ``"operating-point"`` (default: the factor is evaluated at the local speed
        ratio and chord of the point being solved) or ``"preprocessed"`` (tables
        corrected once at ``design_tsr``, as AirfoilPrep's ``correction3D``).
    stall_search_deg
        Window (deg) in which the stall angle is the angle of maximum C_L.
    stall_angle_deg
        Per-airfoil override of the stall angle, ``((name, deg), ...)``; a station
        takes the value of its dominant airfoil.
    reynolds
        ``"nearest"`` or ``"interpolate"`` (in ln Re) between tables.
    reynolds_number
        Design Reynolds number used to choose/interpolate tables (all stations);
        ``None`` estimates it per station at ``design_tsr``/``design_wind``.
    smoothing
        Smoothing-spline λ (0 = interpolate the table).
    blend
        ``"thickness"`` (the blade's weights) or ``"nearest"`` (dominant airfoil).
    frictionless
        Set C_D = 0 (ideal-rotor checks and the Glauert problem).
    """

    extrapolation: str = "viterna"
    aspect_ratio: float | None = None
    cd_max: float | None = None
    aspect_ratio_correction: bool = False
    stall_delay: Any = None
    stall_delay_form: str = "operating-point"
    stall_search_deg: tuple[float, float] = STALL_SEARCH_DEG
    stall_angle_deg: tuple[tuple[str, float], ...] = ()
    reynolds: str = "nearest"
    reynolds_number: float | None = None
    design_tsr: float = 8.0
    design_wind: float = 10.0
    smoothing: float = 0.0
    blend: str = "thickness"
    frictionless: bool = False

    def __post_init__(self) -> None:
        if self.extrapolation not in EXTRAPOLATIONS:
            raise InputError(f"extrapolation must be one of {', '.join(EXTRAPOLATIONS)}",
                             field="polars.extrapolation", value=self.extrapolation)
        if self.reynolds not in REYNOLDS_MODES:
            raise InputError(f"reynolds must be one of {', '.join(REYNOLDS_MODES)}",
                             field="polars.reynolds", value=self.reynolds)
        if self.blend not in ("thickness", "nearest"):
            raise InputError("blend must be 'thickness' or 'nearest'", field="polars.blend",
                             value=self.blend)
        if self.stall_delay_form not in STALL_DELAY_FORMS:
            raise InputError(f"stall_delay_form must be one of {', '.join(STALL_DELAY_FORMS)}",
                             field="polars.stall_delay_form", value=self.stall_delay_form)
        lo, hi = (float(x) for x in self.stall_search_deg)
        if not (np.isfinite(lo) and np.isfinite(hi) and -30.0 <= lo < hi <= 90.0):
            raise InputError("stall_search_deg must be [low, high] deg with -30 <= low < "
                             "high <= 90", field="polars.stall_search_deg",
                             value=self.stall_search_deg)
        object.__setattr__(self, "stall_search_deg", (lo, hi))
        for name, deg in self.stall_angle_deg:
            if not (np.isfinite(deg) and -30.0 < deg < 90.0):
                raise InputError("a stall angle must lie in (-30, 90) deg",
                                 field=f"polars.stall_angle_deg.{name}", value=deg)
        for name, lo, hi, low_open in _OPTION_RANGES:
            v = getattr(self, name)
            if v is None:
                continue
            if not (math.isfinite(v) and (v > lo if low_open else v >= lo) and v <= hi):
                rel = ">" if low_open else ">="
                raise InputError(f"{name} must be a finite number {rel} {lo:g} and <= {hi:g}",
                                 field=f"polars.{name}", value=v)


#: Documented ranges of the numeric polar options: (name, low, high, low excluded).
_OPTION_RANGES = (
    ("smoothing", 0.0, 1e6, False),
    ("reynolds_number", 0.0, 1e10, True),
    ("design_tsr", 0.0, 30.0, True),
    ("design_wind", 0.0, 100.0, True),
    ("aspect_ratio", 0.0, 1e4, True),
    ("cd_max", 0.0, 5.0, True),
)
