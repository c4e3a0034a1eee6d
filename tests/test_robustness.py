"""Robustness of the operating-point solve over the whole envelope a user can ask for.

The NREL 5-MW rotor (5° tilt: four azimuth sectors; a synthetic rotor with tilt and
precone when the shared data are absent) over TSR 0.5–25 × pitch −5…30°, parked at
90° (Ω = 0 and a slowly idling rotor) and storm winds. Every result must be free of
NaN, every station either on the windmill branch or flagged with its region, and the
regions must be those of the independent float bracketing solver. Any exception fails.
"""

from __future__ import annotations

import collections

import numpy as np
import pytest
from rotors import nrel5mw_rotor, synthetic_rotor

from rotoropt.analysis import reference
from rotoropt.analysis.operating import RPM, BEMTModel

TSRS = np.geomspace(0.5, 25.0, 12)
PITCHES = np.linspace(-5.0, 30.0, 8)
WIND = 10.0
#: (wind m/s, rotor speed rpm, pitch deg): parked, idling and storm points
EXTRA_POINTS = (
    (10.0, 0.0, 90.0), (50.0, 0.0, 90.0), (70.0, 0.0, 90.0),
    (10.0, 0.2, 90.0), (50.0, 0.5, 90.0), (40.0, 1.0, 85.0),
    (25.0, 12.1, 0.0), (25.0, 12.1, 23.5), (30.0, 12.1, 25.0), (40.0, 12.1, 30.0),
    (25.0, 6.0, 0.0), (3.0, 12.1, 0.0),
)
FLAGGED = {reference.BRAKE, reference.REVERSED, reference.NO_ROOT}
ORDER = (reference.NO_ROOT, reference.REVERSED, reference.BRAKE, reference.PARKED,
         reference.WINDMILL)


@pytest.fixture(scope="module")
def sweep_model():
    try:
        rotor = nrel5mw_rotor()
    except pytest.skip.Exception:
        rotor = synthetic_rotor(n_stations=17, precone_deg=2.5, tilt_deg=5.0)
    return BEMTModel(rotor)


def _worst(regions, n_sectors):
    """Per station, the worst region over the sectors (as the result reports it)."""
    reg = np.asarray(regions, dtype=object).reshape(n_sectors, -1)
    out = []
    for col in reg.T:
        out.append(next(r for r in ORDER if r in set(col)))
    return np.array(out, dtype=object)


def _check_point(model, V, rpm, pitch, r, counts):
    label = f"V={V}, rpm={rpm:.4g}, pitch={pitch}"
    # no NaN anywhere
    for name in ("power", "thrust", "torque", "cp", "ct", "cq", "root_flap_moment", "tsr"):
        assert np.isfinite(getattr(r, name)), f"{name} at {label}"
    assert np.all(np.isfinite(r.phi_points)), label
    for key, v in r.stations.arrays().items():
        if key != "region":
            assert np.all(np.isfinite(np.asarray(v, float))), f"{key} at {label}"
    interior = model.interior
    regions = r.stations.region[interior]
    assert np.all(r.stations.region[~interior] == reference.END)
    counts.update(str(g) for g in regions)
    omega = rpm * RPM
    if omega == 0.0:
        assert set(regions) == {reference.PARKED} and r.converged, label
        assert r.power == 0.0
        return
    # every station windmill or flagged, and flagged as the float solver finds it
    assert set(regions) <= FLAGGED | {reference.WINDMILL}, label
    ctx = model.numeric_context(V, omega, np.radians(pitch))
    ref = reference.solve_phi(ctx)
    np.testing.assert_array_equal(regions, _worst(ref.region, model.n_sectors), err_msg=label)
    has_root = bool(np.all(ref.region != reference.NO_ROOT))
    assert r.converged == has_root, label
    assert r.windmill == bool(np.all(ref.region == reference.WINDMILL)), label
    # windmill points are roots, the ones the bracketing picks
    wm = ref.region == reference.WINDMILL
    x = ctx.state(np.asarray(r.phi_points))
    assert np.all(np.abs(x.residual[wm]) < 1e-9), label
    np.testing.assert_allclose(np.asarray(r.phi_points)[wm], ref.phi[wm], atol=1e-8, err_msg=label)
    assert r.power == pytest.approx(omega * r.torque, rel=1e-13)


@pytest.mark.slow
def test_envelope_sweep_has_no_nan_and_flags_every_non_windmill_station(sweep_model):
    model = sweep_model
    counts: collections.Counter = collections.Counter()
    n_points = 0
    previous = None
    for i, tsr in enumerate(TSRS):
        # snake order, warm-started from the neighbour: must land on the same roots as cold
        pitches = PITCHES if i % 2 == 0 else PITCHES[::-1]
        for pitch in pitches:
            rpm = tsr * WIND / model.rotor_radius / RPM
            r = model.solve(WIND, rpm, float(pitch))
            _check_point(model, WIND, rpm, float(pitch), r, counts)
            if previous is not None:
                w = model.solve(WIND, rpm, float(pitch), warm_start=previous)
                wm = r.stations.region == reference.WINDMILL
                np.testing.assert_allclose(w.stations.phi[wm], r.stations.phi[wm], atol=1e-8)
                assert w.converged == r.converged
            previous = r.phi_points
            n_points += 1
    for V, rpm, pitch in EXTRA_POINTS:
        r = model.solve(V, rpm, pitch)
        _check_point(model, V, rpm, pitch, r, counts)
        n_points += 1
    flagged = sum(v for k, v in counts.items() if k in FLAGGED)
    print(f"\n{model.rotor.name}: {n_points} operating points, station counts {dict(counts)}, "
          f"{flagged} flagged stations")
    # what the sweep must reach for its checks to mean something: every station of the
    # three parked points (Ω = 0) parked, flagged stations (the propeller brake at high TSR
    # and negative pitch) so that the flag checks are not vacuous, and most stations windmill
    n_int = int(model.interior.sum())
    n_parked = sum(1 for _, rpm, _ in EXTRA_POINTS if rpm == 0.0)
    assert counts[reference.PARKED] == n_parked * n_int
    assert counts[reference.BRAKE] > 0
    assert sum(counts.values()) == n_points * n_int
    assert counts[reference.WINDMILL] > 0.8 * sum(counts.values())


def test_invalid_operating_points_are_refused_not_solved(sweep_model):
    from rotoropt.errors import InputError

    for args in ((0.0, 10.0, 0.0), (-3.0, 10.0, 0.0), (10.0, -1.0, 0.0), (float("nan"), 10.0, 0.0),
                 (10.0, float("inf"), 0.0), (10.0, 10.0, 270.0)):
        with pytest.raises(InputError):
            sweep_model.solve(*args)
