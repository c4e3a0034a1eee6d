"""Operating schedules (:mod:`rotoropt.schedule.optimal`): the limits hold, the optimum is the
C_P maximum, the thrust cap holds and its shadow price is the slope of the AEP, every
point is re-analysed, and the two regulation branches differ as they should.

The rotor is the IEA-15-240-RWT at 20 stations, without tilt and shear (one azimuth
sector), from the windIO example shipped with the ``windIO`` package; the wind grid is
3–25 m/s in 1 m/s steps. Schedules are module fixtures, computed once.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rotors import iea15_flat_model

from rotoropt.analysis.operating import RPM, BEMTModel, surface
from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
from rotoropt.schedule.aep import HOURS_PER_YEAR, Rayleigh, annual_energy, iec_class
from rotoropt.schedule.optimal import ControlSpec, ScheduleOptimizer

WINDS = np.arange(3.0, 25.0 + 1e-9, 1.0)
#: Relative tolerance on "power equals rated" and "thrust below the cap": IPOPT's tol is 1e-10
#: on objective and constraints scaled by the rated power and by ½ρA(11 m/s)².
REL = 1e-6
#: Thrust cap of the absolute-cap tests (N); the free schedule peaks at 2.22 MN at 10 m/s.
CAP = 1.6e6
#: Bound tolerances: IPOPT relaxes every bound by bound_relax_factor = 1e-8 (times max(1, |b|))
#: and returns points inside the relaxed bounds: Ω in rad/s (≈ 0.5–0.8) and θ in rad.
BOUND_REL = 1e-7
PITCH_TOL_DEG = 1e-6
#: Tip-speed limit that binds (m/s); Ω_max R is 95.3 m/s for the IEA-15.
TIP_LIMIT = 90.0


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def model():
    return iea15_flat_model(20)


def make_spec(model, **overrides) -> ControlSpec:
    # the windIO control section's limits (the problem layer's mapping), with the cut-in
    # and cut-out, efficiency and tip speed of these tests
    kw = dict(cut_in=3.0, cut_out=25.0, efficiency=1.0, max_tip_speed=None)
    kw.update(overrides)
    return control_spec_from_turbine(turbine_metadata(model.rotor), **kw)


@pytest.fixture(scope="module")
def spec(model):
    return make_spec(model)


@pytest.fixture(scope="module")
def optimizer(model, spec):
    return ScheduleOptimizer(model, spec)


@pytest.fixture(scope="module")
def feather(optimizer):
    return optimizer.run(WINDS)


@pytest.fixture(scope="module")
def tip_limited(model):
    return ScheduleOptimizer(model, make_spec(model, max_tip_speed=TIP_LIMIT)).run(WINDS)


@pytest.fixture(scope="module")
def capped(optimizer):
    return optimizer.run(WINDS, thrust_cap=CAP)


@pytest.fixture(scope="module")
def peak_shaved(model):
    # peak shaving as the schedule run does it: the unconstrained schedule, then the cap
    # at the fraction of its peak thrust
    spec = make_spec(model, peak_shaving=0.8)
    opt = ScheduleOptimizer(model, spec)
    free = opt.run(WINDS)
    out = opt.run(WINDS, thrust_cap=spec.peak_shaving * float(np.max(free.column("thrust"))))
    out.unconstrained = free
    return out


@pytest.fixture(scope="module")
def stall(model):
    # the stall branch needs negative pitch: the windIO fine pitch (0°) would forbid it
    return ScheduleOptimizer(model, make_spec(model, branch="stall", pitch_min_deg=-20.0)).run(WINDS)


def above_rated(sched) -> np.ndarray:
    assert sched.rated_wind is not None, "the schedule never reaches rated power"
    return sched.wind >= sched.rated_wind


def aep_weights(winds, distribution) -> np.ndarray:
    """∂AEP/∂P_i (Wh per W) of :func:`rotoropt.schedule.aep.annual_energy`.

    AEP = 8760 h Σ_i ½ (P_i + P_{i+1}) (F_{i+1} − F_i), so P_i appears in the two
    trapezoids beside V_i: ∂AEP/∂P_i = 8760 h · ½ (F_{i+1} − F_{i−1}), with F_{−1} = F_0
    and F_{n} = F_{n−1} at the ends (one trapezoid only).
    """
    F = np.asarray(distribution.cdf(winds), float)
    return 0.5 * HOURS_PER_YEAR * (np.r_[F[1:], F[-1]] - np.r_[F[0], F[:-1]])


def aep(sched, distribution=None) -> float:
    return annual_energy(sched.wind, sched.column("power"), distribution or Rayleigh(10.0))


# ------------------------------------------------------------------ status and verification


@pytest.mark.parametrize("name", ["feather", "tip_limited", "capped", "peak_shaved", "stall"])
def test_every_point_is_optimal_and_reanalysed(request, name):
    sched = request.getfixturevalue(name)
    bad = [(p.wind, p.status, p.solver_status, p.verified) for p in sched.points
           if p.status != "optimal" or not p.verified]
    assert not bad
    assert sched.ok
    assert np.array_equal(sched.wind, WINDS)


@pytest.mark.parametrize("offset", [0.0, 0.5])
def test_a_broken_reference_solver_fails_the_points(model, spec, monkeypatch, offset):
    """Re-analysis at a pitch off by 0.5° (ΔC_P ≈ 1e-3) fails every point; the same wrapper
    with no offset passes them (the wrapper itself is harmless).

    The re-analysis is one batched float solve (BEMTModel.solve_many) of every point,
    whose input the test perturbs (the start's C_P surface goes through it too)."""
    solve_many = BEMTModel.solve_many
    sizes = []

    def perturbed(self, wind, rpm, pitch_deg, **kw):
        sizes.append(np.size(wind))
        return solve_many(self, wind, rpm, np.asarray(pitch_deg, float) + offset, **kw)

    monkeypatch.setattr(BEMTModel, "solve_many", perturbed)
    winds = np.array([6.0, 8.0, 10.0, 12.0])
    sched = ScheduleOptimizer(model, spec).run(winds)
    assert sizes[-1] == winds.size  # every point in one batch
    if offset == 0.0:
        assert all(p.verified and p.status == "optimal" for p in sched.points)
        return
    assert not sched.ok
    for p in sched.points:
        assert not p.verified
        assert p.status == "failed"
        assert any(a.startswith("re-analysis mismatch") for a in p.active)


def test_batched_reanalysis_flags_what_the_single_point_one_flags(model, spec, feather):
    """verify_points over many points fails exactly the points verify fails one by one: a
    point whose C_P is off by 1e-5 (as a spurious NLP root would make it) among good ones."""
    opt = ScheduleOptimizer(model, spec)
    pts = [dataclasses.replace(p, active=list(p.active), verified=False)
           for p in feather.points[4:9]]
    pts[2].cp += 1e-5
    singles = [dataclasses.replace(p, active=list(p.active)) for p in pts]
    opt.verify_points(pts)
    for p in singles:
        opt.verify(p)
    assert [p.verified for p in pts] == [p.verified for p in singles] == \
        [True, True, False, True, True]
    assert pts[2].status == singles[2].status == "failed"
    assert pts[2].active[-1] == singles[2].active[-1] == "re-analysis mismatch dCP=1.00e-05"
    # the last iterate of a failed solve (NaN) fails alone, without stopping the batch
    bad = [dataclasses.replace(p, active=list(p.active), verified=False)
           for p in feather.points[4:6]]
    bad[0].rpm = float("nan")
    opt.verify_points(bad)
    assert [p.verified for p in bad] == [False, True]
    assert bad[0].active[-1] == "re-analysis: a station has no windmill root"


# --------------------------------------------------------------------------- above rated


def test_power_is_rated_above_rated_and_below_it_under(feather, spec):
    up = above_rated(feather)
    P = feather.column("power")
    assert 10.0 <= feather.rated_wind <= 12.0  # IEA-15: 10.6 m/s published
    np.testing.assert_allclose(P[up], spec.rated_power, rtol=REL, atol=0)
    assert np.all(P[~up] < spec.rated_power * (1 - REL))
    assert np.all(np.diff(P[~up]) > 0)


def test_rotor_speed_within_its_limits(feather, spec, model):
    rpm = feather.column("rpm")
    assert np.all(rpm >= spec.rpm_min * (1 - BOUND_REL))
    assert np.all(rpm <= spec.rpm_max * (1 + BOUND_REL))
    v_max = spec.rpm_max * RPM * model.rotor.tip_radius  # tip speed on the blade tip radius
    assert np.all(feather.column("tip_speed") <= v_max * (1 + BOUND_REL))
    # the tie-break holds Ω at its limit above rated (to IPOPT's barrier: ~1e-5 relative)
    np.testing.assert_allclose(rpm[above_rated(feather)], spec.rpm_max, rtol=1e-4)
    # below rated the minimum speed binds at low wind (region 1.5)
    assert "min rotor speed" in feather.points[0].active


def test_tip_speed_limit_binds(tip_limited, feather, model, spec):
    assert TIP_LIMIT < spec.rpm_max * RPM * model.rotor_radius
    v_tip = tip_limited.column("tip_speed")
    assert np.all(v_tip <= TIP_LIMIT * (1 + BOUND_REL))
    binding = [p for p in tip_limited.points if "tip speed" in p.active]
    assert binding, "the tip-speed limit never binds"
    assert any(p.region == "2.5" for p in binding)
    # below rated the limit costs power; above rated Ω sits there by the tie-break alone,
    # which is no power (the tie-break's own share is taken off the multiplier)
    assert all(p.tip_speed_price > 0 for p in binding if p.region == "2.5")
    assert all(p.tip_speed_price == 0 for p in binding if p.region == "3")
    np.testing.assert_allclose(v_tip[above_rated(tip_limited)], TIP_LIMIT, rtol=1e-4)
    # a lower speed limit costs energy and does not change the rated power
    assert aep(tip_limited) < aep(feather)
    np.testing.assert_allclose(tip_limited.column("power")[above_rated(tip_limited)],
                               spec.rated_power, rtol=REL)


def test_feather_pitch_increases_with_wind_above_rated(feather, spec):
    up = above_rated(feather)
    pitch = feather.column("pitch_deg")
    assert np.all(np.diff(pitch[up]) > 0)
    assert pitch[up][0] > pitch[~up][-1]
    assert np.all(pitch >= spec.pitch_min_deg - PITCH_TOL_DEG)


def test_schedule_is_continuous(feather, model):
    """No jump between neighbouring wind speeds (ΔV = 1 m/s) beyond what a continuous
    schedule moves.

    Rotor speed: Ω is constant in regions 1.5 and 3 and Ω = λ* V / R in region 2, so a
    step of ΔV changes it by at most λ* ΔV / R (0.72 rpm here); allowed: 1.1 × that.
    A jump to the other rotor-speed limit (a low-wind local optimum) is 2.6 rpm.

    Pitch: 6° per step. Just above rated θ grows like √(V − V_rated) (∂C_P/∂θ ≈ 0 at
    fine pitch), so the step that contains rated is the largest: 4.4° here (0° at 10 m/s,
    rated at ≈10.4 m/s, 4.4° at 11 m/s); the others are ≤ 2.6° (region 3) and ≤ 1.4°
    (region 1.5). A jump to the stall branch is ≥ 12° (−8.3° vs +4.4° at 11 m/s).
    """
    dV = np.diff(feather.wind)
    tsr = feather.column("tsr")
    drpm = np.abs(np.diff(feather.column("rpm")))
    assert np.all(drpm <= 1.1 * tsr.max() * dV / model.rotor_radius / RPM)
    dpitch = np.abs(np.diff(feather.column("pitch_deg")))
    assert np.all(dpitch <= 6.0 * dV)


# --------------------------------------------------------------------------- below rated


@pytest.mark.parametrize("pitch_min", [None, -5.0], ids=["fine-pitch-0", "pitch-free"])
def test_below_rated_optimum_is_the_cp_surface_maximum(model, pitch_min):
    """At 8 m/s (region 2, Ω inside its limits) the schedule's (λ, θ) is the maximum of a
    0.05 × 0.1° C_P grid to within one grid step, and no grid point beats its C_P.

    With the windIO fine pitch (0°) the pitch bound is active; with −5° the optimum is
    interior (θ ≈ −0.2°)."""
    V = 8.0
    over = {} if pitch_min is None else {"pitch_min_deg": pitch_min}
    spec = make_spec(model, **over)
    # region 2 only: above rated a pitch-free spec is tested with its branch bound below
    sched = ScheduleOptimizer(model, spec).run(np.array([6.0, 7.0, 8.0, 9.0]))
    pt = sched.points[2]
    assert pt.status == "optimal" and pt.verified
    assert pt.region == "2", pt.active
    tsr = np.round(np.arange(8.6, 9.5 + 1e-9, 0.05), 10)
    p_lo = max(spec.pitch_min_deg, -1.0)
    pitch = np.round(np.arange(p_lo, 0.6 + 1e-9, 0.1), 10)
    surf = surface(model, tsr, pitch, V)
    assert surf.windmill.all()
    i, j = np.unravel_index(np.argmax(surf.cp), surf.cp.shape)
    # the grid brackets the optimum: the maximum is inside it (or on the pitch bound)
    assert 0 < i < tsr.size - 1
    assert j < pitch.size - 1 and (j > 0 or pitch[0] == spec.pitch_min_deg)
    assert abs(pt.tsr - tsr[i]) <= 0.05 + 1e-9
    assert abs(pt.pitch_deg - pitch[j]) <= 0.1 + 1e-9
    assert pt.cp >= surf.cp.max() * (1 - 1e-9)


def test_cut_in_point_is_not_beaten_by_a_feasible_grid_point(feather, model, spec):
    """The low-wind local optimum of the notes: at 3 m/s no (Ω, θ) of a 0.25 rpm × 0.1°
    grid that satisfies the bounds and a ≤ a_max gives more power than the schedule."""
    p = feather.points[0]
    best = -np.inf
    for rpm in np.arange(spec.rpm_min, spec.rpm_min + 0.5 + 1e-9, 0.25):
        warm = None
        for th in np.arange(max(spec.pitch_min_deg, 2.0), 7.0 + 1e-9, 0.1):
            r = model.solve(p.wind, rpm, th, warm_start=warm)
            warm = r.phi_points if r.windmill else None
            if r.windmill and r.stations.a.max() <= spec.a_max:
                best = max(best, r.power)
    assert np.isfinite(best)
    assert p.power >= best * (1 - 1e-9)


# ---------------------------------------------------------------------------- thrust cap


def test_absolute_thrust_cap_holds_and_costs_energy(capped, feather):
    T = capped.column("thrust")
    assert np.all(T <= CAP * (1 + REL))
    assert capped.thrust_cap == CAP
    active = np.array(["thrust cap" in p.active for p in capped.points])
    assert active.any()
    np.testing.assert_allclose(T[active], CAP, rtol=REL)
    price = capped.column("thrust_price")
    assert np.all(price[active] > 0) and np.all(price[~active] == 0)
    assert feather.column("thrust").max() > CAP
    for dist in (Rayleigh(10.0), iec_class("I")):
        assert aep(capped, dist) < aep(feather, dist)


def test_peak_shaving_caps_thrust_at_the_fraction_of_the_free_peak(peak_shaved, feather):
    free_peak = feather.column("thrust").max()
    np.testing.assert_allclose(peak_shaved.unconstrained.column("thrust").max(), free_peak,
                               rtol=1e-8)
    cap = peak_shaved.thrust_cap
    np.testing.assert_allclose(cap, 0.8 * free_peak, rtol=1e-12)
    assert np.all(peak_shaved.column("thrust") <= cap * (1 + REL))
    assert any("thrust cap" in p.active for p in peak_shaved.points)
    assert aep(peak_shaved, iec_class("I")) < aep(feather, iec_class("I"))


def test_aep_weights_are_those_of_rotoropt_aep():
    """The derived ∂AEP/∂P_i reproduce annual_energy (which is linear in P) exactly."""
    dist = Rayleigh(10.0)
    w = aep_weights(WINDS, dist)
    P = np.random.default_rng(1).uniform(0, 15e6, WINDS.size)
    np.testing.assert_allclose(w @ P, annual_energy(WINDS, P, dist), rtol=1e-13)
    for i in (0, 7, WINDS.size - 1):
        e = np.zeros(WINDS.size)
        e[i] = 1.0
        np.testing.assert_allclose(w[i], annual_energy(WINDS, e, dist), rtol=1e-13)


def test_thrust_cap_shadow_price_is_the_aep_slope(optimizer, capped):
    """Σ_i thrust_price_i ∂AEP/∂P_i equals the central difference of AEP against the cap.

    δ = 1 kN (6e-4 of the cap): the active set (9–11 m/s) does not change, the
    truncation error is O(δ²) and IPOPT's 1e-10 tolerance puts ~1e-3 W of noise on each
    power, i.e. < 1e-8 of the slope. Measured agreement: 1.2e-6. Tolerance 1e-4 — a wrong
    scaling of the multiplier or a missing point is off by O(1).
    """
    dist = Rayleigh(10.0)
    w = aep_weights(WINDS, dist)
    dAEP = float(w @ capped.column("thrust_price"))  # Wh per N
    assert dAEP > 0
    d = 1e3
    hi = optimizer.run(WINDS, thrust_cap=CAP + d)
    lo = optimizer.run(WINDS, thrust_cap=CAP - d)
    assert hi.ok and lo.ok
    fd = (aep(hi, dist) - aep(lo, dist)) / (2 * d)
    np.testing.assert_allclose(dAEP, fd, rtol=1e-4)


# ------------------------------------------------------------------------------- stall


def test_stall_branch_pitches_toward_stall(stall, feather):
    """On ``branch="stall"`` pitch does not rise above its value at rated: it goes down
    (toward stall) on entering region 3, stays below the below-rated pitch, and differs
    from the feather schedule by many degrees (with a thrust larger than feather's)."""
    up = above_rated(stall)
    pitch = stall.column("pitch_deg")
    below = pitch[~up][-1]
    assert pitch[up][0] < below
    assert np.all(pitch[up] <= below + PITCH_TOL_DEG)
    both = up & above_rated(feather)
    assert both.any()
    assert np.all(feather.column("pitch_deg")[both] - pitch[both] > 5.0)
    assert np.all(stall.column("thrust")[both] > feather.column("thrust")[both])


# ------------------------------------------------------- branch and activity reporting


def test_stall_branch_holds_rated_power_to_cut_out(stall):
    """On the stall side at Ω_max the rated-power pitch is −11.7° at 17 m/s, ≈ −11.6° at
    18 m/s and ≈ −10.3° at 25 m/s (direct analyses), so rated power is reachable there."""
    up = above_rated(stall)
    np.testing.assert_allclose(stall.column("power")[up], stall.spec.rated_power, rtol=REL)


def test_feather_branch_with_negative_pitch_limit(model):
    """With pitch allowed down to −5° the feather schedule must still pitch to feather:
    today 11 m/s ends 'infeasible' at θ = −5° and 12–16 m/s stay at θ ≈ −5° with Ω
    reduced to 5.45 rpm (the stall side), instead of θ rising from ≈ −0.2°."""
    sched = ScheduleOptimizer(model, make_spec(model, pitch_min_deg=-5.0)).run(
        np.arange(8.0, 16.0 + 1e-9, 1.0))
    assert sched.ok
    up = above_rated(sched)
    pitch = sched.column("pitch_deg")
    assert np.all(np.diff(pitch[up]) > 0)
    assert pitch[up][0] > pitch[~up][-1]


def test_rotor_speed_limit_reported_active_above_rated(feather, tip_limited):
    for sched, name in ((feather, "max rotor speed"), (tip_limited, "tip speed")):
        for p in (q for q in sched.points if q.wind >= sched.rated_wind):
            assert name in p.active, (p.wind, p.active)



def test_binding_induction_bound_is_reported(feather, model, spec):
    """At 3 m/s (Ω_min, λ = 21) a ≤ 0.5 binds: without it the power would be ~40 % higher
    (θ ≈ 3.8° instead of 4.6°, N = 30 in benchmarks/schedule.py); the point must say which
    constraint holds it."""
    p = feather.points[0]
    a = model.solve(p.wind, p.rpm, p.pitch_deg).stations.a
    assert a.max() >= spec.a_max - 1e-6  # the bound binds ...
    assert any("induction" in s or "a_max" in s for s in p.active), p.active  # ... and is named
