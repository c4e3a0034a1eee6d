"""The compiled station kernel: the float equations exactly, the same numbers compiled or not.

The kernel (:mod:`rotoropt.analysis.kernel`) drives the single-point Newton; every root it
finds is still proven in floats (largest-root check), so these tests compare it with the
float residual, with CasADi's virtual machine, with bracketing, and check that the
largest-root proof from kept per-pitch grid residuals decides exactly as a fresh scan.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from rotors import synthetic_rotor

import rotoropt as ro
from rotoropt import compiled
from rotoropt.analysis import kernel, reference
from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel, surface
from rotoropt.bemt import Closure

TSR = np.array([3.0, 5.0, 7.0, 8.5, 10.0, 12.0])
PITCH = np.array([-2.0, 0.0, 4.0, 12.0])


def _iea15(tilted: bool) -> BEMTModel:
    t = ro.load_turbine("IEA-15-240-RWT")
    if tilted:
        return BEMTModel(t, AnalysisOptions(n_sectors=4))
    return BEMTModel(dataclasses.replace(t, precone_deg=0.0, tilt_deg=0.0),
                     AnalysisOptions(shear=False))


@pytest.fixture(scope="module", params=["flat", "tilted"])
def model(request):
    return _iea15(request.param == "tilted")


def _rpm(model, tsr, wind=10.0):
    return tsr * wind / model.rotor_radius / RPM


def test_kernel_is_the_float_residual_and_its_exact_slope(model):
    ev = model._evaluator
    assert ev is not None
    ctx = model.numeric_context(10.0, _rpm(model, 7.0) * RPM, np.radians(1.0))
    rng = np.random.default_rng(3)
    phi = rng.uniform(0.02, 1.5, ctx.size)
    out = ev.evaluate(phi, np.radians(1.0), ctx.vx, ctx.vy)
    st = ctx.state(phi)
    for name in ("residual", "a", "ap", "F", "k", "alpha", "cl", "cd", "W"):
        np.testing.assert_allclose(out[kernel.ROW[name]], getattr(st, name), rtol=1e-13,
                                   atol=1e-13, err_msg=name)
    h = 1e-6
    fd = (ctx.state(phi + h).residual - ctx.state(phi - h).residual) / (2 * h)
    np.testing.assert_allclose(out[kernel.ROW["slope"]], fd, rtol=1e-5, atol=1e-6)


def test_newton_roots_agree_with_bracketing(model):
    """Newton (the kernel) vs the float bracketing reference on 24 points: ≤ 1e-8 in φ."""
    compared = 0
    for tsr in TSR:
        for pitch in PITCH:
            r = model.solve(10.0, _rpm(model, tsr), pitch)
            ref = reference.solve_phi(model.numeric_context(10.0, _rpm(model, tsr) * RPM,
                                                            np.radians(pitch)))
            assert r.converged
            wm = ref.region == reference.WINDMILL
            assert r.windmill == bool(wm.all())
            np.testing.assert_allclose(r.phi_points[wm], ref.phi[wm], rtol=0, atol=1e-8)
            compared += 1
    assert compared >= 20


def _vm_model(tilted: bool) -> BEMTModel:
    compiled.set_enabled(False)
    try:
        m = _iea15(tilted)
        assert not m._evaluator.kernel.is_compiled
    finally:
        compiled.set_enabled(None)
    return m


@pytest.mark.parametrize("tilted", [False, True], ids=["flat", "tilted"])
def test_compiled_and_virtual_machine_give_the_same_numbers(tilted):
    fast = _iea15(tilted)
    assert fast._evaluator.kernel.is_compiled
    vm = _vm_model(tilted)
    for tsr, pitch in ((7.55, 0.0), (4.0, 8.0), (11.0, -1.0)):
        a = fast.solve(10.0, _rpm(fast, tsr), pitch)
        b = vm.solve(10.0, _rpm(vm, tsr), pitch)
        np.testing.assert_allclose(a.phi_points, b.phi_points, rtol=0, atol=1e-12)
        assert abs(a.cp - b.cp) <= 1e-12 and a.windmill == b.windmill
    sa = surface(fast, TSR[::2], PITCH, 10.0)
    sb = surface(vm, TSR[::2], PITCH, 10.0)
    np.testing.assert_allclose(sa.cp, sb.cp, rtol=0, atol=1e-12)
    assert np.array_equal(sa.windmill, sb.windmill)


def test_without_a_compiler_the_virtual_machine_gives_the_numbers_with_one_warning(
        monkeypatch, tmp_path):
    ref = _iea15(False)
    expected = ref.solve(10.0, _rpm(ref, 7.55), 0.0)
    monkeypatch.setenv("ROTOROPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", "rotoropt-no-such-compiler")
    monkeypatch.setattr(compiled, "_LOADED", {})
    monkeypatch.setattr(compiled, "_WARNED", False)
    monkeypatch.setattr(kernel, "_KERNELS", {})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = _iea15(False)
        got = m.solve(10.0, _rpm(m, 7.55), 0.0)
        m.solve(10.0, _rpm(m, 9.0), 1.0)
        _iea15(True).solve(10.0, _rpm(m, 7.55), 0.0)
    ours = [w for w in caught if "rotoropt" in str(w.message)]
    assert len(ours) == 1 and "C compiler" in str(ours[0].message)
    assert not m._evaluator.kernel.is_compiled
    np.testing.assert_allclose(got.phi_points, expected.phi_points, rtol=0, atol=1e-12)
    assert got.cp == pytest.approx(expected.cp, abs=1e-12)
    assert not list(tmp_path.glob("*.so"))


def _corpus(model):
    """Candidate roots the proof must judge: the true root, every other sign change of R
    (smaller roots of stalled stations), φ → 0 (a → 1), φ just above and below the root,
    the propeller-brake and reversed regions, non-finite values, and high induction."""
    cases = []
    for tsr, pitch in ((2.0, 20.0), (5.0, 0.0), (9.0, -3.0), (14.0, -5.0), (18.0, 0.0),
                       (0.5, 45.0), (7.0, 85.0)):
        om, th = _rpm(model, tsr) * RPM, np.radians(pitch)
        ctx = model.numeric_context(10.0, om, th)
        ref = reference.solve_phi(ctx).phi
        fine = np.linspace(1e-6, np.pi / 2, 1201)
        with np.errstate(all="ignore"):
            vals = ctx.subset(np.tile(np.arange(ctx.size), fine.size)).state(
                np.repeat(fine, ctx.size)).residual.reshape(fine.size, ctx.size)
        change = (np.sign(vals[:-1]) * np.sign(vals[1:]) < 0) & np.isfinite(vals[:-1]) \
            & np.isfinite(vals[1:])
        others = np.where(change.any(axis=0), fine[:-1][np.argmax(change, axis=0)], ref)
        for phi in (ref, others, ref + 1e-3, ref - 1e-3, np.full(ctx.size, 1e-6),
                    np.full(ctx.size, 1e-3), np.full(ctx.size, -0.2), np.full(ctx.size, 2.0),
                    np.full(ctx.size, np.nan), np.full(ctx.size, np.pi / 2)):
            cases.append((ctx, th, phi))
    return cases


def test_largest_root_proof_from_kept_grid_residuals_decides_as_the_fresh_scan(model):
    decided = rejected = 0
    for ctx, th, phi in _corpus(model):
        fresh = reference.largest_root_check(ctx, phi, tol=np.inf)
        kept = reference.largest_root_check(ctx, phi, tol=np.inf,
                                            prefix=model._grid_prefix(th))
        assert np.array_equal(fresh, kept)
        # the single-point path: roots and the points above them through RootValues
        assert model._root_values is not None and model._root_values.matches(ctx)
        fused = reference.largest_root_check(ctx, phi, tol=np.inf, prefix=model._grid_prefix(th),
                                             values=model._root_values)
        assert np.array_equal(fresh, fused)
        for tol in (1e-9, 1e-12):  # the residual's size decides as well
            assert np.array_equal(
                reference.largest_root_check(ctx, phi, tol=tol),
                reference.largest_root_check(ctx, phi, tol=tol, prefix=model._grid_prefix(th),
                                             values=model._root_values))
        decided += fresh.size
        rejected += int((~fresh).sum())
    assert rejected > decided // 4  # the corpus holds plenty of roots the proof refuses


def test_one_point_proof_is_every_station_s_proof(model):
    """all_largest_roots (a point's proof: reductions, stopping at the first failed test)
    decides as largest_root_check(...).all() — on the corpus, and on the roots with one
    station's φ replaced by each of the corpus's refused values."""
    proven = refused = 0
    roots = {}
    for ctx, th, phi in _corpus(model):
        roots.setdefault(id(ctx), reference.solve_phi(ctx).phi)
        ref = roots[id(ctx)]
        cases = [phi]
        for j in (0, ctx.size // 2, ctx.size - 1):  # one station wrong, the others roots
            one = ref.copy()
            one[j] = phi[j]
            cases.append(one)
        for x in cases:
            for tol in (np.inf, 1e-9, 1e-12):
                each = reference.largest_root_check(ctx, x, tol=tol)
                point = reference.all_largest_roots(ctx, x, tol=tol,
                                                    prefix=model._grid_prefix(th),
                                                    values=model._root_values)
                assert point is bool(each.all())
                proven += point
                refused += not point
    assert proven > 10 and refused > 10


def test_grid_scan_shared_rows_decide_as_the_fresh_scan(model):
    """The kept grid prefix with one row per (pitch, station) shared by many stations, and the
    scan done once ahead of the proof (grid_changes, as solve_many does), decides every case
    of the corpus as the fresh scan; its last bracket is the one bracketing picks."""
    n = model.n_interior
    for ctx, th, phi in _corpus(model):
        fresh = reference.largest_root_check(ctx, phi, tol=np.inf)
        A, C = model._grid_prefix(th, tiled=False)
        rows = np.arange(ctx.size) % n
        scan = reference.grid_changes(A, C, rows, ctx.vy / ctx.vx)
        kept = reference.largest_root_check(ctx, phi, tol=np.inf, prefix=(A, C, rows),
                                            last=scan.last)
        assert np.array_equal(fresh, kept)
        ref = reference.solve_phi(ctx)
        found = ref.region == reference.WINDMILL
        assert np.array_equal(scan.last >= 0, found)
        grid = np.linspace(reference.EPS, np.pi / 2, 48)
        lo, hi = grid[scan.last[found]], grid[scan.last[found] + 1]
        assert np.all((ref.phi[found] >= lo) & (ref.phi[found] <= hi))
        g = scan.guess[found]
        ok = np.isfinite(g)
        assert np.all((g[ok] >= lo[ok]) & (g[ok] <= hi[ok]))


def test_prefix_needs_an_inflow_free_residual():
    m = BEMTModel(synthetic_rotor(n_stations=8),
                  AnalysisOptions(closure=Closure(cascade=True)))
    assert m._evaluator is None  # the cascade correction keeps the CasADi rootfinder
    assert m._grid_prefix(0.0) is None
    ctx = m.numeric_context(8.0, 1.0, 0.0)
    with pytest.raises(ValueError):
        reference.largest_root_check(ctx, np.full(ctx.size, 0.3), prefix=(None, None))


@pytest.mark.parametrize("tsr, pitch", [(7.55, 0.0), (3.0, 12.0), (12.0, -2.0), (1.0, 85.0)])
def test_compiled_steps_are_the_step_loop(model, tsr, pitch):
    """The compiled steps skip a block's remaining steps once none of its stations moves:
    the same φ and outputs as every step taken, bit for bit (and at stepping 0, one
    evaluation is the outputs at φ)."""
    ev = model._evaluator
    assert ev.kernel.is_compiled
    ctx = model.numeric_context(10.0, _rpm(model, tsr) * RPM, np.radians(pitch))
    x = np.arctan2(ctx.vx * (2.0 / 3.0), ctx.vy)
    th = np.radians(pitch)
    x0 = x.copy()
    for _ in range(kernel.NEWTON_STEPS):
        out = ev.evaluate(x, th, ctx.vx, ctx.vy)
        moving = np.abs(out[0]) >= kernel.NEWTON_TOL
        with np.errstate(all="ignore"):
            x = np.where(moving, kernel.newton_step(x, out[0], out[1]), x)
    want = ev.evaluate(x, th, ctx.vx, ctx.vy)
    got_x, got = ev.steps(x0, th, ctx.vx, ctx.vy)
    np.testing.assert_array_equal(got_x, x)
    np.testing.assert_array_equal(got, want)


def test_compiled_steps_do_not_depend_on_how_many_unknowns_a_call_holds(model):
    """The stations repeated past one call's capacity (several calls, the last one partly
    filled) and subsets of every size across a sub-block's end: each unknown's φ and
    outputs are those of the stations evaluated once, bit for bit."""
    ev = model._evaluator
    ctx = model.numeric_context(10.0, _rpm(model, 7.55) * RPM, 0.0)
    x0 = np.arctan2(ctx.vx * (2.0 / 3.0), ctx.vy)
    one_x, one = ev.steps(x0, 0.0, ctx.vx, ctx.vy)
    reps = kernel.CAPACITY // x0.size + 2
    assert reps * x0.size > kernel.CAPACITY
    many_x, many = ev.steps(np.tile(x0, reps), 0.0, np.tile(ctx.vx, reps), np.tile(ctx.vy, reps))
    np.testing.assert_array_equal(many_x, np.tile(one_x, reps))
    np.testing.assert_array_equal(many, np.tile(one, reps))
    full = ev.evaluate(x0, 0.0, ctx.vx, ctx.vy)
    for m in (1, kernel.SUB - 1, kernel.SUB, kernel.SUB + 1, 3 * kernel.SUB + 2):
        act = np.arange(x0.size)[-m:]
        got = ev.evaluate(x0[act], 0.0, ctx.vx[act], ctx.vy[act], ev.subset_index(x0.size, act))
        np.testing.assert_array_equal(got, full[:, act])
