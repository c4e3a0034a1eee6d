"""Calls of the built SAND problem's functions through numpy buffers.

:meth:`rotoropt.nlp.parametric.ParametricFunction.evaluate` is the same call as the DM call
(``fn(**args)``) without the DM copies of the table-sized parameter vector: it must give
the same numbers bit for bit, put back the defaults of inputs a later call leaves out,
report each solve's own statistics (a buffer's counters add up over its calls), and keep
one buffer per thread.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from rotors import synthetic_rotor

from rotoropt.analysis.operating import BEMTModel
from rotoropt.nlp.records import Constraint, DesignVariables, OperatingSpec
from rotoropt.nlp.sand import clear_built
from rotoropt.nlp.spec import SANDProblem


@pytest.fixture(scope="module")
def built():
    clear_built()
    model = BEMTModel(synthetic_rotor(n_stations=16))
    prob = SANDProblem(model, [OperatingSpec(wind=10.0, tsr=7.0)],
                       DesignVariables(chord_points=6, twist_points=6),
                       constraints=[Constraint("thrust", 2.5e5, name="cap")])
    b = prob.built()
    args = prob.arguments(b, None).solver_args()
    return b, {k: np.asarray(v, float).ravel() for k, v in args.items()}


def _dm(sol):
    return {k: np.array(v, float).ravel() for k, v in sol.items()}


def test_evaluate_equals_the_dm_call_bit_for_bit(built):
    b, args = built
    s = b.solver()
    ref = _dm(s(**args))
    ref_stats = s.fn.stats()
    out = s.evaluate(args)
    st = s.stats()
    assert st["return_status"] == ref_stats["return_status"] == "Solve_Succeeded"
    assert st["iter_count"] == ref_stats["iter_count"]
    assert set(out) == set(ref)
    for k in ref:
        np.testing.assert_array_equal(out[k], ref[k], err_msg=k)
    # the values function on numbers, too
    v_ref = _dm(b.values.call({"x": out["x"], "p": args["p"]}))
    v = b.values.evaluate({"x": out["x"], "p": args["p"]})
    for k in v_ref:
        np.testing.assert_array_equal(v[k], v_ref[k], err_msg=k)
    np.testing.assert_array_equal(b.totals(out["x"], args["p"]), v_ref["totals"])


def test_a_later_call_without_an_input_gets_its_default(built):
    b, args = built
    s = b.solver(warm=True)
    first = s.evaluate(args)
    warm = dict(args, lam_x0=first["lam_x"], lam_g0=first["lam_g"])
    s.evaluate(warm)
    # lam_x0 and lam_g0 left out: zeros again, as a DM call without them
    again = s.evaluate(args)
    ref = _dm(s(**args))
    for k in ref:
        np.testing.assert_array_equal(again[k], ref[k], err_msg=k)
    with pytest.raises(ValueError, match="parameters given"):
        s.evaluate(dict(args, p=args["p"][:-1]))


def test_each_solve_reports_its_own_counters(built):
    b, args = built
    s = b.solver()
    s.evaluate(args)
    one = s.stats()
    s.evaluate(args)
    two = s.stats()
    ref = (s(**args), s.fn.stats())[1]
    for k in ("n_call_nlp_f", "n_call_nlp_g", "n_call_nlp_jac_g", "n_call_nlp_hess_l"):
        assert one[k] == two[k] == ref[k] > 0, k
    assert 0 < two["t_wall_nlp_jac_g"] < 1.0
    # stats() after a DM call are the function's own
    assert s.stats()["n_call_nlp_f"] == ref["n_call_nlp_f"]


def test_threads_have_their_own_buffers(built):
    b, args = built
    s = b.solver()
    ref = s.evaluate(args)["x"]
    winds = [9.0, 10.0, 11.0, 12.0]
    V = b.ps["V0"]

    def at(wind):
        p = args["p"].copy()
        p[V] = wind
        return dict(args, p=p)

    expect = {w: _dm(s(**at(w)))["x"] for w in winds}
    got, errors = {}, []

    def work(w):
        try:
            for _ in range(3):
                got[w] = s.evaluate(at(w))["x"]
        except Exception as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(w,)) for w in winds]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for w in winds:
        np.testing.assert_array_equal(got[w], expect[w], err_msg=str(w))
    np.testing.assert_array_equal(s.evaluate(args)["x"], ref)
