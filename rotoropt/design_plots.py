"""Figures of a design run: the optimised blade against the reference blade.

Pure functions in the style of :mod:`rotoropt.plots`: each takes arrays or
:class:`~rotoropt.results.OperatingPointResult` records and a path, builds a
:class:`matplotlib.figure.Figure` on the Agg canvas (no ``pyplot``, no window),
writes the file atomically and returns its path.

* :func:`plot_planform` — chord and twist, reference and optimised;
* :func:`plot_induction` — a and a' along the span;
* :func:`plot_alpha_stall` — angle of attack against the fitted polars' stall angle;
* :func:`plot_spanwise_loads` — normal and tangential load per unit span, N' and T'.

Optimised curves are solid, reference curves dashed; several operating points get
one colour each.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_alpha_stall", "plot_induction", "plot_planform", "plot_spanwise_loads"]

_DPI = 130


def _save(fig: Figure, path) -> Path:
    from .atomicfile import atomic_write

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=_DPI))


def _axes(n: int, title: str):
    fig = Figure(figsize=(6.4 * n if n < 3 else 13.0, 4.2), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    fig.suptitle(title, fontsize="medium")
    for ax in axes:
        ax.grid(True, color="0.88", linewidth=0.7)
        ax.set_axisbelow(True)
    return fig, axes


def _colors(n: int) -> list[str]:
    return [f"C{i % 10}" for i in range(n)]


def _labels(labels: Sequence[str] | None, n: int) -> list[str]:
    return list(labels) if labels is not None else [f"point {k}" for k in range(n)]


def plot_planform(span, chord_ref, chord_opt, twist_ref_deg, twist_opt_deg, path, *,
                  title: str = "Planform") -> Path:
    """Chord (m) and twist (deg) against span (m): reference dashed, optimised solid."""
    fig, (ax_c, ax_t) = _axes(2, title)
    ax_c.plot(span, chord_ref, "--", color="0.45", label="reference")
    ax_c.plot(span, chord_opt, "-", color="C0", label="optimised")
    ax_c.set_xlabel("span (m)")
    ax_c.set_ylabel("chord (m)")
    ax_c.legend(fontsize="small")
    ax_t.plot(span, twist_ref_deg, "--", color="0.45", label="reference")
    ax_t.plot(span, twist_opt_deg, "-", color="C1", label="optimised")
    ax_t.set_xlabel("span (m)")
    ax_t.set_ylabel("twist (deg)")
    ax_t.legend(fontsize="small")
    return _save(fig, path)


def plot_induction(optimised, path, *, reference=None, labels: Sequence[str] | None = None,
                   title: str = "Induction") -> Path:
    """Axial a and tangential a' induction along the span, per operating point."""
    fig, (ax_a, ax_ap) = _axes(2, title)
    labels = _labels(labels, len(optimised))
    for k, (res, col) in enumerate(zip(optimised, _colors(len(optimised)))):
        s = res.stations
        ax_a.plot(s["r"], s["a"], "-", color=col, label=f"{labels[k]} optimised")
        ax_ap.plot(s["r"], s["ap"], "-", color=col, label=f"{labels[k]} optimised")
        if reference is not None:
            r = reference[k].stations
            ax_a.plot(r["r"], r["a"], "--", color=col, alpha=0.6, label=f"{labels[k]} reference")
            ax_ap.plot(r["r"], r["ap"], "--", color=col, alpha=0.6)
    ax_a.axhline(1.0 / 3.0, color="0.6", linewidth=0.8, linestyle=":")
    ax_a.set_xlabel("span (m)")
    ax_a.set_ylabel("a (-)")
    ax_ap.set_xlabel("span (m)")
    ax_ap.set_ylabel("a' (-)")
    ax_a.legend(fontsize="small")
    return _save(fig, path)


def plot_alpha_stall(optimised, alpha_stall_deg, path, *, reference=None,
                     labels: Sequence[str] | None = None, title: str = "Angle of attack") -> Path:
    """α (deg) at every station against the fitted polars' stall angle α_stall."""
    fig, (ax,) = _axes(1, title)
    labels = _labels(labels, len(optimised))
    r0 = optimised[0].stations["r"]
    ax.plot(r0, alpha_stall_deg, "-", color="k", linewidth=1.4, label="α_stall (fitted polar)")
    for k, (res, col) in enumerate(zip(optimised, _colors(len(optimised)))):
        s = res.stations
        ax.plot(s["r"], np.degrees(s["alpha"]), "-", color=col, label=f"{labels[k]} optimised")
        if reference is not None:
            r = reference[k].stations
            ax.plot(r["r"], np.degrees(r["alpha"]), "--", color=col, alpha=0.6,
                    label=f"{labels[k]} reference")
    ax.set_xlabel("span (m)")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize="small")
    return _save(fig, path)


def plot_spanwise_loads(optimised, path, *, reference=None, labels: Sequence[str] | None = None,
                        title: str = "Spanwise loads") -> Path:
    """Normal N' and tangential T' load per unit span of one blade (kN/m)."""
    fig, (ax_n, ax_t) = _axes(2, title)
    labels = _labels(labels, len(optimised))
    for k, (res, col) in enumerate(zip(optimised, _colors(len(optimised)))):
        s = res.stations
        ax_n.plot(s["r"], s["Np"] / 1e3, "-", color=col, label=f"{labels[k]} optimised")
        ax_t.plot(s["r"], s["Tp"] / 1e3, "-", color=col, label=f"{labels[k]} optimised")
        if reference is not None:
            r = reference[k].stations
            ax_n.plot(r["r"], r["Np"] / 1e3, "--", color=col, alpha=0.6,
                      label=f"{labels[k]} reference")
            ax_t.plot(r["r"], r["Tp"] / 1e3, "--", color=col, alpha=0.6)
    ax_n.set_xlabel("span (m)")
    ax_n.set_ylabel("N' (kN/m)")
    ax_t.set_xlabel("span (m)")
    ax_t.set_ylabel("T' (kN/m)")
    ax_n.legend(fontsize="small")
    return _save(fig, path)
