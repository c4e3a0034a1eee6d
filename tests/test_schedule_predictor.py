"""The schedule's continuation predictor (:meth:`ScheduleOptimizer.predict`) changes how each
wind speed is started, never where it ends:

* its pieces: the Lagrange weights reproduce low-degree polynomials, a multiplier that
  would change sign starts at zero, solver outputs flatten the same as numpy's conversion;
* the schedule started from the predictor (the NLP's own variables, the regime rule, the
  rated-contour start) has the optimum of the plain continuation from the last solution
  and of a start without multipliers at several wind speeds, in fewer IPOPT iterations;
* the rated-contour start lies on the contour (its BEMT power is the cap), is refused
  where the cap cannot be held, and starts the first rated wind speed in fewer
  iterations than the extrapolation alone.

IEA-15-240-RWT at 20 stations without tilt and shear, 3-25 m/s in 1 m/s steps (the
schedule tests' set-up).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from rotors import iea15_flat_model

from rotoropt.analysis.operating import RPM
from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
from rotoropt.schedule.optimal import (
    ScheduleOptimizer,
    extrapolate_multipliers,
    flat,
    lagrange_weights,
)

WINDS = np.arange(3.0, 25.0 + 1e-9, 1.0)
#: wind speeds re-solved from the neighbour's solution without multipliers: region 1.5,
#: region 2, the first rated one, the next, and deep in region 3
CHECK = (5.0, 8.0, 11.0, 12.0, 20.0)


@pytest.fixture(scope="module")
def model():
    return iea15_flat_model(20)


@pytest.fixture(scope="module")
def spec(model):
    return control_spec_from_turbine(turbine_metadata(model.rotor), cut_in=3.0, cut_out=25.0,
                                     efficiency=1.0, max_tip_speed=None)


@pytest.fixture(scope="module")
def predicted(model, spec):
    opt = ScheduleOptimizer(model, spec)
    return opt, opt.run(WINDS)


@pytest.fixture(scope="module")
def plain(model, spec):
    opt = ScheduleOptimizer(model, spec)
    opt.extrapolate = False
    opt.rated_start = False
    return opt.run(WINDS)


# ------------------------------------------------------------------------------ pieces


def test_lagrange_weights_reproduce_polynomials():
    Vs = np.array([9.0, 9.5, 10.5])
    w = lagrange_weights(Vs, 11.25)
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    for coef in ([2.0], [1.0, -3.0], [0.5, 2.0, -1.5]):  # degree 0, 1, 2
        assert w @ np.polyval(coef, Vs) == pytest.approx(np.polyval(coef, 11.25), rel=1e-13)
    # two points: the line through them; one point: the point itself
    assert lagrange_weights(np.array([1.0, 2.0]), 3.0) == pytest.approx([-1.0, 2.0])
    assert lagrange_weights(np.array([4.0]), 7.0) == pytest.approx([1.0])


def test_multiplier_that_would_change_sign_starts_at_zero():
    ls = np.array([[3.0, -1.0, 0.5], [1.0, -2.0, 0.2]])
    out = extrapolate_multipliers(ls, np.array([-1.0, 2.0]))  # 2 l2 - l1
    # 2 l2 - l1 = (-1, -3, -0.1): the first and the last change sign and start at zero
    np.testing.assert_allclose(out, [0.0, -3.0, 0.0])


def test_flat_is_numpys_conversion():
    v = np.linspace(-1.0, 2.0, 7)
    np.testing.assert_array_equal(flat(ca.DM(v)), v)
    np.testing.assert_array_equal(flat(v), v)
    sparse = ca.DM.zeros(5, 1)  # structurally zero: no nonzeros to read
    sparse[2] = 4.0
    np.testing.assert_array_equal(flat(sparse), np.array(sparse).ravel())


# --------------------------------------------------------------------------- schedules


def test_predicted_schedule_is_the_plain_continuations_optimum(predicted, plain, spec):
    _, sched = predicted
    assert sched.ok and plain.ok
    assert all(p.verified for p in sched.points)
    np.testing.assert_allclose(sched.column("power"), plain.column("power"), rtol=1e-7)
    np.testing.assert_allclose(sched.column("cp"), plain.column("cp"), rtol=1e-7)
    # above rated only the 1e-6 tie-break (under IPOPT's barrier) fixes Ω and θ
    np.testing.assert_allclose(sched.column("rpm"), plain.column("rpm"), rtol=1e-5)
    np.testing.assert_allclose(sched.column("pitch_deg"), plain.column("pitch_deg"), atol=1e-3)
    assert [p.region for p in sched.points] == [p.region for p in plain.points]
    its, its_plain = sched.column("iterations"), plain.column("iterations")
    assert its.sum() < 0.85 * its_plain.sum(), (its, its_plain)


@pytest.mark.parametrize("V", CHECK)
def test_predicted_point_is_the_optimum_of_a_start_without_multipliers(predicted, model, V):
    opt, sched = predicted
    k = int(np.flatnonzero(WINDS == V)[0])
    pt = sched.points[k]
    # the neighbour on the side the continuation came from (it runs outward from ~8 m/s)
    nb = sched.points[k - 1 if V > 8.0 else k + 1]
    x0 = np.concatenate([nb.phi, [nb.rpm * RPM, np.radians(nb.pitch_deg)]])
    cold = opt.solve_point(V, x0, None, None, None)
    assert cold.stats["return_status"] == "Solve_Succeeded"
    n = cold.n
    assert cold.totals[2] == pytest.approx(pt.power, rel=1e-7)
    assert cold.x[n] / RPM == pytest.approx(pt.rpm, rel=1e-5)
    assert np.degrees(cold.x[n + 1]) == pytest.approx(pt.pitch_deg, abs=1e-3)


def test_regimes_follow_the_control_regions(predicted):
    opt, sched = predicted
    by_region = {"1.5": (False, -1), "2": (False, 0), "3": (True, 1)}
    # the regime of each point, from its solution: re-solve three and compare
    for V, region in ((5.0, "1.5"), (8.0, "2"), (15.0, "3")):
        k = int(np.flatnonzero(WINDS == V)[0])
        pt = sched.points[k]
        assert pt.region == region
        x0 = np.concatenate([pt.phi, [pt.rpm * RPM, np.radians(pt.pitch_deg)]])
        reg = opt.regime(opt.solve_point(V, x0, None, None, None))
        assert reg[:2] == by_region[region]
        assert reg[3] is False  # no thrust cap


# --------------------------------------------------------------------- the rated start


def test_contour_start_holds_the_cap_at_the_rotor_speed_limit(predicted, model, spec):
    opt, sched = predicted
    V = sched.rated_wind
    k = int(np.flatnonzero(WINDS == V)[0])
    below = sched.points[k - 1]  # the last below rated
    x = np.concatenate([below.phi, [below.rpm * RPM, np.radians(below.pitch_deg)]])
    n = below.phi.size
    lo = np.concatenate([np.full(n, 1e-4), [opt.omega_bounds[0], np.radians(spec.pitch_min_deg)]])
    hi = np.concatenate([np.full(n, np.pi / 2),
                         [opt.omega_bounds[1], np.radians(spec.pitch_max_deg)]])
    start = opt.contour_start(V, x, lo, hi)
    assert start is not None
    assert start[n] == opt.omega_bounds[1]
    r = model.solve(V, start[n] / RPM, float(np.degrees(start[n + 1])))
    assert r.windmill and r.power == pytest.approx(spec.rated_power, rel=opt.rated_rel)
    np.testing.assert_allclose(start[:n], r.phi_points, atol=1e-8)
    # the optimum's pitch is the contour's at Ω's limit (Ω sits 1e-5 inside under the barrier)
    assert np.degrees(start[n + 1]) == pytest.approx(sched.points[k].pitch_deg, abs=0.05)
    # where the rotor cannot reach the cap at all, no start
    assert opt.contour_start(6.0, x, lo, hi) is None
    # nor where the cap would be held only above a thrust cap
    assert opt.contour_start(V, x, lo, hi, thrust_cap=0.5 * r.thrust) is None


def test_contour_start_saves_iterations_at_rated(model, spec, predicted, plain):
    opt, sched = predicted
    no_contour = ScheduleOptimizer(model, spec)
    no_contour.rated_start = False
    other = no_contour.run(WINDS)
    assert other.ok
    np.testing.assert_allclose(other.column("power"), sched.column("power"), rtol=1e-7)
    first = [k for k, p in enumerate(sched.points) if p.region == "3"][:2]
    assert sum(sched.points[k].iterations for k in first) < sum(other.points[k].iterations
                                                                for k in first)


def test_stall_branch_without_room_below_the_fine_pitch_reports_not_optimal(model):
    # the windIO fine pitch (0°) leaves the stall branch no room once the optimum sits on
    # it: the branch bound (the last pitch, within IPOPT's relaxation of 0°) must stay a
    # valid bound, and the rated points are reported infeasible, not raised from IPOPT
    spec = control_spec_from_turbine(turbine_metadata(model.rotor), cut_in=3.0, cut_out=25.0,
                                     efficiency=1.0, max_tip_speed=None, branch="stall")
    sched = ScheduleOptimizer(model, spec).run(np.arange(7.0, 12.0 + 1e-9, 1.0))
    status = {p.wind: p.status for p in sched.points}
    assert all(status[V] == "optimal" for V in (7.0, 8.0, 9.0, 10.0))
    assert status[11.0] == status[12.0] == "infeasible"
    assert not sched.ok
