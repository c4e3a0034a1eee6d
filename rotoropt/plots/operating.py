"""Figures: pure functions that take rotoropt objects and a path and write an image.

Every function builds a :class:`matplotlib.figure.Figure` in the common style and
writes it with :func:`~rotoropt.plots.figure.save_figure` (atomically; the format
follows the file's extension), and returns the path.

* :func:`plot_polar` — a polar table as read, as extrapolated to ±180° and as
  fitted (the spline the solver uses), C_L and C_D over the full range and
  zoomed on the attached-flow range.
* :func:`plot_rotor` — the planform (chord, twist, relative thickness against
  span) and the polars of the distinct airfoils.
* :func:`plot_operating_point` — spanwise distributions of one analysed
  operating point (induction, angles, C_L, loads, flap moment, loss factor).
* :func:`plot_surface` — C_P, C_T and C_Q over tip-speed ratio and pitch, with the
  maximum C_P marked and the points off the windmill state marked.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rotoropt.plots.figure import (
    FAIL_COLOR,
    ImagePath,
    check_image_path,
    label_contours,
    new_figure,
    save_figure,
    style_axes,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from rotoropt.analysis.operating import Surface
    from rotoropt.analysis.results import OperatingPointResult
    from rotoropt.polars.fit import SplineTable
    from rotoropt.polars.table import Polar
    from rotoropt.rotor import Rotor

# check_image_path and label_contours are imported from here by the CLI and the tests.
__all__ = ["ZOOM_DEG", "check_image_path", "label_contours", "plot_operating_point",
           "plot_polar", "plot_rotor", "plot_surface", "surface_maximum"]

#: Angle-of-attack window (deg) of the "attached flow" zoom panels.
ZOOM_DEG = (-20.0, 30.0)


# --------------------------------------------------------------------------- helpers


def _engineering(values, unit: str) -> tuple[float, str]:
    """A factor and a prefixed unit so that the largest |value| reads between 1 and 1000."""
    vmax = float(np.nanmax(np.abs(values))) if np.size(values) else 0.0
    for factor, prefix in ((1e-9, "G"), (1e-6, "M"), (1e-3, "k")):
        if vmax * factor >= 1.0:
            return factor, prefix + unit
    return 1.0, unit


def _as_list(x, n: int | None = None) -> list:
    if x is None:
        return [None] * (n or 0)
    if isinstance(x, (list, tuple)):
        return list(x)
    return [x]


def _zoom_limits(alpha_deg: np.ndarray, values: np.ndarray, window, *, floor=None):
    inside = (alpha_deg >= window[0]) & (alpha_deg <= window[1])
    if not np.any(inside):
        return None
    lo, hi = float(np.min(values[inside])), float(np.max(values[inside]))
    pad = 0.08 * max(hi - lo, 1e-3)
    lo, hi = lo - pad, hi + pad
    if floor is not None:
        lo = max(lo, floor)
    return lo, hi


# --------------------------------------------------------------------------- polar


def plot_polar(raw: Polar | Sequence[Polar], path: ImagePath, *,
               extended: Polar | Sequence[Polar | None] | None = None,
               fit: SplineTable | Sequence[SplineTable | None] | None = None,
               labels: Sequence[str] | None = None, title: str | None = None,
               zoom_deg: tuple[float, float] = ZOOM_DEG) -> Path:
    """C_L and C_D against α: raw rows, the extrapolated table and the fitted spline.

    Parameters
    ----------
    raw
        A :class:`~rotoropt.polars.table.Polar` or a sequence of them (one per
        Reynolds number): the table as read, drawn as points.
    path
        Image file to write.
    extended
        The full-range tables (same length as ``raw``; ``None`` entries allowed),
        drawn as thin lines.
    fit
        :class:`~rotoropt.polars.fit.SplineTable` (one per table, or one table
        whose sections match ``raw``), drawn as a solid line, with its stall
        angle marked in the zoom panels.
    labels
        Legend label per table (default from the Reynolds number).
    title
        Figure title.
    zoom_deg
        α window (deg) of the lower panels.
    """
    raws = _as_list(raw)
    n = len(raws)
    exts = _as_list(extended, n) if extended is not None else [None] * n
    fits = _as_list(fit, n) if fit is not None else [None] * n
    if len(fits) == 1 and n > 1 and fits[0] is not None and fits[0].n_sections == n:
        fits = [(fits[0], j) for j in range(n)]
    else:
        fits = [None if f is None else (f, 0) for f in fits]
    if len(exts) != n or len(fits) != n:
        raise ValueError("raw, extended and fit must have one entry per table")
    if labels is None:
        labels = [f"Re {p.re:.3g}" if p.re else f"table {i + 1}" for i, p in enumerate(raws)]

    fig = new_figure(11.0, 7.2)
    axes = fig.subplots(2, 2)
    (ax_cl, ax_cd), (ax_clz, ax_cdz) = axes
    dense = np.linspace(-180.0, 180.0, 2881)
    colors = [f"C{i % 10}" for i in range(n)]
    multi = n > 1
    zoom_cl, zoom_cd = [], []
    for j, (p, ext, ft, lab, col) in enumerate(zip(raws, exts, fits, labels, colors)):
        tag = f" ({lab})" if multi else ""
        table_col = col if multi else "0.2"
        for ax_l, ax_d in ((ax_cl, ax_cd), (ax_clz, ax_cdz)):
            if ext is not None:
                kw = dict(color=table_col, lw=0.9, ls="--", marker=".", ms=2.5, zorder=2)
                ax_l.plot(ext.alpha_deg, ext.cl, label="extrapolated table" + tag, **kw)
                ax_d.plot(ext.alpha_deg, ext.cd, **kw)
            if ft is not None:
                table, k = ft
                cl, cd = table.evaluate(np.radians(dense), np.full(dense.shape, k))
                kw = dict(color=col, lw=3.2, alpha=0.4, solid_capstyle="round", zorder=1)
                ax_l.plot(dense, cl, "-", label="fitted spline" + tag, **kw)
                ax_d.plot(dense, cd, "-", **kw)
            ax_l.plot(p.alpha_deg, p.cl, "o", ms=3.6, mfc="white", mec=col, mew=1.0,
                      label="data" + tag, zorder=3)
            ax_d.plot(p.alpha_deg, p.cd, "o", ms=3.6, mfc="white", mec=col, mew=1.0, zorder=3)
        ref = ext if ext is not None else p
        zl = _zoom_limits(ref.alpha_deg, ref.cl, zoom_deg)
        zd = _zoom_limits(ref.alpha_deg, ref.cd, zoom_deg, floor=0.0)
        if zl:
            zoom_cl.append(zl)
        if zd:
            zoom_cd.append(zd)
        if ft is not None and zoom_deg[0] < np.degrees(ft[0].alpha_stall[ft[1]]) < zoom_deg[1]:
            table, k = ft
            a_s = float(np.degrees(table.alpha_stall[k]))
            cl_s = float(table.cl(np.radians([a_s]), np.array([k]))[0])
            ax_clz.axvline(a_s, color=col, ls=":", lw=1.0)
            ax_clz.annotate(f"stall {a_s:.1f}°, $C_{{L,max}}$ = {cl_s:.2f}", (a_s, cl_s),
                            xytext=(8, -28 - 14 * j), textcoords="offset points",
                            fontsize="small", color=col, va="top",
                            bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none",
                                      alpha=0.85),
                            arrowprops=dict(arrowstyle="-", color=col, lw=0.6))
    for ax in (ax_cl, ax_cd):
        ax.set_xlim(-180, 180)
        ax.set_xticks(np.arange(-180, 181, 45))
        ax.axvspan(*zoom_deg, color="0.93", zorder=0)
    for ax in (ax_clz, ax_cdz):
        ax.set_xlim(*zoom_deg)
    if zoom_cl:
        ax_clz.set_ylim(min(z[0] for z in zoom_cl), max(z[1] for z in zoom_cl))
    if zoom_cd:
        ax_cdz.set_ylim(min(z[0] for z in zoom_cd), max(z[1] for z in zoom_cd))
    alpha_label = "angle of attack α (deg)"
    style_axes(ax_cl, alpha_label, "lift coefficient $C_L$ (–)", "lift, full range")
    style_axes(ax_cd, alpha_label, "drag coefficient $C_D$ (–)", "drag, full range")
    style_axes(ax_clz, alpha_label, "lift coefficient $C_L$ (–)",
           f"lift, {zoom_deg[0]:g}…{zoom_deg[1]:g}°")
    style_axes(ax_cdz, alpha_label, "drag coefficient $C_D$ (–)",
           f"drag, {zoom_deg[0]:g}…{zoom_deg[1]:g}°")
    for ax in axes.ravel():
        ax.axhline(0.0, color="0.6", lw=0.6)
    if multi:
        ax_clz.legend(fontsize="small", loc="lower right")
    else:
        ax_cl.legend(fontsize="small", loc="lower left")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


# --------------------------------------------------------------------------- rotor


def _representative_tables(airfoil):
    """The tables of an airfoil, each with a label (one per Reynolds number)."""
    out = []
    for p in airfoil.polars:
        out.append((p, f"Re {p.re:.2g}" if p.re else ""))
    return out


def plot_rotor(rotor: Rotor, path: ImagePath, *, title: str | None = None,
               zoom_deg: tuple[float, float] = ZOOM_DEG) -> Path:
    """Planform (chord, twist, t/c against span) and the polars of the distinct airfoils.

    Stations are coloured by the airfoil with the largest weight; the lower
    panels draw C_L, C_D and C_L/C_D of each airfoil's tables in the
    attached-flow window (every table of an airfoil in its colour, further
    Reynolds numbers dashed).
    """
    b = rotor.blade
    s = b.span
    names = list(b.airfoil_names)
    # order from root to tip, then any airfoil the blade does not use
    names += [n for n in rotor.airfoils if n not in names]
    colors = {nm: f"C{i % 10}" for i, nm in enumerate(names)}
    dominant = b.dominant_airfoil()

    fig = new_figure(13.0, 7.6)
    gs = fig.add_gridspec(2, 3)
    ax_c = fig.add_subplot(gs[0, 0])
    ax_t = fig.add_subplot(gs[0, 1], sharex=ax_c)
    ax_tc = fig.add_subplot(gs[0, 2], sharex=ax_c)
    ax_l = fig.add_subplot(gs[1, 0])
    ax_d = fig.add_subplot(gs[1, 1], sharex=ax_l)
    ax_ld = fig.add_subplot(gs[1, 2], sharex=ax_l)

    pt_colors = [colors[d] for d in dominant]
    ax_c.plot(s, b.chord, "-", color="0.35", lw=1.2)
    ax_c.scatter(s, b.chord, c=pt_colors, s=16, zorder=3)
    ax_t.plot(s, b.twist_deg, "-", color="0.35", lw=1.2)
    ax_t.scatter(s, b.twist_deg, c=pt_colors, s=16, zorder=3)
    if np.any(b.precurve != 0.0):
        ax_p = ax_t.twinx()
        ax_p.plot(s, b.precurve, "--", color="tab:purple", lw=1.0)
        ax_p.set_ylabel("precurve (m)", color="tab:purple")
        ax_p.tick_params(axis="y", colors="tab:purple")
        ax_t.plot([], [], "--", color="tab:purple", lw=1.0, label="precurve (right axis)")
        ax_t.legend(fontsize="small", loc="upper right")
    thickness = rotor.station_thickness()
    if thickness is not None:
        tc = 100.0 * thickness
        ax_tc.plot(s, tc, "-", color="0.35", lw=1.2)
        ax_tc.scatter(s, tc, c=pt_colors, s=16, zorder=3)
        ax_tc.set_ylim(0.0, max(105.0, float(tc.max()) * 1.05))
    else:
        # no t/c known (AeroDyn input): show which airfoil each station uses instead
        used = [nm for nm in names if nm in set(dominant)]
        k = np.array([used.index(d) for d in dominant])
        ax_tc.step(s, k, where="mid", color="0.35", lw=1.0)
        ax_tc.scatter(s, k, c=pt_colors, s=16, zorder=3)
        ax_tc.set_yticks(range(len(used)), used, fontsize="x-small")
        ax_tc.set_ylim(-0.6, len(used) - 0.4)
        ax_tc.text(0.98, 0.02, "no t/c in the airfoil files", ha="right", va="bottom",
                   transform=ax_tc.transAxes, color="0.4", fontsize="x-small")
    for ax in (ax_c, ax_t, ax_tc):
        ax.axvline(rotor.hub_radius, color="0.6", ls=":", lw=0.9)
        ax.axvline(rotor.tip_radius, color="0.6", ls=":", lw=0.9)
        ax.set_xlim(0.0, rotor.tip_radius * 1.02)
    ax_c.set_ylim(bottom=0.0)
    span_label = "span s (m)"
    style_axes(ax_c, span_label, "chord c (m)", "chord")
    style_axes(ax_t, span_label, "twist β (deg, + to feather)", "twist")
    if thickness is not None:
        style_axes(ax_tc, span_label, "relative thickness t/c (%)", "relative thickness")
    else:
        style_axes(ax_tc, span_label, None, "airfoil at each station")

    dense = np.linspace(-180.0, 180.0, 3601)
    styles = ("-", "--", ":", "-.")
    handles = []
    for nm in names:
        af = rotor.airfoils[nm]
        col = colors[nm]
        for k, (p, _lab) in enumerate(_representative_tables(af)):
            ls = styles[k % len(styles)]
            a = p.alpha_deg
            # tables with few rows (cylinders) are drawn as they interpolate
            x = dense[(dense >= a[0]) & (dense <= a[-1])]
            cl = np.interp(x, a, p.cl)
            cd = np.interp(x, a, p.cd)
            tc = f", t/c {100 * af.relative_thickness:.0f} %" if af.relative_thickness else ""
            ntab = f", {len(af.polars)} Re" if len(af.polars) > 1 else ""
            (h,) = ax_l.plot(x, cl, ls, color=col, lw=1.3,
                             label=f"{nm}{tc}{ntab}" if k == 0 else None)
            if k == 0:
                handles.append(h)
            ax_d.plot(x, cd, ls, color=col, lw=1.3)
            with np.errstate(divide="ignore", invalid="ignore"):
                ld = np.where(cd > 0, cl / cd, np.nan)
            ax_ld.plot(x, ld, ls, color=col, lw=1.3)
    for ax in (ax_l, ax_d, ax_ld):
        ax.set_xlim(*zoom_deg)
        ax.axhline(0.0, color="0.6", lw=0.6)
    # C_D in the zoom window: up to the largest value of the thin sections (cylinders are flat)
    cds = []
    for nm in names:
        for p in rotor.airfoils[nm].polars:
            inside = (p.alpha_deg >= zoom_deg[0]) & (p.alpha_deg <= zoom_deg[1])
            if np.any(inside):
                cds.append(float(np.max(p.cd[inside])))
    if cds:
        ax_d.set_ylim(0.0, min(max(cds) * 1.08, 1.5))
    alpha_label = "angle of attack α (deg)"
    style_axes(ax_l, alpha_label, "lift coefficient $C_L$ (–)", "airfoil lift")
    style_axes(ax_d, alpha_label, "drag coefficient $C_D$ (–)", "airfoil drag")
    style_axes(ax_ld, alpha_label, "lift-to-drag ratio $C_L/C_D$ (–)", "lift-to-drag ratio")
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4),
               fontsize="small", frameon=False)
    head = title or rotor.name
    fig.suptitle(f"{head}\nB = {rotor.n_blades}, R = {rotor.tip_radius:.2f} m, "
                 f"$R_{{hub}}$ = {rotor.hub_radius:.2f} m, precone {rotor.precone_deg:g}°, "
                 f"tilt {rotor.tilt_deg:g}°")
    return save_figure(fig, path)


# --------------------------------------------------------------------------- operating point


def plot_operating_point(result: OperatingPointResult, path: ImagePath, *,
                         title: str | None = None, rotor: Rotor | None = None) -> Path:
    """Spanwise distributions of one operating point (a result of ``BEMTModel.solve``).

    Panels: induction a and a'; inflow angle φ and angle of attack α; C_L (and
    C_D on the right axis); distributed loads N' and T' (normal to and in the
    rotor plane, per unit span); flap moment; tip/hub loss factor F and the
    local thrust coefficient. Stations not in the windmill state are marked.

    With ``rotor`` given, the zero-load end nodes at R_hub and R that the
    integration adds (when the blade has no stations there) are drawn dashed in
    the load and moment panels, with the root flap moment at R_hub.
    """
    st = result.stations
    r = np.asarray(st.r, float)
    region = np.asarray(st.region, dtype=object)
    interior = region != "end"
    odd = (region != "windmill") & interior

    fig = new_figure(13.0, 7.6)
    axes = fig.subplots(2, 3, sharex=True)
    (ax_a, ax_ang, ax_cl), (ax_load, ax_m, ax_f) = axes

    ri = r[interior]

    def inner(key, scale=1.0):
        return scale * np.asarray(getattr(st, key), float)[interior]

    def mark(ax, y):
        if np.any(odd):
            ax.plot(r[odd], np.asarray(y)[odd], "x", color=FAIL_COLOR, ms=6, mew=1.5,
                    zorder=4)

    # induction, angles and coefficients at the BEMT stations; the end nodes (hub, tip)
    # carry no solution (zero load by construction) and are left out of these panels
    ax_a.plot(ri, inner("a"), "-o", ms=2.5, label="axial a")
    ax_a.plot(ri, inner("ap"), "-o", ms=2.5, label="tangential a'")
    ax_a.axhline(1.0 / 3.0, color="0.5", ls=":", lw=0.9)
    ax_a.annotate("a = 1/3", (ri[0], 1.0 / 3.0), xytext=(2, 3), textcoords="offset points",
                  fontsize="small", color="0.4")
    mark(ax_a, st.a)
    style_axes(ax_a, None, "induction factor (–)", "induction")

    deg = 180.0 / np.pi
    ax_ang.plot(ri, inner("phi", deg), "-o", ms=2.5, label="inflow angle φ")
    ax_ang.plot(ri, inner("alpha", deg), "-o", ms=2.5, label="angle of attack α")
    mark(ax_ang, np.degrees(st.alpha))
    ax_ang.legend(fontsize="small")
    style_axes(ax_ang, None, "angle (deg)", "inflow and angle of attack")

    ax_cl.plot(ri, inner("cl"), "-o", ms=2.5, color="C0", label="$C_L$")
    mark(ax_cl, st.cl)
    ax_cd = ax_cl.twinx()
    ax_cd.plot(ri, inner("cd"), "-", color="C3", lw=1.1)
    ax_cd.set_ylabel("drag coefficient $C_D$ (–)", color="C3")
    ax_cd.tick_params(axis="y", colors="C3")
    ax_cd.set_ylim(bottom=0.0)
    ax_cl.plot([], [], "-", color="C3", lw=1.1, label="$C_D$ (right axis)")
    ax_cl.legend(fontsize="small", loc="lower center")
    style_axes(ax_cl, None, "lift coefficient $C_L$ (–)", "section coefficients")

    np_, tp = np.asarray(st.Np), np.asarray(st.Tp)
    f, unit = _engineering(np.concatenate([np_, tp]), "N/m")
    ax_load.plot(r, f * np_, "-o", ms=2.5, label="normal N' (out of plane)")
    ax_load.plot(r, f * tp, "-o", ms=2.5, label="tangential T' (in plane)")
    ends = []
    if rotor is not None:
        tol = 1e-9 * rotor.tip_radius
        if r[0] > rotor.hub_radius + tol:
            ends.append((rotor.hub_radius, 0))
        if r[-1] < rotor.tip_radius - tol:
            ends.append((rotor.tip_radius, -1))
    for x_end, k in ends:
        for y, c in ((np_, "C0"), (tp, "C1")):
            ax_load.plot([x_end, r[k]], [0.0, f * y[k]], ":", color=c, lw=1.2)
    if ends:
        ax_load.plot([], [], ":", color="0.4", label="to the zero-load ends")
    ax_load.legend(fontsize="small")
    style_axes(ax_load, "span r (m)", f"load per unit span ({unit})", "distributed loads")

    mflap = np.asarray(st.flap_moment)
    f, unit = _engineering(mflap, "N·m")
    ax_m.plot(r, f * mflap, "-o", ms=2.5, color="C2")
    for x_end, k in ends:
        y_end = result.root_flap_moment if k == 0 else 0.0
        ax_m.plot([x_end, r[k]], [f * y_end, f * mflap[k]], ":", color="C2", lw=1.2)
        if k == 0:
            ax_m.plot([x_end], [f * y_end], "s", ms=4, color="C2", label="root ($R_{hub}$)")
            ax_m.legend(fontsize="small")
    style_axes(ax_m, "span r (m)", f"flap moment ({unit})", "flapwise bending moment")

    ax_f.plot(ri, inner("F"), "-o", ms=2.5, label="loss factor F")
    ax_f.plot(ri, inner("local_ct"), "-o", ms=2.5, label="local thrust coefficient")
    ax_f.legend(fontsize="small")
    style_axes(ax_f, "span r (m)", "(–)", "tip/hub loss and local $C_T$")

    if np.any(odd):
        ax_a.plot([], [], "x", color=FAIL_COLOR, label="not windmill state")
    ax_a.legend(fontsize="small")
    for ax in axes.ravel():
        ax.set_xlim(0.0, float(r[-1]) * 1.02)
    p_f, p_unit = _engineering([result.power], "W")
    t_f, t_unit = _engineering([result.thrust], "N")
    head = f"{title}\n" if title else ""
    fig.suptitle(
        f"{head}V = {result.wind:g} m/s, Ω = {result.rotor_speed_rpm:g} rpm, "
        f"θ = {result.pitch_deg:g}°, λ = {result.tsr:.2f}  →  P = {p_f * result.power:.3g} "
        f"{p_unit}, T = {t_f * result.thrust:.3g} {t_unit}, $C_P$ = {result.cp:.3f}, "
        f"$C_T$ = {result.ct:.3f}" + ("" if result.converged else "  (NOT CONVERGED)"))
    return save_figure(fig, path)


# --------------------------------------------------------------------------- surface


def surface_maximum(surface: Surface) -> tuple[int, int] | None:
    """Index (i_tsr, j_pitch) of the largest C_P among converged points, or ``None``."""
    ok = np.asarray(surface.converged, bool) & np.isfinite(surface.cp)
    if not ok.any():
        return None
    masked = np.where(ok, surface.cp, -np.inf)
    i, j = np.unravel_index(int(np.argmax(masked)), masked.shape)
    return int(i), int(j)


def _contour_panel(fig: Figure, ax: Axes, x, y, z, *, label: str, cmap: str, lower: float | None,
                   bad: np.ndarray, odd: np.ndarray | None = None):
    """Filled contours of z (rows: x, columns: y); values below ``lower`` drawn grey."""
    from matplotlib import colormaps
    from matplotlib.ticker import MaxNLocator

    zz = np.ma.masked_invalid(np.where(bad, np.nan, z))
    zmin = float(np.min(zz)) if zz.count() else 0.0
    zmax = float(np.max(zz)) if zz.count() else 1.0
    vmin = lower if lower is not None else zmin
    if not zmax > vmin:
        zmax = vmin + 1e-3
    levels = MaxNLocator(nbins=20).tick_values(vmin, zmax)
    if lower is not None:
        levels = levels[levels >= lower - 1e-12]
    if levels[-1] < zmax:
        levels = np.append(levels, zmax)
    cm = colormaps[cmap].copy()
    extend = "neither"
    if lower is not None and zmin < lower:
        cm.set_under("0.85")
        extend = "min"
    cs = ax.contourf(x, y, zz.T, levels=levels, cmap=cm, extend=extend)
    step = max(1, (len(levels) - 1) // 5)
    lines = ax.contour(x, y, zz.T, levels=levels[::step], colors="k", linewidths=0.5, alpha=0.6)
    label_contours(ax, lines)
    cb = fig.colorbar(cs, ax=ax, shrink=0.95)
    cb.set_label(label)
    if lower is not None and extend == "min":
        ax.text(0.98, 0.97, f"grey: below {lower:g}", transform=ax.transAxes, ha="right",
                va="top", fontsize="small", color="0.3")
    if odd is not None and np.any(odd & ~bad):
        ii, jj = np.nonzero(odd & ~bad)
        ax.plot(x[ii], y[jj], "o", ms=3.4, mfc="k", mec="white", mew=0.7, zorder=4,
                label="not windmill state (brake, reversed)")
    if np.any(bad):
        ii, jj = np.nonzero(bad)
        ax.plot(x[ii], y[jj], "x", color=FAIL_COLOR, ms=4, mew=1.0,
                label="no BEMT root")
    if np.any(bad) or (odd is not None and np.any(odd & ~bad)):
        ax.legend(fontsize="x-small", loc="best", framealpha=0.9)


def plot_surface(surface: Surface, path: ImagePath, *, title: str | None = None) -> Path:
    """C_P, C_T and C_Q against tip-speed ratio and pitch, with the maximum C_P marked.

    ``surface`` is a :class:`~rotoropt.analysis.operating.Surface` (rows: tip-speed
    ratio, columns: pitch). Points without a BEMT root are crossed out; converged
    points with a station off the windmill state (propeller brake, reversed flow)
    are dotted; C_P < 0 and C_Q < 0 (the rotor driven by the generator) are drawn
    grey. A grid with a single tip-speed ratio or pitch is drawn as curves.
    """
    tsr = np.asarray(surface.tsr, float)
    pitch = np.asarray(surface.pitch_deg, float)
    cp = np.asarray(surface.cp, float)
    ct = np.asarray(surface.ct, float)
    cq = np.asarray(surface.cq, float)
    bad = ~np.asarray(surface.converged, bool)
    odd = ~np.asarray(getattr(surface, "windmill", ~bad), bool)
    best = surface_maximum(surface)
    head = f"{title}\n" if title else ""
    fig = new_figure(17.5, 5.2)
    ax_p, ax_t, ax_q = fig.subplots(1, 3)
    panels = ((ax_p, cp, "power coefficient $C_P$", "viridis", 0.0),
              (ax_t, ct, "thrust coefficient $C_T$", "magma", None),
              (ax_q, cq, "torque coefficient $C_Q$", "cividis", 0.0))
    xl, yl = "tip-speed ratio λ (–)", "blade pitch θ (deg)"
    if tsr.size >= 2 and pitch.size >= 2:
        for ax, z, name, cmap, lower in panels:
            _contour_panel(fig, ax, tsr, pitch, z, label=f"{name} (–)", cmap=cmap, lower=lower,
                           bad=bad, odd=odd)
            style_axes(ax, xl, yl, name)
            ax.grid(False)
        if best is not None:
            i, j = best
            for ax in (ax_p, ax_t, ax_q):
                ax.plot(tsr[i], pitch[j], "*", ms=15, mfc="white", mec="k", mew=1.0, zorder=5)
            ax_p.annotate(f"$C_{{P,max}}$ = {cp[i, j]:.4f}\nλ = {tsr[i]:g}, θ = {pitch[j]:g}°",
                          (tsr[i], pitch[j]), xytext=(10, 10), textcoords="offset points",
                          fontsize="small",
                          bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.5", alpha=0.9))
    else:
        # one row or one column: curves against the variable that varies
        along_tsr = tsr.size >= pitch.size
        x = tsr if along_tsr else pitch
        fixed = (f"θ = {pitch[0]:g}°" if along_tsr else f"λ = {tsr[0]:g}")
        for ax, z, name, _, _ in panels:
            zz = z[:, 0] if along_tsr else z[0, :]
            oo = odd[:, 0] if along_tsr else odd[0, :]
            ax.plot(x, zz, "-o", ms=3, label=fixed)
            if np.any(oo):
                ax.plot(x[oo], zz[oo], "x", color=FAIL_COLOR, ms=6,
                        label="not windmill state")
            ax.legend(fontsize="small")
            style_axes(ax, xl if along_tsr else yl, f"{name} (–)", name)
        if best is not None:
            i, j = best
            ax_p.plot(tsr[i] if along_tsr else pitch[j], cp[i, j], "*", ms=14, mfc="white",
                      mec="k")
    fig.suptitle(f"{head}$C_P$, $C_T$ and $C_Q$ at V = {surface.wind:g} m/s "
                 f"({tsr.size} × {pitch.size} points)")
    return save_figure(fig, path)
