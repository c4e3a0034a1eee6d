"""The float residual R(φ) and induction a of fixed stations taken several times over.

:class:`RootValues` serves the largest-root proof of one operating point
(:func:`rotoropt.analysis.reference.largest_root_check`), which evaluates the roots and the
points just above them, a few hundred values, where numpy's cost per call, not per value,
is the whole cost. It keeps the station record and the polar's section rows repeated
(``copies`` times) once per model, instead of gathering them per call, and evaluates
:func:`rotoropt.bemt.station_state` on them: the same equations and the same floats as
every other float evaluation, with nothing of its own. Nothing here calls CasADi.

Covered: Prandtl's tip and hub loss with a hub radius, the Wilson–Walker momentum model,
wake rotation, no cascade correction, no operating-point stall delay, the polar as
:class:`~rotoropt.analysis.floatpolar.PiecewiseCubic` pieces. :meth:`RootValues.build`
returns None for anything else (the callers then evaluate the context's own state).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rotoropt.analysis.floatpolar import NumpyPolar
from rotoropt.bemt import Prandtl, StationContext, WilsonWalker, prandtl_terms, station_state


class RootValues:
    """R(φ) and a of the stations of ``ctx`` repeated ``copies`` times (φ of length
    ``copies`` × stations), at any pitch and inflow ratio λ_r = Vy/Vx.

    Keyed by the context's station record, polar and closure (:meth:`matches`): the
    repeated record holds for those objects only.
    """

    def __init__(self, ctx: StationContext, copies: int = 2) -> None:
        st, pol, cl = ctx.st, ctx.polar, ctx.closure
        self.st, self.polar, self.closure = st, pol, cl
        self.copies = int(copies)
        self.size = int(np.size(st.s)) * self.copies

        def rep(x):
            return np.tile(np.broadcast_to(np.asarray(x, float), np.shape(st.s)), self.copies)

        arrays = {name: rep(getattr(st, name)) for name in _STATION_ARRAYS}
        # Prandtl's φ-free terms kept with the repeated record (station_state reads them)
        self._st = SimpleNamespace(B=st.B, R=st.R, R_hub=st.R_hub, **arrays,
                                   loss_terms=prandtl_terms(st.B, arrays["s"], st.R, st.R_hub))
        self._polar = NumpyPolar(pol.table, np.tile(np.asarray(pol.index, int), self.copies),
                                 pol.pieces)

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
        # R depends on the inflow through λ_r = vy / vx only: vx = 1 gives λ_r itself
        state = station_state(phi, st=self._st, polar=self._polar, closure=self.closure,
                              pitch=pitch, vx=1.0, vy=lam, speed=False)
        return state.residual, state.a


#: The per-station fields of a station record (:func:`rotoropt.bemt.station_state`'s ``st``).
_STATION_ARRAYS = ("s", "chord", "twist", "elastic_twist", "sigma", "cone", "alpha_stall",
                   "thickness")
