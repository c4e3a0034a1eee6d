"""Figures of a schedule run: power curve, Ω and pitch schedules, thrust, C_P surface.

Pure functions in the style of :mod:`rotoropt.design_plots`: each takes arrays
(or :class:`~rotoropt.schedule.SchedulePoint` lists) and a path, builds a
:class:`matplotlib.figure.Figure` on the Agg canvas, writes the file atomically
and returns its path.

* :func:`plot_power_curve` — power (and C_P) against wind speed, rated power drawn;
* :func:`plot_speed_pitch` — rotor speed and pitch schedules with their limits;
* :func:`plot_thrust` — thrust against wind speed, the thrust cap drawn;
* :func:`plot_cp_surface` — the C_P(λ, θ) contour with the schedule's operating
  trajectory (λ(V), θ(V)) drawn on it.

The schedule of the run is solid; comparison schedules (the unconstrained schedule
of a peak-shaving run, the reference blade of a design+schedule run) are dashed.
Points that are not optimal are marked with a red cross.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .design_plots import _save

__all__ = ["plot_cp_surface", "plot_power_curve", "plot_speed_pitch", "plot_thrust"]

_FAIL = "#d62728"


def _grid(ax) -> None:
    ax.grid(True, color="0.88", linewidth=0.7)
    ax.set_axisbelow(True)


def _col(points, name: str) -> np.ndarray:
    return np.array([getattr(p, name) for p in points], float)


def _failed(ax, points, y) -> None:
    bad = [k for k, p in enumerate(points) if p.status != "optimal"]
    if bad:
        V = _col(points, "wind")
        ax.plot(V[bad], np.asarray(y)[bad], "x", color=_FAIL, ms=8, mew=2, zorder=6,
                label="not optimal")


def _others(others) -> list[tuple[str, Sequence]]:
    return [(label, pts) for label, pts in (others or []) if pts]


def plot_power_curve(points, path, *, rated_power: float, others=None,
                     title: str = "Power curve") -> Path:
    """Aerodynamic power (MW) and C_P against wind speed; the rated power dashed."""
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    ax_p, ax_c = fig.subplots(1, 2)
    fig.suptitle(title, fontsize="medium")
    V = _col(points, "wind")
    P = _col(points, "power") / 1e6
    ax_p.plot(V, P, "-o", ms=3, color="C0", label="schedule")
    ax_c.plot(V, _col(points, "cp"), "-o", ms=3, color="C0", label="schedule")
    for i, (label, pts) in enumerate(_others(others)):
        ax_p.plot(_col(pts, "wind"), _col(pts, "power") / 1e6, "--", color=f"C{i + 1}",
                  label=label)
        ax_c.plot(_col(pts, "wind"), _col(pts, "cp"), "--", color=f"C{i + 1}", label=label)
    ax_p.axhline(rated_power / 1e6, color="0.4", ls=":", lw=1.0,
                 label=f"rated {rated_power / 1e6:g} MW")
    _failed(ax_p, points, P)
    ax_p.set_xlabel("wind speed V (m/s)")
    ax_p.set_ylabel("aerodynamic power P (MW)")
    ax_c.set_xlabel("wind speed V (m/s)")
    ax_c.set_ylabel("power coefficient $C_P$ (–)")
    for ax in (ax_p, ax_c):
        _grid(ax)
        ax.legend(fontsize="small")
    return _save(fig, path)


def plot_speed_pitch(points, path, *, rpm_limits: tuple[float, float],
                     pitch_limits: tuple[float, float], others=None,
                     title: str = "Rotor speed and pitch schedule") -> Path:
    """Ω(V) (rpm) with its limits and θ(V) (deg) with the fine pitch."""
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    ax_o, ax_t = fig.subplots(1, 2)
    fig.suptitle(title, fontsize="medium")
    V = _col(points, "wind")
    rpm = _col(points, "rpm")
    pitch = _col(points, "pitch_deg")
    ax_o.plot(V, rpm, "-o", ms=3, color="C0", label="schedule")
    ax_t.plot(V, pitch, "-o", ms=3, color="C0", label="schedule")
    for i, (label, pts) in enumerate(_others(others)):
        ax_o.plot(_col(pts, "wind"), _col(pts, "rpm"), "--", color=f"C{i + 1}", label=label)
        ax_t.plot(_col(pts, "wind"), _col(pts, "pitch_deg"), "--", color=f"C{i + 1}",
                  label=label)
    lo, hi = rpm_limits
    ax_o.axhline(lo, color="0.4", ls=":", lw=1.0, label=f"limits {lo:.3g}, {hi:.3g} rpm")
    ax_o.axhline(hi, color="0.4", ls=":", lw=1.0)
    ax_t.axhline(pitch_limits[0], color="0.4", ls=":", lw=1.0,
                 label=f"min pitch {pitch_limits[0]:g}°")
    _failed(ax_o, points, rpm)
    _failed(ax_t, points, pitch)
    ax_o.set_ylabel("rotor speed Ω (rpm)")
    ax_t.set_ylabel("blade pitch θ (deg)")
    for ax in (ax_o, ax_t):
        ax.set_xlabel("wind speed V (m/s)")
        _grid(ax)
        ax.legend(fontsize="small")
    return _save(fig, path)


def plot_thrust(points, path, *, cap: float | None = None, others=None,
                title: str = "Rotor thrust") -> Path:
    """Thrust (MN) against wind speed; the thrust cap drawn where there is one."""
    fig = Figure(figsize=(6.8, 4.4), layout="constrained")
    ax = fig.subplots()
    fig.suptitle(title, fontsize="medium")
    V = _col(points, "wind")
    T = _col(points, "thrust") / 1e6
    ax.plot(V, T, "-o", ms=3, color="C0", label="schedule")
    for i, (label, pts) in enumerate(_others(others)):
        ax.plot(_col(pts, "wind"), _col(pts, "thrust") / 1e6, "--", color=f"C{i + 1}",
                label=label)
    if cap is not None:
        ax.axhline(cap / 1e6, color=_FAIL, ls="-.", lw=1.2, label=f"thrust cap {cap / 1e6:.4g} MN")
    k = int(np.argmax(T))
    ax.annotate(f"max {T[k]:.4g} MN at {V[k]:g} m/s", (V[k], T[k]), xytext=(12, 8),
                textcoords="offset points", fontsize="small")
    _failed(ax, points, T)
    ax.set_xlabel("wind speed V (m/s)")
    ax.set_ylabel("rotor thrust T (MN)")
    ax.set_ylim(bottom=0.0)
    _grid(ax)
    ax.legend(fontsize="small")
    return _save(fig, path)


def plot_cp_surface(surface, points, path, *, title: str = "C_P surface") -> Path:
    """C_P(λ, θ) filled contours with the schedule's (λ, θ) at every wind speed on top.

    Points of the trajectory outside the surface's grid are listed in the corner
    (at low wind the minimum rotor speed drives λ far above the C_P maximum).
    """
    from matplotlib.ticker import MaxNLocator

    tsr = np.asarray(surface.tsr, float)
    pitch = np.asarray(surface.pitch_deg, float)
    cp = np.where(np.asarray(surface.converged, bool), np.asarray(surface.cp, float), np.nan)
    fig = Figure(figsize=(8.6, 5.8), layout="constrained")
    ax = fig.subplots()
    zz = np.ma.masked_invalid(np.where(cp < 0, np.nan, cp))
    zmax = float(zz.max()) if zz.count() else 1.0
    levels = MaxNLocator(nbins=20).tick_values(0.0, max(zmax, 1e-3))
    cs = ax.contourf(tsr, pitch, zz.T, levels=levels, cmap="viridis")
    lines = ax.contour(tsr, pitch, zz.T, levels=levels[::4], colors="k", linewidths=0.5,
                       alpha=0.6)
    ax.clabel(lines, fmt="%g", fontsize="x-small")
    fig.colorbar(cs, ax=ax, shrink=0.95).set_label("power coefficient $C_P$ (–), grey: < 0")
    ax.set_facecolor("0.85")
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
                        fontsize="x-small", color="white", zorder=8)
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
    return _save(fig, path)
