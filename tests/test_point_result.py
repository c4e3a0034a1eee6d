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
from rotoropt.analysis.results import StationResults

POINTS = ((10.0, 7.0, 0.0), (4.0, 5.0, 0.0), (20.0, 7.0, 15.0), (25.0, 3.0, -3.0))


@pytest.fixture(scope="module")
def iea15():
    return ro.load_turbine("IEA-15-240-RWT")


def _arrays(s: StationResults) -> dict:
    return {f.name: np.asarray(getattr(s, f.name)) for f in dataclasses.fields(s)}


def test_deferred_station_record_is_the_eager_one(iea15):
    lazy = BEMTModel(iea15)
    eager = BEMTModel(iea15)
    eager.__dict__["_ends_finite"] = False  # never deferred
    deferred = 0
    for point in POINTS:
        a, b = lazy.solve(*point), eager.solve(*point)
        assert "_build" not in b.stations.__dict__
        deferred += "_build" in a.stations.__dict__
        for name in ("converged", "windmill", "parked", "power", "thrust", "root_flap_moment"):
            assert getattr(a, name) == getattr(b, name)
        x, y = _arrays(a.stations), _arrays(b.stations)
        assert x.keys() == y.keys()
        for k in x:
            assert np.array_equal(x[k], y[k]), k
    assert deferred >= 2  # the windmill points were deferred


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
