"""From a rotor's airfoils to one fitted polar per blade station.

The preparation chain, per station:

1. pick the Reynolds table (``reynolds="nearest"``) or interpolate between the
   two neighbouring tables linearly in ln Re (``"interpolate"``) at the
   station's design Reynolds number (``reynolds_number`` if given, else
   ρ W c / μ at the design tip-speed ratio and wind speed of the options);
2. optional finite-aspect-ratio pre-stall correction (A.60–A.62);
3. optional 3-D rotational augmentation (Snel, Du–Selig, Du–Selig–Eggers). By
   default it follows the operating point: the increments ΔC_L(α), ΔC_D(α) are
   fitted per station on the same grid (step 6) and the factor f(c/r, λ_r) is
   evaluated inside the BEMT residual (:mod:`rotoropt.polars.stall_delay`);
   ``stall_delay_form = "preprocessed"`` corrects the tables once at
   ``design_tsr`` instead (AirfoilPrep's and CCBlade's ``correction3D``);
4. extrapolation to −180…180° (Viterna–Corrigan or flat plate) unless the
   table already covers the full range;
5. resampling on a grid shared by all stations and blending by the blade's
   weights (relative thickness);
6. one C² spline fit per station on the shared knots
   (:class:`rotoropt.polars.fit.SplineTable`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from rotoropt.errors import InputError
from rotoropt.polars.fit import SplineTable, resample, union_grid
from rotoropt.polars.options import (
    PolarOptions,
)
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Rotor


def select_table(airfoil: Airfoil, re: float | None, mode: str) -> Polar:
    """The table at Reynolds number ``re``: nearest, or interpolated in ln Re."""
    polars = airfoil.polars
    if len(polars) == 1 or re is None:
        # one table (its Re may be unknown), or no Reynolds number to choose by
        return polars[0]
    res = np.array([p.re for p in polars])
    if mode == "nearest":
        return polars[int(np.argmin(np.abs(np.log(res / re))))]
    if re <= res[0]:
        return polars[0]
    if re >= res[-1]:
        return polars[-1]
    j = int(np.searchsorted(res, re)) - 1
    lo, hi = polars[j], polars[j + 1]
    w = (np.log(re) - np.log(lo.re)) / (np.log(hi.re) - np.log(lo.re))
    grid = np.union1d(lo.alpha_deg, hi.alpha_deg)
    grid = grid[(grid >= max(lo.alpha_deg[0], hi.alpha_deg[0]))
                & (grid <= min(lo.alpha_deg[-1], hi.alpha_deg[-1]))]

    def mix(name):
        a = getattr(lo, name)
        b = getattr(hi, name)
        if a is None or b is None:
            return None
        return (1 - w) * np.interp(grid, lo.alpha_deg, a) + w * np.interp(grid, hi.alpha_deg, b)

    return Polar(grid, mix("cl"), mix("cd"), mix("cm"), re=float(re),
                 source=f"{airfoil.source} (Re {lo.re:.3g}..{hi.re:.3g} at {re:.3g})")


def blade_aspect_ratio(rotor: Rotor) -> float:
    """Blade aspect ratio (R − R_hub)² / planform area, the usual definition for Viterna."""
    b = rotor.blade
    area = float(np.trapezoid(b.chord, b.span)) if hasattr(np, "trapezoid") else float(
        np.trapz(b.chord, b.span))
    return (rotor.tip_radius - rotor.hub_radius) ** 2 / area


def _extrapolate(polar: Polar, options: PolarOptions, aspect_ratio: float) -> Polar:
    if polar.is_full_range or options.extrapolation == "none":
        return polar
    from rotoropt.polars import poststall

    if options.extrapolation == "viterna":
        # as CCBlade and AirfoilPrep: keep every data row and start Viterna at the last one
        return poststall.viterna_extrapolate(polar, aspect_ratio=aspect_ratio,
                                             cd_max=options.cd_max,
                                             alpha_stall_deg=float(polar.alpha_deg[-1]))
    return poststall.flat_plate_extrapolate(polar)


def station_polars(rotor: Rotor, options: PolarOptions | None = None) -> SplineTable:
    """Fitted polars for every station of the rotor's blade (one section per station)."""
    options = options or PolarOptions()
    b = rotor.blade
    env = rotor.environment
    ar = options.aspect_ratio or blade_aspect_ratio(rotor)
    omega = options.design_tsr * options.design_wind / rotor.rotor_radius
    per_station: list[list[tuple[Polar, float]]] = []
    labels = []
    cache: dict[tuple, tuple] = {}
    delay = options.stall_delay
    if delay is not None and not hasattr(delay, "operating_factors"):
        delay = None  # NoStallDelay
    pre = delay is not None and options.stall_delay_form == "preprocessed"
    live = delay is not None and not pre
    increments: list[list[tuple[Any, float]]] = []
    for i, st in enumerate(b.airfoils):
        if options.blend == "nearest":
            st = ((max(st, key=lambda x: x[1])[0], 1.0),)
        re = options.reynolds_number
        if re is None:
            w = np.hypot(options.design_wind, omega * b.span[i])
            re = env.rho * w * b.chord[i] / env.mu
        parts = []
        deltas = []
        for name, weight in st:
            if weight == 0.0:
                continue
            af = rotor.airfoils[name]
            table = select_table(af, re, options.reynolds)
            key = (name, id(table), table.re)
            if not pre and key in cache:
                parts.append((cache[key][0], weight))
                deltas.append((cache[key][1], weight))
                continue
            p = table
            if options.aspect_ratio_correction:
                from rotoropt.polars import poststall

                p = poststall.aspect_ratio_correction(p, ar)
            given = p
            if pre:
                p = delay.apply(
                    p, r_over_R=b.span[i] / rotor.tip_radius, chord_over_r=b.chord[i] / b.span[i],
                    tsr=options.design_tsr,
                )
            p = _extrapolate(p, options, ar)
            # operating-point form: increments per unit factor on the full-range 2-D
            # table, the attached lift line from the table as given
            inc = delay.increment_table(p, line_from=given) if live else None
            if not pre:
                # the entry holds the table itself, so its id() is not reused while cached
                # (an interpolated table is a new object per station)
                cache[key] = (p, inc, table)
            parts.append((p, weight))
            deltas.append((inc, weight))
        per_station.append(parts)
        increments.append(deltas)
        labels.append(" + ".join(f"{w:.2f} {n}" if w < 1 else n for n, w in st if w > 0))
    grid = union_grid([p.alpha_deg for parts in per_station for p, _ in parts])
    tables = []
    resampled: dict[int, tuple] = {}
    for parts in per_station:
        cl = np.zeros_like(grid)
        cd = np.zeros_like(grid)
        cm = np.zeros_like(grid)
        for p, w in parts:
            key = id(p)
            if key not in resampled:
                resampled[key] = resample(p, grid)
            pl, pd, pm = resampled[key]
            cl += w * pl
            cd += w * pd
            cm += w * pm
        tables.append((cl, cd, cm))
    table = SplineTable.fit(tables, grid, labels, smoothing=options.smoothing)
    if tuple(options.stall_search_deg) != tuple(table.stall_search_deg):
        table = dataclasses.replace(table, stall_search_deg=tuple(options.stall_search_deg),
                                    alpha_stall=None)
    if options.stall_angle_deg:
        table = _override_stall(table, rotor, dict(options.stall_angle_deg))
    if live:
        dtables = []
        for deltas in increments:
            dl = np.zeros_like(grid)
            dd = np.zeros_like(grid)
            for inc, w in deltas:
                if inc is None:
                    continue
                a_deg, il, idd = inc
                dl += w * np.interp(grid, a_deg, il, left=0.0, right=0.0)
                dd += w * np.interp(grid, a_deg, idd, left=0.0, right=0.0)
            dtables.append((dl, dd))
        table = table.with_stall_delay(delay, dtables, grid)
    if options.frictionless:
        table = dataclasses.replace(table, drag_factor=0.0)
    return table


def _override_stall(table: SplineTable, rotor: Rotor, angles: dict) -> SplineTable:
    unknown = sorted(set(angles) - set(rotor.airfoils))
    if unknown:
        raise InputError(f"no airfoil '{unknown[0]}' on this rotor (known: "
                         f"{', '.join(sorted(rotor.airfoils))})", source=rotor.source,
                         field=f"polars.stall_angle_deg.{unknown[0]}")
    out = np.array(table.alpha_stall, float)
    for i, name in enumerate(rotor.blade.dominant_airfoil()):
        if name in angles:
            out[i] = np.radians(angles[name])
    return dataclasses.replace(table, alpha_stall=out)


_OPTION_TYPES = {
    "extrapolation": str, "aspect_ratio": float, "cd_max": float,
    "aspect_ratio_correction": bool, "stall_delay": str, "reynolds": str,
    "reynolds_number": float, "design_tsr": float, "design_wind": float, "smoothing": float,
    "blend": str, "frictionless": bool, "stall_delay_form": str, "stall_search_deg": list,
    "stall_angle_deg": dict,
}
STALL_DELAYS = ("none", "snel", "du-selig", "du-selig-eggers")


def stall_delay_model(name: str) -> Any:
    """The stall-delay object called ``name`` (one of :data:`STALL_DELAYS`; ``none`` → None)."""
    from rotoropt.polars import stall_delay as sd

    models = {"none": None, "snel": sd.Snel(), "du-selig": sd.DuSelig(),
              "du-selig-eggers": sd.DuSeligEggers()}
    if name not in models:
        raise InputError(f"must be one of {', '.join(STALL_DELAYS)}", field="stall_delay",
                         value=name)
    return models[name]


def polar_options_from_table(table: dict, *, source: str | None = None,
                             prefix: str = "polars") -> PolarOptions:
    """A ``[polars]`` table of a turbine or problem file → :class:`PolarOptions`.

    Keys are the field names of :class:`PolarOptions`; ``stall_delay`` is one of
    ``none``, ``snel``, ``du-selig``, ``du-selig-eggers``; ``stall_search_deg`` is
    ``[low, high]``; ``stall_angle_deg`` a table ``{airfoil = deg}``. Unknown keys
    and wrong types are rejected with the file and key named.
    """
    kw = {}
    for key, value in table.items():
        where = f"{prefix}.{key}"
        if key not in _OPTION_TYPES:
            raise InputError(f"unknown key '{where}'; known: {', '.join(_OPTION_TYPES)}",
                             source=source, field=where)
        want = _OPTION_TYPES[key]
        if want is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError("must be a number", source=source, field=where, value=value)
            value = float(value)
        elif not isinstance(value, want):
            raise InputError(f"must be a {want.__name__}", source=source, field=where, value=value)
        kw[key] = value
    delay = kw.pop("stall_delay", "none")
    if delay not in STALL_DELAYS:
        raise InputError(f"must be one of {', '.join(STALL_DELAYS)}", source=source,
                         field=f"{prefix}.stall_delay", value=delay)
    kw["stall_delay"] = stall_delay_model(delay)
    if "stall_search_deg" in kw:
        win = kw["stall_search_deg"]
        if len(win) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                for v in win):
            raise InputError("must be [low, high] in deg", source=source,
                             field=f"{prefix}.stall_search_deg", value=win)
        kw["stall_search_deg"] = (float(win[0]), float(win[1]))
    if "stall_angle_deg" in kw:
        pairs = []
        for name, deg in kw["stall_angle_deg"].items():
            if isinstance(deg, bool) or not isinstance(deg, (int, float)):
                raise InputError("must be a number (deg)", source=source,
                                 field=f"{prefix}.stall_angle_deg.{name}", value=deg)
            pairs.append((str(name), float(deg)))
        kw["stall_angle_deg"] = tuple(pairs)
    try:
        return PolarOptions(**kw)
    except InputError as exc:
        raise InputError(exc.message, source=source, field=exc.field, value=exc.value) from None
