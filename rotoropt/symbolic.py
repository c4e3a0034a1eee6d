"""Array math that works on numbers and on CasADi symbols alike.

The physics in :mod:`rotoropt.bemt` is written once and called with numpy arrays
(the float reference solver) and with CasADi ``MX``/``SX`` expressions (the
NLP). :func:`ops` picks the namespace from the arguments.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import casadi as ca
import numpy as np

_CASADI = (ca.MX, ca.SX, ca.DM)

#: What the physics functions take and return: a number, a numpy array or a CasADi
#: expression (the same formula serves the float solver and the NLP).
Expr = float | np.ndarray | ca.MX | ca.SX | ca.DM


def is_symbolic(*args) -> bool:
    """True if any argument is a CasADi matrix or expression."""
    for x in args:  # a loop, not any(generator): called on every float evaluation
        if isinstance(x, _CASADI):
            return True
    return False


def _np_where(cond, a, b):
    return np.where(cond, a, b)


def _ca_where(cond, a, b):
    return ca.if_else(cond, a, b)


NUMPY = SimpleNamespace(
    sin=np.sin, cos=np.cos, tan=np.tan, arctan=np.arctan, arctan2=np.arctan2,
    sqrt=np.sqrt, exp=np.exp, log=np.log, arccos=np.arccos, tanh=np.tanh,
    fabs=np.abs, fmax=np.maximum, fmin=np.minimum, where=_np_where, sign=np.sign,
    symbolic=False,
)


def _float_max(a: float, b: float) -> float:
    # numpy's maximum on one pair: the first if it is NaN or not below the second
    return a if (a >= b or a != a) else b


#: The few operations the heavy-loading root needs, on single Python floats: IEEE's
#: exactly rounded +, −, ×, ÷ and √ as numpy's (NaN passed on, never an exception).
SCALAR = SimpleNamespace(
    sqrt=math.sqrt, fmax=_float_max, fabs=abs, where=lambda c, a, b: a if c else b,
    symbolic=False,
)
CASADI = SimpleNamespace(
    sin=ca.sin, cos=ca.cos, tan=ca.tan, arctan=ca.atan, arctan2=ca.atan2,
    sqrt=ca.sqrt, exp=ca.exp, log=ca.log, arccos=ca.acos, tanh=ca.tanh,
    fabs=ca.fabs, fmax=ca.fmax, fmin=ca.fmin, where=_ca_where, sign=ca.sign,
    symbolic=True,
)


def ops(*args) -> SimpleNamespace:
    """The math namespace for these arguments: CasADi if any is symbolic, else numpy."""
    return CASADI if is_symbolic(*args) else NUMPY


def smooth_step(x: Expr, width: float) -> Expr:
    """A logistic step 0 → 1 around x = 0 with the given width (C∞).

    >>> round(float(smooth_step(0.0, 1.0)), 6)
    0.5
    """
    m = ops(x)
    return 0.5 * (1.0 + m.tanh(x / width))


def weighted_sum(w: np.ndarray, x: Expr) -> Expr:
    """Σ_i w_i x_i over the last axis of x: ``x @ w`` on numpy arrays (one sum per row of
    a 2-D x), ``dot(w, x)`` on a CasADi column. ``w`` are numbers (quadrature weights).

    >>> float(weighted_sum(np.array([0.5, 0.5]), np.array([1.0, 3.0])))
    2.0
    """
    if is_symbolic(x):
        return ca.dot(ca.DM(w), x)
    # ndarray.dot: the BLAS product of ``@`` (the same floats) with less dispatch
    return np.asarray(x).dot(w)
