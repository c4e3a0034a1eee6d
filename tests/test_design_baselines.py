"""Fair design baselines: the pitch-twist gauge, the reference blade on the design's free
operating variables, and the end stations of exported blades (:mod:`rotoropt.runs.design`).

The synthetic 40 m rotor of ``test_problem_file.py`` (12 design stations plus hub and tip
nodes) keeps every solve well under a second.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from rotors import synthetic_rotor
from test_problem_file import base_problem, write_problem, write_turbine

from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.errors import InputError
from rotoropt.formats.turbine import load_turbine
from rotoropt.nlp.records import DesignVariables, OperatingSpec, has_pitch_twist_gauge
from rotoropt.nlp.spec import SANDProblem
from rotoropt.problem.reader import load_problem
from rotoropt.runs import design
from rotoropt.runs.design import run_problem


@pytest.fixture(scope="module")
def model():
    return BEMTModel(synthetic_rotor(n_stations=16))


# --------------------------------------------------------------------------- the gauge


def test_twist_plus_c_pitch_minus_c_is_an_exact_symmetry(model):
    """The gauge the refusal is about is real: the same loads to rounding."""
    b = model.rotor.blade
    omega = 7.0 * 8.0 / model.rotor_radius
    c = np.radians(3.0)
    r0 = model.solve(8.0, omega / RPM, 1.0)
    shifted = model.rotor.with_blade(twist_deg=b.twist_deg + 3.0)
    r1 = BEMTModel(shifted, model.options).solve(8.0, omega / RPM, 1.0 - np.degrees(c))
    assert r1.cp == pytest.approx(r0.cp, rel=0, abs=1e-12)
    assert r1.ct == pytest.approx(r0.ct, rel=0, abs=1e-12)


def test_free_pitch_everywhere_with_free_twist_is_refused(model):
    free = [OperatingSpec(wind=8.0, tsr=7.0, pitch_bounds=(-5.0, 5.0)),
            OperatingSpec(wind=9.0, tsr=7.0, pitch_bounds=(-5.0, 5.0))]
    dv = DesignVariables(chord_points=6, twist_points=6, freeze_root_twist=False)
    assert has_pitch_twist_gauge(free, dv)
    with pytest.raises(InputError, match="gauge") as e:
        SANDProblem(model, free, dv)
    assert e.value.field == "design.freeze_root_twist"
    # pinned: the root twist held, one fixed pitch, or the twist frozen
    assert not has_pitch_twist_gauge(free, DesignVariables(twist_points=6, freeze_root_twist=True))
    assert not has_pitch_twist_gauge([free[0], OperatingSpec(wind=9.0, tsr=7.0)], dv)
    assert not has_pitch_twist_gauge(free, DesignVariables(twist_points=0))


def test_problem_file_with_the_gauge_is_refused_naming_the_file(tmp_path):
    write_turbine(tmp_path)
    doc = base_problem()
    doc["points"][0]["pitch_bounds"] = [-5.0, 5.0]
    doc["design"]["freeze_root_twist"] = False
    path = write_problem(tmp_path, doc)
    with pytest.raises(InputError, match="share a gauge") as e:
        run_problem(path, tmp_path / "out")
    assert e.value.field == "design.freeze_root_twist"
    assert str(path.name) in str(e.value)


# --------------------------------------------------------------------------- the reference


def _free_run(tmp_path):
    write_turbine(tmp_path)
    doc = base_problem()
    doc["points"][0].update(tsr_bounds=[5.0, 9.5], pitch_bounds=[-4.0, 4.0], tsr=7.0,
                            pitch_deg=0.0)
    doc["design"]["freeze_root_twist"] = True
    doc["constraints"] = [{"kind": "max_chord", "bound": 3.5}]
    # without the induction safeguard, which the reference blade's start violates
    doc["solver"]["a_max"] = False
    return run_problem(write_problem(tmp_path, doc), tmp_path / "out")


def test_reference_blade_is_reoptimised_on_the_free_operating_variables(tmp_path):
    o = _free_run(tmp_path)
    assert o.status == "optimal", o.describe()
    s = o.summary
    (ref,) = s["reference"]
    # the reference at its own best TSR and pitch: no grid point of (TSR, pitch) beats it
    _, m = design.build_model(load_problem(tmp_path / "problem.toml"))  # the run's model
    R = m.rotor_radius
    best = max(m.solve(8.0, lam * 8.0 / R / RPM, th).cp
               for lam in np.linspace(5.0, 9.5, 10) for th in np.linspace(-4.0, 4.0, 9))
    start = m.solve(8.0, 7.0 * 8.0 / R / RPM, 0.0).cp
    assert best > start + 1e-5  # the starting values are not the reference's optimum
    assert ref["CP"] >= best - 1e-9
    assert ref["tsr"] != pytest.approx(7.0, abs=1e-3)
    assert any("reference blade re-optimised" in msg for msg in s["messages"])
    # and the design still gains on it, at its own free operating point
    assert s["points"][0]["CP"] >= ref["CP"]


def test_fixed_operating_points_keep_the_reference_analysis(tmp_path):
    write_turbine(tmp_path)
    o = run_problem(write_problem(tmp_path, base_problem()), tmp_path / "out")
    assert o.status == "optimal", o.describe()
    (ref,) = o.summary["reference"]
    assert (ref["tsr"], ref["pitch_deg"]) == (pytest.approx(7.0, rel=1e-12), 0.0)
    assert not any("re-optimised" in msg for msg in o.summary["messages"])


# --------------------------------------------------------------------------- end stations


def test_exported_blade_has_no_kink_at_its_end_stations(tmp_path):
    o = _free_run(tmp_path)
    assert o.status == "optimal", o.describe()
    with open(tmp_path / "out" / "blade.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    r = np.array([float(x["r_m"]) for x in rows])
    t = np.array([float(x["twist_deg"]) for x in rows])
    c = np.array([float(x["chord_m"]) for x in rows])
    ref = load_turbine(tmp_path / "turbine.toml").blade
    for end, near, other in ((0, 1, 2), (-1, -2, -3)):
        # the twist continues the design's end slope: no change of slope at the last
        # interior station (the old export kept the reference's end value there)
        s_end = (t[end] - t[near]) / (r[end] - r[near])
        s_in = (t[near] - t[other]) / (r[near] - r[other])
        assert s_end == pytest.approx(s_in, rel=1e-6, abs=1e-9)  # CSV: 10 digits
        # the chord keeps the reference blade's end taper, scaled
        assert c[end] / c[near] == pytest.approx(ref.chord[end] / ref.chord[near], rel=1e-8)
    # the tip twist moved with the design (the reference value would be a kink here)
    assert abs(t[-1] - ref.twist_deg[-1]) > 1e-3
    # the end stations carry no load: the fresh model of the exported blade agrees
    assert o.summary["verification"]["passed"]
    assert o.designs[0].analyses[0].cp == pytest.approx(o.summary["points"][0]["CP"], abs=1e-9)
