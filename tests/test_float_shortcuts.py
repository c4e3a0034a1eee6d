"""The float evaluation of the BEMT equations in fewer numpy calls: the same floats.

On numbers :func:`rotoropt.bemt.station_state` reuses what it has already computed — the
heavy-loading root of a in 1/(1 − a), |sin φ| for both Prandtl factors, sin φ and cos φ
in the force coefficients, 4 F sin φ in k and k′ — skips the heavy branch where every
value is lightly loaded, and the analysis keeps the inflow geometry per model. Each
shortcut is held here bit for bit to the formula it replaces (so are those of a point's
result: the loads and totals without dispatch, the inflow without its ±0 terms), on corner cases (NaN, ±inf,
0, negative inflow, heavy loading, F = 0); on CasADi symbols none applies, so the
expressions (and the compiled code built from them) are the ones written in the equations.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from rotoropt import bemt, momentum
from rotoropt.bemt import Classical, Closure, Prandtl, WilsonWalker

RNG = np.random.default_rng(11)


def _corner(values: np.ndarray) -> np.ndarray:
    out = values.copy()
    out[:8] = [np.nan, np.inf, -np.inf, 0.0, -0.0, 1e-300, -1e-300, 1e300]
    return out


def _same(x, y) -> bool:
    x, y = np.asarray(x, float), np.asarray(y, float)
    # bit for bit, a NaN's payload and sign aside (numpy's vector loops and single floats
    # may carry either sign on a NaN): equal values with equal signs of zero
    num = ~np.isnan(x)
    return bool(np.array_equal(x, y, equal_nan=True)
                and np.array_equal(np.signbit(x[num]), np.signbit(y[num])))


@pytest.mark.parametrize("model", [WilsonWalker(), WilsonWalker(a_c=0.3), WilsonWalker(a_c=None),
                                   Classical(), Classical(a_c=None)])
def test_one_minus_a_inverse_from_a_is_the_formula(model):
    k = _corner(np.concatenate([RNG.uniform(-1.5, 0.6, 200), RNG.uniform(0.6, 50.0, 200)]))
    F = np.concatenate([RNG.uniform(0.0, 1.0, 396), [0.0, 1.0, np.nan, 0.5]])
    with np.errstate(all="ignore"):
        a = model.axial_induction(k, F)
        assert _same(model.one_minus_a_inverse(k, F, a), model.one_minus_a_inverse(k, F))
        # every value lightly loaded: the heavy branch is not evaluated, the floats the same
        light = np.abs(k[8:]) < 0.3
        kl, Fl = k[8:][light], F[8:][light]
        al = model.axial_induction(kl, Fl)
        assert _same(model.one_minus_a_inverse(kl, Fl, al), model.one_minus_a_inverse(kl, Fl))


def test_axial_induction_all_light_is_the_where():
    ww = WilsonWalker()
    with np.errstate(all="ignore"):
        for k in (RNG.uniform(-0.9, 0.6, 50), _corner(RNG.uniform(-0.9, 0.6, 50))):
            F = RNG.uniform(0.01, 1.0, k.size)
            b0, b1, b2 = ww.heavy_coefficients(F)
            full = np.where(k <= ww.k_switch(F), k / (1.0 + k),
                            momentum._heavy_root(bemt.ops(k), b0, b1, b2, F, k))
            assert _same(ww.axial_induction(k, F), full)
    # a scalar keeps its type (no shortcut on numbers that are not arrays)
    assert isinstance(ww.axial_induction(0.1, 0.9), np.ndarray)


def _prandtl_case():
    """B, R, R_hub, stations from hub to tip and angles with corner values."""
    B, R, Rh = 3, 120.0, 3.0
    s = np.concatenate([RNG.uniform(Rh, R, 300), [Rh, R, 0.5 * R]])
    return B, R, Rh, s, _corner(RNG.uniform(-3.5, 3.5, s.size))


def test_prandtl_on_numbers_is_tip_times_hub():
    B, R, Rh, s, phi = _prandtl_case()
    loss = Prandtl()
    with np.errstate(all="ignore"):
        ref = loss.tip_factor(B, s, R, Rh, phi) * loss.hub_factor(B, s, R, Rh, phi)
        assert _same(loss.factor(B, s, R, Rh, phi), ref)
        assert _same(loss.factor(B, s, R, Rh, phi), bemt.prandtl(B, R - s, s, phi)
                     * bemt.prandtl(B, s - Rh, Rh, phi))


def test_force_coefficients_with_given_sin_cos():
    phi = _corner(RNG.uniform(-3.5, 3.5, 300))
    cl, cd = RNG.normal(size=300), RNG.uniform(0.0, 1.5, 300)
    for drag in (True, False):
        with np.errstate(all="ignore"):
            a = bemt.force_coefficients(cl, cd, phi, drag)
            b = bemt.force_coefficients(cl, cd, phi, drag, (np.sin(phi), np.cos(phi)))
        assert all(_same(x, y) for x, y in zip(a, b))


def test_loads_and_totals_on_numbers_are_the_formulas():
    """distributed_loads as q (c_n, c_t), rotor_totals' weighted sums (weighted_sum's
    ndarray.dot) as the @ product, the sector mean as its sum over the count:
    bit for bit, on corner values, one point (1-D) and many (rows)."""
    n = 300
    phi = _corner(RNG.uniform(-3.5, 3.5, n))
    cl, cd = _corner(RNG.normal(size=n))[::-1], RNG.uniform(0.0, 1.5, n)
    W, chord = _corner(RNG.uniform(0.0, 90.0, n)), RNG.uniform(0.5, 5.0, n)
    with np.errstate(all="ignore"):
        got = bemt.distributed_loads(1.225, W, chord, cl, cd, phi)
        cn, ct = bemt.force_coefficients(cl, cd, phi, True)
        q = 0.5 * 1.225 * W**2 * chord
        assert _same(got[0], q * cn) and _same(got[1], q * ct)
    kw = dict(n_blades=3, w_thrust=RNG.uniform(0.0, 2.0, 49), w_torque=RNG.uniform(0.0, 60.0, 49))
    for rows in ((49,), (5, 49), (7, 49)):
        Np, Tp = RNG.normal(size=rows) * 1e4, _corner(RNG.normal(size=(int(np.prod(rows)),)))
        Tp = Tp.reshape(rows)
        for flap in (None, RNG.uniform(0.0, 3e3, 49)):
            with np.errstate(all="ignore"):
                got = bemt.rotor_totals(Np, Tp, **kw, w_flap=flap, xi=0.1, omega=0.8)
                T, Q = 3 * (Np @ kw["w_thrust"]), 3 * (Tp @ kw["w_torque"])
            assert _same(got[0], T) and _same(got[1], Q) and _same(got[2], 0.8 * Q)
            assert np.asarray(got[0]).dtype == np.asarray(T).dtype
    # the quadratures and sector means of a point's result
    M = RNG.uniform(0.0, 3e3, (51, 49))
    for sectors in (2, 4, 8):
        X = RNG.normal(size=(12, sectors * 49)) * 10.0 ** RNG.uniform(-3, 6, (12, 1))
        X[9, :8] = _corner(X[9, :8])
        with np.errstate(all="ignore"):
            mean = X.reshape(12, sectors, 49).mean(axis=1)
            assert _same(np.add.reduce(X[8:10].reshape(2, sectors, 49), 1) / sectors,
                         mean[8:10])
            assert _same(M.dot(mean[8]), M @ mean[8]) and _same(M.dot(mean[9]), M @ mean[9])


def _station_record(n):
    from types import SimpleNamespace

    s = RNG.uniform(4.0, 118.0, n)
    chord = RNG.uniform(0.5, 5.0, n)
    return SimpleNamespace(B=3, R=120.0, R_hub=3.0, s=s, chord=chord,
                           twist=RNG.uniform(-0.1, 0.3, n), elastic_twist=np.zeros(n),
                           sigma=bemt.solidity(3, chord, s), cone=RNG.uniform(0.0, 0.1, n),
                           alpha_stall=np.full(n, 0.25), thickness=np.full(n, 0.3))


def _thin_polar(alpha):
    return 2 * np.pi * np.sin(alpha), 0.01 + 0.0 * alpha


@pytest.mark.parametrize("closure", [Closure(), Closure(precone_closure="seed"),
                                     Closure(drag_in_induction=False),
                                     Closure(momentum=Classical()),
                                     Closure(wake_rotation=False), Closure(cascade=True)],
                         ids=["default", "seed", "no-drag", "classical", "no-swirl", "cascade"])
def test_station_state_on_numbers_is_the_written_formula(closure):
    """station_state on numbers against k, k′, a and R formed as written (A.71–A.76)."""
    n = 400
    st = _station_record(n)
    phi = _corner(RNG.uniform(-0.8, 1.7, n))
    vx = np.concatenate([RNG.uniform(-2.0, 12.0, n - 4), [0.0, np.inf, 1.0, 1.0]])
    vy = np.concatenate([RNG.uniform(-5.0, 90.0, n - 4), [1.0, 1.0, 0.0, np.nan]])
    pitch = RNG.uniform(-0.1, 0.5, n)
    with np.errstate(all="ignore"):
        x = bemt.station_state(phi, st=st, polar=_thin_polar, closure=closure, pitch=pitch,
                               vx=vx, vy=vy)
        lean = bemt.station_state(phi, st=st, polar=_thin_polar, closure=closure,
                                  pitch=pitch, vx=vx, vy=vy, speed=False)
        if closure.cascade:
            assert lean.ap is None and lean.W is None
            return  # the cascade's second pass reads the first; the rest is checked below
        sp, cp = np.sin(phi), np.cos(phi)
        cn, ct = bemt.force_coefficients(x.cl, x.cd, phi, closure.drag_in_induction)
        F = closure.loss.tip_factor(st.B, st.s, st.R, st.R_hub, phi) * closure.loss.hub_factor(
            st.B, st.s, st.R, st.R_hub, phi)
        if closure.precone_closure == "seed":
            kt, kq = np.cos(st.cone), 1.0 / np.cos(st.cone)
        else:
            kt, kq = 1.0, 1.0
        k = st.sigma * cn * kt / (4.0 * F * sp * sp)
        kp = st.sigma * ct * kq / (4.0 * F * sp * cp)
        mom = closure.momentum
        a = mom.axial_induction(k, F)
        inv = (mom.one_minus_a_inverse(k, F) if isinstance(mom, WilsonWalker)
               else 1.0 / (1.0 - mom.axial_induction(k, F)) + 0.0 * np.sin(k))
        frac = mom.swirl_fraction(kp, a, F) if closure.wake_rotation else 0.0 * kp
        R = sp * inv - cp * (1.0 - frac) / (vy / vx)
        ap = frac / (1.0 - frac)
        W = np.sqrt((vx * (1.0 - a)) ** 2 + (vy * (1.0 + ap)) ** 2)
    for name, ref in (("F", F), ("k", k), ("kp", kp), ("a", a), ("residual", R), ("ap", ap),
                      ("W", W)):
        assert _same(getattr(x, name), ref), name
    for name in ("residual", "a", "F", "k", "kp", "alpha", "cl", "cd"):
        assert _same(getattr(lean, name), getattr(x, name)), name
    assert lean.ap is None and lean.W is None


def test_symbols_keep_the_written_expressions():
    """No shortcut reaches CasADi: the expressions are those of the formulas as written."""
    k, F, a = ca.SX.sym("k"), ca.SX.sym("F"), ca.SX.sym("a")
    for mom in (WilsonWalker(), Classical()):
        assert ca.is_equal(mom.one_minus_a_inverse(k, F, a), mom.one_minus_a_inverse(k, F), 40)
    phi, s = ca.SX.sym("phi"), ca.SX.sym("s")
    loss = Prandtl()
    ref = loss.tip_factor(3, s, 120.0, 3.0, phi) * loss.hub_factor(3, s, 120.0, 3.0, phi)
    assert ca.is_equal(loss.factor(3, s, 120.0, 3.0, phi), ref, 40)
    # the residual of one symbolic station: the same as k, k′, a and R formed as written
    st = _station_record(1)
    sym = dict(vars(st))
    sym.update(s=s, sigma=ca.SX.sym("sigma"))
    from types import SimpleNamespace

    rec = SimpleNamespace(**sym)
    vx, vy = ca.SX.sym("vx"), ca.SX.sym("vy")
    x = bemt.station_state(phi, st=rec, polar=lambda al: (2 * np.pi * ca.sin(al), 0.01 + 0 * al),
                           closure=Closure(), pitch=0.1, vx=vx, vy=vy)
    sp = ca.sin(phi)
    cn, _ = bemt.force_coefficients(x.cl, x.cd, phi, True)
    Fx = loss.tip_factor(3, s, rec.R, rec.R_hub, phi) * loss.hub_factor(3, s, rec.R, rec.R_hub,
                                                                        phi)
    kk = rec.sigma * cn * 1.0 / (4.0 * Fx * sp * sp)
    assert ca.is_equal(x.k, kk, 60)
    f = ca.Function("f", [phi, s, rec.sigma, vx, vy], [x.residual, x.k, x.kp, x.a, x.W])
    g = ca.Function("g", [phi, s, rec.sigma, vx, vy], [x.residual])
    assert f.n_instructions() > g.n_instructions() > 0


def test_kept_inflow_geometry_is_wind_components():
    n = 60
    geo = dict(x_az=RNG.normal(size=n), y_az=RNG.normal(size=n), z_az=RNG.uniform(3, 120, n),
               cone=RNG.uniform(-0.1, 0.1, n))
    psi = RNG.uniform(0.0, 2 * np.pi, n)
    for tilt, yaw, shear in ((0.0, 0.0, 0.0), (0.1, 0.0, 0.2), (0.087, 0.3, 0.14), (0.0, -0.2, 0.0)):
        kw = dict(tilt=tilt, yaw=yaw, hub_height=150.0, shear=shear)
        g = bemt.inflow_geometry(psi, **geo, **kw)
        for V, om in ((10.0, 0.8), (np.full(n, 3.3), np.full(n, 0.0)), (25.0, 1.2)):
            a = bemt.wind_components(V, om, psi, **geo, **kw)
            b = bemt.wind_components(V, om, 0.0, x_az=None, y_az=None, z_az=None, cone=None,
                                     geometry=g)
            assert _same(a[0], b[0]) and _same(a[1], b[1])
    # symbolic wind and rotor speed: the same expressions
    V, om = ca.MX.sym("V"), ca.MX.sym("om")
    a = bemt.wind_components(V, om, psi, **geo, tilt=0.1, shear=0.2)
    b = bemt.wind_components(V, om, 0.0, x_az=None, y_az=None, z_az=None, cone=None,
                             geometry=bemt.inflow_geometry(psi, **geo, tilt=0.1, shear=0.2))
    fa = ca.Function("fa", [V, om], list(a))
    fb = ca.Function("fb", [V, om], list(b))
    assert fa.n_instructions() == fb.n_instructions()
    for x, y in zip(fa(9.0, 0.7), fb(9.0, 0.7)):
        assert _same(np.array(x), np.array(y))


def _wind_formula(V, omega, g):
    # wind_components' formula on kept geometry, every term written
    Vs = V * g.shear if g.shear is not None else V + g.zero
    return Vs * g.normal - omega * g.y_az * g.sin_cone, Vs * g.tangential + omega * g.z_az


def test_wind_components_without_zero_terms_is_the_formula():
    """Without sweep the rotation's share of Vx is ±0 at every station, without tilt and
    yaw the wind's share of Vy: left out on positive V and Ω, the same floats (signs of
    zero included) — at tiny, subnormal and huge speeds, cones of either sign and ±0."""
    n = 40
    cone = RNG.uniform(-0.1, 0.1, n)
    cone[:5] = [-0.0, 0.0, -0.05, 1e-300, -1e-300]
    y_az = np.zeros(n)
    y_az[::3] = -0.0
    z_az = RNG.uniform(3.0, 120.0, n)
    z_az[:2] = [1e-320, 5e-324]  # Ω z_az underflows to +0
    geo = dict(x_az=RNG.normal(size=n), y_az=y_az, z_az=z_az, cone=cone)
    psi = RNG.uniform(0.0, 2 * np.pi, n)
    psi[:4] = [0.0, np.pi, 0.5 * np.pi, 1.5 * np.pi]
    seen = set()
    for azimuth in (0.0, psi):
        for tilt, yaw, shear in ((0.0, 0.0, 0.0), (0.0, 0.0, 0.2), (0.1, 0.0, 0.0),
                                 (0.087, 0.0, 0.14), (0.0, 0.3, 0.0)):
            g = bemt.inflow_geometry(azimuth, **geo, tilt=tilt, yaw=yaw, hub_height=150.0,
                                     shear=shear)
            seen.add((g.sweep_free, g.axial))
            assert g.sweep_free  # no sweep anywhere: always
            # (at ψ = 0 a tilt has no tangential share either)
            assert g.axial == (tilt == 0.0 and yaw == 0.0 or np.ndim(azimuth) == 0 and yaw == 0)
            full = dataclasses.replace(g, sweep_free=False, axial=False)
            for V in (1e-300, 0.1, 10.0, np.float64(11.4), 99.0, 9e99):
                for om in (5e-324, 1e-300, 0.7, np.float64(1.2), 1e300, 0.0, -0.0):
                    with np.errstate(all="ignore"):
                        got = bemt.wind_components(V, om, 0.0, x_az=None, y_az=None, z_az=None,
                                                   cone=None, geometry=g)
                        ref = _wind_formula(V, om, full)
                    assert _same(got[0], ref[0]) and _same(got[1], ref[1]), (V, om)
                    assert np.shape(got[0]) == np.shape(ref[0]) == (n,)
    assert seen == {(True, True), (True, False)}
    # swept stations: neither term is ±0, nothing left out
    g = bemt.inflow_geometry(psi, **(geo | {"y_az": RNG.normal(size=n)}))
    assert not g.sweep_free and g.axial
    # unbounded geometry: no shortcut (V + 0·height is V only for finite heights)
    with np.errstate(all="ignore"):
        bad = bemt.inflow_geometry(0.0, **(geo | {"x_az": _corner(RNG.normal(size=n))}),
                                   tilt=0.1)
    assert not bad.sweep_free and not bad.axial


def test_heavy_root_on_numbers_is_the_formula():
    k = _corner(RNG.uniform(-2.0, 60.0, 300))
    F = np.concatenate([RNG.uniform(0.0, 1.0, 297), [0.0, 1.0, np.nan]])
    for mom in (WilsonWalker(), Classical()):
        c2h, c1h, c0h = mom.heavy_coefficients(F)
        with np.errstate(all="ignore"):
            c2, c1, c0 = c2h - 4.0 * F * k, c1h + 8.0 * F * k, c0h - 4.0 * F * k
            denom = -c1 - np.sqrt(np.maximum(c1**2 - 4.0 * c2 * c0, 0.0))
            ref = 2.0 * c0 / np.where(np.abs(denom) > 1e-300, denom, -1e-300)
            assert _same(momentum._heavy_root(bemt.ops(k), c2h, c1h, c0h, F, k), ref)


@pytest.mark.parametrize("model", [WilsonWalker(), WilsonWalker(a_c=0.3), WilsonWalker(a_c=None),
                                   Classical(), Classical(a_c=None)])
def test_induction_on_numbers_is_a_and_its_inverse(model):
    """a and 1/(1 − a) together: the floats of axial_induction and one_minus_a_inverse —
    many heavily loaded values (numpy), none, and a few (taken one float at a time)."""
    k = _corner(np.concatenate([RNG.uniform(-1.5, 0.6, 200), RNG.uniform(0.6, 50.0, 200)]))
    F = np.concatenate([RNG.uniform(0.0, 1.0, 396), [0.0, 1.0, np.nan, 0.5]])
    light = RNG.uniform(-0.3, 0.3, 300)
    few = light.copy()
    few[[0, 7, 150, 299]] = [0.9, 45.0, 1.0 / 0.6 * 0.4 + 1e-12, np.nan]  # past k_switch
    few2 = _corner(RNG.uniform(-0.3, 0.3, 300))  # NaN, ±inf, 1e300 among the light ones
    Fl = np.concatenate([RNG.uniform(0.0, 1.0, 297), [0.0, 1.0, 1e-300]])
    with np.errstate(all="ignore"):
        for kk, FF in ((k, F), (light, Fl), (few, Fl), (few2, Fl), (few2, F[:300])):
            a, inv = model.induction(kk, FF)
            assert _same(a, model.axial_induction(kk, FF))
            assert _same(inv, model.one_minus_a_inverse(kk, FF))
    if isinstance(model, WilsonWalker) and model.a_c is not None:
        assert 0 < np.count_nonzero(few > model.k_switch(Fl)) <= momentum.FEW_HEAVY


def test_prandtl_from_kept_terms_is_tip_times_hub():
    B, R, Rh, s, phi = _prandtl_case()
    loss = Prandtl()
    with np.errstate(all="ignore"):
        ref = bemt.prandtl(B, R - s, s, phi) * bemt.prandtl(B, s - Rh, Rh, phi)
        terms = bemt.prandtl_terms(B, s, R, Rh)
        assert _same(loss.factor(B, s, R, Rh, phi, terms=terms), ref)
        assert _same(loss.factor(B, s, R, Rh, phi, sin_phi=np.sin(phi), terms=terms), ref)
        assert _same(loss.factor(B, s, R, Rh, phi, sin_phi=np.sin(phi)), ref)
    # the other loss models take the same keywords and ignore them
    for other in (bemt.Xu(), bemt.NoLoss(), Prandtl(hub=False)):
        with np.errstate(all="ignore"):
            assert _same(other.factor(B, s, R, Rh, phi, sin_phi=np.sin(phi), terms=terms),
                         other.factor(B, s, R, Rh, phi))


def test_inflow_ratio_given_as_vy_with_unit_vx():
    """vx = 1.0 (a float) passes vy on as λ_r: vy / 1.0 is vy, the same floats."""
    n = 300
    st = _station_record(n)
    phi = _corner(RNG.uniform(-0.8, 1.7, n))
    lam = np.concatenate([RNG.uniform(-5.0, 90.0, n - 3), [0.0, np.inf, np.nan]])
    with np.errstate(all="ignore"):
        for closure in (Closure(), Closure(momentum=Classical())):
            one = bemt.station_state(phi, st=st, polar=_thin_polar, closure=closure, pitch=0.1,
                                     vx=1.0, vy=lam)
            ones = bemt.station_state(phi, st=st, polar=_thin_polar, closure=closure,
                                      pitch=0.1, vx=np.ones(n), vy=lam)
            for name in ("residual", "a", "ap", "F", "k", "kp", "W"):
                assert _same(getattr(one, name), getattr(ones, name)), name
