"""The second and third attempts of the solvers, forced: ``BEMTModel.solve_many``'s restart
from the nearest accepted neighbour and its last-resort bracketing, and the operating
schedule's cold retry after a failed warm start.

Each first attempt is made to fail by wrapping the function it calls (the batch float
Newton ``reference.newton_phi``; ``ScheduleOptimizer.solve_point``) so that its answer is
rejected; the fallback then runs for real. Its answer must be the float bracketing
reference root (solve_many) or the schedule point the undisturbed run finds, and a point
whose fallback fails as well must not be reported optimal.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rotors import synthetic_rotor

import rotoropt as ro
from rotoropt.analysis import reference
from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
from rotoropt.schedule.optimal import ScheduleOptimizer

RPM = np.pi / 30.0

# ----------------------------------------------------------------------------- solve_many

WIND = 8.0
TSRS = np.array([4.0, 5.5, 7.0, 8.5, 10.0])
BAD = 2  # the point whose first (and in one test second) attempt is made to fail


@pytest.fixture(scope="module")
def model():
    return ro.BEMTModel(synthetic_rotor(n_stations=12, precone_deg=2.5))


def _points(model):
    rpm = TSRS * WIND / model.rotor_radius / RPM
    return np.full(TSRS.size, WIND), rpm, np.zeros(TSRS.size)


def _reference_totals(model, V, rpm, pitch_deg):
    """(T, Q, P, M) from the float bracketing root (reference.solve_phi), not from Newton."""
    omega, pitch = rpm * RPM, np.radians(pitch_deg)
    ref = reference.solve_phi(model.numeric_context(V, omega, pitch))
    assert np.all(ref.region == reference.WINDMILL)
    return np.array([float(x) for x in model.totals_function(ref.phi,
                                                             model.parameters(V, omega, pitch))])


def _failing_newton(monkeypatch, model, fail_calls: set[int]):
    """Wrap reference.newton_phi: on the listed calls (0 = first) the unknowns of point BAD
    get a NaN residual, so the batch check rejects that point. The first call holds every
    point (point-major, n_interior × n_sectors unknowns each), a restart only the rejected
    one. Returns the call log (start φ, solution φ)."""
    original = reference.newton_phi
    m = model.n_interior * model.n_sectors
    log = []

    def wrapped(ctx, phi0, **kwargs):
        sol = original(ctx, phi0, **kwargs)
        log.append((np.array(phi0, float), sol.phi.copy()))
        if len(log) - 1 in fail_calls:
            start = BAD * m if len(log) == 1 else 0
            residual = sol.residual.copy()
            residual[start:start + m] = np.nan
            sol = dataclasses.replace(sol, residual=residual)
        return sol

    monkeypatch.setattr(reference, "newton_phi", wrapped)
    return log


def _check_against_reference(model, out):
    V, rpm, pitch = _points(model)
    assert out.converged.all() and out.windmill.all()
    for j in range(TSRS.size):
        T, Q, P, M = _reference_totals(model, V[j], rpm[j], pitch[j])
        assert out.thrust[j] == pytest.approx(T, rel=1e-9), j
        assert out.torque[j] == pytest.approx(Q, rel=1e-9), j
        assert out.power[j] == pytest.approx(P, rel=1e-9), j
        assert out.root_flap_moment[j] == pytest.approx(M, rel=1e-9), j


def test_undisturbed_batch_accepts_every_point_at_the_first_attempt(model):
    out = model.solve_many(*_points(model))
    assert out.rechecked == 0
    _check_against_reference(model, out)


def test_rejected_point_restarts_from_its_nearest_accepted_neighbour(model, monkeypatch):
    log = _failing_newton(monkeypatch, model, fail_calls={0})
    out = model.solve_many(*_points(model))
    # two batch Newton calls: all points, then the rejected one alone, started from the φ
    # its nearest accepted neighbour (point 1: the first of the two equally near) found
    assert len(log) == 2
    first_phi = log[0][1].reshape(TSRS.size, model.n_interior * model.n_sectors)
    np.testing.assert_array_equal(log[1][0], first_phi[BAD - 1])
    assert out.rechecked == 0  # accepted at the second attempt, no bracketing
    _check_against_reference(model, out)


def test_point_rejected_twice_is_bracketed_one_by_one(model, monkeypatch):
    log = _failing_newton(monkeypatch, model, fail_calls={0, 1})
    out = model.solve_many(*_points(model))
    assert len(log) == 2
    assert out.rechecked == 1  # the last resort: model.solve with bracketing, for BAD only
    _check_against_reference(model, out)


def test_every_point_rejected_goes_to_bracketing(model, monkeypatch):
    """No point accepted: no neighbour to restart from, every point bracketed."""
    original = reference.newton_phi

    def never(ctx, phi0, **kwargs):
        sol = original(ctx, phi0, **kwargs)
        return dataclasses.replace(sol, residual=np.full_like(sol.residual, np.inf))

    monkeypatch.setattr(reference, "newton_phi", never)
    out = model.solve_many(*_points(model))
    assert out.rechecked == TSRS.size
    _check_against_reference(model, out)


# ----------------------------------------------------------------------------- schedule

WINDS = np.arange(5.0, 13.0 + 1e-9, 1.0)
RETRY_WIND = 10.0  # region 2 (Ω free), reached by warm start from the 9 m/s start point


@pytest.fixture(scope="module")
def iea15():
    try:
        rotor = ro.load_turbine("IEA-15-240-RWT", n_stations=12)
    except ro.InputError as exc:
        pytest.skip(f"IEA-15-240-RWT not available: {exc}")
    model = ro.BEMTModel(rotor, ro.AnalysisOptions(tilt=False, shear=False))
    # the windIO control section's limits, with the efficiency and tip-speed limit left out
    # as the windIO mapping of these tests has always been read
    spec = control_spec_from_turbine(turbine_metadata(rotor), cut_in=3.0, cut_out=25.0, efficiency=1.0,
                                     max_tip_speed=None)
    return model, spec


@pytest.fixture(scope="module")
def undisturbed(iea15):
    model, spec = iea15
    return ScheduleOptimizer(model, spec).run(WINDS)


def _failing_warm_start(monkeypatch, *, retry_fails: bool):
    """Wrap solve_point: at RETRY_WIND a warm-started solve (multipliers given) reports
    IPOPT's Maximum_Iterations_Exceeded; so does the cold retry if ``retry_fails``."""
    original = ScheduleOptimizer.solve_point
    calls = []

    def wrapped(self, V, x0, lam0=None, pitch_bounds=None, thrust_cap=None, options=None):
        out = original(self, V, x0, lam0, pitch_bounds, thrust_cap, options)
        calls.append((V, lam0 is not None))
        if V == RETRY_WIND and (lam0 is not None or retry_fails):
            stats = dict(out.stats, return_status="Maximum_Iterations_Exceeded", success=False)
            out = dataclasses.replace(out, stats=stats)
        return out

    monkeypatch.setattr(ScheduleOptimizer, "solve_point", wrapped)
    return calls


def test_failed_warm_start_is_retried_cold_and_finds_the_same_point(iea15, undisturbed,
                                                                     monkeypatch):
    model, spec = iea15
    calls = _failing_warm_start(monkeypatch, retry_fails=False)
    sched = ScheduleOptimizer(model, spec).run(WINDS)
    at = [c for c in calls if c[0] == RETRY_WIND]
    assert at == [(RETRY_WIND, True), (RETRY_WIND, False)]  # warm, then cold
    k = int(np.flatnonzero(WINDS == RETRY_WIND)[0])
    pt, ref = sched.points[k], undisturbed.points[k]
    assert pt.status == "optimal" and pt.verified
    assert pt.rpm == pytest.approx(ref.rpm, rel=1e-6)
    assert pt.pitch_deg == pytest.approx(ref.pitch_deg, abs=1e-5)
    assert pt.power == pytest.approx(ref.power, rel=1e-6)
    # the retried point is a BEMT solution: a fresh analysis at its Ω and θ gives its power
    fresh = model.solve(RETRY_WIND, pt.rpm, pt.pitch_deg)
    assert fresh.windmill and fresh.power == pytest.approx(pt.power, rel=1e-6)
    # and the continuation goes on from it: the rest of the schedule is the undisturbed one
    for p, q in zip(sched.points, undisturbed.points):
        assert p.status == "optimal" and p.power == pytest.approx(q.power, rel=1e-6)


def test_failed_retry_is_not_reported_optimal(iea15, undisturbed, monkeypatch):
    model, spec = iea15
    _failing_warm_start(monkeypatch, retry_fails=True)
    sched = ScheduleOptimizer(model, spec).run(WINDS)
    k = int(np.flatnonzero(WINDS == RETRY_WIND)[0])
    assert sched.points[k].status != "optimal"
    assert sched.points[k].solver_status == "Maximum_Iterations_Exceeded"
    # the next point continues from the last optimal one (9 m/s) and is still found
    nxt, ref = sched.points[k + 1], undisturbed.points[k + 1]
    assert nxt.status == "optimal" and nxt.power == pytest.approx(ref.power, rel=1e-6)
