"""IPOPT's derivative functions compiled to C against CasADi's virtual machine.

:meth:`rotoropt.nlp.sand.BuiltProblem.solver` hands IPOPT either the VM functions of
:meth:`~rotoropt.nlp.sand.BuiltProblem.nlp_functions` or the same functions compiled
(:func:`rotoropt.compiled.compile_function`). The generated code performs the VM's
operations in the VM's order, so the two must give the same optimum to 1e-12: the same
IPOPT iterations, the same φ, C_P, design, multipliers and shadow prices (observed:
bitwise equal). Without a compiler the VM is used with one warning.

Each problem structure compiles once per session (about 30 s at -O1 on a 2-core
machine), which is why the rest of the suite runs with ``ROTOROPT_COMPILE_NLP=0``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rotoropt import compiled
from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.formats.turbine import load_turbine
from rotoropt.nlp import sand
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.spec import SANDProblem

TOL = 1e-12


@pytest.fixture(scope="module")
def iea15():
    rotor = load_turbine("IEA-15-240-RWT", n_stations=30).replace(precone_deg=0.0, tilt_deg=0.0)
    return BEMTModel(rotor, AnalysisOptions(tilt=False, shear=False, precurve=False,
                                            n_sectors=1))


def _design(model: BEMTModel) -> SANDProblem:
    """The benchmark's design: 8 + 8 control points, chord cap, thrust ≤ 0.8 × reference."""
    rpm = 9.0 * 10.0 / model.rotor_radius * 30.0 / np.pi
    T0 = model.solve(10.0, rpm, 0.0).thrust
    return SANDProblem(model, [OperatingSpec(10.0, tsr=9.0)],
                       DesignVariables(chord_points=8, twist_points=8),
                       constraints=[Constraint("max_chord", float(model.rotor.blade.chord.max())),
                                    Constraint("thrust", 0.8 * T0, name="thrust cap")])


def _solve_design(model, how, monkeypatch):
    with monkeypatch.context() as mp:
        mp.setenv("ROTOROPT_COMPILE_NLP", how)
        sand.clear_built()
        prob = _design(model)
        res = prob.solve()
        return res, prob.built()


def _schedule(model, how, monkeypatch, winds=(5.0, 9.0, 10.5, 12.0, 18.0)):
    from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
    from rotoropt.schedule.optimal import ScheduleOptimizer

    spec = control_spec_from_turbine(turbine_metadata(model.rotor), cut_in=3.0, cut_out=25.0,
                                     efficiency=1.0, max_tip_speed=None)
    with monkeypatch.context() as mp:
        mp.setenv("ROTOROPT_COMPILE_NLP", how)
        sand.clear_built()
        opt = ScheduleOptimizer(model, spec)
        sched = opt.run(np.array(winds))
        b = opt._problem[0]
        # one re-solve from the schedule's own point, to compare the multipliers
        pt = sched.points[2]
        x0 = np.concatenate([pt.phi, [pt.rpm * np.pi / 30.0, np.radians(pt.pitch_deg)]])
        again = opt.solve_point(pt.wind, x0)
        return sched, again, b


def _close(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    np.testing.assert_allclose(a, b, rtol=0, atol=TOL * max(1.0, float(np.abs(b).max())),
                               err_msg=what)


def test_compiled_design_equals_the_vm_design(iea15, monkeypatch):
    vm, b_vm = _solve_design(iea15, "0", monkeypatch)
    cc, b_cc = _solve_design(iea15, "1", monkeypatch)
    assert b_vm._compiled is None and b_cc._compiled, "the compiled run used compiled functions"
    # every function IPOPT calls is the compiled one: the objective and the rows through
    # nlpsol's function cache, the derivatives as options
    names = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
    kinds = {n: b_cc.solver().get_function(n).class_name() for n in names}
    assert set(kinds.values()) == {"External"}, kinds
    assert b_vm.solver(compile=False).get_function("nlp_f").class_name() == "MXFunction"
    assert vm.status == cc.status == "optimal", (vm.message, cc.message)
    assert vm.iterations == cc.iterations
    for name in ("cp", "ct", "chord", "twist_deg", "x", "lam_x", "lam_g"):
        _close(getattr(cc, name), getattr(vm, name), name)
    _close(np.concatenate(cc.phi), np.concatenate(vm.phi), "phi")
    _close([r.shadow_price for r in cc.constraints], [r.shadow_price for r in vm.constraints],
           "shadow prices")
    assert any(r.active for r in cc.constraints if r.name == "thrust cap")


def test_compiled_schedule_equals_the_vm_schedule(iea15, monkeypatch):
    vm, vm_again, _ = _schedule(iea15, "0", monkeypatch)
    cc, cc_again, b = _schedule(iea15, "1", monkeypatch)
    assert b._compiled
    assert vm.ok and cc.ok
    for col in ("power", "thrust", "rpm", "pitch_deg", "cp", "iterations"):
        _close(cc.column(col), vm.column(col), col)
    _close(np.stack([p.phi for p in cc.points]), np.stack([p.phi for p in vm.points]), "phi")
    for k in range(2):
        _close(cc_again.lam[k], vm_again.lam[k], f"multipliers {k}")
    _close(cc_again.x, vm_again.x, "x")
    _close(cc_again.totals, vm_again.totals, "totals")  # the compiled totals function
    assert {"totals", "values"} <= set(b._compiled)


def test_auto_takes_the_cached_library_from_the_third_solve(iea15, monkeypatch):
    """COMPILE_NLP = None: the first two solves of a built problem in the VM, then (the
    library is in the cache) the compiled functions."""
    _schedule(iea15, "1", monkeypatch)  # compiled (or found in the cache) beforehand
    seen = []
    real = sand.BuiltProblem.solver

    def spy(self, *args, **kw):
        out = real(self, *args, **kw)
        seen.append(self._compiled is not None and bool(self._compiled))
        return out

    monkeypatch.setattr(sand.BuiltProblem, "solver", spy)
    monkeypatch.setattr(sand, "COMPILE_NLP", None)
    cc, _, _ = _schedule(iea15, "", monkeypatch)
    assert cc.ok
    hot = sand.HOT_SOLVES
    assert seen[:hot - 1] == [False] * (hot - 1) and all(seen[hot - 1:]), seen


def test_without_a_compiler_the_vm_solves_with_one_warning(iea15, monkeypatch, tmp_path):
    vm, _ = _solve_design(iea15, "0", monkeypatch)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("ROTOROPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(compiled, "_LOADED", {})
    monkeypatch.setattr(compiled, "_WARNED", False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res, b = _solve_design(iea15, "1", monkeypatch)
    mine = [w for w in caught if "virtual machine" in str(w.message)]
    assert len(mine) == 1 and "compiler" in str(mine[0].message)
    assert not b._compiled  # every function fell back: the VM solver
    assert res.status == "optimal" and res.iterations == vm.iterations
    _close(res.cp, vm.cp, "cp")
    _close(res.x, vm.x, "x")


def test_the_switch_turns_nlp_compiling_off(iea15, monkeypatch):
    compiled.set_enabled(False)
    try:
        _, b = _solve_design(iea15, "1", monkeypatch)
    finally:
        compiled.set_enabled(None)
    assert b._compiled is None
