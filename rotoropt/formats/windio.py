"""windIO turbine files (v1 and v2) read into a :class:`~rotoropt.rotor.Rotor`.

windIO is the field's YAML description of a whole turbine. rotoropt reads the
parts a BEMT analysis needs: blade count, hub, cone, tilt, hub height, the
blade's outer shape and reference axis, and the airfoil polars.

Versions
--------
The version is detected from ``windIO_version`` (``'2.0'``...) or, when that
key is absent, from the blade: ``components.blade.outer_shape`` is v2,
``components.blade.outer_shape_bem`` is v1.

========================  =====================================  ======================================
quantity                  v2 (windIO 2.x schema)                 v1
========================  =====================================  ======================================
chord, twist              ``blade.outer_shape.chord/twist``,     ``blade.outer_shape_bem.chord/twist``,
                          twist in **degrees**                   twist in **radians**
relative thickness        ``blade.outer_shape.rthick``           from the airfoils at their positions
airfoil positions         ``outer_shape.airfoils[i]`` with       ``outer_shape_bem.airfoil_position``
                          ``name``, ``spanwise_position``        ``{grid, labels}``
reference axis            ``blade.reference_axis.{x,y,z}``       ``outer_shape_bem.reference_axis``
polars                    ``airfoils[i].polars[j].re_sets[k]``,  ``airfoils[i].polars[j]`` with ``re``,
                          ``cl/cd/cm`` grids in **degrees**      ``c_l/c_d/c_m`` grids in **radians**
airfoil t/c               ``airfoils[i].rthick``                 ``airfoils[i].relative_thickness``
cone                      ``hub.cone_angle`` (deg)               ``hub.cone_angle`` (rad)
tilt                      ``drivetrain.outer_shape.uptilt``      ``nacelle.drivetrain.uptilt`` (rad)
                          (deg)
hub height, blades        ``assembly.hub_height``,               same
                          ``assembly.number_of_blades``
========================  =====================================  ======================================

Geometry and sign conventions
-----------------------------
* **Span.** windIO's ``grid`` is a non-dimensional position (0 root, 1 tip)
  along the reference axis; ``reference_axis.z`` is the distance from the blade
  root along the pitch axis. The station span is ``s = hub_radius + z``
  (``hub_radius = hub.diameter / 2``), the same as CCBlade/WISDEM's
  ``r = Rhub + z`` and AeroDyn's ``BlSpn`` (IEA-15: BlSpn tip 117.0 m = z tip).
  The 3-D arc length along the prebent axis is *not* used: on the IEA-15 it is
  117.149 m against z = 117.0 m (0.13 %). The tip radius is ``hub_radius +
  z(1)``; windIO's ``assembly.rotor_diameter`` is defined as
  ``2 (R_hub + z_tip) cos(cone)``, i.e. the rotor-plane diameter.
* **Prebend.** windIO's ``x`` points toward the airfoils' suction side, which
  is downwind ("standard prebend will be negative", schema), the same sign as
  AeroDyn's ``BlCrvAC`` (positive downwind) and CCBlade's ``precurve``. So
  ``precurve = x`` (IEA-15: x tip = -4.0 m, BlCrvAC tip = -3.9987 m in its
  OpenFAST model). ``presweep = y`` (toward the trailing edge, as ``BlSwpAC``).
* **Cone.** The schema defines ``cone_angle`` "positive for both upwind and
  downwind rotors", i.e. blades coned away from the tower. WISDEM connects it
  unchanged to CCBlade's ``precone`` (IEA-15: +4°), and WEIS writes
  ``PreCone = -cone_angle`` into ElastoDyn for an upwind rotor (the IEA-15
  OpenFAST model has -4°). rotoropt stores CCBlade's sign, so
  ``precone_deg = +cone_angle`` for an upwind rotor and ``-cone_angle`` for a
  downwind rotor (where "away from the tower" is the other direction).
  Note what that sign means physically: CCBlade places a section at
  ``x_az = -r sin(precone) + precurve cos(precone)`` with ``x_az`` downwind,
  so a positive precone moves the blade *upwind* while a positive precurve
  moves it *downwind*; the IEA-15 (+4° cone, -4 m prebend) has both upwind.
* **Tilt.** ``uptilt`` is "always defined positive" (rotor end of the shaft
  raised for tower clearance). CCBlade's positive tilt "tilts the rotor up for
  an upwind machine", so ``tilt_deg = +uptilt`` upwind and ``-uptilt``
  downwind (WEIS writes ``ShftTilt = -uptilt`` for an upwind rotor; the IEA-15
  OpenFAST model has -6°).

Airfoils along the span
-----------------------
windIO names airfoils at spanwise positions. Each station is given a blend of
the two airfoils at the neighbouring positions (in spanwise order), weighted by
relative thickness as WISDEM does: with the station's t/c ``t`` and the two
airfoils' ``t_a``, ``t_b``, the outboard weight is ``(t - t_a) / (t_b - t_a)``
clipped to [0, 1]. When the two thicknesses are equal the weight falls back to
the position along the span between the two positions. ``airfoil_blend =
"nearest"`` gives each station the one airfoil that carries the larger weight.
The station t/c is v2's ``rthick``; v1 has none, so it is the PCHIP
interpolation of the airfoils' t/c over their positions (WISDEM's v1 way).

Only polars of the ``configuration`` asked for (``"default"``, else the first
set) are read; each Reynolds-number table becomes one
:class:`~rotoropt.polars.table.Polar` of the :class:`~rotoropt.polars.table.Airfoil`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator

from rotoropt.errors import InputError
from rotoropt.formats.windio_airfoils import airfoil_index, read_windio_airfoil
from rotoropt.formats.windio_yaml import (
    YamlContext,
    child,
    first_present,
    gridded,
    join_key,
    load_yaml,
    lookup,
    number,
    plain,
    vector,
)
from rotoropt.polars.table import Airfoil
from rotoropt.rotor import Blade, Environment, Rotor, StationAirfoils

__all__ = [
    "AIRFOIL_BLENDS",
    "read_windio",
    "rotor_from_windio",
    "windio_version",
]

#: Accepted values of ``airfoil_blend``.
AIRFOIL_BLENDS = ("thickness", "nearest")

# Weights below this are dropped: a 1e-13 share of a neighbouring airfoil is
# round-off of the thickness interpolation, not a blend.
_TINY_WEIGHT = 1e-12
# Grid ends may carry round-off ("0.9999999999"); this much is accepted.
_GRID_TOL = 1e-9
# Schema defaults used when an optional assembly/drivetrain key is absent.
_DEFAULT_BLADES = 3
_DEFAULT_UPTILT_DEG = 5.0


def _nd_grid_check(grid: np.ndarray, path: str, ctx: YamlContext) -> None:
    if grid[0] < -_GRID_TOL or grid[-1] > 1.0 + _GRID_TOL:
        raise ctx.error("a blade grid is non-dimensional and must lie in [0, 1]",
                        join_key(path, "grid"), (float(grid[0]), float(grid[-1])))


def _interp(grid: np.ndarray, values: np.ndarray, at: np.ndarray, path: str,
            ctx: YamlContext) -> np.ndarray:
    """PCHIP through the file's points (windIO's and WISDEM's interpolant).

    PCHIP keeps the data's shape between points (no overshoot), so a positive
    chord stays positive and a thickness stays between its neighbours.
    """
    lo, hi = float(at.min()), float(at.max())
    if lo < grid[0] - _GRID_TOL or hi > grid[-1] + _GRID_TOL:
        raise ctx.error(
            f"grid covers {grid[0]:g}..{grid[-1]:g} but the stations reach {lo:g}..{hi:g}",
            join_key(path, "grid"), (float(grid[0]), float(grid[-1])),
        )
    out = PchipInterpolator(grid, values, extrapolate=True)(np.clip(at, grid[0], grid[-1]))
    # At the file's own points give the file's numbers, not PCHIP's round-off of them.
    k = np.searchsorted(grid, at).clip(0, grid.size - 1)
    exact = grid[k] == at
    out[exact] = values[k[exact]]
    return out


def windio_version(data: Mapping, *, source: str = "<windIO>") -> int:
    """The major windIO version of a loaded file: 1 or 2.

    ``windIO_version`` decides when present; otherwise the blade's layout
    (``outer_shape_bem`` is v1, ``outer_shape`` is v2).
    """
    ctx = YamlContext(source)
    tag = data.get("windIO_version")
    if tag is not None:
        try:
            major = int(str(tag).strip().lstrip("vV").split(".")[0])
        except ValueError as exc:
            raise ctx.error("cannot read the version", "windIO_version", tag) from exc
        if major not in (1, 2):
            raise ctx.error("only windIO versions 1.x and 2.x are supported", "windIO_version",
                            tag)
        return major
    blade = lookup(data, "components.blade", ctx)
    if isinstance(blade, Mapping) and "outer_shape_bem" in blade:
        return 1
    if isinstance(blade, Mapping) and "outer_shape" in blade:
        return 2
    raise ctx.error("no windIO_version and no blade outer_shape / outer_shape_bem",
                    "components.blade")


# --------------------------------------------------------------------------- blade


@dataclass
class _BladeDefinition:
    """The blade as the file gives it, version differences already resolved."""

    base: str  # key path of the outer shape, for messages
    chord: tuple[np.ndarray, np.ndarray]
    twist_deg: tuple[np.ndarray, np.ndarray]
    rthick: tuple[np.ndarray, np.ndarray] | None
    axis: dict[str, tuple[np.ndarray, np.ndarray]]
    axis_path: str
    positions: list[tuple[str, float | None, str]]  # (name, position or None, key path)


def _blade_v2(data: Mapping, ctx: YamlContext) -> _BladeDefinition:
    base = "components.blade.outer_shape"
    shape = lookup(data, base, ctx)
    chord = gridded(child(shape, "chord", base, ctx), f"{base}.chord", ctx)
    twist = gridded(child(shape, "twist", base, ctx), f"{base}.twist", ctx)
    rt_node = child(shape, "rthick", base, ctx, required=False)
    rthick = None if rt_node is None else gridded(rt_node, f"{base}.rthick", ctx)
    axis_path = "components.blade.reference_axis"
    axis_node = lookup(data, axis_path, ctx)
    axis = {k: gridded(child(axis_node, k, axis_path, ctx), f"{axis_path}.{k}", ctx)
            for k in ("x", "y", "z")}
    entries = child(shape, "airfoils", base, ctx)
    if not isinstance(entries, list) or not entries:
        raise ctx.error("must be a non-empty list of airfoil positions", f"{base}.airfoils")
    positions: list[tuple[str, float | None, str]] = []
    for i, entry in enumerate(entries):
        p = f"{base}.airfoils[{i}]"
        name = str(child(entry, "name", p, ctx))
        raw = child(entry, "spanwise_position", p, ctx, required=False)
        pos = None if raw is None else number(raw, f"{p}.spanwise_position", ctx)
        weights = entry.get("weight")
        if isinstance(weights, list) and sum(1 for w in weights if w) > 1:
            ctx.notes.append(f"{ctx.source} ({p}): blends several polar configurations; "
                             "rotoropt uses one configuration per airfoil")
        positions.append((name, pos, f"{p}.name"))
    return _BladeDefinition(base, chord, twist, rthick, axis, axis_path, positions)


def _blade_v1(data: Mapping, ctx: YamlContext) -> _BladeDefinition:
    base = "components.blade.outer_shape_bem"
    shape = lookup(data, base, ctx)
    chord = gridded(child(shape, "chord", base, ctx), f"{base}.chord", ctx)
    tg, tv = gridded(child(shape, "twist", base, ctx), f"{base}.twist", ctx)
    if np.max(np.abs(tv)) > 0.5 * np.pi:
        raise ctx.error("twist in a windIO v1 file is in radians; values beyond ±π/2 look like "
                        "degrees", f"{base}.twist.values", float(np.max(np.abs(tv))))
    twist = (tg, np.degrees(tv))
    axis_path = f"{base}.reference_axis"
    axis_node = child(shape, "reference_axis", base, ctx)
    axis = {k: gridded(child(axis_node, k, axis_path, ctx), f"{axis_path}.{k}", ctx)
            for k in ("x", "y", "z")}
    pos_path = f"{base}.airfoil_position"
    pos_node = child(shape, "airfoil_position", base, ctx)
    grid = vector(child(pos_node, "grid", pos_path, ctx), f"{pos_path}.grid", ctx)
    labels = child(pos_node, "labels", pos_path, ctx)
    if not isinstance(labels, list) or len(labels) != grid.size:
        raise ctx.error(f"needs one label per grid point ({grid.size})", f"{pos_path}.labels",
                        None if not isinstance(labels, list) else len(labels))
    positions = [(str(nm), float(g), f"{pos_path}.labels[{i}]")
                 for i, (nm, g) in enumerate(zip(labels, grid))]
    return _BladeDefinition(base, chord, twist, None, axis, axis_path, positions)


def _station_thickness_from_airfoils(
    positions: list[tuple[str, float, str]], tc: dict[str, float], at: np.ndarray,
    path: str, ctx: YamlContext,
) -> np.ndarray:
    """v1 has no t/c distribution: PCHIP of the airfoils' t/c over their positions."""
    ps = np.array([p for _, p, _ in positions])
    ts = np.array([tc[n] for n, _, _ in positions])
    if np.any(np.diff(ps) <= 0):
        i = int(np.flatnonzero(np.diff(ps) <= 0)[0]) + 1
        raise ctx.error("airfoil positions must be strictly increasing", path, float(ps[i]))
    if ps.size == 1:
        return np.full(at.shape, ts[0])
    return PchipInterpolator(ps, ts, extrapolate=False)(np.clip(at, ps[0], ps[-1]))


def _blend_by_position(
    g: float, t: float | None, positions: list[tuple[str, float]], tc: dict[str, float | None],
    nearest: bool,
) -> tuple[StationAirfoils, bool]:
    """Airfoil weights of one station between its two neighbouring positions.

    Returns the weights and whether the thickness weight had to be clipped
    (the station's t/c outside its two airfoils' range).
    """
    ps = [p for _, p in positions]
    if g <= ps[0]:
        return ((positions[0][0], 1.0),), False
    if g >= ps[-1]:
        return ((positions[-1][0], 1.0),), False
    i = int(np.searchsorted(ps, g, side="right")) - 1
    (na, pa), (nb, pb) = positions[i], positions[i + 1]
    if na == nb or g == pa:
        return ((na, 1.0),), False
    ta, tb = tc.get(na), tc.get(nb)
    clipped = False
    if t is not None and ta is not None and tb is not None and abs(tb - ta) > 1e-9:
        wb = (t - ta) / (tb - ta)
        clipped = wb < -1e-3 or wb > 1.0 + 1e-3
    else:
        wb = (g - pa) / (pb - pa)
    wb = float(np.clip(wb, 0.0, 1.0))
    return _weights(na, nb, wb, nearest), clipped


def _blend_by_thickness(t: float, tc: dict[str, float | None], names: list[str],
                        nearest: bool) -> StationAirfoils:
    """Without spanwise positions: the two listed airfoils that bracket the station's t/c."""
    order = sorted(set(names), key=lambda n: tc[n])  # thinnest first
    ts = [tc[n] for n in order]
    if t <= ts[0]:
        return ((order[0], 1.0),)
    if t >= ts[-1]:
        return ((order[-1], 1.0),)
    i = int(np.searchsorted(ts, t, side="right")) - 1
    na, nb = order[i], order[i + 1]
    wb = (t - ts[i]) / (ts[i + 1] - ts[i])
    return _weights(na, nb, wb, nearest)


def _weights(na: str, nb: str, wb: float, nearest: bool) -> StationAirfoils:
    if nearest:
        return ((nb if wb > 0.5 else na, 1.0),)
    if wb <= _TINY_WEIGHT:
        return ((na, 1.0),)
    if wb >= 1.0 - _TINY_WEIGHT:
        return ((nb, 1.0),)
    return ((na, 1.0 - wb), (nb, wb))


# --------------------------------------------------------------------------- rotor


def _orientation(data: Mapping, ctx: YamlContext) -> str:
    raw = lookup(data, "assembly.rotor_orientation", ctx, required=False)
    if raw is None:
        return "upwind"
    value = str(raw).strip().lower()
    if value not in ("upwind", "downwind"):
        raise ctx.error("must be 'upwind' or 'downwind'", "assembly.rotor_orientation", raw)
    return value


def _angle(data: Mapping, candidates: Sequence[str], ctx: YamlContext, *, radians: bool,
           limit_deg: float) -> tuple[float | None, str | None]:
    raw, key = first_present(data, candidates, ctx)
    if raw is None:
        return None, None
    value = number(raw, key, ctx)
    deg = float(np.degrees(value)) if radians else value
    if abs(deg) > limit_deg:
        hint = " (v1 angles are in radians; degrees written into a v1 file?)" if radians else ""
        raise ctx.error(f"must be within ±{limit_deg:g} deg{hint}", key, value)
    return deg, key


def _environment(data: Mapping, ctx: YamlContext) -> Environment:
    node = data.get("environment")
    if node is None:
        return Environment()
    if not isinstance(node, Mapping):
        raise ctx.error("must be a mapping", "environment", type(node).__name__)
    names = {"rho": "air_density", "mu": "air_dyn_viscosity", "shear_exponent": "shear_exp"}
    kwargs = {ours: number(node[theirs], f"environment.{theirs}", ctx)
              for ours, theirs in names.items() if node.get(theirs) is not None}
    try:
        return Environment(**kwargs)
    except InputError as exc:
        raise ctx.error(exc.message, f"environment.{names.get(exc.field, exc.field)}",
                        exc.value) from exc


def rotor_from_windio(
    data: Mapping,
    *,
    source: str = "<windIO>",
    n_stations: int | None = None,
    airfoil_blend: str = "thickness",
    configuration: str = "default",
) -> Rotor:
    """Build a :class:`~rotoropt.rotor.Rotor` from a loaded windIO document.

    Parameters are those of :func:`read_windio`; ``data`` is the parsed YAML.
    """
    ctx = YamlContext(source)
    if airfoil_blend not in AIRFOIL_BLENDS:
        raise InputError(f"airfoil_blend must be one of {', '.join(AIRFOIL_BLENDS)}",
                         source=source, field="airfoil_blend", value=airfoil_blend)
    if n_stations is not None and (isinstance(n_stations, bool)
                                   or not isinstance(n_stations, (int, np.integer))
                                   or n_stations < 2):
        raise InputError("n_stations must be a whole number >= 2 (or None for the file's grid)",
                         source=source, field="n_stations", value=n_stations)
    version = windio_version(data, source=source)
    bdef = _blade_v2(data, ctx) if version == 2 else _blade_v1(data, ctx)

    # Airfoils the blade refers to must exist; read only those (a broken
    # polar of an unused airfoil should not stop the analysis).
    index = airfoil_index(data, ctx)
    for name, _, path in bdef.positions:
        if name not in index:
            raise ctx.error(f"airfoil '{name}' is not in the airfoils list (known: "
                            f"{', '.join(index)})", path, name)
    airfoils: dict[str, Airfoil] = {}
    for name, _, _ in bdef.positions:
        if name not in airfoils:
            i, entry = index[name]
            airfoils[name] = read_windio_airfoil(entry, f"airfoils[{i}]", ctx, version=version,
                                           configuration=configuration)
    tc = {n: a.relative_thickness for n, a in airfoils.items()}

    # Station grid: the chord grid (the file's own), or n evenly spaced points.
    cg, cv = bdef.chord
    cpath = f"{bdef.base}.chord"
    _nd_grid_check(cg, cpath, ctx)
    bad = np.flatnonzero(cv <= 0)
    if bad.size:
        i = int(bad[0])
        raise ctx.error(f"chord must be > 0 (point {i + 1}, grid {cg[i]:g})",
                        f"{cpath}.values[{i}]", float(cv[i]))
    zg, zv = bdef.axis["z"]
    zpath = f"{bdef.axis_path}.z"
    _nd_grid_check(zg, zpath, ctx)
    if zg[0] > _GRID_TOL or zg[-1] < 1.0 - _GRID_TOL:
        raise ctx.error("the reference axis must be given from root (0) to tip (1)",
                        f"{zpath}.grid", (float(zg[0]), float(zg[-1])))
    if np.any(np.diff(zv) <= 0):
        i = int(np.flatnonzero(np.diff(zv) <= 0)[0]) + 1
        raise ctx.error("z must increase from root to tip", f"{zpath}.values[{i}]",
                        float(zv[i]))
    grid = cg.copy() if n_stations is None else np.linspace(cg[0], cg[-1], int(n_stations))

    # Early windIO v1 files kept the hub under outer_shape_bem.
    hub_keys = (("components.hub.diameter",) if version == 2 else
                ("components.hub.diameter", "components.hub.outer_shape_bem.diameter"))
    hub_raw, hub_key = first_present(data, hub_keys, ctx)
    if hub_raw is None:
        raise ctx.error("missing key", hub_keys[0])
    hub_d = number(hub_raw, hub_key, ctx)
    if hub_d < 0:
        raise ctx.error("must be >= 0", hub_key, hub_d)
    hub_radius = 0.5 * hub_d

    z = _interp(zg, zv, grid, zpath, ctx)
    span = hub_radius + z
    tip_radius = hub_radius + float(_interp(zg, zv, np.array([1.0]), zpath, ctx)[0])
    chord = _interp(cg, cv, grid, cpath, ctx)
    twist = _interp(*bdef.twist_deg, grid, f"{bdef.base}.twist", ctx)
    precurve = _interp(*bdef.axis["x"], grid, f"{bdef.axis_path}.x", ctx)
    presweep = _interp(*bdef.axis["y"], grid, f"{bdef.axis_path}.y", ctx)

    # Per-station thickness and airfoil blend.
    have_pos = [p is not None for _, p, _ in bdef.positions]
    if any(have_pos) and not all(have_pos):
        i = have_pos.index(False)
        raise ctx.error("give spanwise_position for every airfoil or for none",
                        bdef.positions[i][2].replace(".name", ".spanwise_position"))
    nearest = airfoil_blend == "nearest"
    if bdef.rthick is not None:
        rg, rv = bdef.rthick
        rthick = _interp(rg, rv, grid, f"{bdef.base}.rthick", ctx)
    elif all(t is not None for t in tc.values()) and all(have_pos):
        rthick = _station_thickness_from_airfoils(
            [(n, float(p), k) for n, p, k in bdef.positions], tc, grid,
            f"{bdef.base}.airfoil_position.grid", ctx)
    else:
        rthick = None
    stations: list[StationAirfoils] = []
    n_clipped = 0
    if all(have_pos):
        order = sorted(((n, float(p)) for n, p, _ in bdef.positions), key=lambda x: x[1])
        for k, g in enumerate(grid):
            t = None if rthick is None else float(rthick[k])
            st, clipped = _blend_by_position(float(g), t, order, tc, nearest)
            n_clipped += clipped
            stations.append(st)
    else:
        if rthick is None or any(t is None for t in tc.values()):
            raise ctx.error("without spanwise positions the airfoils are placed by relative "
                            "thickness, which needs rthick on the blade and on every airfoil",
                            f"{bdef.base}.airfoils")
        names = [n for n, _, _ in bdef.positions]
        stations = [_blend_by_thickness(float(t), tc, names, nearest) for t in rthick]
    if n_clipped:
        ctx.notes.append(f"{source}: at {n_clipped} station(s) the blade's relative thickness "
                         "lies outside its two neighbouring airfoils' range; weights clipped")

    # Hub, cone, tilt, orientation.
    orientation = _orientation(data, ctx)
    flip = -1.0 if orientation == "downwind" else 1.0
    v1 = version == 1
    cone_deg, cone_key = _angle(
        data, ("components.hub.cone_angle",) if not v1 else
        ("components.hub.cone_angle", "components.hub.outer_shape_bem.cone_angle"),
        ctx, radians=v1, limit_deg=45.0)
    if cone_deg is None:
        raise ctx.error("missing key", "components.hub.cone_angle")
    tilt_keys = (("components.drivetrain.outer_shape.uptilt",) if not v1 else
                 ("components.nacelle.drivetrain.uptilt", "components.drivetrain.uptilt",
                  "components.drivetrain.outer_shape.uptilt",
                  "components.nacelle.outer_shape_bem.uptilt_angle"))
    uptilt_deg, tilt_key = _angle(data, tilt_keys, ctx, radians=v1, limit_deg=45.0)
    if uptilt_deg is None:
        uptilt_deg = _DEFAULT_UPTILT_DEG
        ctx.notes.append(f"{source}: no {tilt_keys[0]}; using the windIO schema's default uptilt "
                         f"of {_DEFAULT_UPTILT_DEG:g} deg")

    blades_raw = lookup(data, "assembly.number_of_blades", ctx, required=False)
    if blades_raw is None:
        n_blades: Any = _DEFAULT_BLADES
        ctx.notes.append(f"{source}: no assembly.number_of_blades; using the windIO default 3")
    else:
        n_blades = number(blades_raw, "assembly.number_of_blades", ctx)
        if not float(n_blades).is_integer() or n_blades < 1:
            raise ctx.error("must be a whole number >= 1", "assembly.number_of_blades",
                            blades_raw)
        n_blades = int(n_blades)
    hh_raw = lookup(data, "assembly.hub_height", ctx, required=False)
    extra: dict[str, Any] = {}
    if hh_raw is None:
        ctx.notes.append(f"{source}: no assembly.hub_height; using rotoropt's default "
                         f"{Rotor.__dataclass_fields__['hub_height'].default:g} m "
                         "(it matters only with wind shear)")
    else:
        extra["hub_height"] = number(hh_raw, "assembly.hub_height", ctx)

    assembly = data.get("assembly") if isinstance(data.get("assembly"), Mapping) else {}
    info: dict[str, Any] = {
        "format": "windIO",
        "windio_version": str(data.get("windIO_version", f"{version}.x (detected)")),
        "file": Path(source).name,
        "source": source,
        "station_grid": tuple(float(g) for g in grid),
        "airfoil_blend": airfoil_blend,
        "polar_configuration": configuration,
        "rotor_orientation": orientation,
        "hub_diameter": hub_d,
        "cone_angle_deg_windio": cone_deg,
        "cone_angle_key": cone_key,
        "uptilt_deg_windio": uptilt_deg,
        "uptilt_key": tilt_key,
        "reference_axis_arc_length": float(np.sum(np.sqrt(
            np.diff(_interp(*bdef.axis["x"], zg, f"{bdef.axis_path}.x", ctx)) ** 2
            + np.diff(_interp(*bdef.axis["y"], zg, f"{bdef.axis_path}.y", ctx)) ** 2
            + np.diff(zv) ** 2))),
    }
    for key in ("rated_power", "cut_in_wind_speed", "cut_out_wind_speed", "rotor_diameter",
                "turbine_class", "turbulence_class", "drivetrain", "lifetime"):
        if assembly.get(key) is not None:
            info[key] = plain(assembly[key], string_keys=True)
    if isinstance(data.get("control"), Mapping):
        extra["control"] = plain(data["control"], string_keys=True)
    notes = list(ctx.notes)
    for af in airfoils.values():
        notes.extend(af.notes)
    info["notes"] = notes

    blade = Blade(
        span=span, chord=chord, twist_deg=twist, airfoils=tuple(stations),
        relative_thickness=rthick, precurve=precurve, presweep=presweep,
        source=f"{source} ({bdef.base})",
    )
    return Rotor(
        n_blades=n_blades,
        hub_radius=hub_radius,
        tip_radius=tip_radius,
        blade=blade,
        airfoils=airfoils,
        precone_deg=flip * cone_deg,
        tilt_deg=flip * uptilt_deg,
        name=str(data.get("name", Path(source).stem)),
        source=source,
        environment=_environment(data, ctx),
        info=info,
        **extra,
    )


def read_windio(
    path: str | os.PathLike[str],
    *,
    source: str | None = None,
    n_stations: int | None = None,
    airfoil_blend: str = "thickness",
    configuration: str = "default",
) -> Rotor:
    """Read a windIO v1 or v2 turbine file.

    Parameters
    ----------
    path
        The ``.yaml`` file.
    source
        Name used in messages and ``Rotor.source`` (default: the path as given).
    n_stations
        ``None`` (default) keeps the file's chord grid as the stations; an
        integer resamples the blade at that many points evenly spaced in the
        non-dimensional grid, root and tip included.
    airfoil_blend
        ``"thickness"`` (default): each station blends its two neighbouring
        airfoils by relative thickness; ``"nearest"``: each station uses the
        neighbour with the larger weight only.
    configuration
        Polar configuration to read (default ``"default"``; the first set if
        an airfoil has no set of that name).

    Returns
    -------
    Rotor
        Precone and tilt in CCBlade's sign (see the module docstring);
        ``Rotor.info`` holds the windIO version, file name, rated power,
        cut-in/out speeds, rotor diameter, the control section and notes.

    Raises
    ------
    InputError
        Naming the file and the YAML key path for a missing key, a value that
        is not a number, a chord <= 0, an airfoil name the airfoils list does
        not define, and so on.
    """
    src = os.fspath(path) if source is None else source
    data = load_yaml(path, source=src)
    return rotor_from_windio(data, source=src, n_stations=n_stations,
                             airfoil_blend=airfoil_blend, configuration=configuration)
