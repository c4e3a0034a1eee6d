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


def test_plot_polar_writes_a_png_with_data_table_and_fit(tmp_path):
    full = flat_plate_polar()
    keep = (full.alpha_deg >= -20) & (full.alpha_deg <= 24)
    raw = Polar(full.alpha_deg[keep], full.cl[keep], full.cd[keep], re=2e6, source="raw")
    fit = SplineTable.from_polar(full)
    path = plots.plot_polar(raw, tmp_path / "polar.png", extended=full, fit=fit, title="test")
    assert path == tmp_path / "polar.png"
    w, h = png_size(path)
    assert w > 1000 and h > 700
    assert path.stat().st_size > 20_000
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's private 0600


def test_plot_polar_takes_several_tables(tmp_path):
    p1, p2 = flat_plate_polar("a", 0.01), flat_plate_polar("b", 0.02)
    p2 = Polar(p2.alpha_deg, p2.cl, p2.cd, re=4e6, source="b")
    fits = [SplineTable.from_polar(p1), SplineTable.from_polar(p2)]
    path = plots.plot_polar([p1, p2], tmp_path / "two.png", fit=fits)
    png_size(path)
    with pytest.raises(ValueError):
        plots.plot_polar([p1, p2], tmp_path / "bad.png", fit=fits[:1] * 3)


def test_station_thickness_falls_back_to_the_airfoils(rotor):
    tc = plots.station_thickness(rotor)
    assert tc.shape == (rotor.blade.n_stations,)
    assert tc[0] == pytest.approx(0.3) and tc[-1] == pytest.approx(0.15)
    assert np.all(np.diff(tc) <= 1e-12)


def test_plot_rotor_writes_a_png(rotor, tmp_path):
    path = plots.plot_rotor(rotor, tmp_path / "deep" / "rotor.png")
    w, h = png_size(path)
    assert w > 1200 and h > 800


def test_plot_operating_point_writes_a_png(rotor, tmp_path):
    model = BEMTModel(rotor)
    result = model.solve(8.0, 18.0, 0.0)
    assert result.converged
    path = plots.plot_operating_point(result, tmp_path / "op.png", title="test", rotor=rotor)
    w, h = png_size(path)
    assert w > 1200 and h > 800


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


def test_other_formats_follow_the_extension_and_typos_are_input_errors(tmp_path):
    path = plots.plot_surface(_surface(), tmp_path / "surface.svg")
    assert path.read_text().lstrip().startswith("<?xml")
    with pytest.raises(InputError) as info:
        plots.plot_surface(_surface(), tmp_path / "surface.pnq")
    assert "pnq" in str(info.value)
    with pytest.raises(InputError):
        plots.check_image_path(tmp_path)  # a folder, not a file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["surface.svg"]  # no temp files left
