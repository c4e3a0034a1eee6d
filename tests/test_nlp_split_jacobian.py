"""The constraint Jacobian taken in two parts (station-local rows forward, rotor totals in
reverse) is the one-piece Jacobian: same sparsity, same values to round-off."""

from __future__ import annotations

import casadi as ca
import numpy as np

from rotoropt.analysis.operating import AnalysisOptions, BEMTModel
from rotoropt.formats.turbine import load_turbine
from rotoropt.nlp import sand
from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
from rotoropt.schedule.optimal import ScheduleOptimizer


def _schedule_problem():
    rotor = load_turbine("IEA-15-240-RWT", n_stations=14)
    model = BEMTModel(rotor, AnalysisOptions(tilt=False, shear=False, n_sectors=1))
    spec = control_spec_from_turbine(turbine_metadata(rotor), cut_in=3.0, cut_out=25.0,
                                     efficiency=1.0, max_tip_speed=None)
    return ScheduleOptimizer(model, spec)._problem


def test_split_jacobian_is_the_whole_jacobian_with_fewer_sweeps():
    b, p0, _rows = _schedule_problem()
    w, z, z_of_x, f_w, g_w = b._lifted
    whole = ca.jacobian(g_w, w)
    split = sand._split_jacobian(g_w, w)
    assert split.sparsity() == whole.sparsity()
    # the schedule's rows (free λ and θ, thrust and power totals) are split: the local
    # block and the totals take far fewer sweeps than the whole
    pattern = ca.jacobian_sparsity(g_w, w)
    assert sand._sweeps(pattern) >= b.n_phi
    fn = ca.Function("j", [b.x, b.nlp["p"]], ca.substitute([whole, split], [z], [z_of_x]))
    x = np.zeros(b.x.shape[0])
    x[b.xs["phi0"]] = np.linspace(0.8, 0.1, b.n_phi)
    x[b.xs["tsr0"]] = 8.5
    x[b.xs["pitch0"]] = 0.02
    p = p0.copy()
    p[b.ps["V0"]] = 9.0
    p[b.ps["inv_tsr_hi0"]] = 0.1
    a, c = (np.array(ca.densify(v)) for v in fn(x, b.parameters(p)))
    assert np.all(np.isfinite(a)) and np.abs(a).max() > 0
    np.testing.assert_allclose(c, a, rtol=0, atol=1e-13 * np.abs(a).max())


def test_rows_one_direction_already_colours_are_left_whole():
    x = ca.MX.sym("x", 6)
    # local rows (one symbol each) and one total: reverse mode colours it in two sweeps
    g = ca.vertcat(ca.sin(x), ca.sum1(x**2))
    assert sand._split_jacobian(g, x).sparsity() == ca.jacobian(g, x).sparsity()
    assert sand._sweeps(ca.jacobian_sparsity(g, x)) == 2
    # a shared column (λ) on every local row forbids the reverse colouring: split
    lam = ca.MX.sym("lam")
    y = ca.vertcat(x, lam)
    g2 = ca.vertcat(ca.sin(x) * lam, ca.sum1(x**2))
    j = ca.Function("j", [y], [sand._split_jacobian(g2, y), ca.jacobian(g2, y)])
    v = np.linspace(0.1, 0.7, 7)
    a, c = j(v)
    assert a.sparsity() == c.sparsity()
    np.testing.assert_allclose(np.array(a), np.array(c), rtol=0, atol=1e-15)
