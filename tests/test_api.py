"""The flat public API: ``import rotoropt as ro``, one options object, array solves,
the files' names on results, short reprs."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from rotors import synthetic_rotor

import rotoropt as ro
from rotoropt.analysis.options import flatten
from rotoropt.analysis.results import STATION_COLUMNS


@pytest.fixture(scope="module")
def model():
    return ro.BEMTModel(synthetic_rotor(n_stations=12))


def test_the_flat_namespace_has_what_a_user_needs():
    for name in ("load_turbine", "BEMTModel", "Options", "options", "solve", "evaluate",
                 "surface", "Rotor", "Closure", "PolarOptions", "AnalysisOptions", "InputError"):
        assert hasattr(ro, name), name
    assert set(ro.__all__) <= set(dir(ro))


def test_options_routes_flat_keys_to_their_group():
    o = ro.options(drag_in_induction=True, precone_closure="ccblade", yaw_deg=10.0,
                   extrapolation="flat-plate", smoothing=0.5)
    assert isinstance(o, ro.AnalysisOptions)
    assert o.closure.drag_in_induction and o.closure.precone_closure == "ccblade"
    assert o.yaw_deg == 10.0
    assert o.polars.extrapolation == "flat-plate" and o.polars.smoothing == 0.5
    # unset keys keep their dataclass defaults, whatever those are
    assert o.closure.wake_rotation == ro.Closure().wake_rotation
    assert ro.options() == ro.AnalysisOptions()
    assert ro.options().polars is None  # the turbine file's [polars] table still applies
    flat = flatten(o)
    assert flat["drag_in_induction"] is True and flat["yaw_deg"] == 10.0
    assert ro.options(**{k: v for k, v in flat.items()}) == o


def test_the_options_class_is_an_analysis_options_built_from_flat_keys():
    import dataclasses

    o = ro.Options(drag_in_induction=True, yaw_deg=5.0, smoothing=0.2)
    assert isinstance(o, ro.AnalysisOptions)
    plain = ro.options(drag_in_induction=True, yaw_deg=5.0, smoothing=0.2)
    assert all(getattr(o, f.name) == getattr(plain, f.name)
               for f in dataclasses.fields(ro.AnalysisOptions))
    o2 = dataclasses.replace(o, yaw_deg=0.0)
    assert isinstance(o2, ro.Options) and o2.yaw_deg == 0.0 and o2.closure.drag_in_induction
    assert hash(o) == hash(ro.Options(drag_in_induction=True, yaw_deg=5.0, smoothing=0.2))
    with pytest.raises(ro.InputError):
        ro.Options(colour="red")
    m = ro.BEMTModel(synthetic_rotor(n_stations=6), ro.Options(n_sectors=2))
    assert m.n_sectors == 2


def test_options_refuse_unknown_keys_and_bad_values():
    with pytest.raises(ro.InputError, match="unknown analysis option 'drag'"):
        ro.options(drag=True)
    with pytest.raises(ro.InputError):
        ro.options(precone_closure="nope")


def test_the_old_option_objects_still_work(model):
    o = ro.AnalysisOptions(closure=ro.Closure(drag_in_induction=True))
    assert ro.options(drag_in_induction=True) == o


def test_array_solve_broadcasts_and_matches_single_solves(model):
    lam = np.array([5.0, 7.0, 9.0])
    th = np.array([0.0, 2.0])
    out = ro.solve(model, 8.0, tsr=lam[:, None], pitch_deg=th[None, :])
    assert out.shape == (3, 2) and out.cp.shape == (3, 2)
    assert np.all(out.converged)
    np.testing.assert_allclose(out.tsr, np.broadcast_to(lam[:, None], (3, 2)), rtol=1e-12)
    for i in range(3):
        for j in range(2):
            r = model.solve(8.0, float(out.rotor_speed_rpm[i, j]), float(th[j]))
            assert out.power[i, j] == pytest.approx(r.power, rel=1e-9)
            assert out.cp[i, j] == pytest.approx(r.cp, rel=1e-9)
    cols = out.columns()
    assert set(cols) >= {"wind_m_s", "rotor_speed_rpm", "pitch_deg", "power_W", "thrust_N", "CP"}
    assert cols["power_W"].shape == (6,)
    assert "ArrayResult(shape=(3, 2)" in repr(out)


def test_array_solve_takes_rpm_and_refuses_bad_input(model):
    out = ro.solve(model, [6.0, 8.0, 10.0], rpm=12.0, pitch_deg=0.0)
    assert out.shape == (3,) and np.all(out.rpm == 12.0)
    with pytest.raises(ro.InputError):
        ro.solve(model, 8.0, rpm=10.0, tsr=7.0)
    with pytest.raises(ro.InputError):
        ro.solve(model, [8.0, -1.0], rpm=10.0)
    with pytest.raises(ro.InputError):
        ro.solve(model, [8.0, 9.0], rpm=[10.0, 11.0, 12.0])


def test_results_answer_to_the_files_names_and_units(model):
    r = model.solve(8.0, 12.0, 1.0)
    st = r.stations
    cols = st.columns()
    np.testing.assert_array_equal(cols["a_prime"], st.ap)
    np.testing.assert_allclose(cols["phi_deg"], np.degrees(st.phi))
    np.testing.assert_allclose(cols["alpha_deg"], np.degrees(st.alpha))
    assert "phi_deg" not in st.arrays() and "ap" in st.arrays()  # solver names, SI and rad
    with pytest.raises(AttributeError):
        st.nonsense  # noqa: B018
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.a = st.a  # a record, not a bag
    assert list(cols)[:-1] == [c for _, c, _ in STATION_COLUMNS]
    assert r.power_W == r.power and r.CP == r.cp and r.root_flap_moment_Nm == r.root_flap_moment
    assert r.rpm == r.rotor_speed_rpm
    d = r.to_dict()
    np.testing.assert_allclose(d["stations"]["phi_deg"], cols["phi_deg"])
    with pytest.raises(AttributeError):
        r.nonsense  # noqa: B018
    r2 = pickle.loads(pickle.dumps(r))  # process pools send results between processes
    np.testing.assert_array_equal(r2.stations.ap, st.ap)


def test_reprs_are_short():
    rotor = ro.load_turbine("IEA-15-240-RWT")
    for obj in (rotor, rotor.blade, *rotor.airfoils.values(),
                next(iter(rotor.airfoils.values())).polars[0]):
        text = repr(obj)
        assert len(text) < 300, (type(obj).__name__, len(text))
    assert repr(rotor).startswith("Rotor('IEA-15-240-RWT'") or "IEA" in repr(rotor)
    assert "stations" in repr(rotor) and "B=3" in repr(rotor)
    fitted = ro.BEMTModel(rotor).polars
    assert len(repr(fitted)) < 200 and "sections" in repr(fitted)


def test_options_preset_selects_the_named_closure():
    from rotoropt.bemt import CCBLADE, SEED

    assert ro.Options(preset="seed").closure == SEED.closure
    assert ro.Options(preset="ccblade").closure == CCBLADE.closure
    assert ro.Options().closure == CCBLADE.closure
    seed_no_drag = ro.Options(preset="seed", drag_in_induction=True).closure
    assert seed_no_drag.precone_closure == SEED.closure.precone_closure
    assert seed_no_drag.drag_in_induction
    with pytest.raises(ro.InputError, match="preset"):
        ro.Options(preset="aerodyn15")
