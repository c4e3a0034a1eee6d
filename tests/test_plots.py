"""Figures: each plotting function writes a complete image from rotoropt objects.

The rotor here is built from the data classes directly (no file readers), on a
full-range synthetic polar, so these tests depend only on the plotting code and
the solver.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from rotoropt.analysis.operating import BEMTModel, Surface
from rotoropt.errors import InputError
from rotoropt.plots import operating as plots
from rotoropt.polars.fit import SplineTable
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Blade, Rotor

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path: Path) -> tuple[int, int]:
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE, "not a PNG file"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def flat_plate_polar(name="plate", thickness_drag=0.01) -> Polar:
    a = np.arange(-180.0, 180.0 + 1e-9, 2.0)
    r = np.radians(a)
    w = 1.0 / (1.0 + np.exp((np.abs(a) - 12.0) / 2.0))
    cl = w * 2 * np.pi * r + (1 - w) * 2 * np.sin(r) * np.cos(r)
    cd = thickness_drag + (1 - w) * 2 * np.sin(r) ** 2
    return Polar(a, cl, cd, re=2e6, source=f"synthetic:{name}")


@pytest.fixture(scope="module")
def rotor() -> Rotor:
    n = 12
    s = np.linspace(2.0, 29.5, n)
    chord = np.linspace(2.2, 0.8, n)
    twist = np.linspace(14.0, 0.0, n)
    stations = tuple((("thick", 1.0 - w), ("thin", w)) if 0 < w < 1 else
                     ((("thick", 1.0),) if w == 0 else (("thin", 1.0),))
                     for w in np.clip(np.linspace(-0.5, 1.5, n), 0, 1))
    blade = Blade(span=s, chord=chord, twist_deg=twist, airfoils=stations,
                  precurve=-0.002 * (s - 2.0) ** 2, source="<plots test>")
    airfoils = {
        "thick": Airfoil("thick", (flat_plate_polar("thick", 0.03),), relative_thickness=0.3),
        "thin": Airfoil("thin", (flat_plate_polar("thin", 0.008),), relative_thickness=0.15),
    }
    return Rotor(n_blades=3, hub_radius=1.0, tip_radius=30.0, blade=blade, airfoils=airfoils,
                 precone_deg=2.0, tilt_deg=5.0, name="plot test rotor")


def test_plot_polar_writes_a_png_with_data_table_and_fit(tmp_path, saved_figures):
    full = flat_plate_polar()
    keep = (full.alpha_deg >= -20) & (full.alpha_deg <= 24)
    raw = Polar(full.alpha_deg[keep], full.cl[keep], full.cd[keep], re=2e6, source="raw")
    fit = SplineTable.from_polar(full)
    path = plots.plot_polar(raw, tmp_path / "polar.png", extended=full, fit=fit, title="test")
    assert path == tmp_path / "polar.png"
    w, h = png_size(path)
    assert w > 1000 and h > 700
    assert path.stat().st_size > 20_000
    # the drawn curves: the table as read, the extended table and the fitted spline
    (fig,) = saved_figures
    ax_cl = [a for a in fig.axes if a.get_title() == "lift, full range"][0]
    assert ax_cl.get_xlabel() == "angle of attack α (deg)"
    assert ax_cl.get_ylabel() == "lift coefficient $C_L$ (–)"
    x, y = _line(ax_cl, "data")
    np.testing.assert_array_equal(x, raw.alpha_deg)
    np.testing.assert_array_equal(y, raw.cl)
    x, y = _line(ax_cl, "extrapolated table")
    np.testing.assert_array_equal(y, full.cl)
    x, y = _line(ax_cl, "fitted spline")
    assert x[0] == -180.0 and x[-1] == 180.0 and x.size > 1000
    np.testing.assert_allclose(y, fit.cl(np.radians(x), np.zeros(x.size, int)), rtol=0,
                               atol=1e-14)
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's private 0600


def test_plot_polar_takes_several_tables(tmp_path, saved_figures):
    p1, p2 = flat_plate_polar("a", 0.01), flat_plate_polar("b", 0.02)
    p2 = Polar(p2.alpha_deg, p2.cl, p2.cd, re=4e6, source="b")
    fits = [SplineTable.from_polar(p1), SplineTable.from_polar(p2)]
    path = plots.plot_polar([p1, p2], tmp_path / "two.png", fit=fits)
    png_size(path)
    # each table drawn with its own Reynolds-number label, data and fit
    (fig,) = saved_figures
    ax_cd = [a for a in fig.axes if a.get_title() == "drag, full range"][0]
    ax_cl = [a for a in fig.axes if a.get_title() == "lift, full range"][0]
    for p, fit, tag in ((p1, fits[0], "Re 2e+06"), (p2, fits[1], "Re 4e+06")):
        x, y = _line(ax_cl, f"data ({tag})")
        np.testing.assert_array_equal(y, p.cl)
        x, y = _line(ax_cl, f"fitted spline ({tag})")
        np.testing.assert_allclose(y, fit.cl(np.radians(x), np.zeros(x.size, int)), atol=1e-14)
    # the drag panel's markers are the two tables' C_D (unlabelled: the legend is C_L's)
    markers = [np.asarray(ln.get_ydata()) for ln in ax_cd.get_lines() if ln.get_marker() == "o"]
    assert len(markers) == 2
    np.testing.assert_array_equal(markers[0], p1.cd)
    np.testing.assert_array_equal(markers[1], p2.cd)
    with pytest.raises(ValueError):
        plots.plot_polar([p1, p2], tmp_path / "bad.png", fit=fits[:1] * 3)


def test_station_thickness_falls_back_to_the_airfoils(rotor):
    tc = rotor.station_thickness()
    assert tc.shape == (rotor.blade.n_stations,)
    assert tc[0] == pytest.approx(0.3) and tc[-1] == pytest.approx(0.15)
    assert np.all(np.diff(tc) <= 1e-12)


def test_plot_rotor_writes_a_png(rotor, tmp_path, saved_figures):
    path = plots.plot_rotor(rotor, tmp_path / "deep" / "rotor.png")
    w, h = png_size(path)
    assert w > 1200 and h > 800
    # the planform panels draw the blade's numbers against span in m
    (fig,) = saved_figures
    b = rotor.blade
    for ylabel, values in (("chord c (m)", b.chord), ("twist β (deg, + to feather)", b.twist_deg),
                           ("relative thickness t/c (%)", 100.0 * rotor.station_thickness())):
        ax = _axis(fig, ylabel)
        assert ax.get_xlabel() == "span s (m)"
        (line,) = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
        np.testing.assert_array_equal(line.get_xdata(), b.span)
        np.testing.assert_allclose(line.get_ydata(), values, rtol=1e-15)
    # the lift panel: one solid curve per airfoil, the table as it interpolates
    ax_l = _axis(fig, "lift coefficient $C_L$ (–)")
    for name in ("thick", "thin"):
        p = rotor.airfoils[name].polars[0]
        (label,) = [ln.get_label() for ln in ax_l.get_lines() if ln.get_label().startswith(name)]
        x, y = _line(ax_l, label)
        np.testing.assert_allclose(y, np.interp(x, p.alpha_deg, p.cl), rtol=1e-15)
    assert "B = 3, R = 30.00 m" in fig.get_suptitle()


def _surface(converged=None, n_tsr=6, n_pitch=5):
    tsr = np.linspace(3, 11, n_tsr)
    pitch = np.linspace(-2, 6, n_pitch)
    T, P = np.meshgrid(tsr, pitch, indexing="ij")
    cp = 0.48 - 0.004 * (T - 7.5) ** 2 - 0.003 * (P - 1.0) ** 2 - 0.02 * np.maximum(P - 3, 0) ** 2
    ct = 0.3 + 0.06 * T - 0.05 * P
    conv = np.ones(cp.shape, bool) if converged is None else converged
    return Surface(tsr=tsr, pitch_deg=pitch, wind=10.0, cp=cp, ct=ct, cq=cp / T,
                   converged=conv, windmill=conv.copy(), solve_time=0.1)


def test_surface_maximum_ignores_points_without_a_root():
    s = _surface()
    i, j = plots.surface_maximum(s)
    assert s.cp[i, j] == s.cp.max()
    conv = np.ones_like(s.converged)
    conv[i, j] = False
    s2 = _surface(conv)
    i2, j2 = plots.surface_maximum(s2)
    assert (i2, j2) != (i, j)
    assert s2.cp[i2, j2] == np.sort(s.cp.ravel())[-2]
    assert plots.surface_maximum(_surface(np.zeros_like(conv))) is None


def test_plot_surface_writes_a_png_also_for_one_row(tmp_path):
    conv = np.ones((6, 5), bool)
    conv[0, -1] = False
    path = plots.plot_surface(_surface(conv), tmp_path / "surface.png", title="test")
    w, h = png_size(path)
    assert w > 1200 and h > 500
    path = plots.plot_surface(_surface(n_pitch=1), tmp_path / "line.png")
    png_size(path)
    path = plots.plot_surface(_surface(n_tsr=1), tmp_path / "line2.png")
    png_size(path)


def _capture(monkeypatch, *, render: bool) -> list:
    """Every matplotlib Figure written while the test runs (the figure objects, in order);
    ``render=False`` writes an empty file instead of the image (the figure is still built
    in full: only the drawing of the pixels is skipped, which the PNG tests check)."""
    from matplotlib.figure import Figure

    figures = []
    original = Figure.savefig

    def keep(self, fname, *args, **kwargs):
        figures.append(self)
        if render:
            return original(self, fname, *args, **kwargs)
        Path(fname).write_bytes(b"")

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


@pytest.fixture()
def saved_figures(monkeypatch):
    return _capture(monkeypatch, render=True)


@pytest.fixture()
def built_figures(monkeypatch):
    return _capture(monkeypatch, render=False)


def _axis(fig, ylabel: str):
    (ax,) = [a for a in fig.axes if a.get_ylabel() == ylabel]
    return ax


def _line(ax, label: str):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


def test_plot_operating_point_draws_the_result(rotor, tmp_path, saved_figures):
    """The curves are the result's station values (φ and α in degrees, loads scaled to the
    unit in the axis label), against span in m, and the title states the totals."""
    model = BEMTModel(rotor)
    result = model.solve(8.0, 18.0, 0.0)
    assert result.converged
    path = plots.plot_operating_point(result, tmp_path / "op.png", title="test", rotor=rotor)
    w, h = png_size(path)
    assert w > 1200 and h > 800
    (fig,) = saved_figures
    st = result.to_dict()["stations"]
    r = np.asarray(st["r_m"], float)
    inner = np.asarray(st["region"]) != "end"
    a_ax = _axis(fig, "induction factor (–)")
    x, y = _line(a_ax, "axial a")
    np.testing.assert_allclose(x, r[inner], rtol=1e-15)
    np.testing.assert_allclose(y, np.asarray(st["a"], float)[inner], rtol=1e-15)
    ang = _axis(fig, "angle (deg)")
    _, y = _line(ang, "inflow angle φ")
    np.testing.assert_allclose(y, np.asarray(st["phi_deg"], float)[inner], rtol=1e-14)
    _, y = _line(ang, "angle of attack α")
    np.testing.assert_allclose(y, np.asarray(st["alpha_deg"], float)[inner], rtol=1e-14)
    (load_ax,) = [a for a in fig.axes if a.get_ylabel().startswith("load per unit span (")]
    unit = load_ax.get_ylabel().removeprefix("load per unit span (").removesuffix(")")
    scale = {"N/m": 1.0, "kN/m": 1e-3, "MN/m": 1e-6}[unit]
    x, y = _line(load_ax, "normal N' (out of plane)")
    np.testing.assert_allclose(x, r, rtol=1e-15)
    np.testing.assert_allclose(y, scale * np.asarray(st["Np_N_m"], float), rtol=1e-14)
    assert 1.0 <= np.max(np.abs(y)) < 1000.0  # the prefix puts the largest load in 1..1000
    for ax in fig.axes:
        if ax.get_xlabel():
            assert ax.get_xlabel() == "span r (m)"
    title = fig.get_suptitle()
    assert "V = 8 m/s" in title and "Ω = 18 rpm" in title and f"$C_P$ = {result.cp:.3f}" in title


def test_plot_surface_draws_the_surface_and_marks_its_maximum(tmp_path, built_figures):
    """Contours of C_P, C_T, C_Q over λ and θ (labelled with units), the star at the
    largest converged C_P, and for a single row curves that are the surface's values."""
    s = _surface()
    plots.plot_surface(s, tmp_path / "surface.png", title="test")
    fig = built_figures[-1]
    main = [a for a in fig.axes if a.get_xlabel() == "tip-speed ratio λ (–)"]
    assert len(main) == 3 and all(a.get_ylabel() == "blade pitch θ (deg)" for a in main)
    assert [a.get_title() for a in main] == ["power coefficient $C_P$",
                                             "thrust coefficient $C_T$",
                                             "torque coefficient $C_Q$"]
    i, j = plots.surface_maximum(s)
    for ax in main:
        (star,) = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert (star.get_xdata()[0], star.get_ydata()[0]) == (s.tsr[i], s.pitch_deg[j])
    # one pitch: C_P against λ as a curve of the surface's numbers
    one = _surface(n_pitch=1)
    plots.plot_surface(one, tmp_path / "line.png")
    fig = built_figures[-1]
    ax_p = _axis(fig, "power coefficient $C_P$ (–)")
    x, y = _line(ax_p, f"θ = {one.pitch_deg[0]:g}°")
    np.testing.assert_array_equal(x, one.tsr)
    np.testing.assert_array_equal(y, one.cp[:, 0])
    assert ax_p.get_xlabel() == "tip-speed ratio λ (–)"


def test_other_formats_follow_the_extension_and_typos_are_input_errors(tmp_path):
    path = plots.plot_surface(_surface(), tmp_path / "surface.svg")
    assert path.read_text().lstrip().startswith("<?xml")
    with pytest.raises(InputError) as info:
        plots.plot_surface(_surface(), tmp_path / "surface.pnq")
    assert "pnq" in str(info.value)
    with pytest.raises(InputError):
        plots.check_image_path(tmp_path)  # a folder, not a file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["surface.svg"]  # no temp files left
