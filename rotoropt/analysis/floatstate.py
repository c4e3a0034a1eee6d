"""The float residual R(φ) and induction a of fixed stations, in few numpy calls.

:class:`RootValues` evaluates, on floats, exactly what :func:`rotoropt.bemt.station_state`
returns as ``residual`` and ``a`` (A.55, A.71–A.76 in Ning's form) — the same floating-point
operations in the same order, so the same floats bit for bit — for the stations of one
:class:`~rotoropt.bemt.StationContext`, with what does not depend on φ or the inflow
(B (R − s), 2 s, B (s − R_hub), the polar's section rows, the Wilson–Walker constants)
computed once. It serves the largest-root proof of one operating point
(:func:`rotoropt.analysis.reference.largest_root_check`), where a few hundred values make
numpy's cost per call, not per value, the whole cost: one evaluation takes about half the
calls of the general function (the loss factors of tip and hub in one array, the polar's
C_L and log C_D Horner steps in one, the heavy-loading root once for a and 1/(1 − a) and
not at all where every value is lightly loaded, no a', W). Nothing here calls CasADi.

Covered: Prandtl's tip and hub loss with a hub radius, the Wilson–Walker momentum model
(with or without its heavy-loading correction), drag in the induction or not, either
precone closure, wake rotation, no cascade correction, no operating-point stall delay, the
polar as :class:`~rotoropt.analysis.floatpolar.PiecewiseCubic` pieces.
:meth:`RootValues.build` returns None for anything else (the callers then evaluate
:func:`~rotoropt.bemt.station_state`).
"""

from __future__ import annotations

import numpy as np

from rotoropt.bemt import Prandtl, StationContext, WilsonWalker


class RootValues:
    """R(φ) and a of the stations of ``ctx`` repeated ``copies`` times (φ of length
    ``copies`` × stations), at any pitch and inflow ratio λ_r = Vy/Vx.

    Keyed by the context's station record, polar and closure (:meth:`matches`): the
    constants hold for those objects only.
    """

    def __init__(self, ctx: StationContext, copies: int = 2) -> None:
        st, pol, cl = ctx.st, ctx.polar, ctx.closure
        self.st, self.polar, self.closure = st, pol, cl
        self.copies = int(copies)
        self.size = int(np.size(st.s)) * self.copies

        def rep(x):
            return np.tile(np.broadcast_to(np.asarray(x, float), np.shape(st.s)), self.copies)

        self.twist = rep(st.twist)
        self.elastic_twist = rep(st.elastic_twist)
        self.sigma = rep(st.sigma)
        # Prandtl's f = B d/(2 r |sin φ| + 1e-300) of tip (d = R − s, r = s) and hub
        # (d = s − R_hub, r = R_hub), rows 0 and 1, as rotoropt.bemt.prandtl forms it
        s = np.asarray(st.s, float)
        self.loss_num = np.stack([rep(st.B * (st.R - s)), rep(st.B * (s - st.R_hub))])
        self.loss_den = np.stack([rep(2.0 * s), np.full(self.size, 2.0 * st.R_hub)])
        if cl.precone_closure == "seed":
            self.kt = rep(np.cos(st.cone))
            self.kq = rep(1.0 / np.cos(st.cone))
        else:
            self.kt = self.kq = None  # κ = 1: the products by 1.0 change no bit
        pieces = pol.pieces
        self.pieces = pieces
        self.index = np.asarray(pol.index, int).copy()
        self.left = pieces.left
        self.n_int = pieces.n_int
        self.row0 = np.tile(self.index, self.copies) * pieces.n_int
        self.drag_factor = pieces.drag_factor
        ac = cl.momentum.a_c
        self.a_c = ac
        if ac is not None:
            self.k_switch = ac / (1.0 - ac)
            self.b0 = 2.0 / (1.0 - ac) ** 2
            self.b1 = 4.0 * ac / (1.0 - ac) ** 2
            self.b2 = 2.0 * ac**2 / (1.0 - ac) ** 2

    @classmethod
    def build(cls, ctx: StationContext, copies: int = 2) -> RootValues | None:
        """The evaluator of ``ctx``'s stations, or None where this module does not cover
        the model (see the module docstring)."""
        cl, pol, st = ctx.closure, ctx.polar, ctx.st
        loss = cl.loss
        if (type(loss) is not Prandtl or not (loss.tip and loss.hub) or not st.R_hub > 0
                or type(cl.momentum) is not WilsonWalker or not cl.wake_rotation
                or cl.cascade or getattr(pol, "stall_delay", None) is not None
                or getattr(pol, "pieces", None) is None or not hasattr(pol, "index")):
            return None
        return cls(ctx, copies)

    def matches(self, ctx: StationContext) -> bool:
        """Whether ``ctx`` has the station record, polar and closure this was built for."""
        return ctx.st is self.st and ctx.polar is self.polar and ctx.closure == self.closure

    def __call__(self, phi: np.ndarray, pitch, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R, a) at φ (``size`` values), pitch (rad; one or one per value) and λ_r."""
        # α (rotoropt.bemt.angle_of_attack, Δα = 0)
        alpha = phi - self.twist - self.elastic_twist - pitch + 0.0
        # the polar (floatpolar.PiecewiseCubic.__call__)
        x = alpha - 2 * np.pi * np.floor((alpha + np.pi) / (2 * np.pi))
        i = np.searchsorted(self.left, x, side="right") - 1
        np.minimum(np.maximum(i, 0, out=i), self.n_int - 1, out=i)
        cl, lcd = self.pieces.horner_rows(self.row0 + i, x - self.left.take(i))
        cd = self.drag_factor * np.exp(lcd)
        # station_state on floats
        sp, cp = np.sin(phi), np.cos(phi)
        if self.closure.drag_in_induction:
            cn, ct = cl * cp + cd * sp, cl * sp - cd * cp
        else:
            cn, ct = cl * cp, cl * sp
        f = self.loss_num / (self.loss_den * np.abs(sp) + 1e-300)
        FF = (2.0 / np.pi) * np.arccos(np.exp(-f))
        F = FF[0] * FF[1]
        F4 = 4.0 * F
        g = F4 * sp
        if self.kt is None:
            k = self.sigma * cn / (g * sp)
            kp = self.sigma * ct / (g * cp)
        else:
            k = self.sigma * cn * self.kt / (g * sp)
            kp = self.sigma * ct * self.kq / (g * cp)
        # WilsonWalker.axial_induction / one_minus_a_inverse: light loading where k ≤ the
        # switch (its + 0·F is NaN only where F is, and then k is NaN and fails the test too)
        light_side = None if self.a_c is None else k <= self.k_switch
        if light_side is None or light_side.all():
            # every value lightly loaded: the heavy root would be computed and discarded
            a = k / (1.0 + k)
            inv_1ma = 1.0 + k
        else:
            light = k / (1.0 + k)
            # rotoropt.bemt._heavy_root
            F4k = F4 * k
            c2 = (self.b0 - F4) - F4k
            c1 = (F4 - self.b1) + 8.0 * F * k
            c0 = self.b2 - F4k
            disc = np.sqrt(np.maximum(c1**2 - 4.0 * c2 * c0, 0.0))
            denom = -c1 - disc
            heavy = 2.0 * c0 / np.where(np.abs(denom) > 1e-300, denom, -1e-300)
            a = np.where(light_side, light, heavy)
            inv_1ma = np.where(light_side, 1.0 + k, 1.0 / (1.0 - heavy))
        # rotoropt.bemt.ning_residual with a'/(1 + a') = k'
        residual = sp * inv_1ma - cp * (1.0 - kp) / lam
        return residual, a
