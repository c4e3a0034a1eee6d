"""The ``rotoropt`` command line.

Subcommands (each has ``--help``)::

    rotoropt polar FILE      read a polar file, extrapolate, fit, summarise, plot
    rotoropt show TURBINE    print (and plot) a rotor: radii, stations, airfoils
    rotoropt analyze TURBINE one operating point (summary, station table or JSON, plot)
    rotoropt surface TURBINE C_P/C_T/C_Q over tip-speed ratio x pitch (CSV tables, plot)

TURBINE is a bundled name (``IEA-15-240-RWT``) or a path to a windIO
``.yaml``/``.yml`` or rotoropt ``.toml`` file
(:func:`rotoropt.formats.turbine.load_turbine`).

Every problem with the input (an :class:`~rotoropt.errors.InputError`, a bad
option) ends the run with one line ``rotoropt: error: ...`` on stderr and exit
status 2; a solver failure or an environment fault (a read-only or full disk,
named by its path) with status 1; Ctrl-C with 130 and SIGTERM with 143, leaving
no result behind (:mod:`rotoropt.runtime.interrupts`, :mod:`rotoropt.files.outfolder`). An
unexpected exception also prints one line (``--debug`` shows the traceback).
Progress of long sweeps goes to stderr, results to stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import os
import re
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rotoropt import __version__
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
from rotoropt.bemt import LOSS_MODELS, MOMENTUM_MODELS
from rotoropt.errors import EnvironmentFault, InputError, RotoroptError, SolverError
from rotoropt.polars.options import EXTRAPOLATIONS
from rotoropt.runtime import interrupts
from rotoropt.runtime.progress import Progress

PROG = "rotoropt"
EXIT_OK = 0
EXIT_FAILURE = 1  # solver failures, unexpected errors
EXIT_USAGE = 2  # bad options and bad input data

TIP_LOSSES = LOSS_MODELS
#: A grid larger than this is refused (a typo such as a step of 0.001).
MAX_GRID_POINTS = 200_000


class UsageError(Exception):
    """A bad command line (raised by the parser instead of exiting)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and never exit the interpreter."""

    def error(self, message: str):  # noqa: D401 - argparse API
        sub = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        where = f"{sub}: " if sub else ""
        raise UsageError(f"{where}{message} (see '{self.prog} --help')")


# --------------------------------------------------------------------------- argument types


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


def _stall_window(text: str) -> tuple[float, float]:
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


# --------------------------------------------------------------------------- shared pieces


def _info(msg: str) -> None:
    print(msg, file=sys.stderr)


def _out(text: str = "") -> None:
    """Print a result to stdout; a closed pipe (``| head``) silences stdout, not the run.

    The command goes on (figures and tables are still written) and exits 0.
    """
    try:
        print(text, flush=True)
    except BrokenPipeError:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit


def _check_plot(path) -> None:
    if path:
        from rotoropt.plots.operating import check_image_path

        check_image_path(path)


def _load_rotor(args):
    from rotoropt.formats.turbine import load_turbine

    return load_turbine(args.turbine, n_stations=getattr(args, "stations", None))


def _closure(args):
    from rotoropt.bemt import Classical, NoLoss, Prandtl, WilsonWalker, Xu, model_preset

    preset = model_preset("ccblade" if args.ccblade_compatible else args.model).closure
    momentum = Classical() if args.momentum == "classical" else WilsonWalker()
    hub = not args.no_hub_loss
    if args.tip_loss == "prandtl":
        loss = Prandtl(tip=True, hub=hub)
    elif args.tip_loss == "xu":
        loss = Xu(tip=True, hub=hub)
    else:
        loss = Prandtl(tip=False, hub=True) if hub else NoLoss()
    drag = bool(args.drag_in_induction or preset.drag_in_induction)
    return dataclasses.replace(preset, momentum=momentum, loss=loss, drag_in_induction=drag,
                               integration=args.integration or preset.integration)


def _analysis_options(args, rotor):
    """The model options of the command line.

    Polar options not given on the command line are left to the model, which
    takes the turbine file's own ``[polars]`` table if it has one.
    """
    from rotoropt.analysis.operating import AnalysisOptions
    from rotoropt.sections import PolarOptions

    changes = {k: v for k, v in (("extrapolation", args.extrapolation),
                                 ("aspect_ratio", args.aspect_ratio),
                                 ("smoothing", args.smoothing),
                                 ("stall_delay_form", args.stall_delay_form)) if v is not None}
    if args.stall_delay is not None:
        from rotoropt.sections import stall_delay_model

        changes["stall_delay"] = stall_delay_model(args.stall_delay)
    polars = None
    if changes:
        base = rotor.polar_options
        polars = dataclasses.replace(base if isinstance(base, PolarOptions) else PolarOptions(),
                                     **changes)
    return AnalysisOptions(closure=_closure(args), yaw_deg=args.yaw, n_sectors=args.sectors,
                           tilt=not args.no_tilt, shear=not args.no_shear,
                           precurve=not args.no_precurve, polars=polars,
                           shear_exponent=args.shear, rho=args.rho, hub_height=args.hub_height)


def _describe_model(args, model) -> str:
    loss = {"prandtl": "Prandtl", "xu": "Xu", "none": "no"}[args.tip_loss] + " tip loss"
    hub = "no hub loss" if args.no_hub_loss else "hub loss"
    mom = "Wilson-Walker" if args.momentum == "wilson-walker" else "classical"
    cl = model.options.closure
    po = _polar_options(model)
    delay = _stall_delay_name(po)
    return (f"preset '{'ccblade' if args.ccblade_compatible else args.model}', "
            f"{mom} momentum, {loss}, {hub}, drag in induction {'yes' if cl.drag_in_induction else 'no'}, "
            f"precone closure '{cl.precone_closure}', {cl.integration} rule, "
            f"stall delay {delay}{'' if delay == 'none' else ' (' + po.stall_delay_form + ')'}, "
            f"rho {model.rho:g} kg/m^3, hub height {model.hub_height:g} m, "
            f"swept area {model.area:.6g} m^2 (rotor-plane radius {model.rotor_radius:.4f} m, "
            f"precone and prebend), tilt {'on' if model.tilt else 'off'} "
            f"({np.degrees(model.tilt):g} deg), shear exponent {model.shear:g}, "
            f"precurve {'on' if model.options.precurve else 'off'}, yaw {model.options.yaw_deg:g} deg, "
            f"{model.n_sectors} azimuth sector{'s' if model.n_sectors > 1 else ''}, "
            f"polars: {_polar_options(model).extrapolation} extrapolation")


def _stall_delay_name(po) -> str:
    from rotoropt.sections import STALL_DELAYS, stall_delay_model

    for name in STALL_DELAYS:
        if stall_delay_model(name) == po.stall_delay:
            return name
    return type(po.stall_delay).__name__


def _polar_options(model):
    """The polar options the model used (its own choice when the CLI gave none)."""
    from rotoropt.sections import PolarOptions

    return (getattr(model, "polar_options", None) or model.options.polars or PolarOptions())


def _model_options_dict(args, model) -> dict:
    cl = model.options.closure
    return {
        "momentum": args.momentum,
        "tip_loss": args.tip_loss,
        "hub_loss": not args.no_hub_loss,
        "drag_in_induction": bool(cl.drag_in_induction),
        "precone_closure": cl.precone_closure,
        "preset": "ccblade" if args.ccblade_compatible else args.model,
        "integration": cl.integration,
        "stall_delay": _stall_delay_name(_polar_options(model)),
        "stall_delay_form": _polar_options(model).stall_delay_form,
        "rho": float(model.rho),
        "hub_height": float(model.hub_height),
        "swept_area_m2": float(model.area),
        "rotor_radius_m": float(model.rotor_radius),
        "yaw_deg": float(model.options.yaw_deg),
        "tilt_deg": float(np.degrees(model.tilt)),
        "shear_exponent": float(model.shear),
        "precurve": bool(model.options.precurve),
        "n_sectors": int(model.n_sectors),
        "extrapolation": _polar_options(model).extrapolation,
    }


def _finite_json(obj):
    """Replace non-finite floats by ``None`` (JSON has no NaN) and numpy scalars by Python ones."""
    if isinstance(obj, dict):
        return {k: _finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_json(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _si(value: float, unit: str, digits: int = 4) -> str:
    for factor, prefix in ((1e-9, "G"), (1e-6, "M"), (1e-3, "k")):
        if abs(value) * factor >= 1.0:
            return f"{value * factor:.{digits}g} {prefix}{unit}"
    return f"{value:.{digits}g} {unit}"


def _table(header: Sequence[str], rows: Sequence[Sequence], formats: Sequence[str]) -> str:
    def cell(v, f):
        if not f:
            return str(v)
        if isinstance(v, float) and not math.isfinite(v):
            return "-"
        return format(v, f)

    cells = [[cell(v, f) for v, f in zip(row, formats)] for row in rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(header)]
    lines = ["  ".join(h.rjust(w) if f else h.ljust(w)
                       for h, w, f in zip(header, widths, formats)).rstrip()]
    for r in cells:
        lines.append("  ".join(c.rjust(w) if f else c.ljust(w)
                               for c, w, f in zip(r, widths, formats)).rstrip())
    return "\n".join(lines)


def _blend_text(station) -> str:
    if len(station) == 1:
        return station[0][0]
    return " + ".join(f"{w:.3f} {n}" for n, w in station)


# --------------------------------------------------------------------------- polar


def cmd_polar(args) -> int:
    _check_plot(args.plot)
    from rotoropt.formats.polarfile import detect_polar_format, load_text, read_polar_file
    from rotoropt.polars import poststall
    from rotoropt.polars.fit import STALL_SEARCH_DEG, SplineTable

    airfoil = read_polar_file(args.file)
    fmt = {"aerodyn15": "AeroDyn v15", "aerodyn13": "AeroDyn v13", "csv": "CSV"}.get(
        "csv" if Path(args.file).suffix.lower() == ".csv" else
        detect_polar_format(load_text(args.file)) or "", "unknown")
    raws, exts, fits, lines = [], [], [], []
    tc = (f", t/c {100 * airfoil.relative_thickness:.1f} %"
          if airfoil.relative_thickness else "")
    lines.append(f"{airfoil.name}  ({fmt}, {len(airfoil.polars)} table"
                 f"{'s' if len(airfoil.polars) > 1 else ''}{tc})")
    lines.append(f"  file: {args.file}")
    for k, p in enumerate(airfoil.polars, 1):
        a = p.alpha_deg
        re_text = f"Re = {p.re:.4g}" if p.re else "Re not given"
        lines.append(f"  table {k}: {re_text}, {a.size} rows, alpha {a[0]:g} .. {a[-1]:g} deg"
                     f"{', with cm' if p.cm is not None else ''}")
        if p.is_full_range:
            ext = p
            lines.append("    covers -180..180 deg: no extrapolation needed")
        elif args.extrapolation == "none":
            raise InputError(
                f"table {k} covers only {a[0]:g}..{a[-1]:g} deg and --extrapolation none was "
                "given; the fit needs -180..180 deg (use --extrapolation viterna or flat-plate)",
                source=args.file, field="alpha", value=(float(a[0]), float(a[-1])))
        elif args.extrapolation == "viterna":
            ext = poststall.viterna_extrapolate(p, aspect_ratio=args.aspect_ratio)
            cdmax = poststall.viterna_cd_max(args.aspect_ratio)
            ar = f"aspect ratio {args.aspect_ratio:g}" if args.aspect_ratio else "2-D (no AR)"
            lines.append(f"    extended to -180..180 deg by Viterna-Corrigan, {ar}, "
                         f"C_D,max = {cdmax:.3f}; {ext.alpha_deg.size} rows")
        else:
            if args.aspect_ratio is not None:
                _info("rotoropt: note: --aspect-ratio is used by Viterna only; ignored")
            ext = poststall.flat_plate_extrapolate(p)
            lines.append(f"    extended to -180..180 deg by flat-plate theory; "
                         f"{ext.alpha_deg.size} rows")
        fit = SplineTable.from_polar(ext, smoothing=args.smoothing, label=f"table {k}")
        lo, hi = args.stall_window or STALL_SEARCH_DEG
        if (lo, hi) != tuple(fit.stall_search_deg):
            fit = dataclasses.replace(fit, stall_search_deg=(lo, hi), alpha_stall=None)
        a_s = float(np.degrees(fit.alpha_stall[0]))
        cl_max = float(fit.cl(np.radians([a_s]), np.array([0]))[0])
        win = (a >= -30.0) & (a <= 30.0)
        if win.any():
            i = int(np.flatnonzero(win)[np.argmin(p.cd[win])])
        else:
            i = int(np.argmin(p.cd))
        lines.append(f"    stall angle {a_s:.2f} deg, C_L,max = {cl_max:.4f} "
                     f"(the largest C_L of the fitted spline in {lo:g}..{hi:g} deg; "
                     f"--stall-window, or [polars] stall_angle_deg per airfoil)")
        lines.append(f"    C_D,min = {p.cd[i]:.5f} at {a[i]:g} deg (table"
                     f"{', -30..30 deg' if win.any() else ''})")
        fit_txt = f"smoothing spline, lambda = {args.smoothing:g}" if args.smoothing > 0 else \
            "interpolating spline"
        lines.append(f"    fit: cubic B-spline of C_L and ln C_D ({fit_txt}), "
                     f"{fit.alpha_nodes_deg.size} nodes")
        raws.append(p)
        exts.append(None if ext is p else ext)
        fits.append(fit)
    if airfoil.notes:
        lines.append("  notes from the reader:")
        lines.extend(f"    - {n}" for n in airfoil.notes)
    _out("\n".join(lines))
    if args.plot:
        from rotoropt.plots.operating import plot_polar

        path = plot_polar(raws, args.plot, extended=exts, fit=fits,
                          title=f"{airfoil.name}: data, "
                                + ("extrapolation " if any(e is not None for e in exts) else "")
                                + "and spline fit")
        _info(f"wrote {path}")
    return EXIT_OK


# --------------------------------------------------------------------------- show


def cmd_show(args) -> int:
    _check_plot(args.plot)
    rotor = _load_rotor(args)
    b = rotor.blade
    env = rotor.environment
    out = [rotor.name]
    rows = [
        ("source", rotor.source),
        ("blades", f"{rotor.n_blades}"),
        ("hub radius", f"{rotor.hub_radius:.3f} m"),
        ("tip radius", f"{rotor.tip_radius:.3f} m (in the rotor plane {rotor.rotor_radius:.3f} m)"),
        ("precone", f"{rotor.precone_deg:g} deg (CCBlade's sign: positive moves the tips upwind)"),
        ("tilt", f"{rotor.tilt_deg:g} deg (positive nose up)"),
        ("hub height", f"{rotor.hub_height:g} m"),
        ("air", f"rho {env.rho:g} kg/m^3, mu {env.mu:.4g} kg/(m s), "
                f"shear exponent {env.shear_exponent:g}"),
        ("swept area", f"{rotor.swept_area:.6g} m^2 = pi R_p^2, R_p = R cos(precone) + "
                       f"precurve_tip sin(precone) = {rotor.rotor_radius:.4f} m (CCBlade's "
                       f"rotorR; the area of every C_P, C_T and C_Q)"),
        ("stations", f"{b.n_stations}"),
    ]
    w = max(len(k) for k, _ in rows)
    out += [f"  {k.ljust(w)}  {v}" for k, v in rows]
    out.append(f"  {'airfoils'.ljust(w)}  {len(rotor.airfoils)}")
    for nm in list(b.airfoil_names) + [n for n in rotor.airfoils if n not in b.airfoil_names]:
        af = rotor.airfoils[nm]
        tcs = f"t/c {100 * af.relative_thickness:.1f} %" if af.relative_thickness else "t/c ?"
        res = ", ".join(f"{p.re:.3g}" if p.re else "?" for p in af.polars)
        n_rows = "/".join(str(p.alpha_deg.size) for p in af.polars)
        rng = af.polars[0].alpha_deg
        out.append(f"    {nm}: {tcs}, Re {res}, {n_rows} rows, alpha {rng[0]:g}..{rng[-1]:g} deg")
    header = ["#", "span_m", "r/R", "chord_m", "twist_deg", "t/c", "precurve_m", "airfoils"]
    fmts = ["d", ".3f", ".4f", ".4f", ".3f", ".4f", ".4f", ""]
    from rotoropt.plots.operating import station_thickness

    tc = station_thickness(rotor)
    tc = np.full(b.n_stations, np.nan) if tc is None else tc
    trows = [[i + 1, b.span[i], b.span[i] / rotor.tip_radius, b.chord[i], b.twist_deg[i], tc[i],
              b.precurve[i], _blend_text(b.airfoils[i])] for i in range(b.n_stations)]
    out.append("")
    out.append(_table(header, trows, fmts))
    _out("\n".join(out))
    if args.plot:
        from rotoropt.plots.operating import plot_rotor

        path = plot_rotor(rotor, args.plot)
        _info(f"wrote {path}")
    return EXIT_OK


# --------------------------------------------------------------------------- analyze


def _state_text(result) -> str:
    """What the operating point is: the windmill branch at every station is not a
    windmill if the rotor as a whole takes power or pushes the air upwind."""
    if not result.windmill:
        return ""
    if result.ct < 0.0 or result.cp < 0.0:
        what = " and ".join(t for t, bad in (("C_T < 0 (the rotor pushes the air upwind)",
                                              result.ct < 0.0),
                                             ("C_P < 0 (it takes power from the shaft)",
                                              result.cp < 0.0)) if bad)
        return (f"every station on the windmill branch of the BEMT equations, but {what}: "
                "not a power-producing windmill state")
    return "windmill state at every station"


def _check_point_options(args) -> None:
    """--table excludes the single-point options; without it --wind, --pitch and --rpm/--tsr."""
    if getattr(args, "table", None):
        given = [f"--{k}" for k in ("wind", "rpm", "tsr", "pitch", "plot")
                 if getattr(args, k, None) is not None]
        if given:
            raise InputError(f"--table gives the operating points; {', '.join(given)} cannot "
                             "be combined with it (see 'rotoropt analyze --help')",
                             field="--table")
        return
    if getattr(args, "out", None):
        raise InputError("--out goes with --table (see 'rotoropt analyze --help')",
                         field="--out")
    missing = [k for k, v in (("--wind", args.wind), ("--pitch", args.pitch)) if v is None]
    if args.rpm is None and args.tsr is None:
        missing.append("--rpm or --tsr")
    if missing:
        raise InputError(f"the following arguments are required: {', '.join(missing)} (or "
                         "--table; see 'rotoropt analyze --help')", field="analyze")


def cmd_analyze_table(args) -> int:
    """``analyze --table``: every row solved by one batch solve, totals to CSV or JSON."""
    from rotoropt.analysis.operating import BEMTModel
    from rotoropt.analysis.results import atomic_write_text, write_csv
    from rotoropt.formats.operating_table import read_operating_table, totals_table

    out = Path(args.out) if args.out else None
    if out is not None and out.suffix.lower() not in (".csv", ".json"):
        raise InputError("--out must end in .csv or .json", field="--out", value=args.out)
    table = read_operating_table(args.table)
    rotor = _load_rotor(args)
    model = BEMTModel(rotor, _analysis_options(args, rotor))
    rpm = table.rotor_speed_rpm(model.rotor_radius)
    progress = Progress(f"analyze {len(table.lines)} points", len(table.lines),
                        enabled=len(table.lines) > 1)
    try:
        batch = model.solve_many(table.wind, rpm, table.pitch_deg, progress=progress)
    finally:
        progress.close()
    header, rows = totals_table(table, batch, model.rotor_radius)
    as_json = args.json or (out is not None and out.suffix.lower() == ".json")
    if as_json:
        record = {"turbine": rotor.name, "table": args.table, "columns_read": table.columns,
                  "model": _model_options_dict(args, model),
                  "points": [dict(zip(header, r)) for r in rows]}
        text = json.dumps(_finite_json(record), indent=2, allow_nan=False) + "\n"
    if out is not None:
        try:
            if as_json:
                atomic_write_text(out, text)
            else:
                write_csv(out, header, rows)
        except OSError as exc:
            raise InputError(f"cannot write the file ({exc.strerror or exc})",
                             source=args.out, field="--out") from None
        _info(f"wrote {out} ({len(rows)} points; columns read: "
              + ", ".join(f"{k} <- '{v}'" for k, v in table.columns.items()) + ")")
    elif as_json:
        _out(text.rstrip("\n"))
    else:
        buf = io.StringIO()
        import csv

        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        w.writerows([[f"{v:.10g}" if isinstance(v, float) else v for v in r] for r in rows])
        _out(buf.getvalue().rstrip("\n"))
    bad = [table.lines[k] for k in np.flatnonzero(~batch.converged)]
    if bad:
        _info(f"{PROG}: error: no BEMT solution at {len(bad)} row(s) of {args.table} (lines "
              f"{', '.join(map(str, bad[:10]))}{' ...' if len(bad) > 10 else ''}); their "
              "converged column is false")
        return EXIT_FAILURE
    return EXIT_OK


def cmd_analyze(args) -> int:
    _check_point_options(args)
    if args.table:
        return cmd_analyze_table(args)
    _check_plot(args.plot)
    from rotoropt.analysis.operating import RPM, BEMTModel
    from rotoropt.analysis.results import stations_table

    rotor = _load_rotor(args)
    model = BEMTModel(rotor, _analysis_options(args, rotor))
    rpm = args.rpm if args.rpm is not None else args.tsr * args.wind / model.rotor_radius / RPM
    tsr = rpm * RPM * model.rotor_radius / args.wind
    if tsr > MAX_TSR:
        raise InputError(f"gives a tip-speed ratio of {tsr:.4g} at {args.wind:g} m/s on this "
                         f"rotor (R = {model.rotor_radius:.4g} m); at most {MAX_TSR:g}",
                         field="--rpm" if args.rpm is not None else "--tsr",
                         value=args.rpm if args.rpm is not None else args.tsr)
    result = model.solve(args.wind, rpm, args.pitch)
    if args.json:
        record = {"turbine": rotor.name, **result.to_dict(),
                  "model": _model_options_dict(args, model)}
        _out(json.dumps(_finite_json(record), indent=2, allow_nan=False))
    else:
        conv = "yes" if result.converged else "NO"
        state = _state_text(result)
        if not result.windmill:
            counts: dict[str, int] = {}
            for _, g in result.failed_stations():
                counts[g] = counts.get(g, 0) + 1
            state = "stations not in the windmill state: " + ", ".join(
                f"{n} {g}" for g, n in counts.items())
        lines = [
            f"{rotor.name}: V = {result.wind:g} m/s, {result.rotor_speed_rpm:g} rpm, "
            f"pitch {result.pitch_deg:g} deg, tip-speed ratio {result.tsr:.3f}",
            f"  power             {_si(result.power, 'W', 5)}",
            f"  thrust            {_si(result.thrust, 'N', 5)}",
            f"  torque            {_si(result.torque, 'N m', 5)}",
            f"  root flap moment  {_si(result.root_flap_moment, 'N m', 5)}",
            f"  CP {result.cp:.5f}   CT {result.ct:.5f}   CQ {result.cq:.5f}",
            f"  converged {conv}, {state}, solved in {result.solve_time:.3f} s"
            + (" (bracketing fallback used)" if result.fallback else ""),
            f"  model: {_describe_model(args, model)}",
            "",
        ]
        header, rows = stations_table(result)
        keep = ["r_m", "a", "a_prime", "phi_deg", "alpha_deg", "cl", "cd", "F", "W_m_s",
                "Np_N_m", "Tp_N_m", "region"]
        idx = [header.index(k) for k in keep]
        fmt = {"r_m": ".3f", "a": ".4f", "a_prime": ".4f", "phi_deg": ".3f", "alpha_deg": ".3f",
               "cl": ".4f", "cd": ".5f", "F": ".4f", "W_m_s": ".2f", "Np_N_m": ".1f",
               "Tp_N_m": ".1f", "region": ""}
        lines.append(_table(keep, [[r[i] for i in idx] for r in rows], [fmt[k] for k in keep]))
        _out("\n".join(lines))
    if args.plot:
        from rotoropt.plots.operating import plot_operating_point

        path = plot_operating_point(result, args.plot, title=rotor.name, rotor=rotor)
        _info(f"wrote {path}")
    if not result.converged:
        failed = [f"{r:.2f}" for r, g in result.failed_stations() if g == "no-root"]
        _info(f"{PROG}: error: no BEMT solution at {len(failed)} station(s) "
              f"(r = {', '.join(failed)} m); results there are not valid")
        return EXIT_FAILURE
    return EXIT_OK


# --------------------------------------------------------------------------- surface


def _write_grid(path: Path, tsr, pitch, values) -> None:
    from rotoropt.analysis.results import write_csv

    header = ["tsr\\pitch_deg"] + [f"{p:g}" for p in pitch]
    rows = [[float(t)] + [float(v) for v in row] for t, row in zip(tsr, values)]
    write_csv(path, header, rows)
    # results.atomic_write_text keeps mkstemp's private mode 0600; give the usual one
    mask = os.umask(0o022)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def cmd_surface(args) -> int:
    from rotoropt.analysis.operating import BEMTModel, surface
    from rotoropt.files.outfolder import check_out_arg, open_folder
    from rotoropt.plots.operating import plot_surface, surface_maximum

    check_out_arg(args.out)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("is a file; --out needs a folder", source=args.out, field="--out")
    rotor = _load_rotor(args)
    model = BEMTModel(rotor, _analysis_options(args, rotor))
    tsr, pitch = args.tsr, args.pitch
    if np.any(tsr < 0) or np.any(tsr > MAX_TSR):
        raise InputError(f"tip-speed ratios must lie in 0..{MAX_TSR:g}", field="--tsr",
                         value=float(tsr.min() if np.any(tsr < 0) else tsr.max()))
    if np.any(np.abs(pitch) > 180):
        raise InputError("pitch must lie within ±180 deg", field="--pitch",
                         value=float(np.max(np.abs(pitch))))
    total = tsr.size * pitch.size
    if total > MAX_GRID_POINTS:
        raise InputError(f"the grid has {total} points (at most {MAX_GRID_POINTS})",
                         field="--tsr/--pitch", value=total)
    # one writer per folder, checked before the solve; nothing is written if it fails
    with open_folder(out, force=args.force):
        progress = Progress(f"surface {tsr.size}x{pitch.size}", total, enabled=not args.quiet)
        try:
            surf = surface(model, tsr, pitch, args.wind, progress=progress)
        finally:
            progress.close()
        written = []
        for name, values in (("cp", surf.cp), ("ct", surf.ct), ("cq", surf.cq)):
            path = out / f"{name}.csv"
            _write_grid(path, surf.tsr, surf.pitch_deg, values)
            written.append(path)
        if not args.no_plot:
            written.append(plot_surface(surf, out / "surface.png", title=rotor.name))
        if args.rosco:
            import warnings

            from rotoropt.formats.rosco import surface_to_rosco

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                surface_to_rosco(surf, args.rosco, title=rotor.name)
            for w in caught:
                _info(f"{PROG}: warning: {args.rosco}: {w.message}")
            written.append(Path(args.rosco))
    best = surface_maximum(surf)
    n_bad = int(np.count_nonzero(~surf.converged))
    n_brake = int(np.count_nonzero(surf.converged & ~surf.windmill))
    _out(f"{rotor.name}: C_P/C_T/C_Q surface at V = {surf.wind:g} m/s, "
          f"{tsr.size} tip-speed ratios x {pitch.size} pitch angles, {surf.solve_time:.1f} s")
    _out(f"  model: {_describe_model(args, model)}")
    if best is None:
        _out("  no converged point")
    else:
        i, j = best
        rpm = surf.tsr[i] * surf.wind / model.rotor_radius * 60.0 / (2.0 * np.pi)
        _out(f"  max C_P = {surf.cp[i, j]:.5f} at tip-speed ratio {surf.tsr[i]:g}, pitch "
              f"{surf.pitch_deg[j]:g} deg ({rpm:.3f} rpm; C_T {surf.ct[i, j]:.4f})")
    if n_brake:
        _out(f"  {n_brake} point(s) have stations outside the windmill state")
    if n_bad:
        _out(f"  {n_bad} point(s) without a BEMT solution at some station (crossed out in the plot)")
    for p in written:
        _out(f"  wrote {p}")
    if best is None:
        raise SolverError("no point of the surface converged")
    return EXIT_OK


def cmd_run(args) -> int:
    """Run a problem file: a design, a schedule or a design+schedule (its ``kind``)."""
    from rotoropt.files.outfolder import check_out_arg
    from rotoropt.runs.design import run_problem

    check_out_arg(args.out)
    published = None
    if getattr(args, "reference", None):
        from rotoropt.plots.schedule import read_reference_curve

        published = read_reference_curve(args.reference)  # a bad file fails before the solve
    say = None if args.quiet else _info

    def progress(text: str) -> None:
        interrupts.check()  # stop at the next step after a Ctrl-C that CasADi swallowed
        if say:
            say(text)

    outcome = run_problem(args.problem, args.out, progress=progress, published=published,
                          force=args.force, cli=True)
    _out(outcome.describe())
    return outcome.exit_code


# --------------------------------------------------------------------------- parser


def _add_turbine(p) -> None:
    p.add_argument("turbine", metavar="TURBINE",
                   help="bundled name (e.g. IEA-15-240-RWT) or a windIO .yaml / rotoropt .toml file")
    p.add_argument("--stations", type=station_count, metavar="N",
                   help=f"resample a windIO blade at N stations (default: the file's grid; at "
                        f"most {MAX_STATIONS})")


def _add_model_options(p) -> None:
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


_FORCE_HELP = ("write into a folder that holds files rotoropt did not write (only rotoropt's "
               "own files, listed in its manifest, are replaced)")


def build_parser() -> argparse.ArgumentParser:
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of unexpected errors")
    common.add_argument("--no-compile", action="store_true", default=argparse.SUPPRESS,
                        help="use CasADi's virtual machine instead of compiled C functions "
                             "(also ROTOROPT_COMPILE=0)")
    parser = _Parser(
        prog=PROG,
        description="Wind-turbine rotor analysis by blade element momentum theory (BEMT) in CasADi.",
        epilog="Run 'rotoropt COMMAND --help' for the options of a command.",
        parents=[common],
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("polar", parents=[common], help="read, extrapolate, fit and plot a polar file",
                       description="Read a polar file (AeroDyn v15/v13 or CSV), extend it to "
                                   "-180..180 deg if needed, fit the spline the solver uses and "
                                   "print a summary.")
    p.add_argument("file", metavar="FILE", help="polar file (AeroDyn v15, AeroDyn v13 or CSV)")
    p.add_argument("--extrapolation", choices=EXTRAPOLATIONS, default="viterna",
                   help="extension of tables that do not cover ±180 deg (default viterna)")
    p.add_argument("--aspect-ratio", type=aspect_ratio_value, metavar="AR",
                   help="aspect ratio for Viterna's C_D,max = 1.11 + 0.018 AR (default: 2-D, 2.01)")
    p.add_argument("--smoothing", type=smoothing_value, default=0.0, metavar="LAM",
                   help="smoothing-spline lambda (default 0: interpolate the table)")
    p.add_argument("--stall-window", type=_stall_window, metavar="LO:HI",
                   help="angles (deg) in which the stall angle is the angle of maximum C_L "
                        "(default 0:30)")
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG) of data, table and fit")
    p.set_defaults(func=cmd_polar)

    p = sub.add_parser("show", parents=[common], help="print (and plot) a rotor",
                       description="Print a rotor's data and stations; --plot draws the planform "
                                   "and the airfoil polars.")
    _add_turbine(p)
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG) of planform and polars")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("analyze", parents=[common], help="analyse one operating point",
                       description="Solve the BEMT equations at one operating point and print "
                                   "the rotor totals and the station table (or JSON).")
    _add_turbine(p)
    g = p.add_argument_group("operating point (or --table)")
    g.add_argument("--wind", type=wind_speed, metavar="M_S",
                   help="hub-height wind speed (m/s, > 0)")
    speed = g.add_mutually_exclusive_group()
    speed.add_argument("--rpm", type=rotor_speed, metavar="RPM", help="rotor speed (rpm, >= 0)")
    speed.add_argument("--tsr", type=nonnegative_number, metavar="TSR",
                       help="tip-speed ratio (>= 0) instead of --rpm: rotor speed = "
                            "TSR x wind / rotor-plane tip radius")
    g.add_argument("--pitch", type=pitch_angle, metavar="DEG",
                   help="blade pitch (deg, positive toward feather)")
    t = p.add_argument_group("batch analysis")
    t.add_argument("--table", metavar="CSV",
                   help="analyse every row of a CSV table in one run (instead of --wind/--rpm/"
                        "--pitch); header names, case-insensitive, unit after '_' or in "
                        "brackets: wind (wind, wind_speed, v, u, ws; m_s/mps), rotor speed "
                        "(rpm, rotor_speed, omega; rpm or rad_s) or tip-speed ratio (tsr, "
                        "lambda, tip_speed_ratio), pitch (pitch, blade_pitch, theta; deg or "
                        "rad), e.g. 'wind_m_s,rpm,pitch_deg' or 'U_mps,rotor_speed_rpm,"
                        "pitch_deg'; other columns are ignored")
    t.add_argument("--out", metavar="FILE",
                   help="with --table: write the totals to FILE (.csv or .json; default: CSV "
                        "on stdout, or JSON with --json). Columns: row (line in the table), "
                        "wind_m_s, rotor_speed_rpm, tsr, pitch_deg, power_W, thrust_N, "
                        "torque_Nm, root_flap_moment_Nm, CP, CT, CQ, converged, windmill (as the "
                        "single-point JSON)")
    _add_model_options(p)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (totals and stations; with --table: the rows) "
                        "instead of tables")
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG) of the spanwise results")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("surface", parents=[common], help="C_P/C_T/C_Q over tip-speed ratio and pitch",
                       description="Solve a grid of tip-speed ratio x pitch at one wind speed; "
                                   "write cp.csv, ct.csv, cq.csv (rows: TSR, columns: pitch) "
                                   "and surface.png.")
    _add_turbine(p)
    g = p.add_argument_group("grid")
    g.add_argument("--tsr", type=parse_range, required=True, metavar="START:STOP:STEP",
                   help="tip-speed ratios (stop included when on the grid; or a,b,c or one value)")
    g.add_argument("--pitch", type=parse_range, required=True, metavar="START:STOP:STEP",
                   help="pitch angles (deg), same syntax")
    g.add_argument("--wind", type=wind_speed, default=10.0, metavar="M_S",
                   help="hub-height wind speed (m/s, default 10)")
    _add_model_options(p)
    p.add_argument("--out", default=os.path.join("results", "surface"), metavar="DIR",
                   help="output folder (default results/surface)")
    p.add_argument("--no-plot", action="store_true", help="do not write surface.png")
    p.add_argument("--force", action="store_true", help=_FORCE_HELP)
    p.add_argument("--rosco", metavar="FILE",
                   help="also write the surface as ROSCO's rotor-performance file "
                        "(Cp_Ct_Cq.txt layout: pitch columns, TSR rows, at --wind); grid "
                        "values keep 4 significant digits there")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=cmd_surface)

    p = sub.add_parser("run", parents=[common],
                       help="run a problem file (design, schedule or design+schedule)",
                       description="Solve the problem a TOML file states and write summary.json, "
                                   "tables, blade or schedule files and figures to --out "
                                   "(default results/NAME). kind = \"design\" (the default): "
                                   "chord/twist at operating points; kind = \"schedule\": the "
                                   "optimal rotor-speed and pitch schedule from cut-in to "
                                   "cut-out with AEP, shadow prices and a ROSCO Cp_Ct_Cq.txt; "
                                   "kind = \"design+schedule\": chord, twist and schedule for "
                                   "maximum AEP. Exit 0 only if the result is optimal and its "
                                   "re-analysis by the float solver agrees (for a schedule: at "
                                   "every wind speed).")
    p.add_argument("problem", metavar="PROBLEM", help="problem file (.toml)")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/NAME)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--reference", metavar="CSV",
                   help="schedule problems: draw a published curve on the power, speed/pitch "
                        "and thrust figures (CSV with a wind column such as wind_m_s or U_mps "
                        "and any of P_kW, power_W, thrust_kN, rotor_speed_rpm, pitch_deg, tsr, "
                        "tip_speed_m_s, CP, CT; units in the header)")
    p.add_argument("--force", action="store_true", help=_FORCE_HELP)
    p.set_defaults(func=cmd_run)

    from rotoropt.study.driver import add_study_parser

    add_study_parser(sub, parents=[common])
    return parser


_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d)")


def _join_negative_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--pitch -5:30:1`` → ``--pitch=-5:30:1``.

    argparse takes a value that starts with '-' for an option unless it is a
    plain negative number, so ranges such as ``-5:30:1`` would be refused.
    """
    takes_value = set()

    def collect(p):
        for action in p._actions:  # argparse keeps no public list of actions
            if action.option_strings and action.nargs != 0:
                takes_value.update(action.option_strings)
            if isinstance(action, argparse._SubParsersAction):
                for child in action.choices.values():
                    collect(child)

    collect(parser)
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (tok in takes_value and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 solver/unexpected, 2 input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(_join_negative_values(parser, argv))
        if extra:
            cmd = getattr(args, "command", None)
            prog = f"{PROG} {cmd}" if cmd else PROG
            raise UsageError(f"{cmd + ': ' if cmd else ''}unrecognized arguments: "
                             f"{' '.join(extra)} (see '{prog} --help')")
    except UsageError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    debug = debug or getattr(args, "debug", False)
    if getattr(args, "no_compile", False):
        from rotoropt import compiled

        compiled.set_enabled(False)
    if getattr(args, "func", None) is None:
        print(f"{PROG}: error: choose a command: polar, show, analyze, surface, run or study "
              f"(see '{PROG} --help')", file=sys.stderr)
        return EXIT_USAGE
    if _stdout_closed():
        print(f"{PROG}: error: standard output is closed; results would be lost (redirect it "
              "to a file or /dev/null)", file=sys.stderr)
        return EXIT_FAILURE
    with interrupts.handling():
        try:
            code = int(args.func(args))
            interrupts.check()
            return code
        except KeyboardInterrupt as exc:  # Interrupted too
            return _interrupted(exc)
        except InputError as exc:
            _fail(exc, debug)
            return EXIT_USAGE
        except (SolverError, EnvironmentFault) as exc:
            if interrupts.received():
                return _interrupted(exc)
            _fail(exc, debug)
            return EXIT_FAILURE
        except RotoroptError as exc:
            if interrupts.looks_interrupted(exc):
                return _interrupted(exc)
            _fail(exc, debug)
            return EXIT_FAILURE
        except OSError as exc:
            if interrupts.received():
                return _interrupted(exc)
            if debug:
                traceback.print_exc()
            # an environment fault: name the path the operating system refused
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            print(f"{PROG}: error: {where}{exc.strerror or _one_line(exc)}", file=sys.stderr)
            return EXIT_FAILURE
        except MemoryError:
            print(f"{PROG}: error: out of memory (reduce the grid, stations or sectors)",
                  file=sys.stderr)
            return EXIT_FAILURE
        except Exception as exc:  # noqa: BLE001 - the one place that turns bugs into one line
            if interrupts.looks_interrupted(exc):
                # CasADi wraps a Ctrl-C inside a mapped call in a RuntimeError
                return _interrupted(exc)
            if debug:
                traceback.print_exc()
            hint = "" if debug else " (run with --debug to see the traceback)"
            print(f"{PROG}: error: unexpected {type(exc).__name__}: {_one_line(exc)}{hint}",
                  file=sys.stderr)
            return EXIT_FAILURE


def _stdout_closed() -> bool:
    """True when the shell started us with stdout closed (``>&-``)."""
    out = sys.stdout
    if out is None:
        return True
    try:
        fd = out.fileno()
    except (AttributeError, ValueError, io.UnsupportedOperation):
        return False  # captured (tests) or replaced: writable
    try:
        os.fstat(fd)
    except OSError:
        return True
    return False


def _interrupted(exc: BaseException | None = None) -> int:
    code = interrupts.exit_code(exc if isinstance(exc, interrupts.Interrupted) else None)
    with_what = "SIGTERM" if code == interrupts.EXIT_SIGTERM else "Ctrl-C"
    print(f"\n{PROG}: interrupted ({with_what}); no result was written (a study keeps its "
          "finished points: run again to resume)", file=sys.stderr)
    return code


def _fail(exc: Exception, debug: bool) -> None:
    if debug:
        traceback.print_exc()
    print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
