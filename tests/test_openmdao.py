"""The OpenMDAO component: outputs equal a solve, partials pass ``check_partials``, and a
driver can optimise through it (skipped when OpenMDAO is not installed)."""

from __future__ import annotations

import numpy as np
import pytest
from rotors import synthetic_rotor

om = pytest.importorskip("openmdao.api")

import rotoropt as ro  # noqa: E402
from rotoropt.openmdao import BEMTAnalysis  # noqa: E402


@pytest.fixture(scope="module")
def model():
    return ro.BEMTModel(synthetic_rotor(n_stations=10, precone_deg=2.0))


def _problem(model, **values):
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("rotor", BEMTAnalysis(model=model), promotes=["*"])
    prob.setup(force_alloc_complex=False)
    for k, v in values.items():
        prob.set_val(k, v)
    return prob


def test_outputs_are_those_of_the_solve_and_units_convert(model):
    prob = _problem(model, V=9.0, Omega=14.0, pitch=1.0)
    prob.run_model()
    r = model.solve(9.0, 14.0, 1.0)
    assert prob.get_val("P")[0] == pytest.approx(r.power, rel=1e-10)
    assert prob.get_val("T")[0] == pytest.approx(r.thrust, rel=1e-10)
    assert prob.get_val("Q")[0] == pytest.approx(r.torque, rel=1e-10)
    assert prob.get_val("M_flap")[0] == pytest.approx(r.root_flap_moment, rel=1e-10)
    assert prob.get_val("C_P")[0] == pytest.approx(r.cp, rel=1e-10)
    assert prob.get_val("P", units="kW")[0] == pytest.approx(r.power / 1e3, rel=1e-10)
    # the declared units: the same rotor speed given in rad/s
    prob.set_val("Omega", 14.0 * np.pi / 30, units="rad/s")
    prob.run_model()
    assert prob.get_val("P")[0] == pytest.approx(r.power, rel=1e-9)


def test_check_partials_agrees_with_finite_differences(model):
    prob = _problem(model, V=9.0, Omega=14.0, pitch=1.0)
    b = model.rotor.blade
    prob.set_val("twist", b.twist_deg[model.interior] + 0.5)  # off the reference blade
    prob.set_val("chord", b.chord[model.interior] * 1.02)
    prob.run_model()
    data = prob.check_partials(out_stream=None, method="fd", form="central", step=1e-6,
                               step_calc="rel")
    worst = 0.0
    for (of, wrt), d in data["rotor"].items():
        J, fd = np.asarray(d["J_fwd"]), np.asarray(d["J_fd"])
        scale = max(np.abs(fd).max(), 1e-12 * max(1.0, abs(prob.get_val(of)[0])))
        worst = max(worst, np.abs(J - fd).max() / scale)
        assert np.abs(J - fd).max() <= 2e-5 * scale, (of, wrt)
    assert worst < 2e-5


def test_slsqp_on_twist_raises_cp_under_a_thrust_cap(model):
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("rotor", BEMTAnalysis(model=model), promotes=["*"])
    n = int(model.interior.sum())
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-6, maxiter=100, disp=False)
    prob.model.add_design_var("twist", lower=-10.0, upper=40.0, units="deg")
    prob.model.add_objective("C_P", scaler=-1.0)
    prob.setup()
    prob.set_val("V", 8.0)
    prob.set_val("Omega", 13.0)
    prob.run_model()
    cp0, t0 = float(prob.get_val("C_P")[0]), float(prob.get_val("T")[0])
    prob.model.add_constraint("T", upper=t0, ref=t0)
    prob.setup()
    prob.set_val("V", 8.0)
    prob.set_val("Omega", 13.0)
    failed = prob.run_driver()
    cp1, t1 = float(prob.get_val("C_P")[0]), float(prob.get_val("T")[0])
    assert not (failed if isinstance(failed, bool) else not failed.success)
    assert cp1 > cp0 + 1e-4  # the synthetic blade is not optimal for the real polar
    assert t1 <= t0 * (1 + 1e-6)
    assert prob.get_val("twist").shape == (n,)
    # the optimum is a solve of the model at the optimised twist
    d = ro.evaluate(model, 8.0, 13.0, 0.0, twist_deg=prob.get_val("twist"))
    assert d.cp == pytest.approx(cp1, rel=1e-9)
