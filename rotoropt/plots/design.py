"""Figures of a design run: the optimised blade against the reference blade.

Pure functions in the style of :mod:`rotoropt.plots.operating`: each takes arrays or
:class:`~rotoropt.analysis.results.OperatingPointResult` records and a path, builds a
:class:`matplotlib.figure.Figure` in the common style (:mod:`rotoropt.plots.figure`),
writes the file atomically and returns its path.

* :func:`plot_planform` — chord and twist, reference and optimised, with the
  B-spline control points and the design bounds;
* :func:`plot_induction` — a and a' along the span;
* :func:`plot_alpha_stall` — angle of attack against the fitted polars' stall angle;
* :func:`plot_spanwise_loads` — normal and tangential load per unit span, N' and T'.

Optimised curves are solid, reference curves dashed; several operating points get
one colour each.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.plots.figure import ImagePath, grid, new_figure, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from rotoropt.analysis.results import OperatingPointResult

__all__ = ["plot_alpha_stall", "plot_induction", "plot_planform", "plot_spanwise_loads",
           "spline_control_points"]


def _axes(n: int, title: str) -> tuple[Figure, np.ndarray]:
    fig = new_figure(6.4 * n if n < 3 else 13.0, 4.2, title=title)
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax in axes:
        grid(ax)
    return fig, axes


def _colors(n: int) -> list[str]:
    return [f"C{i % 10}" for i in range(n)]


def _labels(labels: Sequence[str] | None, n: int) -> list[str]:
    return list(labels) if labels is not None else [f"point {k}" for k in range(n)]


def spline_control_points(x: ArrayLike, values: ArrayLike, n_points: int
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Abscissae and values of the B-spline control points of a design distribution.

    ``values`` at the stations ``x`` lie on the clamped cubic B-spline with
    ``n_points`` control points of :func:`rotoropt.nlp.spec.bspline_basis`; the values are
    recovered by least squares (exact for a distribution the NLP made) and placed at
    the Greville abscissae, where a control point pulls the curve. With
    ``n_points >= len(x)`` every station is a control point.
    """
    from rotoropt.nlp.sand import bspline_basis  # here, not at the top: it loads CasADi

    x = np.asarray(x, float)
    values = np.asarray(values, float)
    if n_points >= x.size:
        return x, values
    A = bspline_basis(x, n_points)
    ctrl, *_ = np.linalg.lstsq(A, values, rcond=None)
    degree = 3
    n_inner = n_points - degree - 1
    inner = np.linspace(x[0], x[-1], n_inner + 2)[1:-1] if n_inner > 0 else np.array([])
    t = np.concatenate([[x[0]] * (degree + 1), inner, [x[-1]] * (degree + 1)])
    greville = np.array([t[j + 1:j + 1 + degree].mean() for j in range(n_points)])
    return greville, ctrl


def plot_planform(span: ArrayLike, chord_ref: ArrayLike, chord_opt: ArrayLike,
                  twist_ref_deg: ArrayLike, twist_opt_deg: ArrayLike, path: ImagePath, *,
                  title: str = "Planform", interior: ArrayLike | None = None,
                  chord_points: int = 0,
                  twist_points: int = 0, chord_bounds: tuple[float, float] | None = None,
                  twist_bounds_deg: tuple[float, float] | None = None,
                  max_chord: float | None = None) -> Path:
    """Chord (m) and twist (deg) against span (m): reference dashed, optimised solid.

    With ``interior`` (mask of the design stations) and ``chord_points`` /
    ``twist_points`` (> 0), the B-spline control points of the optimised blade are
    drawn as open squares; the design bounds (and a ``max_chord`` cap) are shaded or
    drawn as dotted lines where they fall near the curves.
    """
    fig, (ax_c, ax_t) = _axes(2, title)
    span = np.asarray(span, float)
    mask = np.ones(span.size, bool) if interior is None else np.asarray(interior, bool)
    for ax, ref, opt, col, n_ctrl, bounds, unit in (
            (ax_c, chord_ref, chord_opt, "C0", chord_points, chord_bounds, "m"),
            (ax_t, twist_ref_deg, twist_opt_deg, "C1", twist_points, twist_bounds_deg, "deg")):
        ax.plot(span, ref, "--", color="0.45", label="reference")
        ax.plot(span, opt, "-", color=col, label="optimised")
        if n_ctrl and mask.sum() >= 2:
            xc, yc = spline_control_points(span[mask], np.asarray(opt, float)[mask], n_ctrl)
            ax.plot(xc, yc, ":", color=col, lw=0.8, alpha=0.8)
            ax.plot(xc, yc, "s", ms=5, mfc="white", mec=col, mew=1.2,
                    label=f"control points ({n_ctrl})")
        if bounds is not None:
            # draw a bound only when it is near the curves (0.05…20 m would flatten them)
            lo, hi = bounds
            y0, y1 = ax.get_ylim()
            pad = 0.25 * (y1 - y0)
            near = [b for b in (lo, hi) if y0 - pad <= b <= y1 + pad]
            if lo >= y0 - pad:
                ax.axhspan(min(y0, lo) - pad, lo, color="0.9", zorder=0, lw=0)
            if hi <= y1 + pad:
                ax.axhspan(hi, max(y1, hi) + pad, color="0.9", zorder=0, lw=0)
            for b in near:
                ax.axhline(b, color="0.3", ls=":", lw=1.0)
            ax.set_ylim(min([y0] + near) - 0.03 * pad, max([y1] + near) + 0.03 * pad)
            ax.plot([], [], ":", color="0.3",
                    label=f"design bounds {lo:g}…{hi:g} {unit}" + ("" if near else " (off scale)"))
    if max_chord is not None:
        ax_c.axhline(max_chord, color="tab:red", ls="-.", lw=1.0,
                     label=f"max chord {max_chord:.3g} m")
    ax_c.set_ylim(bottom=0.0)
    ax_c.set_xlabel("span (m)")
    ax_c.set_ylabel("chord c (m)")
    ax_c.set_title("chord", fontsize="medium")
    ax_t.set_xlabel("span (m)")
    ax_t.set_ylabel("twist β (deg, + to feather)")
    ax_t.set_title("twist", fontsize="medium")
    for ax in (ax_c, ax_t):
        ax.legend(fontsize="small")
    return save_figure(fig, path)


def _legend_styles(ax: Axes, optimised_only: bool) -> None:
    """A legend for line styles next to the per-point colours."""
    ax.plot([], [], "-", color="0.3", label="optimised (solid)")
    if not optimised_only:
        ax.plot([], [], "--", color="0.3", alpha=0.6, label="reference (dashed)")
    ax.legend(fontsize="small")


def _solved(stations) -> np.ndarray:
    """Stations with a BEMT solution: the hub and tip end nodes carry none (zero load)."""
    reg = np.asarray(stations.region, dtype=object)
    return reg != "end"


def plot_induction(optimised: Sequence[OperatingPointResult], path: ImagePath, *,
                   reference: Sequence[OperatingPointResult] | None = None,
                   labels: Sequence[str] | None = None, title: str = "Induction") -> Path:
    """Axial a and tangential a' induction along the span, per operating point
    (the end nodes at hub and tip, which carry no solution, are left out)."""
    fig, (ax_a, ax_ap) = _axes(2, title)
    labels = _labels(labels, len(optimised))
    for k, (res, col) in enumerate(zip(optimised, _colors(len(optimised)))):
        s = res.stations
        m = _solved(s)
        ax_a.plot(s.r[m], s.a[m], "-", color=col, label=f"{labels[k]} optimised")
        ax_ap.plot(s.r[m], s.ap[m], "-", color=col, label=labels[k])
        if reference is not None:
            r = reference[k].stations
            mr = _solved(r)
            ax_a.plot(r.r[mr], r.a[mr], "--", color=col, alpha=0.6,
                      label=f"{labels[k]} reference")
            ax_ap.plot(r.r[mr], r.ap[mr], "--", color=col, alpha=0.6)
    ax_a.axhline(1.0 / 3.0, color="0.6", linewidth=0.8, linestyle=":", label="a = 1/3")
    ax_a.set_xlabel("span (m)")
    ax_a.set_ylabel("axial induction a (–)")
    ax_a.set_title("axial induction a", fontsize="medium")
    ax_ap.set_xlabel("span (m)")
    ax_ap.set_ylabel("tangential induction a' (–)")
    ax_ap.set_title("tangential induction a'", fontsize="medium")
    ax_a.legend(fontsize="small")
    _legend_styles(ax_ap, reference is None)
    return save_figure(fig, path)


def plot_alpha_stall(optimised: Sequence[OperatingPointResult], alpha_stall_deg: ArrayLike,
                     path: ImagePath, *, reference: Sequence[OperatingPointResult] | None = None,
                     labels: Sequence[str] | None = None, title: str = "Angle of attack") -> Path:
    """α (deg) at every station against the fitted polars' stall angle α_stall."""
    fig, (ax,) = _axes(1, title)
    labels = _labels(labels, len(optimised))
    r0 = optimised[0].stations.r
    ax.plot(r0, alpha_stall_deg, "-", color="k", linewidth=1.4, label=r"$\alpha_{stall}$ (fitted polar)")
    for k, (res, col) in enumerate(zip(optimised, _colors(len(optimised)))):
        s = res.stations
        ax.plot(s.r, np.degrees(s.alpha), "-", color=col, label=f"{labels[k]} optimised")
        if reference is not None:
            r = reference[k].stations
            ax.plot(r.r, np.degrees(r.alpha), "--", color=col, alpha=0.6,
                    label=f"{labels[k]} reference")
    ax.set_xlabel("span (m)")
    ax.set_ylabel("angle of attack α (deg)")
    ax.legend(fontsize="small")
    return save_figure(fig, path)


def plot_spanwise_loads(optimised: Sequence[OperatingPointResult], path: ImagePath, *,
                        reference: Sequence[OperatingPointResult] | None = None,
                        labels: Sequence[str] | None = None,
                        title: str = "Spanwise loads") -> Path:
    """Normal N' and tangential T' load per unit span of one blade (kN/m)."""
    fig, (ax_n, ax_t) = _axes(2, title)
    labels = _labels(labels, len(optimised))
    for k, (res, col) in enumerate(zip(optimised, _colors(len(optimised)))):
        s = res.stations
        ax_n.plot(s.r, s.Np / 1e3, "-", color=col, label=f"{labels[k]} optimised")
        ax_t.plot(s.r, s.Tp / 1e3, "-", color=col, label=labels[k])
        if reference is not None:
            r = reference[k].stations
            ax_n.plot(r.r, r.Np / 1e3, "--", color=col, alpha=0.6,
                      label=f"{labels[k]} reference")
            ax_t.plot(r.r, r.Tp / 1e3, "--", color=col, alpha=0.6)
    ax_n.set_xlabel("span (m)")
    ax_n.set_ylabel("normal load N' (kN/m)")
    ax_n.set_title("normal to the rotor plane, N'", fontsize="medium")
    ax_t.set_xlabel("span (m)")
    ax_t.set_ylabel("tangential load T' (kN/m)")
    ax_t.set_title("in the rotor plane, T'", fontsize="medium")
    ax_n.legend(fontsize="small")
    _legend_styles(ax_t, reference is None)
    return save_figure(fig, path)
