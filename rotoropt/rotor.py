"""Rotor and blade geometry as small immutable objects.

Conventions (the ones CCBlade and AeroDyn use):

* ``span`` (s) is measured along the blade from the rotor centre, so the hub
  radius ``hub_radius`` and tip radius ``tip_radius`` are span values too. With
  precone δ the rotor-plane radius is s cos δ.
* Twist and pitch are positive toward feather (nose into the wind, lower α).
* Precone is CCBlade's: positive moves the blade tips *upwind* (away from the
  tower of an upwind rotor; x_az = −s sin δ + precurve cos δ). AeroDyn writes
  the opposite sign (NREL 5-MW: CCBlade +2.5°, AeroDyn −2.5°); readers convert.
  Shaft tilt is positive nose-up.
* Precurve is the out-of-plane offset of the blade reference axis (positive
  downwind, as windIO's reference axis ``x`` and AeroDyn's ``BlCrvAC``);
  presweep is in-plane (AeroDyn's ``BlSwpAC``).

Each station carries the airfoils it uses as a tuple of ``(name, weight)``
pairs: one pair for a station that uses one airfoil, two for a station blended
between neighbouring airfoils by relative thickness (windIO's way).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from rotoropt.errors import InputError
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.table import Airfoil

StationAirfoils = tuple[tuple[str, float], ...]

#: The most blades a rotor may have (horizontal-axis rotors have 1..~20; B = 100000 is a typo).
MAX_BLADES = 20
#: Physical bounds relative to the tip radius R: chord <= MAX_CHORD_FRACTION R,
#: |precurve|, |presweep| <= MAX_OFFSET_FRACTION R; |twist| <= MAX_TWIST_DEG.
MAX_CHORD_FRACTION = 0.5
MAX_OFFSET_FRACTION = 0.5
MAX_TWIST_DEG = 90.0
#: The stations must reach the hub and the tip: the gap between an end and its nearest
#: station may not exceed this fraction of the blade length (R - R_hub) or, on a coarse
#: grid, the largest spacing between stations; loads are never interpolated over a gap.
MAX_END_GAP_FRACTION = 0.05


def _vector(values, name: str, source: str, n: int | None = None) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a list of numbers", source=source, field=name) from exc
    if n is not None and arr.size != n:
        raise InputError(f"{name} has {arr.size} values, expected {n} (one per station)",
                         source=source, field=name, value=arr.size)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{name} is not finite at station {i + 1}", source=source, field=name,
                         value=float(arr[i]))
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Environment:
    """Air and wind properties."""

    rho: float = 1.225
    mu: float = 1.81206e-5
    shear_exponent: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rho", "mu"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"{name} must be positive", field=name, value=v)
        if not np.isfinite(self.shear_exponent) or not -1.0 < self.shear_exponent < 1.0:
            raise InputError("shear exponent must lie in (-1, 1)", field="shear_exponent",
                             value=self.shear_exponent)


@dataclass(frozen=True)
class Blade:
    """Blade stations.

    Parameters
    ----------
    span
        s of each station (m from the rotor centre, along the blade), increasing.
    chord
        Chord (m), > 0.
    twist_deg
        Pre-twist β₀ (deg, positive toward feather).
    airfoils
        Per station, ``((name, weight), ...)`` with weights summing to 1.
    relative_thickness
        t/c per station (fraction) or ``None``.
    elastic_twist_deg
        Elastic twist β_e (deg, same sign as twist), default zero.
    precurve, presweep
        Reference-axis offsets (m), default zero.
    """

    span: np.ndarray
    chord: np.ndarray
    twist_deg: np.ndarray
    airfoils: tuple[StationAirfoils, ...]
    relative_thickness: np.ndarray | None = None
    elastic_twist_deg: np.ndarray | None = None
    precurve: np.ndarray | None = None
    presweep: np.ndarray | None = None
    source: str = "<blade>"

    def __post_init__(self) -> None:
        src = self.source
        s = _vector(self.span, "span", src)
        n = s.size
        if n < 2:
            raise InputError("a blade needs at least 2 stations", source=src, field="span", value=n)
        steps = np.diff(s)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise InputError(
                f"stations must be strictly increasing along the span (station {i + 1})",
                source=src, field="span", value=float(s[i]),
            )
        c = _vector(self.chord, "chord", src, n)
        if np.any(c <= 0):
            i = int(np.flatnonzero(c <= 0)[0])
            raise InputError(f"chord must be > 0 (station {i + 1}, span {s[i]:g} m)",
                             source=src, field="chord", value=float(c[i]))
        tw = _vector(self.twist_deg, "twist", src, n)
        zeros = np.zeros(n)
        zeros.setflags(write=False)

        def opt(val, name):
            return zeros if val is None else _vector(val, name, src, n)

        object.__setattr__(self, "span", s)
        object.__setattr__(self, "chord", c)
        object.__setattr__(self, "twist_deg", tw)
        object.__setattr__(self, "elastic_twist_deg", opt(self.elastic_twist_deg, "elastic_twist"))
        object.__setattr__(self, "precurve", opt(self.precurve, "precurve"))
        object.__setattr__(self, "presweep", opt(self.presweep, "presweep"))
        if self.relative_thickness is not None:
            tc = _vector(self.relative_thickness, "relative_thickness", src, n)
            if np.any(tc <= 0) or np.any(tc > 1.0 + 1e-9):
                i = int(np.flatnonzero((tc <= 0) | (tc > 1.0 + 1e-9))[0])
                raise InputError("relative thickness must be a fraction in (0, 1]", source=src,
                                 field="relative_thickness", value=float(tc[i]))
            object.__setattr__(self, "relative_thickness", tc)
        afs = tuple(tuple((str(nm), float(w)) for nm, w in st) for st in self.airfoils)
        if len(afs) != n:
            raise InputError(f"airfoils given for {len(afs)} stations, expected {n}",
                             source=src, field="airfoils", value=len(afs))
        for i, st in enumerate(afs):
            w = [x[1] for x in st]
            if not st or any(x < 0 for x in w) or abs(sum(w) - 1.0) > 1e-6:
                raise InputError(
                    f"station {i + 1} needs airfoil weights >= 0 that sum to 1",
                    source=src, field="airfoils", value=st,
                )
        object.__setattr__(self, "airfoils", afs)

    @property
    def n_stations(self) -> int:
        return int(self.span.size)

    def __repr__(self) -> str:
        # a summary: the arrays are in the attributes (the full repr ran to tens of kB)
        s, c, t = self.span, self.chord, self.twist_deg
        return (f"Blade({self.n_stations} stations, span {s[0]:.4g}…{s[-1]:.4g} m, "
                f"chord {c.min():.4g}…{c.max():.4g} m, twist {t.min():.4g}…{t.max():.4g}°, "
                f"{len(self.airfoil_names)} airfoils)")

    @property
    def airfoil_names(self) -> tuple[str, ...]:
        """Names used anywhere on the blade, in order of first use."""
        seen: dict[str, None] = {}
        for st in self.airfoils:
            for nm, _ in st:
                seen.setdefault(nm, None)
        return tuple(seen)

    def dominant_airfoil(self) -> tuple[str, ...]:
        """Per station, the airfoil with the largest weight (for tables and plots)."""
        return tuple(max(st, key=lambda x: x[1])[0] for st in self.airfoils)


@dataclass(frozen=True)
class Rotor:
    """A rotor: blade count, radii, cone, tilt, the blade and its airfoils.

    Parameters
    ----------
    n_blades
        B.
    hub_radius, tip_radius
        R_hub and R along the blade (m).
    blade
        The stations; all must lie in [R_hub, R].
    airfoils
        Mapping name → :class:`~rotoropt.polars.table.Airfoil` for every name the
        blade uses.
    precone_deg
        Precone δ (deg, CCBlade's sign: positive tips upwind).
    tilt_deg
        Shaft tilt (deg, positive nose up).
    hub_height
        Hub height (m), used with wind shear.
    control
        The turbine file's control section as read (windIO ``control``: rated power,
        rotor speeds, pitch limits, ...; a TOML turbine's ``[info.control]``), or ``None``.
    polar_options
        The turbine file's own polar options (a TOML turbine's ``[polars]`` table), or
        ``None`` for the defaults; an analysis's options take precedence.
    info
        Plain metadata of the file (format, version, notes, rated power, ...).
    """

    n_blades: int
    hub_radius: float
    tip_radius: float
    blade: Blade
    airfoils: dict[str, Airfoil]
    precone_deg: float = 0.0
    tilt_deg: float = 0.0
    hub_height: float = 100.0
    name: str = "rotor"
    source: str = "<rotor>"
    environment: Environment = field(default_factory=Environment)
    info: dict = field(default_factory=dict, compare=False, repr=False)
    control: dict[str, Any] | None = field(default=None, compare=False, repr=False)
    polar_options: PolarOptions | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        src = self.source
        b = self.n_blades
        try:
            whole = not isinstance(b, bool) and float(b).is_integer()
        except (TypeError, ValueError, OverflowError):
            whole = False
        if not whole or not 1 <= b <= MAX_BLADES:
            raise InputError(f"number of blades must be a whole number in 1..{MAX_BLADES}",
                             source=src, field="n_blades", value=b)
        object.__setattr__(self, "n_blades", int(b))
        for nm in ("hub_radius", "tip_radius", "precone_deg", "tilt_deg", "hub_height"):
            v = getattr(self, nm)
            try:
                v = float(v)
            except (TypeError, ValueError) as exc:
                raise InputError("must be a number", source=src, field=nm, value=v) from exc
            if not np.isfinite(v):
                raise InputError("must be finite", source=src, field=nm, value=v)
            object.__setattr__(self, nm, v)
        if self.hub_radius < 0:
            raise InputError("hub radius must be >= 0", source=src, field="hub_radius",
                             value=self.hub_radius)
        if self.hub_radius >= self.tip_radius:
            raise InputError(
                f"hub radius must be smaller than the tip radius ({self.tip_radius:g} m)",
                source=src, field="hub_radius", value=self.hub_radius,
            )
        if abs(self.precone_deg) >= 45 or abs(self.tilt_deg) >= 45:
            raise InputError("precone and tilt must be within ±45 deg", source=src,
                             field="precone_deg/tilt_deg", value=(self.precone_deg, self.tilt_deg))
        s = self.blade.span
        tol = 1e-9 * self.tip_radius
        out = np.flatnonzero((s < self.hub_radius - tol) | (s > self.tip_radius + tol))
        if out.size:
            i = int(out[0])
            raise InputError(
                f"station {i + 1} lies outside [R_hub, R] = [{self.hub_radius:g}, "
                f"{self.tip_radius:g}] m",
                source=src, field="span", value=float(s[i]),
            )
        self._check_physical()
        missing = [nm for nm in self.blade.airfoil_names if nm not in self.airfoils]
        if missing:
            raise InputError(
                f"no polar defines airfoil '{missing[0]}' (known: {', '.join(sorted(self.airfoils))})",
                source=src, field="airfoils", value=missing[0],
            )

    def __repr__(self) -> str:
        return (f"Rotor({self.name!r}, B={self.n_blades}, R={self.tip_radius:.4g} m, "
                f"R_hub={self.hub_radius:.4g} m, {self.blade.n_stations} stations, "
                f"{len(self.airfoils)} airfoils, precone {self.precone_deg:g}°, "
                f"tilt {self.tilt_deg:g}°, hub height {self.hub_height:g} m)")

    def _check_physical(self) -> None:
        """Documented physical bounds relative to R; stations that reach hub and tip."""
        src, R, Rh, b = self.source, self.tip_radius, self.hub_radius, self.blade
        s = b.span

        def first(mask, name, what, values):
            i = int(np.flatnonzero(mask)[0])
            raise InputError(f"{what} (station {i + 1}, span {s[i]:g} m)", source=src,
                             field=name, value=float(values[i]))

        big = b.chord > MAX_CHORD_FRACTION * R
        if big.any():
            first(big, "chord", f"chord exceeds {MAX_CHORD_FRACTION:g} R = "
                                f"{MAX_CHORD_FRACTION * R:g} m", b.chord)
        tw = np.abs(b.twist_deg) > MAX_TWIST_DEG
        if tw.any():
            first(tw, "twist", f"twist must lie within ±{MAX_TWIST_DEG:g} deg", b.twist_deg)
        for name, arr in (("precurve", b.precurve), ("presweep", b.presweep)):
            off = np.abs(arr) > MAX_OFFSET_FRACTION * R
            if off.any():
                first(off, name, f"|{name}| exceeds {MAX_OFFSET_FRACTION:g} R = "
                                 f"{MAX_OFFSET_FRACTION * R:g} m", arr)
        length = R - Rh
        spacing = float(np.max(np.diff(s))) if s.size > 1 else length
        allowed = max(MAX_END_GAP_FRACTION * length, spacing) * (1 + 1e-9)
        if s[-1] < R - allowed:
            raise InputError(f"the last station (span {s[-1]:g} m) stops {R - s[-1]:g} m short "
                             f"of the tip radius {R:g} m: no loads are interpolated over a gap; "
                             "give stations up to the tip or set tip_radius to the last one",
                             source=src, field="tip_radius", value=R)
        if s[0] > Rh + allowed:
            raise InputError(f"the first station (span {s[0]:g} m) starts {s[0] - Rh:g} m "
                             f"outboard of the hub radius {Rh:g} m: no loads are interpolated "
                             "over a gap; give a station at the hub or set hub_radius",
                             source=src, field="hub_radius", value=Rh)
        env = self.environment
        if env.shear_exponent != 0.0 and self.hub_height <= R:
            raise InputError(f"with wind shear (exponent {env.shear_exponent:g}) the rotor's "
                             f"lowest point must be above ground: hub height must exceed the "
                             f"tip radius {R:g} m", source=src, field="hub_height",
                             value=self.hub_height)

    @property
    def precone(self) -> float:
        return float(np.radians(self.precone_deg))

    @property
    def tilt(self) -> float:
        return float(np.radians(self.tilt_deg))

    @property
    def rotor_radius(self) -> float:
        """Tip radius in the rotor plane, R cos δ + precurve_tip sin δ (CCBlade's ``rotorR``).

        The radius of the swept disc with precone and prebend (a downwind prebend
        on an upwind-coned blade moves the tip outward); every C_P, C_T, C_Q and
        tip-speed ratio of rotoropt refers to this radius.
        """
        pc_tip = float(np.interp(self.tip_radius, self.blade.span, self.blade.precurve))
        return float(self.tip_radius * np.cos(self.precone) + pc_tip * np.sin(self.precone))

    @property
    def swept_area(self) -> float:
        """π rotor_radius² (m²), the reference area of C_P, C_T and C_Q."""
        return float(np.pi * self.rotor_radius**2)

    def station_thickness(self) -> np.ndarray | None:
        """t/c per station: the blade's ``relative_thickness``, else the blend-weighted t/c of
        each station's airfoils, else None (an airfoil without a stated t/c)."""
        b = self.blade
        if b.relative_thickness is not None:
            return np.asarray(b.relative_thickness, float)
        out = []
        for st in b.airfoils:
            tcs = [(self.airfoils[n].relative_thickness, w) for n, w in st]
            if any(tc is None for tc, _ in tcs):
                return None
            out.append(sum(tc * w for tc, w in tcs))
        return np.asarray(out, float)

    def replace(self, **changes) -> Rotor:
        return replace(self, **changes)

    def with_blade(self, **changes) -> Rotor:
        return replace(self, blade=replace(self.blade, **changes))
