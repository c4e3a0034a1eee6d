"""Power-law wind shear in the operating-point solve, against a hand-computed sector average.

With shear V(z) = V_hub (z / H)^α and no tilt, precone or yaw, each blade station in
each azimuth sector is an independent annulus that sees the uniform wind
V_ik = V_hub ((H + s_i cos ψ_k) / H)^α (ψ from the blade pointing up) and Ω s_i in
plane. Its loads are therefore those of the *unsheared* model at wind V_ik and the same
rotor speed (a single polar table per airfoil: nothing depends on the Reynolds number).
The sheared model's thrust and torque must be the average over its four sectors of the
trapezoid integrals of those loads over [R_hub, stations, R] with zero ends
(CCBlade's and rotoropt's integration). Shear 0 must give the no-shear model exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from rotors import synthetic_rotor

import rotoropt as ro

SHEAR = 0.2
V_HUB, RPM_, PITCH = 9.0, 16.0, 1.0


@pytest.fixture(scope="module")
def rotor():
    # 40 m rotor, hub height 60 m: the tip dips to 20 m and rises to 100 m
    base = synthetic_rotor(n_stations=8)
    return base.replace(environment=ro.Environment(rho=1.225, shear_exponent=SHEAR))


def _hand_sector_average(rotor, n_sectors: int):
    """(T, Q, φ per sector and station) from single-wind solves of the unsheared model."""
    flat = ro.BEMTModel(rotor, ro.AnalysisOptions(shear=False))
    assert flat.n_sectors == 1
    s = rotor.blade.span
    H = rotor.hub_height
    nodes = np.concatenate([[rotor.hub_radius], s, [rotor.tip_radius]])
    T = Q = 0.0
    phi = np.zeros((n_sectors, s.size))
    for k in range(n_sectors):
        psi = 2.0 * np.pi * k / n_sectors
        v_local = V_HUB * ((H + s * np.cos(psi)) / H) ** SHEAR
        Np, Tp = np.zeros(s.size), np.zeros(s.size)
        for i, v in enumerate(v_local):
            r = flat.solve(float(v), RPM_, PITCH)
            assert r.converged and r.windmill
            st = r.to_dict()["stations"]
            Np[i], Tp[i] = st["Np_N_m"][i], st["Tp_N_m"][i]
            phi[k, i] = np.radians(st["phi_deg"][i])
        n_full = np.concatenate([[0.0], Np, [0.0]])
        t_full = np.concatenate([[0.0], Tp, [0.0]])
        T += rotor.n_blades * np.trapezoid(n_full, nodes) / n_sectors
        Q += rotor.n_blades * np.trapezoid(t_full * nodes, nodes) / n_sectors
    return T, Q, phi


def test_sheared_rotor_is_the_hand_computed_sector_average(rotor):
    model = ro.BEMTModel(rotor)
    assert model.n_sectors == 4 and model.shear == SHEAR  # CCBlade's default with shear
    r = model.solve(V_HUB, RPM_, PITCH)
    assert r.converged and r.windmill
    T, Q, phi = _hand_sector_average(rotor, 4)
    assert r.thrust == pytest.approx(T, rel=1e-10)
    assert r.torque == pytest.approx(Q, rel=1e-10)
    assert r.power == pytest.approx(Q * RPM_ * np.pi / 30.0, rel=1e-10)
    # sector by sector (phi_points: sector-major, sector k at ψ = 2πk/4 from the blade up):
    # the blade pointing up (ψ = 0) sees the fastest wind, the one pointing down the slowest;
    # the totals alone could not tell the height's sign, the inflow angles can
    np.testing.assert_allclose(np.reshape(r.phi_points, phi.shape), phi, rtol=0, atol=1e-10)
    assert np.all(phi[0] > phi[1]) and np.all(phi[1] > phi[2])
    # the shear matters at this size: the check above is not one of equal numbers
    flat = ro.BEMTModel(rotor, ro.AnalysisOptions(shear=False)).solve(V_HUB, RPM_, PITCH)
    assert abs(r.power / flat.power - 1.0) > 1e-3


def test_eight_sectors_are_the_eight_sector_average(rotor):
    model = ro.BEMTModel(rotor, ro.AnalysisOptions(n_sectors=8))
    r = model.solve(V_HUB, RPM_, PITCH)
    T, Q, _ = _hand_sector_average(rotor, 8)
    assert r.thrust == pytest.approx(T, rel=1e-10)
    assert r.torque == pytest.approx(Q, rel=1e-10)


def test_shear_zero_is_the_no_shear_model_exactly(rotor):
    calm = rotor.replace(environment=ro.Environment(rho=1.225, shear_exponent=0.0))
    a = ro.BEMTModel(calm).solve(V_HUB, RPM_, PITCH)
    b = ro.BEMTModel(rotor, ro.AnalysisOptions(shear=False)).solve(V_HUB, RPM_, PITCH)
    c = ro.BEMTModel(rotor, ro.AnalysisOptions(shear_exponent=0.0)).solve(V_HUB, RPM_, PITCH)
    for x in (b, c):
        assert (x.power, x.thrust, x.torque, x.root_flap_moment) == \
            (a.power, a.thrust, a.torque, a.root_flap_moment)
        np.testing.assert_array_equal(x.phi_points, a.phi_points)
    # shear 0 averaged over four identical sectors: the same numbers to rounding
    d = ro.BEMTModel(calm, ro.AnalysisOptions(n_sectors=4)).solve(V_HUB, RPM_, PITCH)
    for name in ("power", "thrust", "torque", "root_flap_moment"):
        assert getattr(d, name) == pytest.approx(getattr(a, name), rel=1e-13), name
