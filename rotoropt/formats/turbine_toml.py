"""rotoropt's own turbine file: a small TOML file describing one rotor.

The file gives what a BEMT analysis needs and nothing else: blade count, radii,
cone, tilt, hub height, air properties, the blade stations and the polar file
of each airfoil. Paths are relative to the TOML file. Every key is checked:
an unknown key (a typo such as ``tip_radious``), a value of the wrong type, a
missing required key or a file that does not exist is an
:class:`~rotoropt.errors.InputError` naming the TOML file and the key. The keys are
declared once, in :mod:`rotoropt.formats.turbine_schema` (checked by the strict reader of
:mod:`rotoropt.files.schema`); ``docs/reference/turbine-file.md`` lists them all.

Format (``format_version = 1``)
-------------------------------
.. code-block:: toml

    format_version = 1            # optional; 1 is the only version
    name = "NREL 5-MW"            # optional; default the file name
    description = "..."           # optional

    [rotor]
    blades = 3                    # required, whole number >= 1
    hub_radius = 1.5              # required, m (span of the blade root)
    tip_radius = 63.0             # m; optional, default the last station's span
    precone_deg = 2.5             # CCBlade's sign (see below); default 0
    tilt_deg = 5.0                # CCBlade's sign, positive nose-up; default 0
    hub_height = 90.0             # m; default rotoropt's 100 m (used with shear)
    # instead of precone_deg / tilt_deg, the OpenFAST (ElastoDyn) numbers may
    # be copied as they are; the reader changes their sign:
    # openfast_precone_deg = -2.5   (ElastoDyn PreCone)
    # openfast_shaft_tilt_deg = -5  (ElastoDyn ShftTilt)

    [environment]                 # optional table, all keys optional
    rho = 1.225                   # kg/m^3
    mu = 1.81206e-5               # kg/(m s)
    shear_exponent = 0.0

    [blade]                       # either an AeroDyn v15 blade file ...
    aerodyn_blade = "NRELOffshrBsline5MW_AeroDyn_blade.dat"
    airfoil_files = ["Cylinder1.dat", "Cylinder2.dat", "DU40_A17.dat"]  # BlAFID order

    # ... or the stations inline (one value per station):
    # span = [...]                # m from the rotor centre, strictly increasing
    # chord = [...]               # m, > 0
    # twist_deg = [...]           # deg, positive toward feather
    # precurve = [...]            # m, optional (out of plane, positive downwind)
    # presweep = [...]            # m, optional (in plane, toward the trailing edge)
    # relative_thickness = [...]  # t/c fractions, optional
    # airfoil = ["circular", {circular = 0.25, SNL-FFA-W3-500 = 0.75}, ...]

    [[airfoils]]                  # one table per airfoil named in blade.airfoil
    name = "SNL-FFA-W3-500"
    file = "../../airfoils/IEA-15-240-RWT/SNL-FFA-W3-500.dat"  # AeroDyn v15/v13 or CSV
    relative_thickness = 0.5      # optional

    [polars]                      # optional: how the tables become the solver's polars
    extrapolation = "viterna"     # "viterna" | "flat-plate" | "none" (tables already ±180°)
    stall_delay = "none"          # "none" | "snel" | "du-selig" (per station, 3-D rotation)
    reynolds = "nearest"          # "nearest" | "interpolate" (in ln Re) between tables
    # aspect_ratio, cd_max, aspect_ratio_correction, reynolds_number, design_tsr,
    # design_wind, smoothing, blend: see rotoropt.sections.PolarOptions

    [info]                        # optional, free-form: copied into Rotor.info

**Per-station airfoils** (``blade.airfoil``): each entry is either a name
(the station uses that airfoil) or an inline table ``{name = weight, ...}``
blending airfoils with weights >= 0 that sum to 1, e.g.
``{FFA-W3-301 = 0.7, FFA-W3-330blend = 0.3}`` (names with characters other
than letters, digits, ``-`` and ``_`` are quoted: ``{"DU 40" = 1.0}``).

**AeroDyn blade file**: station span ``s = hub_radius + BlSpn``; ``precurve =
BlCrvAC`` (AeroDyn: out-of-plane offset, positive downwind, negative for the
usual upwind prebend), ``presweep = BlSwpAC``, ``twist = BlTwist`` (positive
toward feather), ``chord = BlChord``, and node ``k`` uses
``airfoil_files[BlAFID[k] - 1]``, named after the file's stem.

**Signs**: ``precone_deg`` and ``tilt_deg`` follow CCBlade, the convention of
:class:`~rotoropt.rotor.Rotor`: the NREL 5-MW, whose blades cone upwind away
from the tower, is ``precone_deg = 2.5`` in CCBlade's example, and its ElastoDyn
file has ``PreCone = -2.5`` and ``ShftTilt = -5``. The ``openfast_*`` keys take
the ElastoDyn numbers and negate them.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from rotoropt.errors import InputError
from rotoropt.files.schema import validate
from rotoropt.files.tomlfile import read_toml
from rotoropt.formats.turbine_schema import (
    FORMAT_VERSION,
    BladeTable,
    EnvironmentTable,
    TurbineFile,
)
from rotoropt.polars.table import Airfoil
from rotoropt.rotor import Blade, Environment, Rotor, StationAirfoils
from rotoropt.sections import polar_options_from_table

__all__ = [
    "FORMAT_VERSION",
    "read_turbine_toml",
    "write_turbine_toml",
]

_BLENDS = ("thickness", "nearest")
_INLINE_KEYS = ("span", "chord", "twist_deg", "precurve", "presweep", "relative_thickness",
                "airfoil")
# A station within this fraction of R outside [R_hub, R] is round-off, not an error.
_SPAN_TOL = 1e-9


class _Files:
    """The TOML file's folder (paths are relative to it), its errors and the notes of what
    it reads."""

    def __init__(self, source: str, folder: Path) -> None:
        self.source = source
        self.folder = folder
        self.notes: list[str] = []

    def error(self, message: str, key: str, value: Any = None) -> InputError:
        return InputError(message, source=self.source, field=key, value=value)

    def path(self, given: Any, key: str) -> Path:
        if not isinstance(given, str) or not given.strip():
            raise self.error("must be a file name (string)", key, given)
        p = Path(given)
        resolved = p if p.is_absolute() else self.folder / p
        if not resolved.is_file():
            what = "is a directory, not a file" if resolved.is_dir() else "file not found"
            raise self.error(f"{what}: {resolved} (paths are relative to the TOML file)", key,
                             given)
        return resolved


def _read_polar(path: Path, name: str | None, key: str, rd: _Files) -> Airfoil:
    from rotoropt.formats.polarfile import read_polar_file

    try:
        return read_polar_file(path, name=name)
    except InputError as exc:
        if exc.source is None:
            raise rd.error(exc.message, key, exc.value) from exc
        raise


def _station_airfoil(entry: Any, i: int, rd: _Files) -> StationAirfoils:
    key = f"blade.airfoil[{i}]"
    if isinstance(entry, str):
        return ((entry, 1.0),)
    if isinstance(entry, dict) and entry:
        pairs = []
        for name, w in entry.items():
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not np.isfinite(w) \
                    or w < 0:
                raise rd.error(f"station {i + 1}: weight of '{name}' must be a number >= 0",
                               key, w)
            pairs.append((str(name), float(w)))
        total = sum(w for _, w in pairs)
        if abs(total - 1.0) > 1e-6:
            raise rd.error(f"station {i + 1}: airfoil weights must sum to 1 (sum {total:g})",
                           key, entry)
        # Zero weights carry no information; dropping them keeps names tidy.
        return tuple(p for p in pairs if p[1] > 0.0)
    raise rd.error(f"station {i + 1}: expected an airfoil name or a table "
                   "{name = weight, ...}", key, entry)


def _environment(t: EnvironmentTable, rd: _Files) -> Environment:
    try:
        return Environment(**t.given_values())
    except InputError as exc:
        raise rd.error(exc.message, f"environment.{exc.field}", exc.value) from exc


def _aerodyn_blade(blade: BladeTable, hub_radius: float, rd: _Files
                   ) -> tuple[dict[str, Any], dict[str, Airfoil]]:
    from rotoropt.formats.aerodyn_blade import read_aerodyn_blade

    table = read_aerodyn_blade(rd.path(blade.aerodyn_blade, "blade.aerodyn_blade"))
    rd.notes.extend(table.notes)
    files = blade.airfoil_files
    if files is None:
        raise rd.error("missing key (the polar files in BlAFID order)", "blade.airfoil_files")
    if not files:
        raise rd.error("must be a non-empty array of file names", "blade.airfoil_files", files)
    airfoils: list[Airfoil] = []
    by_name: dict[str, int] = {}
    for i, given in enumerate(files):
        key = f"blade.airfoil_files[{i}]"
        af = _read_polar(rd.path(given, key), None, key, rd)
        if af.name in by_name:
            raise rd.error(f"two airfoil files are both named '{af.name}' (entries "
                           f"{by_name[af.name] + 1} and {i + 1}); names come from file stems",
                           key, given)
        by_name[af.name] = i
        airfoils.append(af)
    top = int(table.af_id.max())
    if top > len(airfoils):
        raise rd.error(f"the blade file uses BlAFID up to {top} but only {len(airfoils)} "
                       "airfoil files are listed", "blade.airfoil_files", len(airfoils))
    stations = tuple(((airfoils[k - 1].name, 1.0),) for k in table.af_id)
    geometry = {
        "span": hub_radius + np.asarray(table.span, dtype=float),
        "chord": np.asarray(table.chord, dtype=float),
        "twist_deg": np.asarray(table.twist_deg, dtype=float),
        "precurve": np.asarray(table.curve_ac, dtype=float),
        "presweep": np.asarray(table.sweep_ac, dtype=float),
        "relative_thickness": None,
        "airfoils": stations,
        "span_key": "blade.aerodyn_blade",
    }
    return geometry, {af.name: af for af in airfoils}


def _inline_blade(doc: TurbineFile, rd: _Files) -> tuple[dict[str, Any], dict[str, Airfoil]]:
    blade = doc.blade
    if blade.airfoil_files is not None:
        raise rd.error("blade.airfoil_files goes with blade.aerodyn_blade; with inline stations "
                       "give [[airfoils]] tables", "blade.airfoil_files")
    if blade.span is None:
        raise rd.error("missing key", "blade.span")
    span = np.asarray(blade.span, dtype=float)
    n = span.size
    if n < 2:
        raise rd.error("a blade needs at least 2 stations", "blade.span", n)
    arrays: dict[str, np.ndarray | None] = {"span": span}
    for key in ("chord", "twist_deg", "precurve", "presweep", "relative_thickness"):
        values = getattr(blade, key)
        if values is None and key in ("chord", "twist_deg"):
            raise rd.error("missing key", f"blade.{key}")
        arr = None if values is None else np.asarray(values, dtype=float)
        if arr is not None and arr.size != n:
            raise rd.error(f"has {arr.size} values but blade.span has {n} (one per station)",
                           f"blade.{key}", arr.size)
        arrays[key] = arr
    tc = arrays["relative_thickness"]
    if tc is not None:
        bad = np.flatnonzero((tc <= 0) | (tc > 1))
        if bad.size:
            i = int(bad[0])
            raise rd.error(f"station {i + 1}: relative thickness must be a fraction in (0, 1]",
                           f"blade.relative_thickness[{i}]", float(tc[i]))
    entries = blade.airfoil
    if entries is None:
        raise rd.error("missing key (the airfoil of each station)", "blade.airfoil")
    if len(entries) != n:
        raise rd.error(f"has {len(entries)} entries but blade.span has {n} (one per station)",
                       "blade.airfoil", len(entries))
    stations = tuple(_station_airfoil(e, i, rd) for i, e in enumerate(entries))

    if doc.airfoils is None:
        raise rd.error("missing [[airfoils]] tables (name and polar file of each airfoil)",
                       "airfoils")
    airfoils: dict[str, Airfoil] = {}
    for i, t in enumerate(doc.airfoils):
        prefix = f"airfoils[{i}]"
        if t.name in airfoils:
            raise rd.error(f"airfoil '{t.name}' is defined twice", f"{prefix}.name", t.name)
        af = _read_polar(rd.path(t.file, f"{prefix}.file"), t.name, f"{prefix}.file", rd)
        if t.relative_thickness is not None:
            af = replace(af, relative_thickness=t.relative_thickness)
        airfoils[t.name] = af
    for i, st in enumerate(stations):
        for name, _ in st:
            if name not in airfoils:
                raise rd.error(f"station {i + 1}: no polar defines airfoil '{name}' (known: "
                               f"{', '.join(airfoils) or 'none'})", f"blade.airfoil[{i}]", name)
    geometry = dict(arrays)
    geometry["airfoils"] = stations
    geometry["span_key"] = "blade.span"
    return geometry, airfoils


def _check_stations(geo: Mapping[str, Any], hub_radius: float, tip_radius: float,
                    rd: _Files) -> None:
    span, key = geo["span"], geo["span_key"]
    steps = np.diff(span)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise rd.error(f"station span must be strictly increasing (station {i + 1}: "
                       f"{span[i - 1]:g} then {span[i]:g} m)", key, float(span[i]))
    tol = _SPAN_TOL * max(tip_radius, 1.0)
    out = np.flatnonzero((span < hub_radius - tol) | (span > tip_radius + tol))
    if out.size:
        i = int(out[0])
        raise rd.error(f"station {i + 1} lies outside [hub_radius, tip_radius] = "
                       f"[{hub_radius:g}, {tip_radius:g}] m", key, float(span[i]))
    chord = geo["chord"]
    bad = np.flatnonzero(chord <= 0)
    if bad.size:
        i = int(bad[0])
        ckey = "blade.chord" if key == "blade.span" else "blade.aerodyn_blade"
        raise rd.error(f"chord must be > 0 (station {i + 1}, span {span[i]:g} m)", ckey,
                       float(chord[i]))


def read_turbine_toml(
    path: str | os.PathLike[str],
    *,
    source: str | None = None,
    airfoil_blend: str | None = None,
) -> Rotor:
    """Read a rotoropt TOML turbine file (keys: ``docs/reference/turbine-file.md``).

    Parameters
    ----------
    path
        The ``.toml`` file.
    source
        Name used in messages (default: the path as given).
    airfoil_blend
        ``None`` or ``"thickness"`` keep the blends the file gives;
        ``"nearest"`` gives each station only its largest-weight airfoil.

    Returns
    -------
    Rotor
        ``Rotor.info`` holds the file's ``[info]`` table plus ``format``,
        ``file``, ``source`` and ``notes``.

    Raises
    ------
    InputError
        Naming the TOML file and the key for unknown keys, wrong types,
        missing keys, missing files, chord <= 0, hub radius >= tip radius,
        stations outside [R_hub, R] or not increasing, and airfoil names no
        polar defines.
    """
    src = os.fspath(path) if source is None else source
    p = Path(path)
    if airfoil_blend is not None and airfoil_blend not in _BLENDS:
        raise InputError(f"airfoil_blend must be one of {', '.join(_BLENDS)}", source=src,
                         field="airfoil_blend", value=airfoil_blend)
    raw = read_toml(p, src)
    doc = validate(TurbineFile, raw, source=src)
    rd = _Files(src, p.resolve().parent)
    name = doc.name or p.stem
    r = doc.rotor
    rotor_kw: dict[str, Any] = {"n_blades": r.blades, "hub_radius": r.hub_radius,
                                "precone_deg": r.angle("precone_deg", "openfast_precone_deg"),
                                "tilt_deg": r.angle("tilt_deg", "openfast_shaft_tilt_deg")}
    if r.hub_height is not None:
        rotor_kw["hub_height"] = r.hub_height
    environment = _environment(doc.environment, rd)
    blade = doc.blade
    hub_radius = r.hub_radius
    if blade.aerodyn_blade is not None:
        mixed = [k for k in _INLINE_KEYS if getattr(blade, k) is not None]
        if mixed:
            raise rd.error(f"blade.{mixed[0]} cannot be combined with blade.aerodyn_blade "
                           "(give the stations either inline or as an AeroDyn blade file)",
                           f"blade.{mixed[0]}")
        if doc.airfoils is not None:
            raise rd.error("[[airfoils]] tables go with inline stations; with "
                           "blade.aerodyn_blade list the polars in blade.airfoil_files",
                           "airfoils")
        geo, airfoils = _aerodyn_blade(blade, hub_radius, rd)
    else:
        geo, airfoils = _inline_blade(doc, rd)
    tip_radius = r.tip_radius
    if tip_radius is None:
        tip_radius = float(geo["span"][-1])
    if hub_radius >= tip_radius:
        raise rd.error(f"hub_radius must be smaller than the tip radius ({tip_radius:g} m)",
                       "rotor.hub_radius", hub_radius)
    _check_stations(geo, hub_radius, tip_radius, rd)

    stations = geo["airfoils"]
    if airfoil_blend == "nearest":
        stations = tuple(((max(st, key=lambda x: x[1])[0], 1.0),) for st in stations)

    info_table = raw.get("info") or {}
    notes = list(info_table.get("notes", [])) if isinstance(info_table.get("notes"), list) \
        else []
    notes += rd.notes
    for af in airfoils.values():
        notes.extend(af.notes)
    info = dict(info_table)
    info.update({"format": "rotoropt-turbine", "format_version": FORMAT_VERSION,
                 "file": p.name, "source": src, "notes": notes})
    if airfoil_blend is not None:
        info["airfoil_blend"] = airfoil_blend
    if doc.polars is not None:
        rotor_kw["polar_options"] = polar_options_from_table(raw["polars"], source=src)

    bl = Blade(
        span=geo["span"], chord=geo["chord"], twist_deg=geo["twist_deg"], airfoils=stations,
        relative_thickness=geo["relative_thickness"], precurve=geo["precurve"],
        presweep=geo["presweep"], source=src,
    )
    return Rotor(blade=bl, airfoils=airfoils, tip_radius=tip_radius, name=name, source=src,
                 environment=environment, info=info, control=info.pop("control", None), **rotor_kw)


# --------------------------------------------------------------------------- writer

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE_KEY.fullmatch(k) else json.dumps(k)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        # repr is the shortest text that reads back to the same double.
        return repr(float(v))
    if isinstance(v, str):
        # A JSON string literal is a valid TOML basic string (same escapes).
        return json.dumps(v)
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _value(v: Any) -> str:
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_key(str(k))} = {_value(x)}" for k, x in v.items()
                               if x is not None) + "}"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return _scalar(v)


def _array_lines(key: str, values: Sequence[float], per_line: int = 4) -> list[str]:
    vals = [_scalar(float(v)) for v in values]
    lines = [f"{key} = ["]
    for i in range(0, len(vals), per_line):
        lines.append("    " + ", ".join(vals[i:i + per_line]) + ",")
    lines.append("]")
    return lines


def _table_lines(header: str, table: Mapping[str, Any]) -> list[str]:
    """A free-form table: plain keys first, then sub-tables as [header.sub] (TOML order)."""
    plain = {k: v for k, v in table.items() if not isinstance(v, Mapping) and v is not None}
    subs = {k: v for k, v in table.items() if isinstance(v, Mapping)}
    lines = ["", f"[{header}]"]
    lines += [f"{_key(str(k))} = {_value(v)}" for k, v in plain.items()]
    for k, v in subs.items():
        lines += _table_lines(f"{header}.{_key(str(k))}", v)
    return lines


def write_turbine_toml(
    rotor: Rotor,
    path: str | os.PathLike[str],
    *,
    airfoil_files: Mapping[str, str | os.PathLike[str]],
    info: Mapping[str, Any] | None = None,
    header: str = "",
) -> Path:
    """Write a rotor as a TOML turbine file with its stations inline.

    Numbers are written with Python's shortest round-trip text, so reading
    the file back gives the same stations bit for bit.

    Parameters
    ----------
    rotor
        The rotor to write.
    path
        Output ``.toml`` file.
    airfoil_files
        Polar file of every airfoil the blade uses; written relative to the
        TOML file's folder (the files themselves are not written here).
    info
        Optional ``[info]`` table (scalars, arrays, nested tables).
    header
        Comment lines for the top of the file.

    Returns
    -------
    Path
        The file written.
    """
    out = Path(path)
    folder = out.resolve().parent
    missing = [n for n in rotor.blade.airfoil_names if n not in airfoil_files]
    if missing:
        raise InputError("no polar file given for an airfoil the blade uses",
                         source=os.fspath(path), field="airfoil_files", value=missing[0])
    b = rotor.blade
    lines = [f"# {c}" if c else "#" for c in header.splitlines()]
    lines += [f"format_version = {FORMAT_VERSION}", f"name = {_scalar(rotor.name)}", "",
              "[rotor]",
              f"blades = {rotor.n_blades}",
              f"hub_radius = {_scalar(rotor.hub_radius)}  # m",
              f"tip_radius = {_scalar(rotor.tip_radius)}  # m",
              f"precone_deg = {_scalar(rotor.precone_deg)}  # CCBlade sign",
              f"tilt_deg = {_scalar(rotor.tilt_deg)}  # CCBlade sign, nose-up positive",
              f"hub_height = {_scalar(rotor.hub_height)}  # m",
              "",
              "[environment]",
              f"rho = {_scalar(rotor.environment.rho)}  # kg/m^3",
              f"mu = {_scalar(rotor.environment.mu)}  # kg/(m s)",
              f"shear_exponent = {_scalar(rotor.environment.shear_exponent)}",
              "",
              "[blade]",
              f"# {b.n_stations} stations; span s from the rotor centre (m)"]
    lines += _array_lines("span", b.span)
    lines += _array_lines("chord", b.chord)
    lines += _array_lines("twist_deg", b.twist_deg)
    if np.any(b.precurve != 0):
        lines += _array_lines("precurve", b.precurve)
    if np.any(b.presweep != 0):
        lines += _array_lines("presweep", b.presweep)
    if b.relative_thickness is not None:
        lines += _array_lines("relative_thickness", b.relative_thickness)
    lines.append("airfoil = [")
    for i, st in enumerate(b.airfoils):
        entry = _scalar(st[0][0]) if len(st) == 1 else \
            "{" + ", ".join(f"{json.dumps(n)} = {_scalar(w)}" for n, w in st) + "}"
        lines.append(f"    {entry},  # station {i + 1}, s = {b.span[i]:.3f} m")
    lines.append("]")
    for name in b.airfoil_names:
        af = rotor.airfoils[name]
        rel = Path(os.path.relpath(Path(airfoil_files[name]).resolve(), folder)).as_posix()
        lines += ["", "[[airfoils]]", f"name = {_scalar(name)}", f"file = {_scalar(rel)}"]
        if af.relative_thickness is not None:
            lines.append(f"relative_thickness = {_scalar(af.relative_thickness)}")
    if info:
        lines += _table_lines("info", info)
    try:
        out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write the file ({exc.strerror or exc})",
                         source=os.fspath(path)) from exc
    return out
