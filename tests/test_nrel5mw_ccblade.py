"""Cross-code check: the NREL 5-MW rotor at CCBlade's example settings against the reference
power, thrust and torque of CCBlade's own test (``../shared/data/nrel5mw``).

Settings, from WISDEM/CCBlade ``docs/examples/example.py``: the 17 stations of
``blade.csv`` (r, chord, twist and the airfoil index list af_idx of the example), the eight
AeroDyn v13 polars of ``5MW_AFFiles`` (read by rotoropt's reader), B = 3, R_hub = 1.5 m,
R_tip = 63 m, precone 2.5°, tilt 5.0°, yaw 0, nSector = 8, ρ = 1.225 kg/m³,
μ = 1.81206e-5 kg/(m s), shearExp = 0.2, hubHt = 90 m; CCBlade's defaults tiploss, hubloss,
wakerotation and usecd = True are rotoropt's ``ccblade`` preset (Prandtl tip and hub loss,
drag in both induction equations, CCBlade's precone closure).

Reference: ``operating_schedule.csv`` = the U, Ω, θ and P, T, Q arrays hard-coded in
CCBlade's ``test/test_ccblade.py::test_thrust_torque`` (an independent simulation). As that
test does, the thrust reference has the rotor-weight component 110 t · 9.81 m/s² · sin 5° =
94.05 kN removed. Tolerances:

* for U < 15 m/s, CCBlade's own acceptance in that test: |ΔP| ≤ 200 kW, |ΔT| ≤ 150 kN,
  |ΔQ| ≤ 150 kNm (measured max 176 kW at 14 m/s, 22.5 kN, 139 kNm; CCBlade itself
  157 kW / 23 kN / 124 kNm with 4 sectors, benchmarks/README.md);
* tighter, in region 2 (5–11 m/s, Ω below rated, pitch 0): P and Q within 4 %, T within
  5 % of the reference (measured −3.4 % … −1.9 % in P and −4.1 % … −2.4 % in T; the
  remaining gap is the polar fit, which the benchmark isolates);
* above 15 m/s CCBlade's test asserts nothing (the reference pitches do not reproduce rated
  power in either BEM code): only convergence, the windmill branch and P = Q Ω.

With wisdem installed, the same case also runs in CCBlade itself (``wisdem.ccblade``) on the
tables rotoropt read, and rotoropt runs on CCBlade's fitted splines: then the two codes
must agree to 1e-6 (measured 2.1e-8 in P and Q, 1e-9 in T).
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import shared_path
from rotors import nrel5mw_rotor

import rotoropt as ro

pytestmark = pytest.mark.shared

#: CCBlade docs/examples/example.py
EXAMPLE = dict(rho=1.225, mu=1.81206e-5, shear=0.2, n_sector=8, precone=2.5, tilt=5.0,
               hub_height=90.0, B=3, Rhub=1.5, Rtip=63.0)
#: the rotor weight component CCBlade's test removes from its thrust reference (kN)
WEIGHT_THRUST_KN = 110.0 * 9.81 * np.sin(np.radians(5.0))
#: CCBlade's test_thrust_torque tolerances for U < 15 m/s (kW, kN, kNm)
CCBLADE_TOL = dict(P=200.0, T=150.0, Q=150.0)
REGION2 = (5.0, 11.0)


@pytest.fixture(scope="module")
def schedule():
    with open(shared_path("nrel5mw", "operating_schedule.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    assert col["U_mps"].size == 23
    return col


@pytest.fixture(scope="module")
def result(schedule):
    rotor = nrel5mw_rotor(tilt_deg=EXAMPLE["tilt"])
    rotor = rotor.replace(environment=ro.Environment(rho=EXAMPLE["rho"], mu=EXAMPLE["mu"],
                                                     shear_exponent=EXAMPLE["shear"]))
    assert (rotor.n_blades, rotor.hub_radius, rotor.tip_radius) == (3, 1.5, 63.0)
    assert (rotor.precone_deg, rotor.hub_height, rotor.blade.n_stations) == (2.5, 90.0, 17)
    model = ro.BEMTModel(rotor, ro.options(preset="ccblade", n_sectors=EXAMPLE["n_sector"]))
    assert model.n_sectors == 8 and model.shear == 0.2
    assert model.tilt == pytest.approx(np.radians(5.0))
    out = model.solve_many(schedule["U_mps"], schedule["rotor_speed_rpm"], schedule["pitch_deg"])
    return model, out


def test_every_schedule_point_converges_on_the_windmill_branch(result, schedule):
    model, out = result
    assert out.converged.all() and out.windmill.all()
    omega = schedule["rotor_speed_rpm"] * np.pi / 30.0
    np.testing.assert_allclose(out.power, out.torque * omega, rtol=1e-12)
    # spot check of the batch against a single full solve at the example's 10 m/s point
    i = int(np.flatnonzero(schedule["U_mps"] == 10.0)[0])
    one = model.solve(10.0, schedule["rotor_speed_rpm"][i], schedule["pitch_deg"][i])
    assert one.power == pytest.approx(out.power[i], rel=1e-9)
    assert one.thrust == pytest.approx(out.thrust[i], rel=1e-9)


def test_within_ccblades_own_tolerances_below_15_m_s(result, schedule):
    _, out = result
    low = schedule["U_mps"] < 15.0
    dP = out.power[low] / 1e3 - schedule["ref_P_kW"][low]
    dT = out.thrust[low] / 1e3 - (schedule["ref_T_kN"][low] - WEIGHT_THRUST_KN)
    dQ = out.torque[low] / 1e3 - schedule["ref_Q_kNm"][low]
    assert np.max(np.abs(dP)) <= CCBLADE_TOL["P"], dP
    assert np.max(np.abs(dT)) <= CCBLADE_TOL["T"], dT
    assert np.max(np.abs(dQ)) <= CCBLADE_TOL["Q"], dQ


def test_region_2_within_a_few_percent(result, schedule):
    _, out = result
    U = schedule["U_mps"]
    r2 = (U >= REGION2[0]) & (U <= REGION2[1])
    assert r2.sum() == 7 and np.all(schedule["pitch_deg"][r2] == 0.0)
    rel_P = out.power[r2] / (1e3 * schedule["ref_P_kW"][r2]) - 1
    rel_Q = out.torque[r2] / (1e3 * schedule["ref_Q_kNm"][r2]) - 1
    rel_T = out.thrust[r2] / (1e3 * (schedule["ref_T_kN"][r2] - WEIGHT_THRUST_KN)) - 1
    assert np.max(np.abs(rel_P)) < 0.04, rel_P
    assert np.max(np.abs(rel_Q)) < 0.04, rel_Q
    assert np.max(np.abs(rel_T)) < 0.05, rel_T


# ------------------------------------------------------------- CCBlade itself (wisdem)
# Skipped without wisdem (``pip install wisdem``; not in the test extra). Importing the wisdem
# package loads its whole OpenMDAO glue code, 20-40 s once per session; the comparisons
# themselves take about a second.


def _ccblade(rotor, airfoils: dict):
    """wisdem.ccblade's CCBlade on the same 17 stations, settings and tables (skip without it)."""
    ccb = pytest.importorskip("wisdem.ccblade.ccblade")
    b = rotor.blade
    af = {}
    for nm, a in airfoils.items():
        p = a.polars[0]
        cm = p.cm if p.cm is not None else np.zeros_like(p.cl)
        af[nm] = ccb.CCAirfoil(np.asarray(p.alpha_deg), [p.re or 1e6], np.asarray(p.cl),
                               np.asarray(p.cd), np.asarray(cm))
    per_station = [st[0][0] for st in b.airfoils]  # one airfoil (weight 1) per station
    return ccb.CCBlade(b.span, b.chord, b.twist_deg, [af[nm] for nm in per_station],
                       EXAMPLE["Rhub"], EXAMPLE["Rtip"], EXAMPLE["B"], EXAMPLE["rho"], EXAMPLE["mu"],
                       EXAMPLE["precone"], EXAMPLE["tilt"], 0.0, shearExp=EXAMPLE["shear"],
                       hubHt=EXAMPLE["hub_height"], nSector=EXAMPLE["n_sector"], tiploss=True,
                       hubloss=True, wakerotation=True, usecd=True), af


def _example_model(rotor):
    rotor = rotor.replace(environment=ro.Environment(rho=EXAMPLE["rho"], mu=EXAMPLE["mu"],
                                                     shear_exponent=EXAMPLE["shear"]))
    return ro.BEMTModel(rotor, ro.options(preset="ccblade", n_sectors=EXAMPLE["n_sector"]))


@pytest.fixture(scope="module")
def ccblade_case(schedule):
    rotor = nrel5mw_rotor(tilt_deg=EXAMPLE["tilt"])
    cc, af = _ccblade(rotor, rotor.airfoils)
    out, _ = cc.evaluate(schedule["U_mps"], schedule["rotor_speed_rpm"], schedule["pitch_deg"])
    return rotor, af, {k: np.asarray(out[k], float) for k in ("P", "T", "Q")}


def test_ccblade_on_the_same_tables_agrees_but_for_its_polar_smoothing(ccblade_case, result):
    """CCBlade fed the tables rotoropt read (its airfoilprep reader is not used): thrust
    within 0.5 % and power within 50 kW at every schedule point (measured 0.29 % and 40.8 kW;
    the cause is CCBlade's smoothing splines against rotoropt's interpolating one, see
    benchmarks/README.md; torque differs up to 9.9 % at 3 m/s, where it is 59 kNm)."""
    _, _, cc = ccblade_case
    _, out = result
    np.testing.assert_allclose(out.thrust, cc["T"], rtol=0.005)
    assert np.max(np.abs(out.power - cc["P"])) < 50e3
    np.testing.assert_allclose(out.torque, cc["Q"], rtol=0.12, atol=40e3)


def test_ccblade_polars_in_rotoropt_give_ccblades_numbers(ccblade_case, schedule):
    """CCBlade's fitted splines sampled every 0.25° and given to rotoropt as tables (which its
    interpolating spline reproduces): the equations, kinematics, shear, sectors, integration
    and root choice are then the only thing compared, and P, T, Q agree to 1e-6 relative
    (measured 2.1e-8 in P and Q, 9.5e-10 in T, as benchmarks/README.md found)."""
    rotor, af, cc = ccblade_case
    alpha = np.arange(-180.0, 180.0 + 1e-9, 0.25)
    a = np.radians(alpha)
    tables = {}
    for nm, f in af.items():
        cl, cd = f.cl_spline.ev(a, 1e6), f.cd_spline.ev(a, 1e6)
        tables[nm] = ro.Airfoil(nm, (ro.Polar(alpha, cl, np.maximum(cd, 1e-4), re=1e6,
                                              source=f"CCBlade spline of {nm}"),))
    model = _example_model(rotor.replace(airfoils=tables))
    out = model.solve_many(schedule["U_mps"], schedule["rotor_speed_rpm"], schedule["pitch_deg"])
    assert out.converged.all() and out.windmill.all()
    np.testing.assert_allclose(out.power, cc["P"], rtol=1e-6)
    np.testing.assert_allclose(out.thrust, cc["T"], rtol=1e-6)
    np.testing.assert_allclose(out.torque, cc["Q"], rtol=1e-6)
