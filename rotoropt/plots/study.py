"""Figures of a constraint study (:mod:`rotoropt.study.spec`).

Pure functions in the style of :mod:`rotoropt.plots.design`: arrays in, a
:class:`matplotlib.figure.Figure` in the common style (:mod:`rotoropt.plots.figure`), the
file written atomically, its path returned.

* :func:`plot_front` — the ε-constraint front (objective or power against the cap's
  bound) with each point's shadow price drawn as a short tangent segment, and below
  it the shadow price against the central finite-difference slope of the front;
* :func:`plot_objective` — the objective against a swept value (no cap on the axis);
* :func:`plot_blades` — chord and twist of every point, coloured by the swept value;
* :func:`plot_contour` — a 2-D sweep's objective as a filled contour map;
* :func:`plot_schedules` — a schedule study's power, thrust, rotor speed and pitch
  against the wind speed, one line per point, coloured by the swept value.

Points that are not optimal are drawn as red crosses on the axis (they have no value).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import cm, colors
from matplotlib.text import Text

from rotoropt.plots.figure import FAIL_COLOR, ImagePath, grid, new_figure, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Coefficient names written as plain text by the callers (``C_P``, ``CP``), as mathtext.
_COEFFICIENT = re.compile(r"(?<![\w$])(C_?([PTQ]))(?![\w$])")


def _mathtext(text: str) -> str:
    return _COEFFICIENT.sub(lambda m: f"$C_{m.group(2)}$", text)


def _save(fig: Figure, path: ImagePath) -> Path:
    """Write the figure with every C_P, C_T, C_Q of its texts in mathtext."""
    for t in fig.findobj(Text):
        txt = t.get_text()
        if txt:
            t.set_text(_mathtext(txt))
    return save_figure(fig, path)

__all__ = ["plot_blades", "plot_contour", "plot_front", "plot_objective", "plot_schedules"]


def _mark_bad(ax: Axes, xs: Sequence[float], label: str | None = "not optimal") -> None:
    xs = [x for x in xs if np.isfinite(x)]
    if xs:
        ax.plot(xs, np.zeros(len(xs)), "x", color=FAIL_COLOR, ms=7, mew=1.6, label=label,
                transform=ax.get_xaxis_transform(), clip_on=False)


def plot_front(fronts: Sequence[dict], path: ImagePath, *, title: str, xlabel: str, ylabel: str,
               price_label: str, x_scale: float = 1.0, price_scale: float = 1.0,
               second_price_label: str | None = None) -> Path:
    """The front(s) and their shadow prices.

    ``fronts``: dicts with lists ``x``, ``y``, ``slope`` (dy/dx from the shadow price),
    ``fd`` (central finite-difference slope dy/dx, NaN where not available), ``status``
    and a ``label`` (one line of a 2-D sweep, "" for a 1-D sweep). The x axis shows
    x / ``x_scale``; the price panel shows slope x ``price_scale`` (e.g. W of power per N
    for a C_P objective), and with ``second_price_label`` the unscaled slope on a second
    axis.
    """
    fig = new_figure(7.6, 7.8, title=title)
    ax, axp = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
    for a in (ax, axp):
        grid(a)
    palette = cm.viridis(np.linspace(0.0, 0.85, max(len(fronts), 1)))
    xs_all = [np.asarray(f["x"], float) / x_scale for f in fronts]
    finite = np.concatenate([x[np.isfinite(x)] for x in xs_all]) if xs_all else np.array([])
    bad_x = []
    for n, (f, color) in enumerate(zip(fronts, palette)):
        x = np.asarray(f["x"], float) / x_scale
        y = np.asarray(f["y"], float)
        s = np.asarray(f["slope"], float) * x_scale  # dy per unit of the scaled axis
        fd = np.asarray(f["fd"], float)
        good = np.isfinite(x) & np.isfinite(y)
        order = np.argsort(x[good])
        lab = f["label"] or "optimum at each bound"
        ax.plot(x[good][order], y[good][order], "-", color="0.6", lw=0.8, zorder=1)
        ax.plot(x[good][order], y[good][order], "o", color=color, ms=3.5, label=lab, zorder=3)
        n_good = int(good.sum())
        span = float(np.ptp(x[good])) if n_good > 1 else (float(np.ptp(finite)) or 1.0)
        half = 0.25 * span / max(n_good - 1, 1)  # a tangent spans half the point spacing
        for xi, yi, si in zip(x[good], y[good], s[good]):
            if np.isfinite(si):
                ax.plot([xi - half, xi + half], [yi - si * half, yi + si * half],
                        color="tab:orange", lw=2.2, solid_capstyle="round", zorder=2)
        price = np.asarray(f["slope"], float) * price_scale
        axp.plot(x[good][order], price[good][order], "o-", color=color, ms=3.5, lw=1.2,
                 label="shadow price" if not f["label"] else f"price, {f['label']}")
        m = np.isfinite(fd)
        if m.any():
            axp.plot(x[m], fd[m] * price_scale, "s", mfc="none", mec="k", ms=6.5,
                     label="finite-difference slope of the front" if n == 0 else None)
        bad_x += [xi for xi, st in zip(x, f["status"]) if st not in ("optimal", "acceptable")]
    ax.plot([], [], color="tab:orange", lw=2.2, label="shadow price as the local slope")
    _mark_bad(ax, bad_x)
    _mark_bad(axp, bad_x, label=None)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize="small", loc="best")
    axp.set_xlabel(xlabel)
    axp.set_ylabel(price_label)
    axp.legend(fontsize="small", loc="best")
    if second_price_label and price_scale not in (0.0, 1.0):
        sec = axp.secondary_yaxis("right", functions=(lambda v: v / price_scale,
                                                       lambda v: v * price_scale))
        sec.set_ylabel(second_price_label)
    return _save(fig, path)


def plot_objective(x: Sequence[float], y: Sequence[float], status: Sequence[str],
                   path: ImagePath, *,
                   title: str, xlabel: str, ylabel: str) -> Path:
    """The objective against the swept value (a sweep that moves no cap)."""
    fig = new_figure(7.0, 4.4, title=title)
    ax = fig.subplots()
    grid(ax)
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    good = np.isfinite(y)
    order = np.argsort(x[good])
    ax.plot(x[good][order], y[good][order], "o-", ms=3.5, lw=1.2)
    _mark_bad(ax, [xi for xi, st in zip(x, status) if st not in ("optimal", "acceptable")])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return _save(fig, path)


def _value_colours(values: Sequence[float]) -> tuple[colors.Normalize, colors.Colormap]:
    """The colour scale of one line per swept value: viridis over the values' range (a
    unit-wide range around a single value)."""
    vals = np.asarray(values, float)
    lo, hi = (float(vals.min()), float(vals.max())) if vals.size else (0.0, 1.0)
    if hi == lo:
        lo, hi = lo - 0.5, hi + 0.5
    return colors.Normalize(lo, hi), cm.viridis


def plot_blades(curves: Sequence[tuple[float, np.ndarray, np.ndarray, np.ndarray]],
                path: ImagePath, *,
                title: str, cbar_label: str) -> Path:
    """Chord and twist against radius, one line per point, coloured by its swept value.

    ``curves``: (value, r_m, chord_m, twist_deg) per point.
    """
    fig = new_figure(12.0, 4.4, title=title)
    ax_c, ax_t = fig.subplots(1, 2)
    norm, cmap = _value_colours([c[0] for c in curves])
    for v, r, c, t in curves:
        col = cmap(norm(v))
        ax_c.plot(r, c, color=col, lw=1.1)
        ax_t.plot(r, t, color=col, lw=1.1)
    for a, lab in ((ax_c, "chord (m)"), (ax_t, "twist (deg)")):
        grid(a)
        a.set_xlabel("r (m)")
        a.set_ylabel(lab)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=[ax_c, ax_t], label=cbar_label, shrink=0.9)
    return _save(fig, path)


def plot_contour(x: np.ndarray, y: np.ndarray, Z: np.ndarray, bad: np.ndarray,
                 path: ImagePath, *,
                 title: str, xlabel: str, ylabel: str, zlabel: str) -> Path:
    """A 2-D sweep: Z[i, j] at (x[i], y[j]); points that are not optimal are crossed out."""
    fig = new_figure(7.2, 5.4, title=title)
    ax = fig.subplots()
    X, Y = np.meshgrid(x, y, indexing="ij")
    Zm = np.ma.masked_invalid(Z)
    if Zm.count() >= 4 and x.size > 1 and y.size > 1:
        cs = ax.contourf(X, Y, Zm, levels=14, cmap="viridis")
        ax.contour(X, Y, Zm, levels=cs.levels, colors="k", linewidths=0.4, alpha=0.5)
        fig.colorbar(cs, ax=ax, label=zlabel)
    else:
        sc = ax.scatter(X.ravel(), Y.ravel(), c=Zm.ravel(), cmap="viridis")
        fig.colorbar(sc, ax=ax, label=zlabel)
    ax.plot(X[~bad], Y[~bad], ".", color="k", ms=3)
    if bad.any():
        ax.plot(X[bad], Y[bad], "x", color=FAIL_COLOR, ms=8, mew=1.8, label="not optimal")
        ax.legend(fontsize="small", loc="best")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return _save(fig, path)


def plot_schedules(curves: Sequence[tuple[float, dict]], path: ImagePath, *, title: str,
                   cbar_label: str) -> Path:
    """Power, thrust, rotor speed and pitch against wind speed, one line per study point.

    ``curves``: (swept value, {wind_m_s, power_W, thrust_N, rotor_speed_rpm, pitch_deg}).
    """
    fig = new_figure(11.0, 7.0, title=title)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    norm, cmap = _value_colours([c[0] for c in curves])
    spec = (("power_W", 1e-6, "power (MW)"), ("thrust_N", 1e-6, "thrust (MN)"),
            ("rotor_speed_rpm", 1.0, "rotor speed (rpm)"), ("pitch_deg", 1.0, "pitch (deg)"))
    for v, d in curves:
        for ax, (key, scale, _) in zip(axes, spec):
            ax.plot(d["wind_m_s"], np.asarray(d[key], float) * scale, color=cmap(norm(v)),
                    lw=1.1)
    for ax, (_, _, lab) in zip(axes, spec):
        grid(ax)
        ax.set_ylabel(lab)
    for ax in axes[2:]:
        ax.set_xlabel("wind speed (m/s)")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), label=cbar_label,
                 shrink=0.9)
    return _save(fig, path)
