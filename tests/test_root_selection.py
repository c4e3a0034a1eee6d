"""The right root, always: every accepted φ is the largest-φ windmill root.

A stalled station can have several roots; rotoropt documents (and the bracketing
solver takes) the one at the largest φ. The Phase VI blade at 19 m/s has a station
with three roots within 2.3°, which the earlier acceptance scan stepped over.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import shared_path
from rotors import synthetic_rotor, thin_airfoil_polar

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel
from rotoropt.bemt import Closure, Prandtl, WilsonWalker
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Blade, Rotor

#: The closure of the regression case, spelled out so that a change of defaults keeps it.
CLOSURE = Closure(momentum=WilsonWalker(), loss=Prandtl(), drag_in_induction=False,
                  precone_closure="seed")
PHASE6 = dict(wind=19.0, rpm=71.9, pitch=4.815)


def _phase6_rotor() -> Rotor:
    from rotoropt.formats.aerodyn_polar import read_aerodyn_polar

    path = shared_path("phase6", "blade.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    s809 = read_aerodyn_polar(path.parent / "S809.dat", name="S809")
    alpha = np.arange(-180.0, 180.0 + 1e-9, 5.0)
    cyl = Airfoil("cylinder", (Polar(alpha, np.zeros_like(alpha), np.full_like(alpha, 0.3),
                                     source="cylinder, C_D 0.3"),), source="cylinder")
    names = ["cylinder" if r["section"] == "cylinder" else "S809" for r in rows]
    blade = Blade(span=[float(r["r_m"]) for r in rows], chord=[float(r["chord_m"]) for r in rows],
                  twist_deg=[float(r["twist_deg"]) for r in rows],
                  airfoils=tuple(((nm, 1.0),) for nm in names), source="phase6/blade.csv")
    return Rotor(n_blades=2, hub_radius=0.432, tip_radius=5.029, blade=blade,
                 airfoils={"cylinder": cyl, "S809": s809}, precone_deg=0.0, tilt_deg=0.0,
                 hub_height=12.0, name="Phase VI", source="phase6/blade.csv")


def _fine_roots(model, V, rpm, pitch_deg, station, n=20001):
    """Every sign change of the float residual of one station on a fine grid of (0, π/2]."""
    ctx = model.numeric_context(V, rpm * RPM, np.radians(pitch_deg))
    sub = ctx.subset(np.full(n, station))
    grid = np.linspace(1e-6, np.pi / 2, n)
    with np.errstate(all="ignore"):
        r = sub.state(grid).residual
    ok = np.isfinite(r[:-1]) & np.isfinite(r[1:])
    return grid[:-1][ok & (np.sign(r[:-1]) * np.sign(r[1:]) < 0)]


@pytest.fixture(scope="module")
def phase6_model():
    return BEMTModel(_phase6_rotor(), AnalysisOptions(closure=CLOSURE))


@pytest.mark.shared
def test_phase6_station_with_three_close_roots_gets_the_largest(phase6_model):
    m = phase6_model
    V, rpm, pitch = PHASE6["wind"], PHASE6["rpm"], PHASE6["pitch"]
    j = int(np.argmin(np.abs(m.stations.s - 5.0)))
    roots = _fine_roots(m, V, rpm, pitch, j)
    # the case is what it was filed as: three roots within a few degrees near 19–22°
    assert roots.size >= 3, np.degrees(roots)
    assert np.degrees(roots[-1] - roots[0]) < 4.0
    r = m.solve(V, rpm, pitch)
    assert r.converged and r.windmill
    assert r.phi_points[j] == pytest.approx(roots[-1], abs=1e-3)
    # every station agrees with full bracketing, and so do the totals
    ref = reference.solve_phi(m.numeric_context(V, rpm * RPM, np.radians(pitch)))
    np.testing.assert_allclose(r.phi_points, ref.phi, rtol=0, atol=1e-8)
    tot = [float(x) for x in m.totals_function(ref.phi, m.parameters(V, rpm * RPM, np.radians(pitch)))]
    assert r.torque == pytest.approx(tot[1], rel=1e-9)
    # the batch path gives the same torque
    b = m.solve_many([V], [rpm], [pitch])
    assert b.converged[0] and b.torque[0] == pytest.approx(r.torque, rel=1e-9)


@pytest.mark.shared
def test_the_check_rejects_the_smaller_roots(phase6_model):
    """Fed the smaller roots of that station, the acceptance check says no."""
    m = phase6_model
    V, rpm, pitch = PHASE6["wind"], PHASE6["rpm"], PHASE6["pitch"]
    ctx = m.numeric_context(V, rpm * RPM, np.radians(pitch))
    ref = reference.solve_phi(ctx)
    j = int(np.argmin(np.abs(m.stations.s - 5.0)))
    sub = ctx.subset(np.array([j]))
    assert reference.largest_root_check(sub, ref.phi[[j]], tol=1e-9)[0]
    for lo in _fine_roots(m, V, rpm, pitch, j)[:-1]:
        # polish the scan's bracket to a root of the float residual
        a = np.array([lo])
        b = a + np.pi / 2 / 20000
        fa = sub.state(a).residual
        fb = sub.state(b).residual
        root = reference._refine(reference.WINDMILL, a, b, fa, fb, sub)
        assert abs(sub.state(root).residual[0]) < 1e-9
        assert not reference.largest_root_check(sub, root, tol=1e-9)[0]


def _random_rotor(rng):
    stall = rng.uniform(8.0, 18.0)
    polar = thin_airfoil_polar(stall_deg=stall, width_deg=rng.uniform(1.0, 4.0),
                               cd0=rng.uniform(0.005, 0.02), step_deg=2.0,
                               name=f"thin{stall:.1f}")
    return synthetic_rotor(n_stations=int(rng.integers(8, 16)), hub_radius=rng.uniform(1.0, 4.0),
                           tip_radius=rng.uniform(30.0, 70.0), n_blades=int(rng.integers(2, 4)),
                           design_tsr=rng.uniform(5.0, 10.0),
                           design_alpha_deg=rng.uniform(3.0, 10.0), polar=polar,
                           precone_deg=rng.uniform(0.0, 4.0), name="random")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_random_rotors_and_points_agree_with_full_bracketing(seed):
    rng = np.random.default_rng(1000 + seed)
    model = BEMTModel(_random_rotor(rng), AnalysisOptions(closure=CLOSURE))
    n = 12
    V = rng.uniform(4.0, 25.0, n)
    tsr = rng.uniform(1.0, 14.0, n)
    pitch = rng.uniform(-5.0, 25.0, n)
    rpm = tsr * V / model.rotor_radius / RPM
    batch = model.solve_many(V, rpm, pitch)
    for i in range(n):
        r = model.solve(V[i], rpm[i], pitch[i])
        ref = reference.solve_phi(model.numeric_context(V[i], rpm[i] * RPM, np.radians(pitch[i])))
        wm = ref.region == reference.WINDMILL
        np.testing.assert_allclose(r.phi_points[wm], ref.phi[wm], rtol=0, atol=1e-8)
        assert r.windmill == bool(wm.all())
        if batch.converged[i] and batch.windmill[i]:
            assert wm.all()
            assert batch.power[i] == pytest.approx(r.power, rel=1e-9, abs=1e-6)
