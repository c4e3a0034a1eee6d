"""RootValues: the float R(φ) and a of station_state, bit for bit, in fewer numpy calls.

The single-point largest-root proof evaluates the roots and the points above them with
:class:`rotoropt.analysis.floatstate.RootValues`; these tests hold it to the same floats as
:func:`rotoropt.bemt.station_state` for every model it covers, refuse the models it does not
cover, and refuse contexts other than the one it was built for (its constants are keyed by
the station record, polar and closure).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rotors import synthetic_rotor

import rotoropt as ro
from rotoropt.analysis.floatstate import RootValues
from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel
from rotoropt.bemt import Classical, Closure, NoLoss, Prandtl, WilsonWalker, Xu

COVERED = [Closure(), Closure(drag_in_induction=False), Closure(precone_closure="seed"),
           Closure(momentum=WilsonWalker(a_c=None))]


@pytest.fixture(scope="module")
def iea15():
    return ro.load_turbine("IEA-15-240-RWT")


@pytest.mark.parametrize("closure", COVERED, ids=["default", "no-drag", "seed-cone", "no-buhl"])
@pytest.mark.parametrize("n_sectors", [1, 4])
def test_root_values_are_station_state_bit_for_bit(iea15, closure, n_sectors):
    m = BEMTModel(iea15, AnalysisOptions(closure=closure, n_sectors=n_sectors))
    rv = m._root_values
    assert rv is not None
    rng = np.random.default_rng(7)
    for _ in range(12):
        ctx = m.numeric_context(rng.uniform(3, 25), rng.uniform(0.5, 12) * RPM,
                                np.radians(rng.uniform(-5, 30)))
        assert rv.matches(ctx)
        phi = np.concatenate([rng.uniform(-0.5, 3.5, ctx.size), rng.uniform(1e-8, 1.6, ctx.size)])
        phi[:6] = [np.nan, np.inf, -np.inf, 0.0, np.pi / 2, 1e-300]
        with np.errstate(all="ignore"):
            st = ctx.subset(np.tile(np.arange(ctx.size), 2)).state(phi)
            r, a = rv(phi, ctx.pitch, np.tile(ctx.vy / ctx.vx, 2))
        assert np.array_equal(r, st.residual, equal_nan=True)
        assert np.array_equal(a, st.a, equal_nan=True)
        # one pitch per value (a batch of points) as well
        pitch = np.full(phi.size, ctx.pitch)
        with np.errstate(all="ignore"):
            r2, _ = rv(phi, pitch, np.tile(ctx.vy / ctx.vx, 2))
        assert np.array_equal(r2, r, equal_nan=True)


@pytest.mark.parametrize("closure", [
    Closure(loss=Xu()), Closure(loss=NoLoss()), Closure(loss=Prandtl(hub=False)),
    Closure(momentum=Classical()), Closure(wake_rotation=False), Closure(cascade=True)])
def test_models_it_does_not_cover_keep_station_state(closure):
    m = BEMTModel(synthetic_rotor(n_stations=8), AnalysisOptions(closure=closure))
    assert m._root_values is None
    assert RootValues.build(m.numeric_context(8.0, 1.0, 0.0)) is None
    r = m.solve(8.0, 12.0, 0.0)  # the proof then evaluates station_state
    assert r.converged and r.windmill


def test_root_values_refuse_another_context(iea15):
    m = BEMTModel(iea15)
    rv = m._root_values
    ctx = m.numeric_context(10.0, 7.0 * RPM, 0.0)
    assert rv.matches(ctx)
    designed = dataclasses.replace(m.stations, chord=1.1 * m.stations.chord)
    assert not rv.matches(m.numeric_context(10.0, 7.0 * RPM, 0.0, st=designed))
    other = BEMTModel(iea15)
    assert not rv.matches(other.numeric_context(10.0, 7.0 * RPM, 0.0))
    assert not rv.matches(dataclasses.replace(ctx, closure=Closure(drag_in_induction=False)))


def test_root_values_at_the_roots_all_lightly_loaded(iea15):
    """At converged roots (every station lightly loaded) the heavy-loading root is skipped:
    still the same floats as station_state, and the proof accepts them."""
    m = BEMTModel(iea15)
    for rpm, light in ((3.0, True), (7.0, False)):  # 7 rpm: some stations heavily loaded
        r = m.solve(10.0, rpm, 0.0)
        assert r.windmill and not r.fallback
        phi = r.phi_points
        ctx = m.numeric_context(10.0, rpm * RPM, 0.0)
        x = np.concatenate([phi, phi + 1e-6])
        st = ctx.subset(np.tile(np.arange(ctx.size), 2)).state(x)
        assert bool(np.all(st.k <= 0.4 / 0.6)) is light
        got, a = m._root_values(x, ctx.pitch, np.tile(ctx.vy / ctx.vx, 2))
        assert np.array_equal(got, st.residual) and np.array_equal(a, st.a)



def test_repeated_inflow_geometry_is_kept_read_only_and_exact(iea15):
    """The model keeps the inflow geometry of the azimuths and stations repeated per number
    of points (it does not change between points): the inflow is wind_components' on fresh
    copies, bit for bit, and the kept arrays cannot be written to."""
    from rotoropt.bemt import wind_components

    m = BEMTModel(iea15, AnalysisOptions(n_sectors=4))
    for points in (1, 3, 1):
        V = np.full(points * m.stations.s.size, 9.0)
        vx, vy = m._vxvy(V, 0.8 * V, points)
        psi = np.tile(np.repeat(m.azimuths, m.n_interior), points)
        g = {k: np.tile(v, m.n_sectors * points) for k, v in m._geo.items()}
        ex, ey = wind_components(V, 0.8 * V, psi, **g, tilt=m.tilt, yaw=m.yaw,
                                 hub_height=m.hub_height, shear=m.shear)
        assert np.array_equal(vx, ex) and np.array_equal(vy, ey)
    assert set(m._tiles) == {1, 3}
    for name in ("zero", "normal", "tangential", "y_az", "sin_cone", "z_az"):
        with pytest.raises(ValueError):
            getattr(m._tiles[1], name)[0] = 1.0
