"""Exact derivatives of power, thrust, torque, root flap moment and C_P against central
finite differences of the converged solve, in SI and at the edges (rpm, degrees)."""

from __future__ import annotations

import numpy as np
import pytest
from rotors import synthetic_rotor

import rotoropt as ro
from rotoropt.analysis.derivatives import OUTPUTS

V, RPM_, PITCH = 9.0, 14.0, 1.0
NAMES = [n for n, _ in OUTPUTS]


@pytest.fixture(scope="module", params=["axisymmetric", "tilted, precone, end stations"])
def model(request):
    if request.param == "axisymmetric":
        return ro.BEMTModel(synthetic_rotor(n_stations=12))
    # four azimuth sectors, precone, and stations at hub and tip that are not variables
    rotor = synthetic_rotor(n_stations=10, precone_deg=3.0, tilt_deg=5.0,
                            with_end_stations=True)
    return ro.BEMTModel(rotor)


def _values(model, **kw):
    args = dict(wind=V, rpm=RPM_, pitch_deg=PITCH)
    args.update({k: v for k, v in kw.items() if k in args})
    geo = {k: v for k, v in kw.items() if k not in args}
    d = ro.evaluate(model, args["wind"], args["rpm"], args["pitch_deg"], **geo)
    return np.array([getattr(d, n) for n in NAMES])


def _central(model, name, h, **base):
    x0 = {"wind": V, "rpm": RPM_, "pitch_deg": PITCH}[name]
    up = _values(model, **{name: x0 + h}, **base)
    dn = _values(model, **{name: x0 - h}, **base)
    return (up - dn) / (2 * h)


def test_values_are_those_of_the_solve(model):
    d = ro.evaluate(model, V, RPM_, PITCH)
    r = model.solve(V, RPM_, PITCH)
    for n in NAMES:
        assert getattr(d, n) == pytest.approx(getattr(r, n), rel=1e-10, abs=1e-9)
    assert d.span.size == int(model.interior.sum())


@pytest.mark.parametrize("name,h", [("wind", 1e-4), ("rpm", 1e-4), ("pitch_deg", 1e-4)])
def test_operating_point_derivatives_match_finite_differences(model, name, h):
    d = ro.evaluate(model, V, RPM_, PITCH)
    fd = _central(model, name, h)
    exact = np.array([d.d[n][name] for n in NAMES])
    scale = np.abs(np.array([getattr(d, n) for n in NAMES]))
    # central differences are O(h²) accurate; compare relative to each output's size
    np.testing.assert_allclose(exact, fd, rtol=1e-5, atol=1e-7 * scale.max())
    assert np.all(np.abs(exact) > 0)  # every output depends on V, Ω and θ


def test_chord_and_twist_derivatives_match_finite_differences(model):
    d = ro.evaluate(model, V, RPM_, PITCH)
    c0, t0 = d.chord.copy(), d.twist_deg.copy()
    n = c0.size
    for k in (0, n // 2, n - 1):
        for key, base, h in (("chord", c0, 1e-6 * c0[k]), ("twist_deg", t0, 1e-5)):
            up, dn = base.copy(), base.copy()
            up[k] += h
            dn[k] -= h
            geo = {"chord": c0, "twist_deg": t0}
            fd = (_values(model, **{**geo, key: up}) - _values(model, **{**geo, key: dn})) / (2 * h)
            exact = np.array([d.d[nm][key][k] for nm in NAMES])
            ref = np.abs(np.array([d.d[nm][key] for nm in NAMES])).max(axis=1)
            np.testing.assert_allclose(exact, fd, rtol=2e-5, atol=1e-6 * ref.max(),
                                       err_msg=f"d/d{key} at station {k}")


def test_edge_units_are_si_scaled(model):
    d = ro.evaluate(model, V, RPM_, PITCH)
    n = d.span.size
    J = d.jacobian_si
    assert d.d["power"]["rpm"] == pytest.approx(J[0, 1] * np.pi / 30)
    assert d.d["thrust"]["pitch_deg"] == pytest.approx(J[1, 2] * np.pi / 180)
    np.testing.assert_allclose(d.d["cp"]["twist_deg"], J[4, 3 + n:] * np.pi / 180)
    rec = d.to_dict()
    assert rec["dpower_W_drpm"] == pytest.approx(d.d["power"]["rpm"])
    assert len(rec["dCP_dtwist_deg"]) == n


def test_geometry_of_all_stations_is_accepted_and_ends_ignored():
    rotor = synthetic_rotor(n_stations=8, with_end_stations=True)
    m = ro.BEMTModel(rotor)
    b = rotor.blade
    d_full = ro.evaluate(m, V, RPM_, PITCH, chord=b.chord, twist_deg=b.twist_deg)
    d_int = ro.evaluate(m, V, RPM_, PITCH)
    assert d_full.power == pytest.approx(d_int.power, rel=1e-12)
    with pytest.raises(ro.InputError):
        ro.evaluate(m, V, RPM_, PITCH, chord=b.chord[:3])


def test_no_derivatives_off_the_windmill_state():
    # the seed's drag-free induction: far above the design TSR with fine pitch the inboard
    # stations have no windmill root (with drag in the induction, CCBlade's default,
    # the windmill branch keeps a root there)
    m = ro.BEMTModel(synthetic_rotor(n_stations=8), ro.Options(preset="seed"))
    assert not m.solve(3.0, 60.0, -10.0).windmill
    with pytest.raises(ro.SolverError):
        ro.evaluate(m, 3.0, 60.0, -10.0)
