"""The smooth polar fit: exact at the nodes, C² across knots, C_D > 0, CasADi = numpy."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from rotoropt.errors import InputError
from rotoropt.polars.fit import SplineTable, resample, union_grid
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.sections import select_table


def full_range_polar(re=1e6, scale=1.0) -> Polar:
    a = np.concatenate([np.arange(-180, -20, 10.0), np.arange(-20, 25, 1.0),
                        np.arange(30, 181, 10.0)])
    r = np.radians(a)
    cl = np.where(np.abs(a) <= 12, scale * 0.11 * a, 1.1 * np.sin(2 * r))
    cd = 0.008 + 1.3 * np.sin(r) ** 2
    return Polar(a, cl, cd, 0.0 * a, re=re, source="synthetic")


def test_spline_reproduces_table_at_its_nodes():
    p = full_range_polar()
    st = SplineTable.from_polar(p)
    x = np.radians(p.alpha_deg)
    sec = np.zeros(x.size, int)
    assert np.max(np.abs(st.cl(x, sec) - p.cl)) < 1e-12
    assert np.max(np.abs(st.cd(x, sec) - p.cd)) < 1e-12


def _one_sided_derivatives(st: SplineTable, x: float, eps: float = 1e-9):
    """First and second derivative of C_L just left and just right of x (CasADi, exact per piece)."""
    a = ca.MX.sym("a")
    cl = st.casadi_function(a)[0]
    f = ca.Function("d", [a], [ca.jacobian(cl, a), ca.hessian(cl, a)[0]])
    left = [float(v) for v in f(x - eps)]
    right = [float(v) for v in f(x + eps)]
    return left, right


def test_spline_is_c2_across_knots():
    p = full_range_polar()
    st = SplineTable.from_polar(p)
    knots = np.unique(st.knots)[1:-1]
    worst1 = worst2 = 0.0
    scale2 = 0.0
    for k in knots[::3]:
        (d1l, d2l), (d1r, d2r) = _one_sided_derivatives(st, float(k))
        worst1 = max(worst1, abs(d1l - d1r))
        worst2 = max(worst2, abs(d2l - d2r))
        scale2 = max(scale2, abs(d2l))
    assert scale2 > 1.0  # the curve does bend: the check is not vacuous
    # across 2·eps the slope changes by at most 2·eps·|C_L''| if C_L' is continuous
    assert worst1 < 4e-9 * scale2 + 1e-9
    assert worst2 < 1e-5 * scale2


def test_fit_reproduces_a_cubic_exactly_between_the_nodes():
    """A not-a-knot cubic spline reproduces any cubic polynomial exactly, off the nodes too:
    a table of C_L = c(α) and ln C_D = d(α) (cubics in α, rad, with equal values at ±180° as
    a full-range table has) at irregular nodes (1° ± 0.3°, so the fit's 5° filler grid adds
    none) is fitted to rounding (1e-12) at 2001 angles between the nodes. A piecewise-linear
    interpolant misses by 1.3e-4 here (checked below), and a fit with other end conditions,
    a linear resampling or a shifted knot vector misses the cubic too."""
    rng = np.random.default_rng(7)
    inner = np.arange(-179.0, 179.5, 1.0) + rng.uniform(-0.3, 0.3, 359)
    alpha_deg = np.concatenate([[-180.0], inner, [180.0]])
    x = np.radians(alpha_deg)
    pi2 = np.pi**2

    def cl_true(a):  # c(−π) = c(π)
        return 0.1 - 0.3 * a**2 + 0.05 * (a**3 - pi2 * a)

    def lcd_true(a):  # d(−π) = d(π)
        return -3.0 + 0.15 * a**2 - 0.02 * (a**3 - pi2 * a)

    p = Polar(alpha_deg, cl_true(x), np.exp(lcd_true(x)), re=1e6, source="cubic")
    st = SplineTable.from_polar(p)
    between = np.radians(np.linspace(-179.9, 179.9, 2001))
    cl, cd = st.evaluate(between, np.zeros(between.size, int))
    np.testing.assert_allclose(cl, cl_true(between), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.log(cd), lcd_true(between), rtol=0, atol=1e-12)
    # the same check would catch a piecewise-linear fit of the same table
    linear = np.interp(between, x, cl_true(x))
    assert np.max(np.abs(linear - cl_true(between))) > 1e-4


def _sine_fit_error(h: float) -> float:
    """Largest |fit − 1.1 sin 2α| at the midpoints of a table of C_L = 1.1 sin 2α every h deg."""
    alpha_deg = np.arange(-180.0, 180.0 + 1e-9, h)
    x = np.radians(alpha_deg)
    st = SplineTable.from_polar(Polar(alpha_deg, 1.1 * np.sin(2 * x), 0.01 + 0.0 * x, re=1e6,
                                      source="sin"))
    mid = np.radians(alpha_deg[:-1] + 0.5 * h)
    return float(np.max(np.abs(st.cl(mid, np.zeros(mid.size, int)) - 1.1 * np.sin(2 * mid))))


def _spline_bound(h: float) -> float:
    """(5/384) h^4 max|f''''| for f = 1.1 sin 2α (max|f''''| = 1.1 * 16), h in deg."""
    return 5.0 / 384.0 * np.radians(h) ** 4 * 1.1 * 16.0


def test_fit_of_a_smooth_table_converges_at_fourth_order():
    """C_L = 1.1 sin 2α tabulated every 1° and every 0.5°: the interpolating cubic spline's
    largest error between the nodes is within the cubic-spline bound (5/384) h^4 max|f''''|
    and falls by 2^4 = 16 when h halves (fourth order)."""
    e1, e05 = _sine_fit_error(1.0), _sine_fit_error(0.5)
    assert e1 <= 1.01 * _spline_bound(1.0) and e05 <= 1.01 * _spline_bound(0.5)
    assert 14.0 < e1 / e05 < 17.0


@pytest.mark.xfail(strict=True, reason=(
    "polars.fit.union_grid adds its 5-deg filler nodes where the nearest table node is "
    ">= 1 deg away, so a table on a regular 2-deg grid gets a filler at every odd multiple "
    "of 5 deg with a linearly resampled value: the fit of 1.1 sin 2a then misses by 6.70e-4 "
    "(the linear-interpolation error h^2/8 |f''|) instead of <= 3.4e-7"))
def test_a_table_on_a_2_degree_grid_is_fitted_as_a_spline_of_its_own_nodes():
    assert _sine_fit_error(2.0) <= 1.01 * _spline_bound(2.0)


def test_drag_stays_positive_everywhere_even_with_zero_table_values():
    p = full_range_polar()
    cd = p.cd.copy()
    cd[p.alpha_deg == 0.0] = 0.0  # a table with C_D = 0 at one node
    st = SplineTable.from_polar(Polar(p.alpha_deg, p.cl, cd, re=1e6))
    a = np.linspace(-np.pi, np.pi, 20001)
    assert np.all(st.cd(a, np.zeros(a.size, int)) > 0)


def test_casadi_evaluation_and_derivatives_match_numpy_and_finite_differences():
    p = full_range_polar()
    st = SplineTable.fit([resample(p, union_grid([p.alpha_deg]))] * 3,
                         union_grid([p.alpha_deg]), ["a", "b", "c"])
    f = st.casadi_function
    a = ca.MX.sym("a", 3)
    cl, cd = f(a)
    jac = ca.Function("j", [a], [ca.jacobian(cl, a), ca.jacobian(cd, a),
                                 ca.hessian(ca.sum1(cl), a)[0]])
    x0 = np.radians([3.3, 17.2, -95.0])
    cl_n, cd_n = st.evaluate(x0)
    cl_c, cd_c = (np.array(v).ravel() for v in f(x0))
    np.testing.assert_allclose(cl_c, cl_n, rtol=0, atol=1e-13)
    np.testing.assert_allclose(cd_c, cd_n, rtol=1e-13)
    J_cl, J_cd, H = (np.array(v) for v in jac(x0))
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        fd_cl = (st.evaluate(x0 + e)[0] - st.evaluate(x0 - e)[0]) / (2 * h)
        fd_cd = (st.evaluate(x0 + e)[1] - st.evaluate(x0 - e)[1]) / (2 * h)
        assert abs(J_cl[i, i] - fd_cl[i]) < 1e-6 * max(1, abs(fd_cl[i]))
        assert abs(J_cd[i, i] - fd_cd[i]) < 1e-6 * max(1, abs(fd_cd[i]))
        fd2 = (st.evaluate(x0 + e)[0][i] - 2 * cl_n[i] + st.evaluate(x0 - e)[0][i]) / h**2
        assert abs(H[i, i] - fd2) < 1e-2 * max(1, abs(fd2))


def test_wrapping_makes_the_fit_periodic():
    p = full_range_polar()
    st = SplineTable.from_polar(p)
    a = np.radians(np.array([10.0, 10.0 + 360.0, 10.0 - 720.0]))
    v = st.cl(a, np.zeros(3, int))
    assert np.ptp(v) < 1e-12


def test_smoothing_spline_departs_from_nodes_but_stays_close():
    p = full_range_polar()
    st = SplineTable.from_polar(p, smoothing=1e-8)
    x = np.radians(p.alpha_deg)
    dev = np.abs(st.cl(x, np.zeros(x.size, int)) - p.cl)
    assert 0 < dev.max() < 0.1


def test_table_without_full_range_and_no_extrapolation_is_an_input_error():
    a = np.arange(-10.0, 20.0)
    p = Polar(a, 0.1 * a, 0.01 + 0 * a, source="short.dat")
    with pytest.raises(InputError, match="short.dat.*-180..180"):
        resample(p, union_grid([a]))


def test_stall_angle_is_the_lift_maximum_of_the_attached_range():
    p = full_range_polar()
    st = SplineTable.from_polar(p)
    assert abs(np.degrees(st.alpha_stall[0]) - 12.0) < 1.5


def test_reynolds_interpolation_in_log_re_and_nearest_choice():
    lo = full_range_polar(re=1e6, scale=1.0)
    hi = full_range_polar(re=4e6, scale=1.2)
    af = Airfoil("x", (hi, lo))
    assert af.polars[0].re == 1e6  # sorted by Re
    mid = select_table(af, 2e6, "interpolate")
    w = np.log(2) / np.log(4)  # = 0.5
    i = int(np.flatnonzero(mid.alpha_deg == 5.0)[0])
    assert abs(mid.cl[i] - ((1 - w) * 0.55 + w * 0.66)) < 1e-12
    assert select_table(af, 1.5e6, "nearest") is lo
    assert select_table(af, 3.5e6, "nearest") is hi
    assert select_table(af, 1e5, "interpolate") is lo



def test_pieces_at_rows_is_the_searched_piece():
    """NumpyPolar through PiecewiseCubic.at_rows (a search whose first end is −∞, so no
    clip; no wrap within ±3 rad) gives the values of with_slopes (the plain search, wrapped
    and clipped), bit for bit: inside and outside ±3 rad, at ±π, at the knots, left of the
    first knot, at ±0, NaN and ±inf."""
    from rotoropt.analysis.floatpolar import NumpyPolar, PiecewiseCubic

    polars = [full_range_polar(scale=f) for f in (1.0, 0.8, 1.2)]
    grid = union_grid([polars[0].alpha_deg])
    table = SplineTable.fit([resample(q, grid) for q in polars], grid, ["a", "b", "c"])
    pieces = PiecewiseCubic(table)
    rng = np.random.default_rng(5)
    edges = [np.pi, -np.pi, 3.0, -3.0, 2.9999999, -2.9999999, np.nan, np.inf, -np.inf, 0.0,
             -0.0, pieces.left[0], pieces.left[1], pieces.left[-1], pieces.left[0] - 1e-9]
    alpha = np.concatenate([rng.uniform(-3.2, 3.2, 300), rng.uniform(-40, 40, 20), edges])
    sec = rng.integers(0, 3, alpha.size)
    inside = np.abs(alpha) < 3.0  # (NaN is not)
    with np.errstate(all="ignore"):
        ref = pieces.with_slopes(alpha, sec)
        for keep in (np.ones(alpha.size, bool), inside):  # the unwrapped path on its own
            cl, cd = NumpyPolar(table, sec[keep], pieces)(alpha[keep])
            assert np.array_equal(cl, ref[0][keep], equal_nan=True)
            assert np.array_equal(cd, ref[1][keep], equal_nan=True)
            assert np.array_equal(np.signbit(cl), np.signbit(ref[0][keep]))
