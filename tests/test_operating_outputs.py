"""The single-point solve's one fused CasADi call of the station quantities gives what
the public ``outputs_function`` and ``check_function`` give, on flat and tilted rotors,
at ordinary, high-induction, stalled, parked and bracketed points."""

from __future__ import annotations

import numpy as np
import pytest
from rotors import nrel5mw_rotor, synthetic_rotor

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.analysis.options import AnalysisOptions

# (tsr, pitch deg, bracket): low/high induction, deep stall, feathered, the brake side
POINTS = [(3.0, 0.0, False), (5.0, -2.0, False), (7.0, 0.0, False), (9.0, 0.0, False),
          (11.0, -3.0, False), (13.0, -5.0, False), (16.0, -8.0, True), (2.0, 10.0, False),
          (1.0, 25.0, False), (6.0, 4.0, True), (8.0, 1.0, True), (20.0, -10.0, True)]


@pytest.fixture(scope="module", params=["flat", "tilted"])
def model(request):
    if request.param == "flat":
        return BEMTModel(synthetic_rotor(n_stations=18, precone_deg=0.0),
                         AnalysisOptions(tilt=False, shear=False))
    return BEMTModel(nrel5mw_rotor(), AnalysisOptions(n_sectors=4))


def _sector_mean(model, x):
    return np.asarray(x, float).reshape(model.n_sectors, model.n_interior).mean(axis=0)


def test_solve_reports_what_outputs_function_gives(model):
    V = 9.0
    regions = set()
    for tsr, pitch_deg, bracket in POINTS:
        rpm = tsr * V / model.rotor_radius / RPM
        r = model.solve(V, rpm, pitch_deg, bracket=bracket)
        p = model.parameters(V, rpm * RPM, np.radians(pitch_deg))
        out = {k: np.array(v).ravel()
               for k, v in model.outputs_function.call({"phi": r.phi_points, "p": p}).items()}
        inner = model.interior
        st = r.stations
        reg = st.region[inner]
        regions |= set(reg)
        wm = reg == reference.WINDMILL
        assert wm.any()
        for name in ("ap", "F", "alpha", "cl", "cd"):
            np.testing.assert_allclose(getattr(st, name)[inner], _sector_mean(model, out[name]),
                                       rtol=1e-13, atol=1e-15, err_msg=name)
        for name in ("a", "W"):  # the brake stations report CCBlade's a and their own W
            np.testing.assert_allclose(getattr(st, name)[inner][wm],
                                       _sector_mean(model, out[name])[wm], rtol=1e-13,
                                       atol=1e-15, err_msg=name)
        # the end nodes: the polars at the geometric angle of attack
        ends = ~inner
        cl, cd = model.polars.evaluate(st.alpha)
        np.testing.assert_allclose(st.cl[ends], cl[ends], rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(st.cd[ends], cd[ends], rtol=1e-14, atol=1e-15)
        # the check the solve used agrees with the public check function
        if r.windmill and not r.fallback:
            chk = model.check_function.call({"phi": r.phi_points, "p": p})
            np.testing.assert_array_equal(np.array(chk["residual"]).ravel(), out["residual"])
            assert np.all(np.abs(out["residual"]) < model.options.residual_tol)
    assert reference.WINDMILL in regions


def test_parked_point_outputs(model):
    r = model.solve(12.0, 0.0, 0.0)
    assert r.parked and r.converged
    inner = model.interior
    np.testing.assert_array_equal(r.stations.a[inner], 0.0)
    np.testing.assert_array_equal(r.stations.F[inner], 1.0)
