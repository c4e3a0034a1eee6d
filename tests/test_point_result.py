"""The station record of a single-point result, made on first access.

:meth:`BEMTModel.solve` leaves the full-span station arrays to be made when first read
where none of them can be non-finite (so ``converged`` is decided without them); these
tests hold the deferred record to the record made at once, bit for bit, through every way
a record is used (attributes, fields, replace, copies, pickles), and check the bound that
lets the end nodes' polar be left for later.
"""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

import rotoropt as ro
from rotoropt.analysis.floatpolar import PiecewiseCubic
from rotoropt.analysis.operating import BEMTModel
from rotoropt.analysis.results import OperatingPointResult, StationResults

POINTS = ((10.0, 7.0, 0.0), (4.0, 5.0, 0.0), (20.0, 7.0, 15.0), (25.0, 3.0, -3.0))


@pytest.fixture(scope="module")
def iea15():
    return ro.load_turbine("IEA-15-240-RWT")


def _arrays(s: StationResults) -> dict:
    return {f.name: np.asarray(getattr(s, f.name)) for f in dataclasses.fields(s)}


def _same_results(a, b) -> None:
    # every field bit for bit, the station record included
    for f in dataclasses.fields(a):
        if f.name not in ("stations", "solve_time"):
            x, y = np.asarray(getattr(a, f.name)), np.asarray(getattr(b, f.name))
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), f.name
    x, y = _arrays(a.stations), _arrays(b.stations)
    assert x.keys() == y.keys()
    for k in x:
        if x[k].dtype == object:
            assert list(x[k]) == list(y[k]), k
        else:
            assert x[k].dtype == y[k].dtype and x[k].tobytes() == y[k].tobytes(), k


@pytest.mark.parametrize("sectors", [1, 4])
def test_deferred_station_record_is_the_eager_one(iea15, sectors):
    options = ro.AnalysisOptions(tilt=sectors > 1, shear=sectors > 1)
    lazy = BEMTModel(iea15, options)
    eager = BEMTModel(iea15, options)
    assert lazy.n_sectors == sectors
    eager._spanwise.lazy = False  # never deferred
    deferred = 0
    # windmill points, then parked, feathered, stalled and reversed ones (made at once)
    for point in POINTS + ((11.0, 0.0, 0.0), (25.0, 7.0, 90.0), (25.0, 2.0, -5.0),
                           (3.0, 20.0, 20.0)):
        a, b = lazy.solve(*point), eager.solve(*point)
        assert "_build" not in b.stations.__dict__
        deferred += "_build" in a.stations.__dict__
        assert a.windmill or "_build" not in a.stations.__dict__
        _same_results(a, b)
    assert deferred >= 2  # the windmill points were deferred


def test_huge_station_values_are_decided_at_once(iea15):
    """The record waits only where it cannot hold a non-finite value: station values made
    ever larger (relative speeds up to 1e160 m/s: loads overflow) give a lazy record equal
    to the one made at once, the converged flag included."""
    lazy, eager = BEMTModel(iea15), BEMTModel(iea15)
    eager._spanwise.lazy = False
    r = lazy.solve(10.0, 7.0, 0.0)
    V, om, th = 10.0, 7.0 * 2 * np.pi / 60, 0.0
    ctx = lazy.numeric_context(V, om, th)
    outs = dict(zip(lazy.outputs_function.name_out(),
                    (np.asarray(x, float).ravel() for x in
                     lazy.outputs_function(r.phi_points, lazy.parameters(V, om, th)))))
    kinds = set()
    for scale in (1.0, 1e60, 1e74, 1e76, 1e80, 1e154, 1e160, np.inf):
        o = outs | {"W": outs["W"] * scale}
        with np.errstate(all="ignore"):
            a = lazy._result(V, om, th, r.phi_points, None, ctx, 0.0, False, None, o)
            b = eager._result(V, om, th, r.phi_points, None, ctx, 0.0, False, None, o)
            kinds.add(("_build" in a.stations.__dict__, a.converged))
            _same_results(a, b)
    # deferred while bounded, at once (and not converged) once loads overflow
    assert kinds == {(True, True), (False, True), (False, False)}
    assert lazy._spanwise.deferrable(1e299, 1.0) and not lazy._spanwise.deferrable(np.nan, 1.0)
    assert not lazy._spanwise.deferrable(1e300, 1.0) and not lazy._spanwise.deferrable(1.0, 1e-200)


def test_assembled_result_is_the_constructed_one(iea15):
    r = BEMTModel(iea15).solve(10.0, 7.0, 0.0)
    values = {f.name: getattr(r, f.name) for f in dataclasses.fields(r)}
    made = OperatingPointResult(**values)
    assert OperatingPointResult.assemble(values) == made == r
    assert r.__dict__.keys() == made.__dict__.keys()
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.power = 0.0
    assert pickle.loads(pickle.dumps(r)).power == r.power


def test_root_flap_moment_is_the_spanwise_root_value(iea15):
    m = BEMTModel(iea15)
    assert m.rotor.blade.span[0] == m.rotor.hub_radius  # the root node is a station
    for point in POINTS:
        r = m.solve(*point)
        assert r.root_flap_moment == r.stations.flap_moment[0]


def test_deferred_record_in_every_use(iea15):
    m = BEMTModel(iea15)
    ref = _arrays(m.solve(10.0, 7.0, 0.0).stations)
    uses = [
        lambda s: _arrays(pickle.loads(pickle.dumps(s))),
        lambda s: _arrays(copy.deepcopy(s)),
        lambda s: _arrays(copy.copy(s)),
        lambda s: _arrays(dataclasses.replace(s)),
        lambda s: (repr(s), _arrays(s))[1],
        lambda s: {k: np.asarray(v) for k, v in s.arrays().items()} | {"region": s.region},
    ]
    for use in uses:
        s = m.solve(10.0, 7.0, 0.0).stations
        assert "_build" in s.__dict__
        got = use(s)
        for k in got:
            assert np.array_equal(got[k], ref[k]), k
    s = m.solve(10.0, 7.0, 0.0).stations
    assert repr(s) == f"StationResults({ref['r'].size} stations)"
    with pytest.raises(AttributeError):
        s.no_such_field  # noqa: B018
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.a = np.zeros(3)


def test_polar_finite_everywhere_bound(iea15):
    m = BEMTModel(iea15)
    assert m._pieces.finite
    # a log C_D that reaches exp overflow somewhere: the bound refuses it
    big = dataclasses.replace(m.polars, logcd_coef=m.polars.logcd_coef * 1e4)
    assert not PiecewiseCubic(big).finite
    # the bound holds: C_L, C_D finite on a dense grid of the whole circle
    alpha = np.linspace(-np.pi, np.pi, 20001)[:-1]
    for sec in range(m.polars.cl_coef.shape[0]):
        cl, cd = m._pieces(alpha, np.full(alpha.size, sec))
        assert np.isfinite(cl).all() and np.isfinite(cd).all()
