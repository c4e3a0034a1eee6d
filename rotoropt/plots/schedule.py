"""Figures of a schedule run: power curve, Ω and pitch schedules, thrust, C_P surface.

Pure functions in the style of :mod:`rotoropt.plots.design`: each takes arrays
(or :class:`~rotoropt.schedule.optimal.SchedulePoint` lists) and a path, builds a
:class:`matplotlib.figure.Figure` in the common style (:mod:`rotoropt.plots.figure`),
writes the file atomically and returns its path.

* :func:`plot_power_curve` — aerodynamic and electrical power and C_P against wind
  speed, rated power drawn;
* :func:`plot_speed_pitch` — rotor speed, pitch, tip-speed ratio and tip speed with
  their limits;
* :func:`plot_thrust` — thrust against wind speed, the thrust cap drawn;
* :func:`plot_cp_surface` — the C_P(λ, θ) contour with the schedule's operating
  trajectory (λ(V), θ(V)) drawn on it.

The schedule of the run is solid; comparison schedules (the unconstrained schedule
of a peak-shaving run, the reference blade of a design+schedule run) are dashed.
Points that are not optimal are marked with a red cross. The control regions (1.5, 2,
2.5, 3) are shaded and named along the top of every panel against wind speed. A
published curve (:func:`read_reference_curve`, ``rotoropt run --reference CSV``) is
drawn as black squares on every panel for which it has a column.
"""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import patheffects

from rotoropt.errors import InputError
from rotoropt.plots.figure import (
    FAIL_COLOR,
    ImagePath,
    grid,
    label_contours,
    new_figure,
    save_figure,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from rotoropt.analysis.operating import Surface
    from rotoropt.schedule.optimal import SchedulePoint

#: Comparison schedules: (legend label, points) pairs, drawn dashed.
OtherSchedules = Sequence[tuple[str, Sequence["SchedulePoint"]]]

__all__ = ["ReferenceCurve", "plot_cp_surface", "plot_power_curve", "plot_speed_pitch",
           "plot_thrust", "read_reference_curve"]

def _col(points, name: str) -> np.ndarray:
    return np.array([getattr(p, name) for p in points], float)


def _failed(ax: Axes, points: Sequence[SchedulePoint], y) -> None:
    bad = [k for k, p in enumerate(points) if p.status != "optimal"]
    if bad:
        V = _col(points, "wind")
        ax.plot(V[bad], np.asarray(y)[bad], "x", color=FAIL_COLOR, ms=8, mew=2, zorder=6,
                label="not optimal")


def _others(others) -> list[tuple[str, Sequence]]:
    return [(label, pts) for label, pts in (others or []) if pts]


# --------------------------------------------------------------------------- reference curve

#: Quantity → (accepted column names, {unit suffix: factor to SI}); names are matched
#: case-insensitively after an optional ``ref_`` prefix, e.g. ``ref_P_kW``, ``power_W``.
_POWER = {"w": 1.0, "kw": 1e3, "mw": 1e6}
_FORCE = {"n": 1.0, "kn": 1e3, "mn": 1e6}
_MOMENT = {"nm": 1.0, "n_m": 1.0, "knm": 1e3, "kn_m": 1e3, "mnm": 1e6, "mn_m": 1e6}
_QUANTITIES = {
    "wind": (("wind", "u", "v", "ws", "wind_speed", "windspeed"), {"m_s": 1.0, "mps": 1.0}),
    "power": (("p", "power", "aero_power", "power_aero", "p_aero", "rotpwr"), _POWER),
    "electrical_power": (("electrical_power", "p_elec", "power_elec", "p_el", "genpwr"), _POWER),
    "thrust": (("t", "thrust", "rotthrust"), _FORCE),
    "torque": (("q", "torque", "rottorq"), _MOMENT),
    "rpm": (("rotor_speed", "rpm", "omega", "rotspeed"), {"rpm": 1.0, "": 1.0}),
    "pitch_deg": (("pitch", "blpitch", "theta"), {"deg": 1.0}),
    "tsr": (("tsr", "lambda"), {"": 1.0}),
    "tip_speed": (("tip_speed", "v_tip"), {"m_s": 1.0, "mps": 1.0}),
    "cp": (("cp", "c_p"), {"": 1.0}),
    "ct": (("ct", "c_t"), {"": 1.0}),
}


@dataclass(frozen=True)
class ReferenceCurve:
    """A published curve against wind speed, in SI (W, N, N m), rpm and degrees."""

    label: str
    wind: np.ndarray
    values: dict

    def get(self, name: str) -> np.ndarray | None:
        """The values of quantity ``name`` (e.g. ``"power"``), or ``None`` without that column."""
        return self.values.get(name)


def _column_quantity(name: str):
    key = name.strip().lower().replace(" ", "_").replace("/", "_").replace("(", "_")
    key = re.sub(r"_+", "_", key.replace(")", "")).strip("_")  # "Wind (m/s)" → wind_m_s
    key = re.sub(r"^ref_", "", key)
    for q, (names, units) in _QUANTITIES.items():
        for n in names:
            if key == n and "" in units:
                return q, units[""]
            if key == n:
                return q, None  # known quantity without a unit
            for u, f in units.items():
                if u and key == f"{n}_{u}":
                    return q, f
    return None, None


def read_reference_curve(path: str | os.PathLike[str], label: str | None = None
                         ) -> ReferenceCurve:
    """Read a CSV of a published schedule or power curve (units in the header).

    One column must be the wind speed (``wind_m_s``, ``U_mps``, …); any of power
    (``P_W``/``_kW``/``_MW``), electrical power, thrust (``_N``/``_kN``/``_MN``), torque
    (``_Nm``/``_kNm``), rotor speed (``rotor_speed_rpm``), pitch (``pitch_deg``), ``tsr``,
    tip speed (``tip_speed_m_s``), ``CP`` and ``CT`` is drawn; a ``ref_`` prefix is
    allowed and other columns are ignored. A dimensional column without a unit is refused.
    """
    src = os.fspath(path)
    try:
        with open(src, newline="") as f:
            rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    except OSError as exc:
        raise InputError(f"cannot read the reference curve ({exc.strerror})", source=src,
                         field="--reference") from exc
    if len(rows) < 2:
        raise InputError("a reference curve needs a header row and at least one data row",
                         source=src, field="--reference")
    header = rows[0]
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        q, factor = _column_quantity(name)
        if q is None or q in cols:
            continue
        if factor is None:
            units = ", ".join(f"{name.strip()}_{u}" for u in _QUANTITIES[q][1] if u)
            raise InputError(f"column '{name.strip()}' has no unit; name it {units}",
                             source=src, field=name.strip())
        vals = []
        for i, r in enumerate(rows[1:], start=2):
            try:
                v = float(r[j])
            except (IndexError, ValueError) as exc:
                raise InputError(f"row {i}: '{name.strip()}' is not a number", source=src,
                                 field=name.strip(),
                                 value=r[j] if j < len(r) else None) from exc
            if not np.isfinite(v):
                raise InputError(f"row {i}: '{name.strip()}' is not finite", source=src,
                                 field=name.strip(), value=v)
            vals.append(v * factor)
        cols[q] = np.array(vals)
    if "wind" not in cols:
        raise InputError("no wind-speed column (e.g. wind_m_s or U_mps)", source=src,
                         field="header", value=",".join(header))
    if len(cols) < 2:
        raise InputError("no column to draw besides the wind speed (known: power, thrust, "
                         "torque, rotor speed, pitch, tsr, tip speed, CP, CT)", source=src,
                         field="header", value=",".join(header))
    wind = cols.pop("wind")
    return ReferenceCurve(label=label or Path(src).stem, wind=wind, values=cols)


def _draw_reference(ax, published: ReferenceCurve | None, name: str, scale: float = 1.0):
    if published is None or published.get(name) is None:
        return
    ax.plot(published.wind, published.get(name) * scale, "s", ms=4, mfc="none", mec="k",
            mew=1.0, ls=":", color="k", lw=0.8, zorder=5, label=published.label)


# --------------------------------------------------------------------------- regions

_REGION_SHADE = {"1.5": "#efefef", "2": "#ffffff", "2.5": "#efefef", "3": "#e6eef7"}


def _regions(ax: Axes, points: Sequence[SchedulePoint]) -> None:
    """Shade the control regions behind the curves and name them along the top."""
    if not points:
        return
    V = _col(points, "wind")
    reg = [str(p.region).split(" ")[0] for p in points]
    edges = np.concatenate([[V[0]], 0.5 * (V[1:] + V[:-1]), [V[-1]]])
    k = 0
    while k < len(reg):
        j = k
        while j + 1 < len(reg) and reg[j + 1] == reg[k]:
            j += 1
        lo, hi = edges[k], edges[j + 1]
        ax.axvspan(lo, hi, color=_REGION_SHADE.get(reg[k], "#ffffff"), zorder=0, lw=0)
        if k > 0:
            ax.axvline(lo, color="0.7", lw=0.6, ls="-", zorder=0.5)
        # names just above the frame, clear of the curves and the legend
        ax.text(0.5 * (lo + hi), 1.005, f"region {reg[k]}" if hi - lo > 0.12 * (V[-1] - V[0])
                else reg[k], transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                fontsize="x-small", color="0.35", clip_on=False)
        k = j + 1


def _title(ax: Axes, text: str) -> None:
    ax.set_title(text, fontsize="medium", pad=13)  # room for the region names


def _electrical(points, efficiency: float | None) -> np.ndarray | None:
    """Electrical power per point: the points' own column when they have one, else P·η."""
    if points and all(getattr(p, "electrical_power", None) is not None for p in points):
        return _col(points, "electrical_power")
    if efficiency is not None and efficiency < 1.0:
        return _col(points, "power") * efficiency
    return None


def plot_power_curve(points: Sequence[SchedulePoint], path: ImagePath, *, rated_power: float,
                     others: OtherSchedules | None = None,
                     title: str = "Power curve", efficiency: float | None = None,
                     published: ReferenceCurve | None = None) -> Path:
    """Aerodynamic and electrical power (MW) and C_P against wind speed.

    ``rated_power`` is the aerodynamic power at rated (W), drawn dotted. The
    electrical power is the points' ``electrical_power`` when they carry it, else
    P·``efficiency`` when an efficiency below 1 is given; it is drawn with the
    electrical rated power (``rated_power``·η).
    """
    fig = new_figure(11.0, 4.4, title=title)
    ax_p, ax_c = fig.subplots(1, 2)
    V = _col(points, "wind")
    P = _col(points, "power") / 1e6
    ax_p.plot(V, P, "-o", ms=3, color="C0", label="aerodynamic, schedule")
    Pe = _electrical(points, efficiency)
    if Pe is not None:
        ax_p.plot(V, Pe / 1e6, "-", color="C2", lw=1.6, label="electrical, schedule")
        if efficiency is not None:
            ax_p.axhline(rated_power * efficiency / 1e6, color="C2", ls=":", lw=1.0,
                         label=f"rated {rated_power * efficiency / 1e6:.4g} MW electrical")
    ax_c.plot(V, _col(points, "cp"), "-o", ms=3, color="C0", label="schedule")
    for i, (label, pts) in enumerate(_others(others)):
        ax_p.plot(_col(pts, "wind"), _col(pts, "power") / 1e6, "--", color=f"C{i + 3}",
                  label=label)
        ax_c.plot(_col(pts, "wind"), _col(pts, "cp"), "--", color=f"C{i + 3}", label=label)
    ax_p.axhline(rated_power / 1e6, color="0.4", ls=":", lw=1.0,
                 label=f"rated {rated_power / 1e6:.4g} MW aerodynamic")
    _draw_reference(ax_p, published, "power", 1e-6)
    if published is not None and published.get("power") is None:
        _draw_reference(ax_p, published, "electrical_power", 1e-6)
    _draw_reference(ax_c, published, "cp")
    _failed(ax_p, points, P)
    ax_p.set_xlabel("wind speed V (m/s)")
    ax_p.set_ylabel("power P (MW)")
    _title(ax_p, "power")
    ax_c.set_xlabel("wind speed V (m/s)")
    ax_c.set_ylabel("power coefficient $C_P$ (–)")
    _title(ax_c, "power coefficient $C_P$")
    ax_c.set_ylim(bottom=0.0)
    for ax in (ax_p, ax_c):
        grid(ax)
        _regions(ax, points)
        ax.legend(fontsize="small", loc="best")
    return save_figure(fig, path)


def plot_speed_pitch(points: Sequence[SchedulePoint], path: ImagePath, *,
                     rpm_limits: tuple[float, float],
                     pitch_limits: tuple[float, float], others: OtherSchedules | None = None,
                     title: str = "Rotor speed and pitch schedule",
                     rotor_radius: float | None = None, max_tip_speed: float | None = None,
                     published: ReferenceCurve | None = None,
                     tip_radius: float | None = None) -> Path:
    """Ω(V) (rpm) with its limits, θ(V) (deg) with the fine pitch, λ(V) and the tip speed
    (m/s) with its limit. λ = Ω R / V on ``rotor_radius``; the tip speed is Ω
    ``tip_radius`` (default ``rotor_radius``)."""
    tip_radius = tip_radius or rotor_radius
    fig = new_figure(11.0, 7.6, title=title)
    (ax_o, ax_t), (ax_l, ax_v) = fig.subplots(2, 2, sharex=True)
    V = _col(points, "wind")
    series = (("rpm", ax_o), ("pitch_deg", ax_t), ("tsr", ax_l), ("tip_speed", ax_v))
    for name, ax in series:
        ax.plot(V, _col(points, name), "-o", ms=3, color="C0", label="schedule")
        for i, (label, pts) in enumerate(_others(others)):
            ax.plot(_col(pts, "wind"), _col(pts, name), "--", color=f"C{i + 1}", label=label)
        _draw_reference(ax, published, name)
        _failed(ax, points, _col(points, name))
    if published is not None and rotor_radius:
        # a published curve with rotor speed but no tip speed or TSR: derive them
        rpm = published.get("rpm")
        if rpm is not None:
            omega = rpm * (2 * np.pi / 60)
            if published.get("tip_speed") is None:
                _draw_reference(ax_v, ReferenceCurve(published.label, published.wind,
                                                     {"tip_speed": omega * tip_radius}),
                                "tip_speed")
            if published.get("tsr") is None:
                _draw_reference(ax_l, ReferenceCurve(published.label, published.wind,
                                                     {"tsr": omega * rotor_radius
                                                      / published.wind}), "tsr")
    lo, hi = rpm_limits
    ax_o.axhline(lo, color="0.4", ls=":", lw=1.0, label=f"limits {lo:.3g}, {hi:.3g} rpm")
    ax_o.axhline(hi, color="0.4", ls=":", lw=1.0)
    ax_t.axhline(pitch_limits[0], color="0.4", ls=":", lw=1.0,
                 label=f"min pitch {pitch_limits[0]:g}°")
    if max_tip_speed is not None:
        ax_v.axhline(max_tip_speed, color=FAIL_COLOR, ls="-.", lw=1.0,
                     label=f"tip-speed limit {max_tip_speed:g} m/s")
    elif rotor_radius:
        ax_v.axhline(hi * (2 * np.pi / 60) * tip_radius, color="0.4", ls=":", lw=1.0,
                     label="at the rotor-speed limit")
    labels = {ax_o: ("rotor speed Ω (rpm)", "rotor speed"), ax_t: ("blade pitch θ (deg)", "pitch"),
              ax_l: ("tip-speed ratio λ (–)", "tip-speed ratio"),
              ax_v: ("tip speed ΩR (m/s)", "tip speed")}
    for ax, (yl, tl) in labels.items():
        ax.set_ylabel(yl)
        _title(ax, tl)
        grid(ax)
        _regions(ax, points)
        ax.legend(fontsize="small", loc="best")
    for ax in (ax_l, ax_v):
        ax.set_xlabel("wind speed V (m/s)")
    return save_figure(fig, path)


def plot_thrust(points: Sequence[SchedulePoint], path: ImagePath, *, cap: float | None = None,
                others: OtherSchedules | None = None,
                title: str = "Rotor thrust", published: ReferenceCurve | None = None) -> Path:
    """Thrust (MN) against wind speed; the thrust cap drawn where there is one."""
    fig = new_figure(6.8, 4.6, title=title)
    ax = fig.subplots()
    V = _col(points, "wind")
    T = _col(points, "thrust") / 1e6
    ax.plot(V, T, "-o", ms=3, color="C0", label="schedule")
    for i, (label, pts) in enumerate(_others(others)):
        ax.plot(_col(pts, "wind"), _col(pts, "thrust") / 1e6, "--", color=f"C{i + 1}",
                label=label)
    if cap is not None:
        ax.axhline(cap / 1e6, color=FAIL_COLOR, ls="-.", lw=1.2, label=f"thrust cap {cap / 1e6:.4g} MN")
    _draw_reference(ax, published, "thrust", 1e-6)
    k = int(np.argmax(T))
    ax.annotate(f"max {T[k]:.4g} MN at {V[k]:g} m/s", (V[k], T[k]), xytext=(12, 8),
                textcoords="offset points", fontsize="small")
    _failed(ax, points, T)
    ax.set_xlabel("wind speed V (m/s)")
    ax.set_ylabel("rotor thrust T (MN)")
    ax.set_ylim(bottom=0.0)
    grid(ax)
    _regions(ax, points)
    ax.legend(fontsize="small", loc="lower right")
    return save_figure(fig, path)


def plot_cp_surface(surface: Surface, points: Sequence[SchedulePoint], path: ImagePath, *,
                    title: str = "$C_P$ surface") -> Path:
    """C_P(λ, θ) filled contours with the schedule's (λ, θ) at every wind speed on top.

    Points of the trajectory outside the surface's grid are listed in the corner
    (at low wind the minimum rotor speed drives λ far above the C_P maximum).
    """
    from matplotlib.ticker import MaxNLocator

    tsr = np.asarray(surface.tsr, float)
    pitch = np.asarray(surface.pitch_deg, float)
    cp = np.where(np.asarray(surface.converged, bool), np.asarray(surface.cp, float), np.nan)
    fig = new_figure(8.6, 5.8)
    ax = fig.subplots()
    zz = np.ma.masked_invalid(np.where(cp < 0, np.nan, cp))
    zmax = float(zz.max()) if zz.count() else 1.0
    levels = MaxNLocator(nbins=20).tick_values(0.0, max(zmax, 1e-3))
    cs = ax.contourf(tsr, pitch, zz.T, levels=levels, cmap="viridis")
    lines = ax.contour(tsr, pitch, zz.T, levels=levels[::4], colors="k", linewidths=0.5,
                       alpha=0.6)
    label_contours(ax, lines)
    fig.colorbar(cs, ax=ax, shrink=0.95).set_label("power coefficient $C_P$ (–), grey: < 0")
    ax.set_facecolor("0.85")
    odd = np.asarray(surface.converged, bool) & ~np.asarray(surface.windmill, bool)
    if odd.any():
        ii, jj = np.nonzero(odd)
        ax.plot(tsr[ii], pitch[jj], "o", ms=3.4, mfc="k", mec="white", mew=0.7, zorder=4,
                label="not windmill state (brake, reversed)")
    if zz.count():
        i, j = np.unravel_index(int(np.nanargmax(np.where(np.isfinite(cp), cp, -np.inf))),
                                cp.shape)
        ax.plot(tsr[i], pitch[j], "*", ms=15, mfc="white", mec="k", zorder=5,
                label=f"$C_{{P,max}}$ = {cp[i, j]:.4f} (λ = {tsr[i]:g}, θ = {pitch[j]:g}°)")
    lam = _col(points, "tsr")
    th = _col(points, "pitch_deg")
    V = _col(points, "wind")
    ax.plot(lam, th, "-", color="white", lw=2.4, zorder=6)
    ax.plot(lam, th, "-o", color="#d95f02", ms=3.5, lw=1.2, zorder=7,
            label="schedule (λ(V), θ(V))")
    inside = (lam >= tsr[0]) & (lam <= tsr[-1]) & (th >= pitch[0]) & (th <= pitch[-1])
    step = max(1, len(V) // 8)
    for k in range(0, len(V), step):
        if inside[k]:
            ax.annotate(f"{V[k]:g}", (lam[k], th[k]), xytext=(4, 4), textcoords="offset points",
                        fontsize="x-small", color="white", zorder=8,
                        path_effects=[patheffects.withStroke(linewidth=2.2, foreground="k")])
    if not inside.all():
        out = [f"{V[k]:g} m/s (λ {lam[k]:.1f}, θ {th[k]:.1f}°)" for k in np.flatnonzero(~inside)]
        text = "off the grid: " + ", ".join(out[:5]) + (" …" if len(out) > 5 else "")
        ax.set_title(text, fontsize="x-small", color="0.3")
    ax.set_xlim(tsr[0], tsr[-1])
    ax.set_ylim(pitch[0], pitch[-1])
    ax.set_xlabel("tip-speed ratio λ (–)")
    ax.set_ylabel("blade pitch θ (deg)")
    ax.legend(fontsize="small", loc="upper right", framealpha=0.9)
    fig.suptitle(f"{title}\n$C_P$ at V = {surface.wind:g} m/s ({tsr.size} × {pitch.size} points)"
                 ", wind speeds (m/s) labelled on the trajectory", fontsize="medium")
    return save_figure(fig, path)
