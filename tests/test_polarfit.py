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


def test_a_c1_only_interpolant_would_fail_the_c2_check():
    """The same one-sided check flags a slope jump: the piecewise-linear table has them."""
    p = full_range_polar()
    x = np.radians(p.alpha_deg)
    h = 1e-7
    jumps = [abs((np.interp(k + h, x, p.cl) - np.interp(k, x, p.cl)) / h
                 - (np.interp(k, x, p.cl) - np.interp(k - h, x, p.cl)) / h) for k in x[1:-1]]
    assert max(jumps) > 1e-3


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
