"""The batch path of solve_many/surface: vectorised float Newton, same roots as solve().

``BEMTModel.solve_many`` solves every (point, sector, station) φ of a chunk at once
with :func:`rotoropt.analysis.reference.newton_phi` and accepts a point only when every root
passes :func:`rotoropt.analysis.reference.largest_root_check`. These tests hold it to the
single-point path (CasADi Newton, else bracketing) and to bracketing itself on the
bundled IEA-15 rotor, and check the pieces it is built from.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO
from rotors import synthetic_rotor

from rotoropt.analysis import reference
from rotoropt.analysis.floatpolar import PiecewiseCubic
from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel, surface
from rotoropt.bemt import Closure
from rotoropt.errors import InputError
from rotoropt.formats.turbine import load_turbine

IEA15_TOML = REPO / "problems" / "turbines" / "IEA-15-240-RWT.toml"
WIND = 10.0


@pytest.fixture(scope="module")
def iea15():
    return load_turbine(IEA15_TOML)


@pytest.fixture(scope="module", params=["flat", "tilted"])
def model(request, iea15):
    if request.param == "flat":
        return BEMTModel(iea15, AnalysisOptions(tilt=False, shear=False))
    return BEMTModel(iea15)  # tilt 6°, precone 4°, shear: 4 sectors


def _grid(model, tsr, pitch):
    lam, th = np.meshgrid(tsr, pitch, indexing="ij")
    rpm = lam.ravel() * WIND / model.rotor_radius / RPM
    return np.full(rpm.size, WIND), rpm, th.ravel()


def _batch_phi(model, wind, rpm, pitch):
    idx = np.arange(wind.size)
    guess = np.stack([model.cold_guess(wind[i], rpm[i] * RPM) for i in idx], 1)
    ok, phi, _ = model._batch_float(idx, guess, wind, rpm, pitch)
    return ok, phi


def test_batch_matches_single_point_solves_and_bracketing(model):
    """≥ 20 surface points: C_P and φ as solve() gives them, φ as bracketing gives it."""
    n_sec = model.n_sectors
    tsr = np.array([3.0, 5.0, 7.5, 9.0, 11.0, 13.5]) if n_sec == 1 else np.array([4.0, 7.5, 12.0])
    pitch = np.array([-4.0, 0.0, 3.0, 8.0, 15.0, 24.0, 30.0]) if n_sec == 1 else \
        np.array([-3.0, 0.0, 6.0, 12.0, 20.0, 28.0, 30.0])
    wind, rpm, pitch_deg = _grid(model, tsr, pitch)
    assert wind.size >= 20
    batch = model.solve_many(wind, rpm, pitch_deg)
    ok, phi = _batch_phi(model, wind, rpm, pitch_deg)
    assert ok.sum() >= 20  # the float Newton path itself is what is tested
    for j in range(wind.size):
        r = model.solve(wind[j], rpm[j], pitch_deg[j])
        assert batch.converged[j] == r.converged and batch.windmill[j] == r.windmill
        assert batch.cp[j] == pytest.approx(r.cp, rel=0, abs=1e-10)
        assert batch.ct[j] == pytest.approx(r.ct, rel=0, abs=1e-10)
        assert batch.thrust[j] == pytest.approx(r.thrust, rel=1e-10)
        assert batch.root_flap_moment[j] == pytest.approx(r.root_flap_moment, rel=1e-9)
        if ok[j]:
            np.testing.assert_allclose(phi[:, j], r.phi_points, rtol=0, atol=1e-10)
            ctx = model.numeric_context(wind[j], rpm[j] * RPM, np.radians(pitch_deg[j]))
            ref = reference.solve_phi(ctx)
            assert np.all(ref.region == reference.WINDMILL)
            np.testing.assert_allclose(phi[:, j], ref.phi, rtol=0, atol=1e-10)


def test_surface_is_solve_many_reshaped(model):
    tsr, pitch = np.array([5.0, 9.0]), np.array([0.0, 10.0, 20.0])
    s = surface(model, tsr, pitch, WIND)
    b = model.solve_many(*_grid(model, tsr, pitch))
    np.testing.assert_array_equal(s.cp.ravel(), b.cp)
    assert s.converged.all()


def test_float_totals_match_the_casadi_totals(model):
    wind, rpm, pitch = _grid(model, np.array([4.0, 8.0, 12.0]), np.array([0.0, 9.0]))
    ok, phi = _batch_phi(model, wind, rpm, pitch)
    assert ok.all()
    om, th = rpm * RPM, np.radians(pitch)
    ctx = model._batch_context(wind, om, th)
    tot = model._float_totals(phi.T.ravel(), ctx, om, th)
    for j in range(wind.size):
        p = model.parameters(wind[j], om[j], th[j])
        ref = np.array([float(x) for x in model.totals_function(phi[:, j], p)])
        np.testing.assert_allclose(tot[:, j], ref, rtol=1e-11, atol=1e-6)


def test_newton_phi_converges_and_stays_on_the_windmill_interval(model):
    wind, rpm, pitch = _grid(model, np.array([2.0, 7.0, 14.5]), np.array([-5.0, 0.0, 30.0]))
    om, th = rpm * RPM, np.radians(pitch)
    ctx = model._batch_context(wind, om, th)
    # a poor start: everything at the top of the interval, and one non-finite value
    phi0 = np.full(ctx.vx.size, np.pi / 2)
    phi0[0] = np.nan
    sol = reference.newton_phi(ctx, phi0)
    assert np.all((sol.phi > 0) & (sol.phi <= np.pi / 2))
    good = np.abs(sol.residual) < 1e-13
    assert good.mean() > 0.9
    res = ctx.state(sol.phi).residual
    np.testing.assert_array_equal(np.abs(res[good]) < 1e-13, True)


def test_newton_phi_budget_is_honest():
    """Stopped early, the reported residual is the residual at the returned φ."""
    m = BEMTModel(synthetic_rotor())
    ctx = m.numeric_context(8.0, 1.2, 0.0)
    sol = reference.newton_phi(ctx, np.full(ctx.vx.size, 1.5), max_iter=1)
    np.testing.assert_allclose(sol.residual, ctx.state(sol.phi).residual,
                               rtol=0, atol=1e-15)
    assert np.any(np.abs(sol.residual) > 1e-13)


@pytest.mark.parametrize("cascade", [False, True])
def test_grouped_largest_root_check_equals_the_plain_one(iea15, cascade):
    """Sharing the inflow-free part of R(φ) within a pitch changes no decision or value."""
    model = BEMTModel(iea15, AnalysisOptions(closure=Closure(cascade=cascade)))
    wind, rpm, pitch = _grid(model, np.array([3.0, 6.0, 9.0, 12.0]), np.array([0.0, 0.0, 5.0]))
    om, th = rpm * RPM, np.radians(pitch)
    ctx = model._batch_context(wind, om, th)
    sol = reference.newton_phi(ctx, np.full(ctx.vx.size, 0.3))
    m = model.stations.s.size
    _, pid = np.unique(th, return_inverse=True)
    groups = np.repeat(pid, m) * m + np.tile(np.arange(m), wind.size)
    # a root nudged off, so that both outcomes occur
    phi = sol.phi.copy()
    phi[::7] += 1e-3
    plain = reference.largest_root_check(ctx, phi)
    grouped = reference.largest_root_check(ctx, phi, groups=groups)
    np.testing.assert_array_equal(plain, grouped)
    assert plain.any() and not plain.all()
    if not cascade:
        grid = np.linspace(reference.EPS, np.pi / 2, 48)
        jj, gg = np.nonzero(np.ones((phi.size, 48), bool))
        shared = reference._grid_residuals(ctx, grid, jj, gg, groups, 48)
        direct = ctx.subset(jj).state(grid[gg]).residual
        fin = np.isfinite(direct)
        np.testing.assert_array_equal(np.isfinite(shared), fin)
        np.testing.assert_allclose(shared[fin], direct[fin], rtol=1e-13, atol=1e-15)
        np.testing.assert_array_equal(np.sign(shared[fin]), np.sign(direct[fin]))


def test_piecewise_cubic_polar_equals_the_spline_table(iea15):
    table = BEMTModel(iea15).polars
    pieces = PiecewiseCubic(table)
    rng = np.random.default_rng(3)
    alpha = np.concatenate([rng.uniform(-7.0, 7.0, 20000), [-np.pi, np.pi, 0.0],
                            table.knots[3:-3]])
    sec = rng.integers(0, table.n_sections, alpha.size)
    cl0, cd0 = table.evaluate(alpha, sections=sec)
    cl1, cd1 = pieces(alpha, sec)
    np.testing.assert_allclose(cl1, cl0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd1, cd0, rtol=1e-12, atol=0)
    # broadcast over a (points, sections) array as SplineTable.evaluate does
    a2 = rng.uniform(-0.5, 0.5, (5, table.n_sections))
    np.testing.assert_allclose(pieces(a2, np.arange(table.n_sections))[0],
                               table.evaluate(a2)[0], rtol=0, atol=1e-12)


def test_initial_phi_starts_newton_but_proves_nothing(model):
    """solve_many(initial=...) from the points' own roots gives the same totals; from a
    spurious start (φ near 0, the a → 1 branch) the proof rejects that root and the point
    still ends on the largest-φ windmill root; a wrong shape is a clear error."""
    wind, rpm, pitch_deg = _grid(model, np.array([4.0, 8.0, 12.0]), np.array([-2.0, 5.0, 20.0]))
    ref = model.solve_many(wind, rpm, pitch_deg)
    exact = np.stack([model.solve(w, r, p).phi_points for w, r, p in zip(wind, rpm, pitch_deg)])
    warm = model.solve_many(wind, rpm, pitch_deg, initial=exact)
    assert warm.converged.all() and warm.windmill.all()
    np.testing.assert_allclose(warm.cp, ref.cp, rtol=0, atol=1e-12)
    spurious = model.solve_many(wind, rpm, pitch_deg, initial=np.full(exact.shape, 1e-4))
    assert spurious.converged.all() and spurious.windmill.all()
    np.testing.assert_allclose(spurious.cp, ref.cp, rtol=0, atol=1e-12)
    with pytest.raises(InputError):
        model.solve_many(wind, rpm, pitch_deg, initial=exact[:, :-1])
