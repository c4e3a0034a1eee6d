"""The command line's argument types and the option groups several subcommands share.

Each type (:func:`wind_speed`, :func:`parse_range`, ...) turns one option's text into a
checked value or raises :class:`argparse.ArgumentTypeError` with a one-line message;
:func:`add_turbine` and :func:`add_model_options` add the TURBINE argument and the
model options to a subcommand.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from rotoropt.analysis.limits import (
    MAX_ASPECT_RATIO,
    MAX_RPM,
    MAX_SECTORS,
    MAX_SMOOTHING,
    MAX_STATIONS,
    MAX_TSR,
    MAX_WIND,
    MIN_WIND,
)

__all__ = ["EXTRAPOLATIONS", "FORCE_HELP", "MAX_GRID_POINTS", "MAX_TSR", "MOMENTUM_MODELS",
           "TIP_LOSSES", "add_model_options", "add_turbine", "aspect_ratio_value",
           "nonnegative_number", "parse_range", "pitch_angle", "positive_int", "positive_number",
           "rotor_speed", "sector_count", "shear_exponent", "smoothing_value", "stall_window",
           "station_count", "wind_speed", "yaw_angle"]

MOMENTUM_MODELS = ("wilson-walker", "classical")
TIP_LOSSES = ("prandtl", "xu", "none")
EXTRAPOLATIONS = ("viterna", "flat-plate", "none")
#: A grid larger than this is refused (a typo such as a step of 0.001).
MAX_GRID_POINTS = 200_000


def _number(text: str, what: str) -> float:
    if "_" in text:  # Python's float() reads 1_0 as 10; nobody means that
        raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}")
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{what} must be a finite number, got {text!r}")
    return value


def wind_speed(text: str) -> float:
    """Wind speed (m/s), finite and > 0."""
    v = _number(text, "wind speed")
    if not MIN_WIND <= v <= MAX_WIND:
        raise argparse.ArgumentTypeError(f"wind speed must lie in {MIN_WIND:g}..{MAX_WIND:g} "
                                         f"m/s, got {text!r}")
    return v


def rotor_speed(text: str) -> float:
    """Rotor speed (rpm), finite and >= 0."""
    v = _number(text, "rotor speed")
    if not 0.0 <= v <= MAX_RPM:
        raise argparse.ArgumentTypeError(f"rotor speed must lie in 0..{MAX_RPM:g} rpm, got "
                                         f"{text!r}")
    return v


def pitch_angle(text: str) -> float:
    """Blade pitch (deg), finite, within ±180."""
    v = _number(text, "pitch")
    if abs(v) > 180.0:
        raise argparse.ArgumentTypeError(f"pitch must lie within ±180 deg, got {text!r}")
    return v


def yaw_angle(text: str) -> float:
    v = _number(text, "yaw")
    if abs(v) >= 90.0:
        raise argparse.ArgumentTypeError(f"yaw must lie within ±90 deg, got {text!r}")
    return v


def positive_number(text: str) -> float:
    v = _number(text, "value")
    if v <= 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def shear_exponent(text: str) -> float:
    v = _number(text, "value")
    if not -1.0 < v < 1.0:
        raise argparse.ArgumentTypeError(f"shear exponent must lie in (-1, 1), got {text!r}")
    return v


def stall_window(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO:HI in deg, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and -30.0 <= lo < hi <= 90.0):
        raise argparse.ArgumentTypeError(f"need -30 <= LO < HI <= 90 deg, got {text!r}")
    return lo, hi


def nonnegative_number(text: str) -> float:
    v = _number(text, "value")
    if v < 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def positive_int(text: str) -> int:
    try:
        if "_" in text:
            raise ValueError(text)
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return v


def _bounded_int(what: str, top: int):
    def parse(text: str) -> int:
        v = positive_int(text)
        if v > top:
            raise argparse.ArgumentTypeError(f"{what} must be at most {top}, got {text!r}")
        return v

    parse.__name__ = what.replace(" ", "_")
    return parse


sector_count = _bounded_int("azimuth sectors", MAX_SECTORS)
station_count = _bounded_int("stations", MAX_STATIONS)


def smoothing_value(text: str) -> float:
    v = _number(text, "smoothing")
    if not 0.0 <= v <= MAX_SMOOTHING:
        raise argparse.ArgumentTypeError(f"smoothing must lie in 0..{MAX_SMOOTHING:g}, got "
                                         f"{text!r}")
    return v


def aspect_ratio_value(text: str) -> float:
    v = _number(text, "aspect ratio")
    if not 0.0 < v <= MAX_ASPECT_RATIO:
        raise argparse.ArgumentTypeError(f"aspect ratio must lie in (0, {MAX_ASPECT_RATIO:g}], "
                                         f"got {text!r}")
    return v


def parse_range(text: str) -> np.ndarray:
    """``start:stop:step`` (stop included when it lies on the grid), ``a,b,c`` or one number.

    ``start:stop`` uses a step of 1. The step must be > 0 and stop >= start.
    Values are rounded to 12 significant decimals so that ``0:1:0.1`` gives 0.3,
    not 0.30000000000000004.
    """
    s = text.strip()
    if not s:
        raise argparse.ArgumentTypeError("empty range")
    if "_" in s:
        raise argparse.ArgumentTypeError(f"expected numbers, got {text!r}")
    if ":" in s:
        parts = s.split(":")
        if len(parts) not in (2, 3):
            raise argparse.ArgumentTypeError(f"expected start:stop:step, got {text!r}")
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected start:stop:step with numbers, got {text!r}") from None
        start, stop = nums[0], nums[1]
        step = nums[2] if len(nums) == 3 else 1.0
        if not all(math.isfinite(x) for x in (start, stop, step)):
            raise argparse.ArgumentTypeError(f"range values must be finite, got {text!r}")
        if step <= 0.0:
            raise argparse.ArgumentTypeError(f"step must be > 0, got {text!r}")
        if stop < start:
            raise argparse.ArgumentTypeError(f"stop must be >= start, got {text!r}")
        ratio = (stop - start) / step
        if not math.isfinite(ratio) or ratio > MAX_GRID_POINTS:
            raise argparse.ArgumentTypeError(f"range {text!r} has too many points "
                                             f"(at most {MAX_GRID_POINTS})")
        count = math.floor(ratio * (1.0 + 1e-12) + 1e-9) + 1
        if count > MAX_GRID_POINTS:
            raise argparse.ArgumentTypeError(f"range {text!r} has {count} points (too many)")
        values = start + step * np.arange(count)
        return np.round(values, 12)
    try:
        values = np.array([float(p) for p in s.split(",") if p.strip()], dtype=float)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected start:stop:step, a comma list or a number, got {text!r}") from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"range values must be finite numbers, got {text!r}")
    if np.any(np.diff(values) <= 0):
        raise argparse.ArgumentTypeError(f"values must be increasing, got {text!r}")
    return values


def add_turbine(p) -> None:
    p.add_argument("turbine", metavar="TURBINE",
                   help="bundled name (e.g. IEA-15-240-RWT) or a windIO .yaml / rotoropt .toml file")
    p.add_argument("--stations", type=station_count, metavar="N",
                   help=f"resample a windIO blade at N stations (default: the file's grid; at "
                        f"most {MAX_STATIONS})")


def add_model_options(p) -> None:
    g = p.add_argument_group("model options")
    g.add_argument("--loss-model", "--momentum", dest="momentum", choices=MOMENTUM_MODELS,
                   default="wilson-walker",
                   help="momentum balance: wilson-walker, C_T = 4aF(1-a) (A.38; default) or "
                        "classical, C_T = 4aF(1-aF) (A.35); both with the heavy-loading "
                        "quadratic above a = 0.4 (Buhl's for wilson-walker)")
    g.add_argument("--tip-loss", choices=TIP_LOSSES, default="prandtl",
                   help="tip-loss factor (default prandtl)")
    g.add_argument("--no-hub-loss", action="store_true", help="no Prandtl hub loss")
    g.add_argument("--model", choices=("ccblade", "seed"), default="ccblade",
                   help="model preset: ccblade (default; CCBlade/WISDEM/AeroDyn: drag in "
                        "induction, momentum on the annulus normal to the coned blade, "
                        "trapezoid rule) or seed (the seed appendix: drag-free induction, "
                        "its precone closure)")
    g.add_argument("--drag-in-induction", action="store_true",
                   help="include C_D in the induction equations (CCBlade's usecd; on in the "
                        "ccblade preset)")
    g.add_argument("--ccblade-compatible", action="store_true",
                   help="same as --model ccblade (kept for old scripts)")
    g.add_argument("--integration", choices=("trapezoid", "simpson"),
                   help="spanwise quadrature (default: the preset's, trapezoid as CCBlade)")
    g.add_argument("--stall-delay", choices=("none", "snel", "du-selig", "du-selig-eggers"),
                   help="3-D stall delay (default: the turbine file's [polars], else none)")
    g.add_argument("--stall-delay-form", choices=("operating-point", "preprocessed"),
                   help="stall delay at each point's local speed ratio (default) or tables "
                        "corrected once at the design tip-speed ratio (correction3D)")
    g.add_argument("--shear", type=shear_exponent, metavar="EXP",
                   help="power-law shear exponent (default: the turbine file's environment)")
    g.add_argument("--rho", type=positive_number, metavar="KG_M3",
                   help="air density (default: the turbine file's environment)")
    g.add_argument("--hub-height", type=positive_number, metavar="M",
                   help="hub height for the shear profile (default: the turbine file's)")
    g.add_argument("--yaw", type=yaw_angle, default=0.0, metavar="DEG",
                   help="yaw misalignment (deg, default 0)")
    g.add_argument("--no-tilt", action="store_true", help="ignore the shaft tilt")
    g.add_argument("--no-shear", action="store_true", help="ignore the wind shear")
    g.add_argument("--no-precurve", action="store_true", help="ignore blade precurve/presweep")
    g.add_argument("--sectors", type=sector_count, metavar="N",
                   help=f"azimuth sectors (default 1 for axisymmetric inflow, else 4; at most "
                        f"{MAX_SECTORS})")
    g.add_argument("--extrapolation", choices=EXTRAPOLATIONS,
                   help="extension of tables that do not cover ±180 deg (default: the turbine "
                        "file's [polars] table, else viterna)")
    g.add_argument("--aspect-ratio", type=aspect_ratio_value, metavar="AR",
                   help="aspect ratio for Viterna's C_D,max (default: the blade's, "
                        "(R - R_hub)^2 / planform area)")
    g.add_argument("--smoothing", type=smoothing_value, metavar="LAM",
                   help="smoothing-spline lambda of the polar fit (default 0: interpolate)")


FORCE_HELP = ("write into a folder that holds files rotoropt did not write (only rotoropt's "
               "own files, listed in its manifest, are replaced)")
