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
and IPOPT's multipliers.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from rotoropt.nlp.records import Constraint, DesignResult
from rotoropt.nlp.sand import BuiltProblem
from rotoropt.nlp.spec import Arguments, SANDProblem

__all__ = ["ResolvedProblem", "extrapolated_state", "extrapolation_step", "numbers_key"]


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
    if last.get("structure") != before.get("structure"):
        return None
    out = dict(last)

    def line(a, b, dual=False):
        if a is None or b is None:
            return a
        a, b = np.asarray(a, float), np.asarray(b, float)
        if a.shape != b.shape:
            raise ValueError
        x = a + t * (a - b)
        if dual:
            x = np.where(x * a < 0, 0.0, x)
        return [float(v) for v in np.ravel(x)]

    try:
        for k in _PRIMAL:
            out[k] = line(last.get(k), before.get(k))
        for k in _DUAL:
            out[k] = line(last.get(k), before.get(k), dual=True)
        phi_a, phi_b = last.get("phi") or [], before.get("phi") or []
        if len(phi_a) != len(phi_b):
            return None
        out["phi"] = [list(np.clip(line(a, b), 1e-4, np.pi / 2)) for a, b in zip(phi_a, phi_b)]
    except ValueError:
        return None
    return out


def extrapolation_step(v0: Sequence, v1: Sequence, v: Sequence) -> float | None:
    """t with v = v1 + t (v1 − v0) for the swept values of three points: the step of the
    continuation predictor; None unless the three lie on one line of numeric values, in
    order, at most four steps on (a 2-D sweep's snake turns are not extrapolated)."""
    try:
        a, b, c = (np.array(x, float) for x in (v0, v1, v))
    except (TypeError, ValueError):
        return None
    d1, d = b - a, c - b
    if d1.shape != d.shape or not (np.all(np.isfinite(d1)) and np.all(np.isfinite(d))):
        return None
    n1 = float(d1 @ d1)
    if n1 <= 0:
        return None
    t = float(d @ d1) / n1
    if np.linalg.norm(d - t * d1) > 1e-9 * (np.linalg.norm(d) + np.linalg.norm(d1)) or \
            not 0 < t <= 4:
        return None
    return t
