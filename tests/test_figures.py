"""What the figures show: panels, marks, legends and overlays (the figure objects are
captured before they are written, so each test reads the axes, not the pixels)."""

from __future__ import annotations

import numpy as np
import pytest
from rotors import nrel5mw_rotor

from rotoropt.analysis.operating import Surface
from rotoropt.errors import InputError
from rotoropt.nlp.sand import bspline_basis
from rotoropt.plots import design as design_plots
from rotoropt.plots import operating as plots
from rotoropt.plots import schedule as schedule_plots
from rotoropt.plots import study as study_plots
from rotoropt.schedule.optimal import SchedulePoint


@pytest.fixture
def figures(monkeypatch):
    """The Figure of every plot call, in order, instead of a file."""
    caught = []

    def keep(fig, path):
        fig.canvas.draw()  # lay out and render text, as saving would
        caught.append(fig)
        return path

    for mod in (plots, design_plots, schedule_plots, study_plots):
        # study_plots rewrites C_P etc. into mathtext before it calls save_figure
        monkeypatch.setattr(mod, "save_figure", keep)
    return caught


def _texts(fig) -> list[str]:
    out = [t.get_text() for t in fig.findobj(match=lambda a: hasattr(a, "get_text"))]
    return [t for t in out if t]


def _legend_texts(ax) -> list[str]:
    leg = ax.get_legend()
    return [] if leg is None else [t.get_text() for t in leg.get_texts()]


def _points(regions=("1.5", "1.5", "2", "2", "2.5", "3", "3"), eff_attr=False):
    pts = []
    for k, reg in enumerate(regions):
        V = 4.0 + 2.0 * k
        rpm = min(5.0 + 0.6 * k, 7.5)
        P = min(1e6 * V**3 / 100, 15e6)
        p = SchedulePoint(wind=V, status="optimal" if k != 3 else "failed", solver_status="",
                          iterations=5, rpm=rpm, pitch_deg=max(0.0, 3.0 * (k - 4)),
                          tsr=rpm * np.pi / 30 * 120 / V, tip_speed=rpm * np.pi / 30 * 120,
                          power=P, thrust=1e6 + 1e5 * k, torque=P / (rpm * np.pi / 30),
                          cp=0.45, ct=0.8, cq=0.05, root_flap_moment=1e7, region=reg)
        if eff_attr:
            p.electrical_power = 0.9 * P
        pts.append(p)
    return pts


def test_schedule_figures_mark_regions_tsr_tip_speed_and_electrical_power(figures, tmp_path):
    pts = _points()
    schedule_plots.plot_power_curve(pts, tmp_path / "p.png", rated_power=15e6 / 0.95,
                                    efficiency=0.95)
    schedule_plots.plot_speed_pitch(pts, tmp_path / "s.png", rpm_limits=(5.0, 7.5),
                                    pitch_limits=(0.0, 90.0), rotor_radius=120.0,
                                    max_tip_speed=95.0)
    power, speed = figures
    text = _texts(power)
    for reg in ("region 1.5", "region 2", "region 3"):
        assert any(reg in t for t in text), reg
    assert any("2.5" in t for t in text)
    ax_p = power.axes[0]
    assert "electrical, schedule" in _legend_texts(ax_p)
    assert any("not optimal" in t for t in _legend_texts(ax_p))
    titles = [ax.get_title() for ax in speed.axes]
    assert titles == ["rotor speed", "pitch", "tip-speed ratio", "tip speed"]
    assert any("tip-speed limit 95" in t for t in _legend_texts(speed.axes[3]))
    # the C_P panel names C_P in mathtext, not as literal "C_P"
    assert "$C_P$" in power.axes[1].get_title()


def test_electrical_power_comes_from_the_points_when_they_carry_it(figures, tmp_path):
    schedule_plots.plot_power_curve(_points(eff_attr=True), tmp_path / "p.png", rated_power=15e6)
    assert "electrical, schedule" in _legend_texts(figures[0].axes[0])
    schedule_plots.plot_power_curve(_points(), tmp_path / "p.png", rated_power=15e6)
    assert "electrical, schedule" not in _legend_texts(figures[1].axes[0])  # η = 1: one curve


def test_reference_curve_is_read_with_units_and_drawn(figures, tmp_path):
    csv = tmp_path / "ref.csv"
    csv.write_text("U_mps,rotor_speed_rpm,pitch_deg,ref_P_kW,ref_T_kN,other\n"
                   "4,5.0,0.0,400,300,x\n8,6.5,0.0,5000,900,y\n12,7.5,4.0,15000,1200,z\n")
    ref = schedule_plots.read_reference_curve(csv, label="published")
    np.testing.assert_allclose(ref.wind, [4, 8, 12])
    np.testing.assert_allclose(ref.get("power"), [4e5, 5e6, 15e6])
    np.testing.assert_allclose(ref.get("thrust"), [3e5, 9e5, 1.2e6])
    assert ref.get("torque") is None
    spaced = tmp_path / "spaced.csv"
    spaced.write_text("Wind (m/s),Power (MW)\n5,1.5\n")
    np.testing.assert_allclose(schedule_plots.read_reference_curve(spaced).get("power"), [1.5e6])
    pts = _points()
    schedule_plots.plot_power_curve(pts, tmp_path / "p.png", rated_power=15e6, published=ref)
    schedule_plots.plot_speed_pitch(pts, tmp_path / "s.png", rpm_limits=(5.0, 7.5),
                                    pitch_limits=(0.0, 90.0), rotor_radius=120.0, published=ref)
    schedule_plots.plot_thrust(pts, tmp_path / "t.png", published=ref)
    power, speed, thrust = figures
    assert "published" in _legend_texts(power.axes[0])
    assert "published" not in _legend_texts(power.axes[1])  # no CP column
    for ax in speed.axes:  # rpm and pitch given; tsr and tip speed derived from rpm
        assert "published" in _legend_texts(ax), ax.get_title()
    line = [ln for ln in thrust.axes[0].get_lines() if ln.get_label() == "published"][0]
    np.testing.assert_allclose(line.get_ydata(), [0.3, 0.9, 1.2])  # MN


@pytest.mark.parametrize("text,match", [
    ("U_mps,P\n4,1\n", "has no unit"),
    ("rpm,pitch_deg\n5,0\n", "no wind-speed column"),
    ("wind_m_s,P_kW\n4,abc\n", "row 2"),
    ("wind_m_s,foo\n4,1\n", "no column to draw"),
    ("wind_m_s,P_kW\n", "at least one data row"),
])
def test_bad_reference_curves_are_one_line_errors(tmp_path, text, match):
    csv = tmp_path / "bad.csv"
    csv.write_text(text)
    with pytest.raises(InputError, match=match):
        schedule_plots.read_reference_curve(csv)
    with pytest.raises(InputError, match="cannot read"):
        schedule_plots.read_reference_curve(tmp_path / "missing.csv")


def test_surface_has_a_cq_panel_readable_labels_and_marks_off_the_windmill_state(figures,
                                                                                 tmp_path):
    tsr = np.linspace(3, 11, 7)
    pitch = np.linspace(-2, 6, 6)
    T, P = np.meshgrid(tsr, pitch, indexing="ij")
    cp = 0.48 - 0.004 * (T - 7.5) ** 2 - 0.003 * (P - 1.0) ** 2
    conv = np.ones(cp.shape, bool)
    conv[0, 0] = False
    wm = conv.copy()
    wm[-1, 0] = wm[-1, 1] = False
    s = Surface(tsr=tsr, pitch_deg=pitch, wind=10.0, cp=cp, ct=0.3 + 0.06 * T, cq=cp / T,
                converged=conv, windmill=wm, solve_time=0.1)
    plots.plot_surface(s, tmp_path / "s.png")
    fig = figures[0]
    titles = [ax.get_title() for ax in fig.axes]
    assert {"power coefficient $C_P$", "thrust coefficient $C_T$",
            "torque coefficient $C_Q$"} <= set(titles)
    ax_p = fig.axes[0]
    marks = [ln for ln in ax_p.get_lines() if "not windmill" in ln.get_label()]
    assert len(marks) == 1 and len(marks[0].get_xdata()) == 2
    assert any("no BEMT root" in t for t in _legend_texts(ax_p))
    labels = [t for t in ax_p.texts if t.get_bbox_patch() is not None and t.get_text()
              .replace(".", "").replace("-", "").isdigit()]
    assert labels, "contour labels"
    assert all(t.get_bbox_patch().get_facecolor()[:3] == (1.0, 1.0, 1.0) for t in labels)


def test_thickness_panel_shows_the_airfoils_when_no_t_c_is_known(figures, tmp_path):
    rotor = nrel5mw_rotor()  # AeroDyn polars: no relative thickness
    assert rotor.station_thickness() is None
    plots.plot_rotor(rotor, tmp_path / "r.png")
    ax = figures[0].axes[2]
    assert ax.get_title() == "airfoil at each station"
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert "DU40_A17" in ticks and "NACA64_A17" in ticks
    assert "$R_{hub}$" in figures[0].texts[0].get_text() or any(
        "$R_{hub}$" in t for t in _texts(figures[0]))


def test_control_points_are_those_of_the_spline():
    x = np.linspace(3.0, 120.0, 40)
    ctrl = np.array([5.0, 5.8, 4.0, 3.2, 2.5, 1.0])
    A = bspline_basis(x, ctrl.size)
    xc, yc = design_plots.spline_control_points(x, A @ ctrl, ctrl.size)
    np.testing.assert_allclose(yc, ctrl, atol=1e-10)
    assert xc[0] == x[0] and xc[-1] == x[-1] and np.all(np.diff(xc) > 0)
    xs, ys = design_plots.spline_control_points(x[:5], np.arange(5.0), 8)  # one per station
    np.testing.assert_array_equal(xs, x[:5])


def test_planform_draws_control_points_and_bounds(figures, tmp_path):
    x = np.linspace(3.0, 120.0, 30)
    c = 5.0 - 0.03 * x
    t = 15.0 - 0.14 * x
    design_plots.plot_planform(x, c, c * 0.95, t, t - 1, tmp_path / "p.png",
                               interior=np.r_[False, np.ones(28, bool), False],
                               chord_points=6, twist_points=5, chord_bounds=(0.3, 10.0),
                               twist_bounds_deg=(-20.0, 45.0))
    ax_c, ax_t = figures[0].axes
    assert "control points (6)" in _legend_texts(ax_c)
    assert "control points (5)" in _legend_texts(ax_t)
    assert any("design bounds 0.3…10 m" in s for s in _legend_texts(ax_c))
    assert any("(off scale)" in s for s in _legend_texts(ax_t))


def test_induction_and_loads_have_titles_and_legends_on_every_panel(figures, tmp_path):
    from rotors import synthetic_rotor

    from rotoropt.analysis.operating import BEMTModel

    m = BEMTModel(synthetic_rotor(n_stations=10, with_end_stations=True))
    r = [m.solve(8.0, 14.0, 0.0)]
    design_plots.plot_induction(r, tmp_path / "i.png", reference=r, labels=["rated"])
    design_plots.plot_spanwise_loads(r, tmp_path / "l.png", reference=r, labels=["rated"])
    for fig in figures:
        for ax in fig.axes:
            assert ax.get_title(), "panel title"
            assert _legend_texts(ax), f"legend on {ax.get_title()}"
    # the end nodes carry no BEMT solution and are not drawn as a = 0
    line = figures[0].axes[0].get_lines()[0]
    assert len(line.get_xdata()) == 10


def test_study_figures_write_coefficients_in_mathtext(figures, tmp_path):
    study_plots.plot_objective([1.0, 2.0, 3.0], [0.40, 0.45, 0.47], ["optimal"] * 3,
                               tmp_path / "o.png", title="study: max C_P",
                               xlabel="thrust cap (MN)", ylabel="C_P")
    ax = figures[0].axes[0]
    assert ax.get_ylabel() == "$C_P$"
    assert figures[0]._suptitle.get_text() == "study: max $C_P$"
