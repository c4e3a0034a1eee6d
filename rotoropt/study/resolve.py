"""One design problem re-solved along a study: what does not move is computed once.

The points of a study sweep usually differ only in constraint bounds (a thrust cap, a
chord limit). A :class:`~rotoropt.nlp.spec.SANDProblem` computes, for every solve, the
reference blade's analysis at each operating point (its start, the objective's and the
loads' reference scales, the residual row scales) and then the constraint bounds;
:class:`ResolvedProblem` keeps the first part of its first solve and takes, for each
study point, only its constraint bounds and its warm start. The symbolic problem and the
IPOPT solver are the one built problem of the structure
(:func:`rotoropt.nlp.sand.built_problem`) either way.

:func:`extrapolated_state` is the study's continuation predictor: the linear
extrapolation of the last two solutions along the swept value, in the primal variables
and IPOPT's multipliers (:func:`predicted_state` with the weights of
:func:`extrapolation_weights`, which also gives the quadratic extrapolation of the last
three). Measured on the IEA-15 thrust-cap study (100 points): linear 534 IPOPT
iterations; quadratic 1555 (the solutions carry a noise of ~1e-6 along a flat direction
of the optimum, which the quadratic weights 3, −3, 1 amplify); quadratic in the
multipliers only 541; the last solution's multipliers with extrapolated primals 795;
extrapolated multipliers with the last primals 607; φ re-solved from the BEMT equations
at the predicted blade 648. Hence :data:`PREDICTOR_ORDER` = 1.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from rotoropt.nlp.records import Constraint, DesignResult
from rotoropt.nlp.sand import BuiltProblem
from rotoropt.nlp.spec import Arguments, SANDProblem

__all__ = ["PREDICTOR_ORDER", "ResolvedProblem", "extrapolated_state", "extrapolation_step",
           "extrapolation_weights", "numbers_key", "predicted_state"]


def numbers_key(constraints: Sequence[Constraint]) -> tuple:
    """What of the constraints the kept numbers depend on: everything but the bounds."""
    return tuple((c.kind, c.point, c.name) for c in constraints)


class ResolvedProblem(SANDProblem):
    """A SANDProblem whose bound-independent numbers are computed once and shared.

    Build it once with the first point's constraints and call :meth:`prime`; then
    :meth:`with_constraints` gives, per study point, the same problem with that point's
    constraint bounds (same kinds, points and names), whose :meth:`arguments` reuse the
    start, parameters and variable bounds of the first. They are exactly what
    :meth:`SANDProblem.arguments <rotoropt.nlp.spec.SANDProblem.arguments>` computes
    (``tests/test_study.py`` compares them).
    """

    #: A continuation step's warm start also keeps the slacks and the variables inside
    #: their bounds by no more than 1e-9 (IPOPT pushes them to 1e-2 · the bound range by
    #: default, which undoes most of the prediction): 534 → about 244 iterations on the
    #: 100-point IEA-15 thrust-cap study. Not for the schedule (163 → 305 there).
    warm_options = {"warm_start_slack_bound_push": 1e-9, "warm_start_slack_bound_frac": 1e-9,
                    "warm_start_bound_frac": 1e-9}

    def prime(self) -> ResolvedProblem:
        """Compute and keep the numbers of this problem (no warm start)."""
        self.kept = {"key": numbers_key(self.constraints),
                     "args": SANDProblem.arguments(self, self.built(), None)}
        return self

    def with_constraints(self, constraints: Sequence[Constraint]) -> ResolvedProblem:
        """This problem with other bounds on the same constraints."""
        if numbers_key(constraints) != self.kept["key"]:
            raise ValueError("with_constraints changes the bounds only, not the constraints")
        new = copy.copy(self)
        new.constraints = list(constraints)
        return new

    def arguments(self, b: BuiltProblem, initial: DesignResult | None = None) -> Arguments:
        a0: Arguments = self.kept["args"]
        lbg, ubg = a0.lbg.copy(), a0.ubg.copy()
        # the kept handles (in the built problem's block order) give each block its scale
        # and the value of a fixed quantity
        kept = {id(blk): h for blk, h in zip(b.handles, a0.handles, strict=True)}
        handles = self.constraint_bounds(b, lambda blk: kept[id(blk)].scale,
                                         lambda blk: kept[id(blk)].fixed_value, lbg, ubg)
        x0 = a0.x0.copy()
        if initial is not None:
            self.warm_start_point(b, x0, initial)
        return replace(a0, x0=x0, lbg=lbg, ubg=ubg, handles=handles)


#: The state entries extrapolated as numbers (the rest is taken from the last state).
_PRIMAL = ("chord_ctrl", "twist_ctrl", "pitch_deg", "tsr")
_DUAL = ("lam_x", "lam_g")


def extrapolated_state(last: Mapping, before: Mapping, t: float) -> dict | None:
    """The warm-start state last + t (last − before) of two neighbouring solutions.

    ``t`` is the step to the new point over the step between the two. The primal values
    (control points, φ, pitch, tip-speed ratio) are extrapolated as they are; a
    multiplier that would change sign is set to zero (a constraint leaving its bound:
    its multiplier ends at zero, not beyond). ``None`` when the two states do not have
    the same structure and sizes.
    """
    return predicted_state([last, before], [1.0 + t, -t])


def predicted_state(states: Sequence[Mapping], weights: Sequence[float]) -> dict | None:
    """The warm-start state Σ wᵢ stateᵢ of the last good solutions (newest first).

    ``weights`` are those of :func:`extrapolation_weights` (they sum to one: a linear or
    quadratic extrapolation along the sweep). As in :func:`extrapolated_state`, a
    multiplier that would change sign against the newest state is set to zero and φ
    stays in (0, π/2]. ``None`` when the states do not all have the newest one's
    structure and sizes.
    """
    if len(states) != len(weights) or not states:
        return None
    last = states[0]
    if any(s.get("structure") != last.get("structure") for s in states[1:]):
        return None
    w = np.asarray(weights, float)
    out = dict(last)

    def comb(vals, dual=False):
        if vals[0] is None:
            return None
        if any(v is None for v in vals[1:]):
            raise ValueError
        a = [np.asarray(v, float) for v in vals]
        if any(x.shape != a[0].shape for x in a[1:]):
            raise ValueError
        x = sum(wi * ai for wi, ai in zip(w, a))
        if dual:
            x = np.where(x * a[0] < 0, 0.0, x)
        return np.ravel(x).tolist()  # Python floats, as float() of each gives

    try:
        for k in _PRIMAL:
            out[k] = comb([s.get(k) for s in states])
        for k in _DUAL:
            out[k] = comb([s.get(k) for s in states], dual=True)
        phis = [s.get("phi") or [] for s in states]
        if any(len(p) != len(phis[0]) for p in phis[1:]):
            return None
        out["phi"] = [np.clip(comb([p[j] for p in phis]), 1e-4, np.pi / 2).tolist()
                      for j in range(len(phis[0]))]
    except ValueError:
        return None
    return out


def extrapolation_step(v0: Sequence, v1: Sequence, v: Sequence) -> float | None:
    """t with v = v1 + t (v1 − v0) for the swept values of three points: the step of the
    continuation predictor; None unless the three lie on one line of numeric values, in
    order, at most four steps on (a 2-D sweep's snake turns are not extrapolated)."""
    w = extrapolation_weights([v1, v0], v, order=1)
    return None if w is None else float(-w[1])


#: The predictor's polynomial degree at most: 1 extrapolates the last two good points
#: linearly, 2 the last three quadratically (measured worse, see the module docstring).
PREDICTOR_ORDER = 1


def extrapolation_weights(known: Sequence[Sequence], v: Sequence,
                          order: int = PREDICTOR_ORDER) -> list[float] | None:
    """Weights w of the polynomial extrapolation state(v) ≈ Σ wᵢ state(knownᵢ).

    ``known``: the swept values of the last good points, newest first (at most
    ``order`` + 1 are used). The points and v must lie on one line of numeric values, in
    order (each step in the direction of the last), v at most four last steps on; the
    degree is one less than the number of points used. None where fewer than two qualify.
    """
    try:
        pts = [np.array(x, float) for x in known[:order + 1]]
        c = np.array(v, float)
    except (TypeError, ValueError):
        return None
    if len(pts) < 2:
        return None
    d1 = pts[0] - pts[1]
    if any(p.shape != d1.shape for p in pts) or c.shape != d1.shape:
        return None
    if not all(np.all(np.isfinite(p)) for p in (*pts, c)):
        return None
    n1 = float(d1 @ d1)
    if n1 <= 0:
        return None
    scale = np.linalg.norm(d1)

    def pos(x):
        """Position along the line in last steps from the newest point (None: off it)."""
        d = x - pts[0]
        u = float(d @ d1) / n1
        if np.linalg.norm(d - u * d1) > 1e-9 * (np.linalg.norm(d) + scale):
            return None
        return u

    t = pos(c)
    if t is None or not 0 < t <= 4:
        return None
    us = [0.0, -1.0]
    for p in pts[2:]:
        u = pos(p)
        if u is None or not u < us[-1] - 1e-12 or u < -4.0:
            break  # not before the last one on the line (a snake turn) or too far back
        us.append(u)
    # Lagrange weights of the points at us, evaluated at t
    w = []
    for i, ui in enumerate(us):
        wi = 1.0
        for j, uj in enumerate(us):
            if j != i:
                wi *= (t - uj) / (ui - uj)
        w.append(wi)
    return w

