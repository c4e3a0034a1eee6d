"""The CasADi operating-point solve against the float bracketing solver, its derivatives
against finite differences, and the consistency of what a solve returns."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rotors import nrel5mw_rotor, synthetic_rotor, thin_airfoil_polar

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.polars.table import Airfoil

TSR_GRID = (3.0, 4.5, 6.0, 7.5, 9.0, 11.0)
PITCH_GRID_DEG = (-2.0, 0.0, 3.0, 8.0)


@pytest.fixture(scope="module")
def nrel_model():
    return BEMTModel(nrel5mw_rotor())  # 5° tilt: four azimuth sectors


@pytest.fixture(scope="module")
def synthetic_model():
    return BEMTModel(synthetic_rotor(n_stations=18, precone_deg=3.0))


@pytest.fixture(params=["nrel5mw", "synthetic"])
def model(request):
    return request.getfixturevalue(f"{'nrel' if request.param == 'nrel5mw' else 'synthetic'}_model")


def _rpm(model, V, tsr):
    return tsr * V / model.rotor_radius / RPM


# --------------------------------------------------------------------------- CasADi vs float


def test_newton_and_bracketing_agree_at_every_windmill_station(model):
    V = 10.0
    n_points = n_windmill = 0
    for tsr in TSR_GRID:
        for pitch in PITCH_GRID_DEG:
            rpm = _rpm(model, V, tsr)
            r = model.solve(V, rpm, pitch)
            ctx = model.numeric_context(V, rpm * RPM, np.radians(pitch))
            ref = reference.solve_phi(ctx)
            wm = ref.region == reference.WINDMILL
            assert wm.sum() >= 0.8 * wm.size, (tsr, pitch)
            phi = np.asarray(r.phi_points)
            assert phi.shape == ref.phi.shape
            np.testing.assert_allclose(phi[wm], ref.phi[wm], rtol=0, atol=1e-8,
                                       err_msg=f"phi at TSR {tsr}, pitch {pitch}")
            x_n, x_r = ctx.state(phi), ctx.state(ref.phi)
            np.testing.assert_allclose(x_n.a[wm], x_r.a[wm], rtol=0, atol=1e-8)
            np.testing.assert_allclose(x_n.ap[wm], x_r.ap[wm], rtol=0, atol=1e-8)
            assert np.all(np.abs(x_n.residual[wm]) < 1e-9)
            if wm.all():
                assert r.windmill and r.converged
                # the reported (sector-mean) station values are those of the float solution
                n = model.n_interior
                a_mean = x_r.a.reshape(model.n_sectors, n).mean(axis=0)
                np.testing.assert_allclose(r.stations.a[model.interior], a_mean, atol=1e-8)
            n_points += 1
            n_windmill += int(wm.sum())
    assert n_points >= 20 and n_windmill > 0


def test_warm_start_gives_the_same_solution(nrel_model):
    m = nrel_model
    r0 = m.solve(9.0, 10.0, 1.0)
    r1 = m.solve(9.0, 10.5, 1.5, warm_start=r0.phi_points)
    r2 = m.solve(9.0, 10.5, 1.5)
    np.testing.assert_allclose(r1.phi_points, r2.phi_points, rtol=0, atol=1e-10)
    assert r1.power == pytest.approx(r2.power, rel=1e-10)


# --------------------------------------------------------------------------- derivatives


def _resolved_totals(model, p):
    """Totals at parameters p, φ re-solved by the float bracketing solver (independent of Newton)."""
    n = model.n_interior
    idx = np.flatnonzero(model.interior)
    col = np.searchsorted(idx, model.point_station)
    chord, twist = p[3:3 + n][col], p[3 + n:][col]
    st = model.stations
    st = dataclasses.replace(st, chord=chord, twist=twist, sigma=st.B * chord / (2 * np.pi * st.s))
    ctx = model.numeric_context(p[0], p[1], p[2], st=st)
    ref = reference.solve_phi(ctx)
    assert np.all(ref.region == reference.WINDMILL)
    return np.array([float(x) for x in model.totals_function(ref.phi, p)])


@pytest.mark.parametrize("V, tsr, pitch", [(8.0, 7.5, 0.0), (14.0, 4.0, 8.0)])
def test_sensitivities_through_the_solve_match_central_differences(model, V, tsr, pitch):
    rpm = _rpm(model, V, tsr)
    r = model.solve(V, rpm, pitch)
    assert r.windmill
    p = model.parameters(V, rpm * RPM, np.radians(pitch))
    tot, jac = (np.array(x) for x in model.sensitivity_function(r.phi_points, p))
    tot = tot.ravel()
    np.testing.assert_allclose(tot, [r.thrust, r.torque, r.power, r.root_flap_moment], rtol=1e-10)
    n = model.n_interior
    j = n // 2 + 2  # one mid-outboard station
    steps = {"wind": (0, 1e-4 * V), "rotor speed": (1, 1e-4 * p[1]), "pitch": (2, 1e-5),
             "chord": (3 + j, 1e-4 * p[3 + j]), "twist": (3 + n + j, 1e-5)}
    for name, (col, h) in steps.items():
        # central differences with one Richardson step: O(h⁴), the torque can curve strongly
        d = []
        for step in (h, 0.5 * h):
            e = np.zeros_like(p)
            e[col] = step
            d.append((_resolved_totals(model, p + e) - _resolved_totals(model, p - e)) / (2 * step))
        fd = (4.0 * d[1] - d[0]) / 3.0
        for row, what in ((0, "thrust"), (1, "torque"), (2, "power")):
            assert jac[row, col] == pytest.approx(fd[row], rel=1e-5), f"d{what}/d{name}"
            assert abs(jac[row, col]) > 0.0


def test_root_flap_sensitivity_to_root_twist_matches_rebuilt_rotor(nrel_model):
    m = nrel_model
    rotor = m.rotor
    assert m.interior[0]  # the first blade station is an interior one
    V, rpm = 8.0, _rpm(m, 8.0, 7.5)
    r = m.solve(V, rpm, 0.0)
    p = m.parameters(V, rpm * RPM, 0.0)
    _, jac = (np.array(x) for x in m.sensitivity_function(r.phi_points, p))
    h = 1e-4
    flap = []
    for sign in (1.0, -1.0):
        tw = rotor.blade.twist_deg.copy()
        tw[0] += sign * np.degrees(h)
        flap.append(BEMTModel(rotor.with_blade(twist_deg=tw)).solve(V, rpm, 0.0).root_flap_moment)
    fd = (flap[0] - flap[1]) / (2 * h)
    assert jac[3, 3 + m.n_interior] == pytest.approx(fd, rel=1e-5)


def test_root_flap_moment_sees_elastic_twist_as_twist():
    """Elastic twist β_e and pre-twist β₀ enter α and ξ = φ − α alike (A.55, A.81)."""
    rotor = synthetic_rotor(n_stations=14)
    n = rotor.blade.n_stations
    elastic = BEMTModel(rotor.with_blade(elastic_twist_deg=np.full(n, 2.0))).solve(8.0, 14.0, 0.0)
    pre = BEMTModel(rotor.with_blade(twist_deg=rotor.blade.twist_deg + 2.0)).solve(8.0, 14.0, 0.0)
    assert elastic.power == pytest.approx(pre.power, rel=1e-12)
    assert elastic.root_flap_moment == pytest.approx(pre.root_flap_moment, rel=1e-12)


# --------------------------------------------------------------------------- the result record


def _assert_no_nan(r):
    for f in dataclasses.fields(r):
        v = getattr(r, f.name)
        if isinstance(v, (float, int, np.floating)):
            assert np.isfinite(v), f.name
    assert np.all(np.isfinite(r.phi_points))
    for key, v in r.stations.arrays().items():
        if key != "region":
            assert np.all(np.isfinite(np.asarray(v, float))), key


@pytest.mark.parametrize("V, tsr, pitch", [(6.0, 8.0, 0.0), (11.0, 7.0, 0.0), (18.0, 4.0, 12.0)])
def test_result_is_finite_and_self_consistent(model, V, tsr, pitch):
    rotor = model.rotor
    rpm = _rpm(model, V, tsr)
    r = model.solve(V, rpm, pitch)
    _assert_no_nan(r)
    assert r.converged and r.windmill
    assert r.thrust > 0 and r.torque > 0 and r.power > 0
    omega = rpm * RPM
    assert r.power == pytest.approx(omega * r.torque, rel=1e-14)
    R_rot = rotor.tip_radius * np.cos(np.radians(rotor.precone_deg))
    assert model.rotor_radius == pytest.approx(R_rot, rel=1e-14)
    q = 0.5 * rotor.environment.rho * V**2
    A = np.pi * R_rot**2
    assert r.cp == pytest.approx(r.power / (q * V * A), rel=1e-13)
    assert r.ct == pytest.approx(r.thrust / (q * A), rel=1e-13)
    assert r.cq == pytest.approx(r.torque / (q * A * R_rot), rel=1e-13)
    assert r.tsr == pytest.approx(tsr, rel=1e-12)
    assert (r.wind, r.rotor_speed_rpm, r.pitch_deg) == pytest.approx((V, rpm, pitch), rel=1e-14)
    assert 0.0 < r.cp < 16.0 / 27.0
    st = r.stations
    assert set(st.region) <= {"windmill", "end"}
    assert r.failed_stations() == []
    np.testing.assert_array_equal(st.r, rotor.blade.span)
    F = st.F[model.interior]
    assert np.all((F > 0) & (F <= 1))
    assert r.to_dict()["converged"] is True


def test_thrust_and_torque_are_the_integrals_of_the_distributed_loads(synthetic_model):
    """T = B ∫ N' cos δ ds, Q = B ∫ T' r ds over [R_hub, stations, R] with zero ends (A.77)."""
    m = synthetic_model
    rotor = m.rotor
    r = m.solve(8.0, 14.0, 0.0)
    st = r.stations
    nodes = np.concatenate([[rotor.hub_radius], st.r, [rotor.tip_radius]])
    Np = np.concatenate([[0.0], st.Np, [0.0]])
    Tp = np.concatenate([[0.0], st.Tp, [0.0]])
    d = np.cos(rotor.precone)
    T = rotor.n_blades * np.trapezoid(Np * d, nodes)
    Q = rotor.n_blades * np.trapezoid(Tp * nodes * d, nodes)
    assert r.thrust == pytest.approx(T, rel=1e-12)
    assert r.torque == pytest.approx(Q, rel=1e-12)


# --------------------------------------------------------------------------- end nodes


def test_end_stations_at_hub_and_tip_change_nothing():
    """A blade with stations exactly at R_hub and R (as AeroDyn files have) solves to the
    same totals: the integration nodes are [R_hub, interior stations, R] either way, with
    zero load at the ends."""
    inner = synthetic_rotor(n_stations=16, precone_deg=2.5)
    ended = synthetic_rotor(n_stations=16, precone_deg=2.5, with_end_stations=True)
    assert ended.blade.span[0] == ended.hub_radius and ended.blade.span[-1] == ended.tip_radius
    m_in, m_end = BEMTModel(inner), BEMTModel(ended)
    np.testing.assert_array_equal(m_in.full_span, m_end.full_span)
    for V, rpm, pitch in ((8.0, 14.0, 0.0), (12.0, 16.0, 6.0), (4.0, 9.0, -1.0)):
        a, b = m_in.solve(V, rpm, pitch), m_end.solve(V, rpm, pitch)
        _assert_no_nan(b)
        assert b.converged
        reg = b.stations.region
        assert reg[0] == "end" and reg[-1] == "end"
        assert set(reg[1:-1]) == {"windmill"}
        for key in ("Np", "Tp", "a", "ap", "local_ct"):
            end = getattr(b.stations, key)
            assert end[0] == 0.0 and end[-1] == 0.0, key
        for name in ("thrust", "torque", "power", "root_flap_moment", "cp", "ct"):
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-12), name
        for key in ("a", "ap", "phi", "alpha", "Np", "Tp", "F", "W", "flap_moment"):
            np.testing.assert_allclose(getattr(b.stations, key)[1:-1], getattr(a.stations, key),
                                       rtol=1e-12,
                                       atol=1e-12, err_msg=key)
    # different chord and twist at the end stations: still no load there, same T, Q, P
    blade = ended.blade
    chord = blade.chord.copy()
    twist = blade.twist_deg.copy()
    chord[[0, -1]] *= [1.3, 0.2]
    twist[[0, -1]] += [5.0, -3.0]
    other = BEMTModel(ended.with_blade(chord=chord, twist_deg=twist)).solve(8.0, 14.0, 0.0)
    ref = m_in.solve(8.0, 14.0, 0.0)
    for name in ("thrust", "torque", "power"):
        assert getattr(other, name) == pytest.approx(getattr(ref, name), rel=1e-12), name


# --------------------------------------------------------------------------- inputs


def test_single_polar_without_reynolds_number_builds_a_model():
    """One table per airfoil needs no Reynolds number: without one the model gives the
    numbers of the same table at Re = 1e6 exactly, and its roots are the float bracketing
    solver's (|Δφ| < 1e-10 rad at every station)."""
    polar = thin_airfoil_polar(re=None)
    base = synthetic_rotor(n_stations=8)
    rotor = base.replace(airfoils={"thin": Airfoil("thin", (polar,))})
    model = BEMTModel(rotor)
    r = model.solve(8.0, 14.0, 0.0)
    assert r.converged and r.windmill
    with_re = BEMTModel(base.replace(airfoils={"thin": Airfoil("thin", (thin_airfoil_polar(),))}))
    q = with_re.solve(8.0, 14.0, 0.0)
    assert (r.power, r.thrust, r.torque) == (q.power, q.thrust, q.torque)
    ref = reference.solve_phi(model.numeric_context(8.0, 14.0 * RPM, 0.0))
    assert np.all(ref.region == reference.WINDMILL)
    np.testing.assert_allclose(r.phi_points, ref.phi, rtol=0, atol=1e-10)
