"""The momentum balance of an annulus with heavy loading (A.35, A.38, A.44, A.45).

:class:`WilsonWalker` (the default: CCBlade's and AeroDyn's with Buhl's correction) and
:class:`Classical` give the axial induction a from the k-form parameter
k = σ' c_n κ_T / (4 F sin²φ) of :mod:`rotoropt.bemt`, the annulus thrust coefficient and
the swirl fraction a'/(1 + a'). Like every BEMT equation they work on floats, numpy arrays
and CasADi symbols alike (:mod:`rotoropt.symbolic`); :mod:`rotoropt.bemt` re-exports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rotoropt.symbolic import NUMPY, SCALAR, Expr, ops


def _sqrt_pos(m, x):
    return m.sqrt(m.fmax(x, 0.0))


@dataclass(frozen=True)
class WilsonWalker:
    """The Wilson–Walker (standard/advanced) model: C_T = 4 a F (1 − a) (A.38).

    Above ``a_c`` the thrust follows the A.45 quadratic, which meets the
    momentum curve in value and slope at a_c and gives C_T(1) = 2 (C¹ by
    construction; with a_c = 0.4 this is Buhl's correction). ``a_c=None``
    switches the heavy-loading correction off (pure momentum).
    """

    a_c: float | None = 0.4

    def heavy_coefficients(self, F: Expr) -> tuple[Expr, Expr, Expr]:
        ac = self.a_c
        b0 = 2.0 / (1.0 - ac) ** 2 - 4.0 * F
        b1 = 4.0 * F - 4.0 * ac / (1.0 - ac) ** 2
        b2 = 2.0 * ac**2 / (1.0 - ac) ** 2
        return b0, b1, b2

    def thrust_coefficient(self, a: Expr, F: Expr) -> Expr:
        """Annulus C_T(a) (A.38, A.45)."""
        m = ops(a, F)
        light = 4.0 * a * F * (1.0 - a)
        if self.a_c is None:
            return light
        b0, b1, b2 = self.heavy_coefficients(F)
        return m.where(a <= self.a_c, light, b0 * a**2 + b1 * a + b2)

    def k_switch(self, F: Expr) -> Expr:
        """k at which a reaches a_c."""
        return self.a_c / (1.0 - self.a_c) + 0.0 * F

    def axial_induction(self, k: Expr, F: Expr) -> Expr:
        """a from k = σ' c_n κ_T / (4 F sin²φ) (A.75 in k-form).

        Light loading: 4 a F (1 − a) = 4 F k (1 − a)², a = k / (1 + k).
        Heavy loading: B₀a² + B₁a + B₂ = 4 F k (1 − a)², the root in [a_c, 1].
        """
        m = ops(k, F)
        light = k / (1.0 + k)
        if self.a_c is None:
            return light
        low = k <= self.k_switch(F)
        if _all_light(m, low, light):
            return light
        b0, b1, b2 = self.heavy_coefficients(F)
        return m.where(low, light, _heavy_root(m, b0, b1, b2, F, k))

    def one_minus_a_inverse(self, k: Expr, F: Expr, a: Expr = None) -> Expr:
        """1/(1 − a): written as 1 + k in light loading, which has no pole at k = −1.

        ``a``: :meth:`axial_induction` of the same k and F if already computed; on
        numbers its heavy-loading root is then not solved again (the same floats: where
        the heavy branch is taken, ``a`` is that root)."""
        m = ops(k, F)
        light = 1.0 + k
        if self.a_c is None:
            return light
        if a is not None and not m.symbolic:
            low = k <= self.k_switch(F)
            return light if _all_light(m, low, light) else np.where(low, light, 1.0 / (1.0 - a))
        b0, b1, b2 = self.heavy_coefficients(F)
        heavy = 1.0 / (1.0 - _heavy_root(m, b0, b1, b2, F, k))
        return m.where(k <= self.k_switch(F), light, heavy)

    def induction(self, k: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """On numbers: (a, 1/(1 − a)), the floats of :meth:`axial_induction` and
        :meth:`one_minus_a_inverse`, with the loading test and 1 + k made once."""
        den = 1.0 + k
        light = k / den
        if self.a_c is None:
            return light, den
        low = k <= self.k_switch(F)
        if _all_light(NUMPY, low, light):
            return light, den
        heavy = _few_heavy(low, light, F)
        if heavy is not None:
            # a few heavily loaded values (a tip station's): their root one float at a time
            # (the same IEEE operations as on arrays) instead of twenty numpy calls
            a, inv = light.copy(), den.copy()
            ks, Fs = k[heavy].tolist(), F[heavy].tolist()
            roots, invs = [], []
            for kj, Fj in zip(ks, Fs):
                b0, b1, b2 = self.heavy_coefficients(Fj)
                aj = _heavy_root(SCALAR, b0, b1, b2, Fj, kj)
                roots.append(aj)
                invs.append(_inverse(1.0 - aj))
            a[heavy] = roots
            inv[heavy] = invs
            return a, inv
        b0, b1, b2 = self.heavy_coefficients(F)
        a = np.where(low, light, _heavy_root(NUMPY, b0, b1, b2, F, k))
        return a, np.where(low, den, 1.0 / (1.0 - a))

    def swirl_fraction(self, kp: Expr, a: Expr, F: Expr) -> Expr:
        """a'/(1 + a') from the tangential balance: k' (A.39)."""
        return kp


@dataclass(frozen=True)
class Classical:
    """The classical (Wilson) model: C_T = 4 a F (1 − a F) (A.35), C_M = 4 a'(1 − aF) λ_r (A.36).

    Reading used (see the notes on the seed): the blade sees the local
    induction a (tan φ and W use 1 − a), the annulus momentum uses aF. Heavy
    loading follows the A.44 quadratic: equal value and slope at a_c and
    C_T(1) = 2 (C¹ by construction).
    """

    a_c: float | None = 0.4

    def heavy_coefficients(self, F: Expr) -> tuple[Expr, Expr, Expr]:
        ac = self.a_c
        d = (1.0 - ac) ** 2
        a0 = (2.0 - 4.0 * F + 4.0 * F**2 * ac * (2.0 - ac)) / d
        a1 = (-4.0 * ac + 4.0 * F * (1.0 + ac**2) - 8.0 * F**2 * ac) / d
        a2 = 2.0 * ac**2 * (1.0 - 2.0 * F + 2.0 * F**2) / d
        return a0, a1, a2

    def thrust_coefficient(self, a: Expr, F: Expr) -> Expr:
        """Annulus C_T(a) (A.35, A.44)."""
        m = ops(a, F)
        light = 4.0 * a * F * (1.0 - a * F)
        if self.a_c is None:
            return light
        a0, a1, a2 = self.heavy_coefficients(F)
        return m.where(a <= self.a_c, light, a0 * a**2 + a1 * a + a2)

    def k_switch(self, F: Expr) -> Expr:
        """k at which a reaches a_c."""
        ac = self.a_c
        return ac * (1.0 - ac * F) / (1.0 - ac) ** 2

    def _light(self, m, k, F):
        # a (1 − aF) = k (1 − a)²  →  (k + F) a² − (2k + 1) a + k = 0, the root → 0 as k → 0
        return 2.0 * k / ((2.0 * k + 1.0) + _sqrt_pos(m, 1.0 + 4.0 * k * (1.0 - F)))

    def axial_induction(self, k: Expr, F: Expr) -> Expr:
        """a from k: the light-loading root of a (1 − aF) = k (1 − a)², A.44 above a_c."""
        m = ops(k, F)
        light = self._light(m, k, F)
        if self.a_c is None:
            return light
        a0, a1, a2 = self.heavy_coefficients(F)
        return m.where(k <= self.k_switch(F), light, _heavy_root(m, a0, a1, a2, F, k))

    def one_minus_a_inverse(self, k: Expr, F: Expr, a: Expr = None) -> Expr:
        """1/(1 − a); ``a``: :meth:`axial_induction` of the same k and F if already
        computed (on numbers it is then used, the same floats)."""
        m = ops(k, F)
        if a is None or m.symbolic:
            a = self.axial_induction(k, F)
        return 1.0 / (1.0 - a) + 0.0 * m.sin(k)

    def induction(self, k: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """On numbers: (a, 1/(1 − a)) as :meth:`axial_induction` and
        :meth:`one_minus_a_inverse` give them."""
        a = self.axial_induction(k, F)
        return a, self.one_minus_a_inverse(k, F, a)

    def swirl_fraction(self, kp: Expr, a: Expr, F: Expr) -> Expr:
        """a'/(1 + a') from C_M0 = 4 a'(1 − aF) λ_r: k' F (1 − a)/(1 − aF)."""
        return kp * F * (1.0 - a) / (1.0 - a * F)


def _all_light(m, low: Expr, light: Expr) -> bool:
    """On numbers: every value lightly loaded (``low``, the light branch's condition, true
    everywhere), so the heavy branch need not be evaluated — ``where(low, light, heavy)``
    would be ``light``, the same floats. Always False on symbols (their expression keeps
    both branches)."""
    return (not m.symbolic and isinstance(low, np.ndarray) and low.shape == np.shape(light)
            and bool(low.all()))


#: Up to this many heavily loaded values :meth:`WilsonWalker.induction` takes one at a time.
FEW_HEAVY = 24


def _few_heavy(low, light, F) -> np.ndarray | None:
    """The indices of the values not lightly loaded (``low`` false; NaN included) if a 1-D
    array holds at most :data:`FEW_HEAVY` of them, else None."""
    if not (isinstance(low, np.ndarray) and low.ndim == 1 and low.shape == np.shape(light)
            and np.shape(F) == low.shape):
        return None
    heavy = np.flatnonzero(~low)
    return heavy if heavy.size <= FEW_HEAVY else None


def _inverse(x: float) -> float:
    """1/x on one float as numpy divides (±inf at ±0, no exception)."""
    return 1.0 / x if x != 0.0 else math.copysign(math.inf, x)


def _heavy_root(m, c2h, c1h, c0h, F, k):
    """Root in [a_c, 1] of c2h a² + c1h a + c0h = 4 F k (1 − a)², in a stable form."""
    if m.symbolic:
        c2 = c2h - 4.0 * F * k
        c1 = c1h + 8.0 * F * k
        c0 = c0h - 4.0 * F * k
        disc = _sqrt_pos(m, c1**2 - 4.0 * c2 * c0)
    else:
        # numbers: 4 F k once (the same floats), fewer numpy calls; c1 · c1 is what numpy
        # computes for c1**2 on arrays, and on single floats the exactly rounded square
        fk = 4.0 * F * k
        c2, c1, c0 = c2h - fk, c1h + 8.0 * F * k, c0h - fk
        disc = _sqrt_pos(m, c1 * c1 - 4.0 * c2 * c0)
    denom = -c1 - disc
    # the heavy branch is also evaluated (and discarded) in light loading, where denom may vanish
    return 2.0 * c0 / m.where(m.fabs(denom) > 1e-300, denom, -1e-300)
