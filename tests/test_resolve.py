"""Re-solving one problem along a sweep, and the batched float re-analysis.

* :class:`rotoropt.study.resolve.ResolvedProblem` keeps the bound-independent numbers of
  its first solve: its arguments for other bounds and a warm start are exactly those
  :class:`~rotoropt.nlp.spec.SANDProblem` computes, and a warm re-solve reaches the
  optimum a cold solve of the same problem finds;
* the continuation predictor (:func:`~rotoropt.study.resolve.extrapolated_state`,
  :func:`~rotoropt.study.resolve.extrapolation_step`) is a linear extrapolation that
  never flips a multiplier's sign;
* :func:`rotoropt.runs.verify.float_reanalysis` (one batched float Newton with the
  branch proof) finds the roots bracketing finds, also where the proof fails and it
  brackets, and :func:`~rotoropt.runs.verify.verify_design` fails a design whose C_P is off;
* a schedule started from extrapolated solutions equals the one started from the last
  solution only.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rotors import synthetic_rotor

from rotoropt.analysis import reference
from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.errors import InputError
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.spec import SANDProblem
from rotoropt.runs.verify import float_reanalysis, verify_design
from rotoropt.study.resolve import (
    ResolvedProblem,
    extrapolated_state,
    extrapolation_step,
    extrapolation_weights,
    predicted_state,
)


@pytest.fixture(scope="module")
def model():
    return BEMTModel(synthetic_rotor(n_stations=20))


def _args(model, cap, cls=SANDProblem, free_pitch=True):
    dv = DesignVariables(chord_points=6, twist_points=6, chord_bounds=(0.05, 20.0),
                         freeze_root_twist=free_pitch)
    sp = OperatingSpec(wind=10.0, tsr=7.0, tsr_bounds=(5.5, 8.5),
                       pitch_bounds=(-3.0, 3.0) if free_pitch else None)
    cons = [Constraint("thrust", cap, name="cap"), Constraint("max_chord", 5.0, name="chord")]
    return cls(model, [sp], dv, constraints=cons), cons


@pytest.fixture(scope="module")
def solved(model):
    prob, _ = _args(model, 1e9)
    r0 = prob.solve()
    assert r0.status == "optimal", r0.message
    return r0


def test_resolved_arguments_are_those_of_a_fresh_problem(model, solved):
    base, _ = _args(model, 0.9 * solved.thrust[0], ResolvedProblem)
    base.prime()
    for cap in (0.8 * solved.thrust[0], 0.7 * solved.thrust[0]):
        fresh, cons = _args(model, cap)
        again = base.with_constraints(cons)
        b = fresh.built()
        assert again.built() is b
        for initial in (None, solved):
            a, e = again.arguments(b, initial), fresh.arguments(b, initial)
            for f in ("x0", "p", "lbx", "ubx", "lbg", "ubg"):
                np.testing.assert_array_equal(getattr(a, f), getattr(e, f), err_msg=f)
            assert [(h.label, h.bound, h.scale) for h in a.handles] == \
                [(h.label, h.bound, h.scale) for h in e.handles]
    with pytest.raises(ValueError):
        base.with_constraints([Constraint("thrust", 1.0, name="other")])


def test_warm_resolve_reaches_the_cold_optimum(model, solved):
    cap = 0.85 * solved.thrust[0]
    base, cons = _args(model, cap, ResolvedProblem)
    base.prime()
    warm = base.with_constraints(cons).solve(initial=solved, warm_dual=True)
    cold = _args(model, cap)[0].solve()
    assert warm.status == cold.status == "optimal"
    assert warm.iterations < cold.iterations
    assert warm.cp[0] == pytest.approx(cold.cp[0], rel=1e-8)
    np.testing.assert_allclose(warm.chord, cold.chord, atol=1e-5)
    # the cap binds, with the same shadow price (the chord bound binds inboard at the
    # barrier's distance of a few 1e-6 m, where "active within 1e-6 relative" is a
    # matter of the last iterations)
    pw, pc = ([r for r in res.constraints if r.name == "cap"][0] for res in (warm, cold))
    assert pw.active and pc.active
    assert pw.shadow_price == pytest.approx(pc.shadow_price, rel=1e-4)


def test_a_violated_fixed_constraint_is_refused_as_by_sandproblem(model):
    # the tip speed at a fixed tip-speed ratio is a fixed quantity: no row, checked when
    # the arguments are made
    sp = OperatingSpec(wind=10.0, tsr=7.0)
    dv = DesignVariables(chord_points=6, twist_points=6)
    base = ResolvedProblem(model, [sp], dv, "max_cp",
                           [Constraint("tip_speed", 1e3, name="tip")]).prime()
    low = [Constraint("tip_speed", 10.0, name="tip")]
    with pytest.raises(InputError) as fresh:
        SANDProblem(model, [sp], dv, "max_cp", low).solve()
    with pytest.raises(InputError) as again:
        base.with_constraints(low).solve()
    assert str(again.value) == str(fresh.value)


def test_extrapolated_state_is_linear_and_keeps_multiplier_signs():
    before = {"structure": "s", "chord_ctrl": [1.0, 2.0], "twist_ctrl": None,
              "phi": [[0.5, 0.6]], "pitch_deg": [1.0], "tsr": [7.0],
              "lam_x": [0.0, 1.0], "lam_g": [2.0, -1.0, 0.3]}
    last = {"structure": "s", "chord_ctrl": [1.5, 2.0], "twist_ctrl": None,
            "phi": [[0.55, 0.6]], "pitch_deg": [2.0], "tsr": [7.5],
            "lam_x": [0.0, 2.0], "lam_g": [1.0, -2.0, 0.1]}
    out = extrapolated_state(last, before, 0.5)
    np.testing.assert_allclose(out["chord_ctrl"], [1.75, 2.0])
    assert out["twist_ctrl"] is None
    np.testing.assert_allclose(out["phi"][0], [0.575, 0.6])
    np.testing.assert_allclose(out["pitch_deg"], [2.5])
    np.testing.assert_allclose(out["lam_x"], [0.0, 2.5])
    # 1 + 0.5 (1 − 2) = 0.5 stays; 0.1 + 0.5 (0.1 − 0.3) = 0 → 0; no sign flips
    np.testing.assert_allclose(out["lam_g"], [0.5, -2.5, 0.0], atol=1e-15)
    assert extrapolated_state(last, {**before, "structure": "other"}, 0.5) is None
    assert extrapolated_state(last, {**before, "lam_g": [1.0]}, 0.5) is None


def test_extrapolation_step_only_along_a_line():
    assert extrapolation_step([1.0], [0.98], [0.96]) == pytest.approx(1.0)
    assert extrapolation_step([1.0], [0.98], [0.97]) == pytest.approx(0.5)
    assert extrapolation_step([1.0, 2.0], [1.0, 3.0], [1.0, 4.0]) == pytest.approx(1.0)
    assert extrapolation_step([1.0, 2.0], [1.0, 3.0], [2.0, 3.0]) is None  # a snake turn
    assert extrapolation_step([1.0], [0.98], [1.0]) is None  # backwards
    assert extrapolation_step([1.0], [1.0], [0.9]) is None
    assert extrapolation_step(["a"], ["b"], ["c"]) is None


def test_extrapolation_weights_are_exact_on_polynomials():
    # newest first: values 0.96, 0.98, 1.0 (a cap tightening by 2 %), the next at 0.95
    known = [[0.96], [0.98], [1.0]]
    w1 = extrapolation_weights(known, [0.95], order=1)
    np.testing.assert_allclose(w1, [1.5, -0.5])
    w2 = extrapolation_weights(known, [0.95], order=2)
    assert len(w2) == 3 and sum(w2) == pytest.approx(1.0)
    for f in (lambda v: 3.0 - 2.0 * v, lambda v: 1.0 + v - 4.0 * v**2):
        got = sum(w * f(k[0]) for w, k in zip(w2, known))
        assert got == pytest.approx(f(0.95), abs=1e-12)
    # an unevenly spaced older point is weighed by its own position
    w = extrapolation_weights([[0.9], [0.95], [1.05]], [0.85], order=2)
    f = lambda v: 2.0 - v + 3.0 * v**2  # noqa: E731
    assert sum(wi * f(x) for wi, x in zip(w, (0.9, 0.95, 1.05))) == pytest.approx(f(0.85))
    # the linear step of extrapolation_step is the order-1 weight
    assert extrapolation_step([1.0], [0.98], [0.97]) == pytest.approx(-w1[1])
    # an older point off the line (a snake turn) or not before the last: linear only
    assert len(extrapolation_weights([[1.0, 3.0], [1.0, 2.0], [0.0, 2.0]], [1.0, 4.0],
                                     order=2)) == 2
    assert len(extrapolation_weights([[0.96], [0.98], [0.97]], [0.95], order=2)) == 2
    assert extrapolation_weights([[0.96]], [0.95]) is None
    assert extrapolation_weights([[0.96], [0.98]], [0.99]) is None  # backwards


def test_predicted_state_combines_states_and_keeps_multiplier_signs():
    states = [{"structure": "s", "chord_ctrl": [3.0], "twist_ctrl": None, "phi": [[0.3]],
               "pitch_deg": [2.0], "tsr": None, "lam_x": [1.0], "lam_g": [0.1, -1.0]},
              {"structure": "s", "chord_ctrl": [2.0], "twist_ctrl": None, "phi": [[0.2]],
               "pitch_deg": [1.0], "tsr": None, "lam_x": [1.0], "lam_g": [0.4, -1.0]},
              {"structure": "s", "chord_ctrl": [1.0], "twist_ctrl": None, "phi": [[0.1]],
               "pitch_deg": [0.0], "tsr": None, "lam_x": [1.0], "lam_g": [0.5, -1.0]}]
    out = predicted_state(states, [3.0, -3.0, 1.0])
    np.testing.assert_allclose(out["chord_ctrl"], [4.0])
    np.testing.assert_allclose(out["phi"][0], [0.4])
    np.testing.assert_allclose(out["pitch_deg"], [3.0])
    # 0.3 - 1.2 + 0.5 = -0.4 would flip the sign: 0
    np.testing.assert_allclose(out["lam_g"], [0.0, -1.0], atol=1e-15)
    assert out["tsr"] is None
    assert predicted_state(states, [1.0, 0.0]) is None  # one weight per state
    assert predicted_state([states[0], {**states[1], "structure": "t"}], [2.0, -1.0]) is None
    # the linear case is extrapolated_state
    lin = predicted_state(states[:2], [1.5, -0.5])
    assert lin == extrapolated_state(states[0], states[1], 0.5)


# ------------------------------------------------------------------ float re-analysis


def _points(model):
    return [(V, lam * V / model.rotor_radius, np.radians(th))
            for V, lam, th in ((6.0, 7.0, 0.0), (10.0, 9.0, 2.0), (14.0, 5.0, 8.0),
                               (9.0, 12.0, -2.0))]


def test_batched_reanalysis_finds_the_bracketing_roots(model):
    ops = _points(model)
    phis, bad = float_reanalysis(model, ops)
    assert bad == [0] * len(ops)
    for (V, om, th), phi in zip(ops, phis):
        ref = reference.solve_phi(model.numeric_context(V, om, th))
        assert np.all(ref.region == reference.WINDMILL)
        np.testing.assert_allclose(phi, ref.phi, rtol=0, atol=1e-10)


def test_batched_reanalysis_brackets_what_the_proof_rejects(model, monkeypatch):
    """A Newton that lands on garbage at some stations: those are bracketed, the rest kept."""
    ops = _points(model)
    expected, _ = float_reanalysis(model, ops)
    newton = reference.newton_phi

    def broken(ctx, phi0, **kw):
        sol = newton(ctx, phi0, **kw)
        phi = sol.phi.copy()
        phi[::7] = 1e-3  # a far-off root candidate: its residual is not small
        return reference.NewtonSolution(phi=phi, residual=sol.residual)

    calls = []
    solve_phi = reference.solve_phi

    def counted(ctx, **kw):
        calls.append(ctx.size)
        return solve_phi(ctx, **kw)

    monkeypatch.setattr(reference, "newton_phi", broken)
    monkeypatch.setattr(reference, "solve_phi", counted)
    phis, bad = float_reanalysis(model, ops)
    assert calls and calls[0] == len(range(0, len(ops) * expected[0].size, 7))
    assert bad == [0] * len(ops)
    for a, b in zip(phis, expected):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10)


def test_verify_design_fails_a_design_whose_cp_is_off(model, solved):
    specs = [OperatingSpec(wind=10.0, tsr=7.0, tsr_bounds=(5.5, 8.5), pitch_bounds=(-3.0, 3.0))]
    ok = verify_design(model, solved, specs)
    assert ok.passed and ok.delta_cp < 1e-8
    assert ok.points[0]["max_delta_phi_deg"] < 1e-5
    off = dataclasses.replace(solved, cp=solved.cp + 1e-5)
    ver = verify_design(model, off, specs)
    assert not ver.passed and ver.delta_cp == pytest.approx(1e-5, rel=1e-3)
    # a spurious NLP φ: C_P at the NLP's φ differs from the float root's
    wrong = dataclasses.replace(solved, phi=[solved.phi[0] * 0.9])
    assert not verify_design(model, wrong, specs).passed


# --------------------------------------------------------------------------- schedules


def test_extrapolated_schedule_equals_the_last_solution_start():
    from rotoropt.schedule.optimal import ControlSpec, ScheduleOptimizer

    m = BEMTModel(synthetic_rotor(n_stations=16), AnalysisOptions(tilt=False, shear=False))
    spec = ControlSpec(rated_power=2.5e6, rpm_min=5.0, rpm_max=16.0, cut_in=3.0,
                       cut_out=20.0, pitch_min_deg=0.0, pitch_max_deg=30.0)
    winds = np.arange(3.0, 20.0 + 1e-9, 1.0)
    plain = ScheduleOptimizer(m, spec)
    plain.extrapolate = False
    a = plain.run(winds)
    b = ScheduleOptimizer(m, spec).run(winds)
    assert a.ok and b.ok
    assert all(p.verified for p in b.points)
    np.testing.assert_allclose(b.column("power"), a.column("power"), rtol=1e-6)
    np.testing.assert_allclose(b.column("cp"), a.column("cp"), rtol=1e-6)
    below = a.column("power") < spec.rated_power * (1 - 1e-6)
    np.testing.assert_allclose(b.column("rpm")[below], a.column("rpm")[below], rtol=1e-5)
    assert sum(p.iterations for p in b.points) <= sum(p.iterations for p in a.points)


# ------------------------------------------------------------------- one built problem


def _count_builds(monkeypatch) -> list:
    from rotoropt.nlp import sand

    built = []
    init = sand.BuiltProblem.__init__

    def counted(self, *args, **kw):
        built.append(1)
        init(self, *args, **kw)

    monkeypatch.setattr(sand.BuiltProblem, "__init__", counted)
    sand.clear_built()
    return built


def _sweep(tmp_path, monkeypatch, base: str, parameter: str, values: str):
    """Run a one-parameter sweep study on ``base`` (a problem file in ``tmp_path``), caches
    cleared; (its outcome, the built problems it made). It must complete."""
    from rotoropt.study.driver import run_study
    from rotoropt.study.points import clear_cache

    (tmp_path / "s.toml").write_text(
        f'name = "caps"\nbase = "{base}"\n[[sweep]]\nparameter = "{parameter}"\n'
        f"values = {values}\n", encoding="utf-8")
    clear_cache()
    built = _count_builds(monkeypatch)
    o = run_study(tmp_path / "s.toml", tmp_path / "out")
    assert o.status == "complete", o.describe()
    return o, built


def test_a_schedule_study_resolves_one_built_problem(tmp_path, monkeypatch):
    """Every point of a schedule study re-solves the one built schedule problem of its
    model (the model is kept per process), not a new one per point."""
    from test_problem_file import dump_toml

    sched = {"name": "sched", "kind": "schedule", "turbine": "IEA-15-240-RWT", "n_stations": 12,
             "model": {"tilt": False, "n_sectors": 1},
             "control": {"from_turbine": True, "thrust_cap": 2.0e6},
             "wind": {"start": 7.0, "stop": 12.0, "step": 1.0}, "energy": {"iec_class": "I"},
             "surface": {"enabled": False}, "output": {"figures": False}}
    (tmp_path / "sched.toml").write_text(dump_toml(sched), encoding="utf-8")
    _, built = _sweep(tmp_path, monkeypatch, "sched.toml", "control.thrust_cap",
                      "[1.8e6, 1.7e6, 1.6e6]")
    assert len(built) == 1


def test_a_design_study_resolves_one_built_problem(tmp_path, monkeypatch):
    """The unconstrained anchor and every capped point: one built problem per structure."""
    from test_problem_file import base_problem, dump_toml, write_turbine

    write_turbine(tmp_path)
    doc = base_problem()
    doc["constraints"] = [{"kind": "thrust", "name": "cap", "point": 0,
                           "bound_fraction_of_unconstrained": 1.0}]
    (tmp_path / "base.toml").write_text(dump_toml(doc), encoding="utf-8")
    o, built = _sweep(tmp_path, monkeypatch, "base.toml",
                      "constraints.cap.bound_fraction_of_unconstrained", "[0.95, 0.9, 0.85, 0.8]")
    # the anchor (no cap) and the capped points are two structures
    assert len(built) == 2
    rows = [r for r in o.records]
    assert [r["started_from"] for r in rows] == [
        "unconstrained optimum", "neighbour", "neighbours (linear extrapolation)",
        "neighbours (linear extrapolation)"]
