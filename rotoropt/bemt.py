"""The BEMT equations of the seed appendix, as pure functions.

Every function here works on floats, numpy arrays *and* CasADi symbols (see
:mod:`rotoropt.symbolic`), so the float reference solver and the NLP share one
implementation of the physics. Equation numbers (A.xx) refer to the seed
appendix; ``bemt-equations.md`` in the project notes restates them.

Sign conventions: φ is the inflow angle from the rotor plane; twist, pitch and
elastic twist are positive toward feather; ``Vx`` is the inflow normal to the
(coned) rotor plane and ``Vy`` the in-plane inflow seen by the blade (Ω r plus
any in-plane wind component), both per blade station and azimuth.

Closure in k-form (Ning 2014, the form CCBlade and AeroDyn solve): with the
local solidity σ' = B c / (2 π s) and element coefficients c_n, c_t,

    k  = σ' c_n / (4 F sin²φ) · κ_T ,   k' = σ' c_t / (4 F sin φ cos φ) · κ_Q

where κ_T = κ_Q = 1 is CCBlade's and AeroDyn's closure (momentum on an annulus
normal to the blade; the default) and κ_T = cos δ, κ_Q = 1 / cos δ the seed's
reading with precone (A.51/A.54 against A.24/A.29 normalised on the rotor
plane; δ the local cone angle). The element thrust coefficient is then C_T = 4 F k (1 − a)², and the
momentum balances A.35/A.38 (light) and A.44/A.45 (heavy loading) fix a(k).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

# the kinematics (A.10–A.17) and the momentum balance (A.35–A.45) are part of the
# equations: re-exported here
from rotoropt.kinematics import (  # noqa: F401
    InflowGeometry,
    curvature,
    inflow_geometry,
    wind_components,
)
from rotoropt.momentum import Classical, WilsonWalker  # noqa: F401
from rotoropt.symbolic import NUMPY, Expr, is_symbolic, ops, smooth_step, weighted_sum

#: Tip-loss model names (problem files, CLI): :class:`Prandtl`, :class:`Xu`, :class:`NoLoss`.
LOSS_MODELS = ("prandtl", "xu", "none")
#: Momentum model names (problem files, CLI): :class:`WilsonWalker`, :class:`Classical`.
MOMENTUM_MODELS = ("wilson-walker", "classical")

# --------------------------------------------------------------------------
# Tip and hub loss (A.31, A.41–A.43)
# --------------------------------------------------------------------------


def prandtl(B: int, distance: Expr, radius: Expr, phi: Expr, abs_sin: Expr = None) -> Expr:
    """Prandtl's factor (2/π) acos(exp(−f)), f = B d / (2 r |sin φ|) (A.41, A.42).

    ``distance`` is R − s (tip) or s − R_hub (hub), ``radius`` is s (tip) or
    R_hub (hub). The smooth formula is used everywhere (no cut-off at f = 7):
    the seed's jump would be visible to a gradient-based solver. |sin φ| keeps
    f positive under negative inflow; ``abs_sin`` is |sin φ| if already computed.
    """
    m = ops(phi)
    if abs_sin is None:
        abs_sin = m.fabs(m.sin(phi))
    return _prandtl_of(m, B * distance, 2.0 * radius, abs_sin)


def _prandtl_of(m, Bd: Expr, two_r: Expr, abs_sin: Expr) -> Expr:
    # (2/π) acos(exp(−B d / (2 r |sin φ|))) from B d and 2 r: prandtl's operations in its order
    f = Bd / (two_r * abs_sin + 1e-300)
    return (2.0 / np.pi) * m.arccos(m.exp(-f))


def prandtl_terms(B: int, s: np.ndarray, R: float, R_hub: float) -> tuple[np.ndarray, np.ndarray]:
    """The φ-free parts of the tip and hub factors of stations at ``s`` (numbers), one row
    each: B d and 2 r of f = B d / (2 r |sin φ|) (:func:`prandtl`), for a caller that
    evaluates the same stations many times (:meth:`Prandtl.factor`'s ``terms``)."""
    s = np.asarray(s, float)
    Bd = np.stack([B * (R - s), B * (s - R_hub)])
    r2 = np.stack([2.0 * s, np.full(s.shape, 2.0 * R_hub)])
    return Bd, r2


@dataclass(frozen=True)
class NoLoss:
    """No tip or hub loss: F = 1."""

    def factor(self, B: int, s: Expr, R: float, R_hub: float, phi: Expr, alpha: Expr = None,
               alpha_stall: Expr = None, *, sin_phi: Expr = None, terms=None) -> Expr:
        return 0.0 * phi + 1.0

    def tip_factor(self, B: int, s: Expr, R: float, R_hub: float, phi: Expr,
                   alpha: Expr = None, alpha_stall: Expr = None) -> Expr:
        return 0.0 * phi + 1.0


@dataclass(frozen=True)
class Prandtl:
    """Prandtl's tip and hub loss, F = F_tip F_hub (A.31, A.41, A.42)."""

    tip: bool = True
    hub: bool = True

    def tip_factor(self, B: int, s: Expr, R: float, R_hub: float, phi: Expr,
                   alpha: Expr = None, alpha_stall: Expr = None) -> Expr:
        return prandtl(B, R - s, s, phi) if self.tip else 0.0 * phi + 1.0

    def hub_factor(self, B: int, s: Expr, R: float, R_hub: float, phi: Expr) -> Expr:
        return prandtl(B, s - R_hub, R_hub, phi) if (self.hub and R_hub > 0) else 0.0 * phi + 1.0

    def factor(self, B: int, s: Expr, R: float, R_hub: float, phi: Expr, alpha: Expr = None,
               alpha_stall: Expr = None, *, sin_phi: Expr = None, terms=None) -> Expr:
        """F = F_tip F_hub. On numbers, ``sin_phi`` is sin φ if already computed and
        ``terms`` (optional) :func:`prandtl_terms` of these stations (any other loss model
        ignores both)."""
        if (type(self) is Prandtl and self.tip and self.hub and R_hub > 0
                and not is_symbolic(phi)):
            # numbers: |sin φ| once for both factors, and with kept terms both factors in
            # one pass over their stacked rows (the same floats, fewer numpy calls);
            # symbols keep the expression as it was, and so the generated code
            abs_sin = np.abs(np.sin(phi) if sin_phi is None else sin_phi)
            if terms is not None:
                both = _prandtl_of(NUMPY, terms[0], terms[1], abs_sin)
                return both[0] * both[1]
            return (prandtl(B, R - s, s, phi, abs_sin)
                    * prandtl(B, s - R_hub, R_hub, phi, abs_sin))
        return self.tip_factor(B, s, R, R_hub, phi, alpha, alpha_stall) * self.hub_factor(
            B, s, R, R_hub, phi
        )


@dataclass(frozen=True)
class Xu(Prandtl):
    """Xu's modification of the Prandtl tip factor (A.43), times Prandtl's hub factor.

    Pre-stall (α < α_s): F = ½ (F_tip^0.85 + 0.5) for s/R ≥ 0.7 and a linear
    ramp 1 − (s/R)(1 − F₀.₇)/0.7 inboard. Post-stall: F = 0.8 for s/R ≥ 0.8, 1
    inboard.

    ``published=True`` anchors the ramp on the *uncorrected* Prandtl factor at
    0.7R, as the seed, AeroDyn's manual and its code do (F jumps at 0.7R);
    the default anchors it on the corrected value, which is continuous. The
    switches in α and s/R are logistic blends of width ``alpha_width`` (rad)
    and ``span_width`` (fraction of R), so the NLP sees a smooth factor.
    """

    published: bool = False
    alpha_width: float = np.radians(1.0)
    span_width: float = 0.01

    def tip_factor(self, B: int, s: Expr, R: float, R_hub: float, phi: Expr,
                   alpha: Expr = None, alpha_stall: Expr = None) -> Expr:
        if not self.tip:
            return 0.0 * phi + 1.0
        m = ops(phi, alpha)
        x = s / R
        f_tip = prandtl(B, R - s, s, phi)
        f07 = prandtl(B, 0.3 * R, 0.7 * R, phi)
        outer = 0.5 * (m.fmax(f_tip, 0.0) ** 0.85 + 0.5)
        anchor = f07 if self.published else 0.5 * (m.fmax(f07, 0.0) ** 0.85 + 0.5)
        inner = 1.0 - x * (1.0 - anchor) / 0.7
        w07 = smooth_step(x - 0.7, self.span_width)
        pre = w07 * outer + (1.0 - w07) * inner
        w08 = smooth_step(x - 0.8, self.span_width)
        post = w08 * 0.8 + (1.0 - w08) * 1.0
        if alpha is None or alpha_stall is None:
            return pre
        ws = smooth_step(alpha - alpha_stall, self.alpha_width)
        return (1.0 - ws) * pre + ws * post


# --------------------------------------------------------------------------
# Blade element (A.46–A.56), cascade (A.57–A.59)
# --------------------------------------------------------------------------


def angle_of_attack(phi: Expr, twist: Expr, pitch: Expr, elastic_twist: Expr = 0.0,
                    delta_alpha: Expr = 0.0) -> Expr:
    """α = φ − β₀ − β_e − θ_p + Δα (A.55), all angles in rad, twist positive toward feather.

    >>> round(float(np.degrees(angle_of_attack(np.radians(10.0), np.radians(4.0), 0.0))), 12)
    6.0
    """
    return phi - twist - elastic_twist - pitch + delta_alpha


def cascade_correction(phi0: Expr, a: Expr, ap: Expr, lambda_r: Expr, cos_delta: Expr, *,
                       B: int, r: Expr, chord: Expr, thickness: Expr) -> Expr:
    """Cascade correction Δα_c = Δα₁ + Δα₂ (A.57–A.59), rad.

    Δα₁ = B A_a cos φ₀ / (2 π r c), A_a ≈ 0.68 c t_max (A.58), φ₀ the inflow
    angle with a' = 0. A.59 is unreadable in the seed's extraction; the
    reconstruction used (consistent with its tokens and with Wilson & Walker's
    PROP code) is

        Δα₂ = ¼ [ atan((1 − a) cos δ / (λ_r (1 + 2a'))) − atan((1 − a) cos δ / λ_r) ].
    """
    m = ops(phi0, a, ap)
    area = 0.68 * chord * (thickness * chord)
    d1 = B * area * m.cos(phi0) / (2.0 * np.pi * r * chord)
    d2 = 0.25 * (
        m.arctan((1.0 - a) * cos_delta / (lambda_r * (1.0 + 2.0 * ap)))
        - m.arctan((1.0 - a) * cos_delta / lambda_r)
    )
    return d1 + d2


def force_coefficients(cl: Expr, cd: Expr, phi: Expr, use_drag: bool = True,
                       sin_cos: tuple[Expr, Expr] | None = None) -> tuple[Expr, Expr]:
    """Normal and tangential coefficients c_n = C_L cos φ + C_D sin φ, c_t = C_L sin φ − C_D cos φ.

    (A.46, A.53, A.79); with ``use_drag=False`` the drag-free forms of A.71/A.72.
    ``sin_cos``: (sin φ, cos φ) if already computed.
    """
    m = ops(cl, cd, phi)
    sp, cp = (m.sin(phi), m.cos(phi)) if sin_cos is None else sin_cos
    if use_drag:
        return cl * cp + cd * sp, cl * sp - cd * cp
    return cl * cp, cl * sp


def solidity(B: int, chord: Expr, span: Expr) -> Expr:
    """σ' = B c / (2 π s) along the blade; σ_r of A.52 is σ'/cos δ.

    The one definition: the analysis's stations, the NLP's symbolic chord and its
    solidity constraints all call it.

    >>> round(float(solidity(3, 2.0, 30.0)), 6)  # three 2 m chords at 30 m
    0.031831
    """
    return B * chord / (2.0 * np.pi * span)


# --------------------------------------------------------------------------
# The BEMT closure: one station, one unknown φ (A.71–A.76 in Ning's form)
# --------------------------------------------------------------------------


#: Spanwise quadratures of :class:`Closure` (``integration``).
INTEGRATIONS = ("trapezoid", "simpson")
#: Precone closures of :class:`Closure` (``precone_closure``).
PRECONE_CLOSURES = ("seed", "ccblade")


@dataclass(frozen=True)
class Closure:
    """How the element and momentum balances are equated.

    The defaults are the conventions of CCBlade, WISDEM and AeroDyn (the
    ``"ccblade"`` preset of :data:`MODEL_PRESETS`); :data:`SEED` is the seed
    appendix's own reading.

    momentum
        :class:`WilsonWalker` (default) or :class:`Classical`.
    loss
        :class:`Prandtl` (default), :class:`Xu` or :class:`NoLoss`.
    drag_in_induction
        Include C_D in the induction (default, CCBlade's ``usecd=True`` and
        AeroDyn's ``UseCd``); the seed neglects it (A.71/A.72); drag enters the
        loads either way.
    precone_closure
        ``"ccblade"`` (default, κ = 1: momentum on the annulus normal to the
        blade) or ``"seed"`` (κ_T = cos δ, κ_Q = 1/cos δ, from A.51/A.54
        normalised on the rotor plane).
    integration
        Spanwise quadrature of the loads: ``"trapezoid"`` (default, CCBlade's and
        AeroDyn's: hub and tip nodes with zero load, the trapezoid rule between)
        or ``"simpson"`` (composite Simpson on the same nodes, see
        :func:`integration_weights`; O(h⁴) instead of O(h²)).
    wake_rotation
        Include the swirl a' (default); False sets a' = 0.
    cascade
        Add the cascade correction Δα_c (A.57–A.59) to the angle of attack
        (default off). Δα depends on a and a'; they are taken from a first
        evaluation at the uncorrected α, so α stays an explicit function of φ
        and both solvers see the same equations.
    """

    momentum: WilsonWalker | Classical = WilsonWalker()
    loss: Prandtl | Xu | NoLoss = Prandtl()
    drag_in_induction: bool = True
    precone_closure: str = "ccblade"
    wake_rotation: bool = True
    cascade: bool = False
    integration: str = "trapezoid"

    def __post_init__(self) -> None:
        if self.precone_closure not in PRECONE_CLOSURES:
            raise ValueError("precone_closure must be 'seed' or 'ccblade'")
        if self.integration not in INTEGRATIONS:
            raise ValueError(f"integration must be one of {', '.join(INTEGRATIONS)}")


@dataclass(frozen=True)
class ModelPreset:
    """A named set of model choices: the closure every solver uses.

    ``closure`` is the :class:`Closure`; ``description`` says whose convention
    it is. Options given next to a preset (loss model, momentum, ...) are
    applied on top of it with :func:`dataclasses.replace`.
    """

    name: str
    description: str
    closure: Closure


#: CCBlade / WISDEM / AeroDyn: drag in the induction, momentum on the annulus normal to
#: the (coned) blade, trapezoid rule over hub, stations and tip with zero end loads.
CCBLADE = ModelPreset("ccblade", "CCBlade/WISDEM/AeroDyn conventions (drag in induction, "
                      "precone closure 'ccblade', trapezoid rule)", Closure())
#: The seed appendix's own reading: drag-free induction (A.71/A.72), its precone closure.
SEED = ModelPreset("seed", "the seed appendix's reading (drag-free induction A.71/A.72, "
                   "precone closure 'seed', trapezoid rule)",
                   Closure(drag_in_induction=False, precone_closure="seed"))
MODEL_PRESETS = {p.name: p for p in (CCBLADE, SEED)}


def model_preset(name: str) -> ModelPreset:
    """The preset called ``name`` (``"ccblade"``, the default, or ``"seed"``)."""
    try:
        return MODEL_PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown model preset '{name}'; known: "
                         f"{', '.join(MODEL_PRESETS)}") from None


@dataclass(frozen=True)
class StationState:
    """Every station quantity at an inflow angle φ, as :func:`station_state` returns it.

    ``residual`` is Ning's R(φ) (zero at a BEMT solution); ``a``, ``ap`` the axial and
    tangential induction; ``F`` the loss factor; ``k``, ``kp`` the induction parameters
    k, k'; ``alpha`` (rad), ``cl``, ``cd`` the element's angle and coefficients; ``W``
    the relative speed (m/s); ``phi`` the angle they belong to. Each is a float, a numpy
    array (one entry per station) or a CasADi expression, like φ (``ap`` and ``W`` None
    from ``station_state(..., speed=False)``).
    """

    residual: Expr
    a: Expr
    ap: Expr
    F: Expr
    k: Expr
    kp: Expr
    alpha: Expr
    cl: Expr
    cd: Expr
    W: Expr
    phi: Expr


@dataclass(frozen=True)
class StationContext:
    """Everything :func:`station_state` needs besides φ: the station data, the polar, the
    model choices, the pitch (rad; one value or one per station) and the inflow (m/s).

    ``st`` is a station record (:class:`rotoropt.analysis.operating.Stations`: ``B, s, R,
    R_hub, chord, twist, elastic_twist, sigma, cone, alpha_stall, thickness``); ``polar``
    the callable α → (C_L, C_D) of the same stations. The float solvers
    (:mod:`rotoropt.analysis.reference`) take one and evaluate :meth:`state` many times.
    """

    st: Any
    polar: Callable
    closure: Closure
    pitch: Expr
    vx: Expr
    vy: Expr

    def state(self, phi: Expr) -> StationState:
        """:func:`station_state` at φ."""
        return station_state(phi, st=self.st, polar=self.polar, closure=self.closure,
                             pitch=self.pitch, vx=self.vx, vy=self.vy)

    @property
    def size(self) -> int:
        """Number of stations (points) in this context."""
        return int(np.size(self.vx))

    def subset(self, mask: np.ndarray) -> StationContext:
        """The context of the stations selected by ``mask`` (boolean or indices)."""
        pol = self.polar
        pitch = self.pitch
        if np.ndim(pitch) == 1 and np.size(pitch) == np.size(self.vx):  # one pitch per station
            pitch = np.asarray(pitch)[mask]
        return replace(self, st=self.st.subset(mask), vx=self.vx[mask], vy=self.vy[mask],
                       polar=pol.subset(mask) if hasattr(pol, "subset") else pol, pitch=pitch)

    @property
    def shares_prefix(self) -> bool:
        """R(φ) depends on the inflow only through its last term λ_r = vy/vx (no cascade
        correction, no operating-point stall delay): see :func:`station_state`."""
        return not self.closure.cascade and getattr(self.polar, "stall_delay", None) is None


def station_state(phi: Expr, *, st: Any, polar: Callable, closure: Closure, pitch: Expr,
                  vx: Expr, vy: Expr, speed: bool = True) -> StationState:
    """Every station quantity as a function of the inflow angle φ (A.71–A.76, Ning's form).

    Parameters
    ----------
    phi
        Inflow angle (rad), one per station (array or CasADi column).
    st
        Station data (:class:`rotoropt.analysis.operating.Stations`-like record with
        ``B, s, R, R_hub, chord, twist, elastic_twist, sigma, cone, alpha_stall,
        thickness``).
    polar
        Callable α → (C_L, C_D) on the same kind of object as φ.
    closure
        The model choices.
    pitch
        Blade pitch (rad).
    vx, vy
        Normal and tangential inflow (m/s) per station.
    speed
        False: a' and W are not formed (None in the result), for a caller that reads the
        residual and the axial induction only (the largest-root proof).

    Returns
    -------
    StationState
        ``residual`` (Ning's R(φ); zero at a BEMT solution) and a, a', F, k, k',
        α, C_L, C_D, W.

    A thin-airfoil station (C_L = 2π α, no drag) at λ_r = 7 with φ = 6°:

    >>> from types import SimpleNamespace
    >>> st = SimpleNamespace(B=3, s=np.array([40.0]), R=50.0, R_hub=2.0,
    ...     chord=np.array([2.0]), twist=np.array([0.0]), elastic_twist=0.0,
    ...     sigma=solidity(3, np.array([2.0]), np.array([40.0])), cone=np.array([0.0]),
    ...     alpha_stall=np.array([0.25]), thickness=np.array([0.2]))
    >>> x = station_state(np.radians([6.0]), st=st, closure=Closure(),
    ...     polar=lambda al: (2 * np.pi * al, 0.0 * al), pitch=0.0,
    ...     vx=np.array([1.0]), vy=np.array([7.0]))
    >>> bool(0.0 < x.a[0] < 0.5), round(float(np.degrees(x.alpha[0])), 9)
    (True, 6.0)
    """
    m = ops(phi, vx, vy, pitch)
    state = _state(m, phi, st, polar, closure, pitch, vx, vy, 0.0, speed or closure.cascade)
    if closure.cascade:
        lam = vy / vx
        phi0 = m.arctan(m.tan(phi) * (1.0 + state.ap))
        d_alpha = cascade_correction(phi0, state.a, state.ap, lam, 1.0, B=st.B, r=st.s,
                                     chord=st.chord, thickness=st.thickness)
        state = _state(m, phi, st, polar, closure, pitch, vx, vy, d_alpha, speed)
    return state


def ning_residual(sin_phi: Expr, cos_phi: Expr, k: Expr, kp: Expr, a: Expr, F: Expr,
                  closure: Closure, lam: Expr, inv_1ma: Expr = None) -> tuple[Expr, Expr]:
    """Ning's one-unknown residual R(φ) = sin φ/(1 − a) − cos φ (1 − a'/(1 + a'))/λ_r
    from the induction parameters k, k′ (A.44/A.45 through ``closure.momentum``), the
    axial induction a and the loss factor F; returns (R, a'/(1 + a')).

    Works on floats and CasADi symbols alike (sin φ and cos φ are passed in, so a
    symbolic φ keeps one node each). Written once for the solvers and for the
    largest-root proof, which re-evaluates it at many λ_r. ``inv_1ma``: 1/(1 − a) if
    already computed (``closure.momentum.induction`` on numbers).
    """
    mom = closure.momentum
    if inv_1ma is None:
        inv_1ma = mom.one_minus_a_inverse(k, F, a)
    frac = mom.swirl_fraction(kp, a, F) if closure.wake_rotation else 0.0 * kp  # a'/(1 + a')
    return sin_phi * inv_1ma - cos_phi * (1.0 - frac) / lam, frac


def _state(m, phi, st, polar, closure, pitch, vx, vy, delta_alpha, speed=True):
    alpha = angle_of_attack(phi, st.twist, pitch, st.elastic_twist, delta_alpha)
    cl, cd = polar(alpha)
    law = getattr(polar, "stall_delay", None)
    if law is not None:
        # 3-D stall delay at this operating point: C = C_2D(α) + f(c/r, λ_r) ΔC(α), the
        # increments fitted once per station, the factor symbolic in chord and λ_r = Vy/Vx
        dcl, dcd = polar.increments(alpha)
        f_l, f_d = law.operating_factors(chord_over_r=st.chord / st.s, lambda_r=vy / vx,
                               r_over_R=st.s / st.R)
        cl = cl + f_l * dcl
        cd = cd + f_d * dcd
    sp, cp = m.sin(phi), m.cos(phi)
    # on numbers sin φ and cos φ are passed on, and below 4 F sin φ is formed once and a
    # product with κ = 1 left out: the same floats (x · 1 = x; products evaluate left to
    # right) in fewer numpy calls, whose cost per call is most of a small evaluation's; on
    # symbols each expression stays as it was, and so the generated code
    cn, ct = force_coefficients(cl, cd, phi, closure.drag_in_induction,
                                None if m.symbolic else (sp, cp))
    if m.symbolic:
        F = closure.loss.factor(st.B, st.s, st.R, st.R_hub, phi, alpha, st.alpha_stall)
    else:  # sin φ passed on, and the loss terms a caller keeps for its stations
        F = closure.loss.factor(st.B, st.s, st.R, st.R_hub, phi, alpha, st.alpha_stall,
                                sin_phi=sp, terms=getattr(st, "loss_terms", None))
    seed = closure.precone_closure == "seed"
    if seed:
        mc = ops(st.cone)  # numbers, or symbols (the compiled kernel's input)
        kt, kq = mc.cos(st.cone), 1.0 / mc.cos(st.cone)
    else:
        kt, kq = 1.0, 1.0
    if m.symbolic:
        k = st.sigma * cn * kt / (4.0 * F * sp * sp)
        kp = st.sigma * ct * kq / (4.0 * F * sp * cp)
    else:
        q = 4.0 * F * sp
        sn, sq = st.sigma * cn, st.sigma * ct
        if seed:
            sn, sq = sn * kt, sq * kq
        k = sn / (q * sp)
        kp = sq / (q * cp)
    if m.symbolic:
        a = closure.momentum.axial_induction(k, F)
        residual, frac = ning_residual(sp, cp, k, kp, a, F, closure, vy / vx)
    else:
        # a and 1/(1 − a) from one loading test; vy/1.0 is vy (the proof passes λ_r as vy)
        a, inv_1ma = closure.momentum.induction(k, F)
        lam = vy if type(vx) is float and vx == 1.0 else vy / vx
        residual, frac = ning_residual(sp, cp, k, kp, a, F, closure, lam, inv_1ma)
    ap = W = None
    if speed:
        ap = frac / (1.0 - frac)
        W = m.sqrt((vx * (1.0 - a)) ** 2 + (vy * (1.0 + ap)) ** 2)
    return StationState(
        residual=residual, a=a, ap=ap, F=F, k=k, kp=kp, alpha=alpha, cl=cl, cd=cd, W=W, phi=phi
    )


# --------------------------------------------------------------------------
# Loads and rotor integrals (A.46–A.54, A.77–A.81)
# --------------------------------------------------------------------------


def distributed_loads(rho: float, W: Expr, chord: Expr, cl: Expr, cd: Expr,
                      phi: Expr) -> tuple[Expr, Expr]:
    """Normal and tangential load per unit span of one blade, N/m (A.46–A.49, A.79).

    N' = ½ ρ W² c (C_L cos φ + C_D sin φ), T' = ½ ρ W² c (C_L sin φ − C_D cos φ).
    """
    cn, ct = force_coefficients(cl, cd, phi, True)
    q = 0.5 * rho * W**2 * chord
    return q * cn, q * ct


def trapezoid_weights(x: np.ndarray) -> np.ndarray:
    """Weights w with Σ w_i y_i = trapezoid integral of y over the nodes x."""
    x = np.asarray(x, float)
    dx = np.diff(x)
    w = np.zeros_like(x)
    w[:-1] += 0.5 * dx
    w[1:] += 0.5 * dx
    return w


def simpson_weights(x: np.ndarray) -> np.ndarray:
    """Weights of the composite Simpson rule on the nodes x (any spacing).

    Pairs of panels (h₀, h₁) take the three-point rule of the parabola through
    their nodes, w = (h₀+h₁)/6 · [2 − h₁/h₀, (h₀+h₁)²/(h₀h₁), 2 − h₀/h₁]; a panel
    that cannot be paired (an odd count, or a neighbour more than twice or less
    than half as long, where the parabola's weights would turn negative) takes
    the trapezoid rule. Exact for cubics on every pair; O(h⁴) on smooth loads.
    """
    x = np.asarray(x, float)
    h = np.diff(x)
    w = np.zeros_like(x)
    i = 0
    while i < h.size:
        if i + 1 < h.size and 0.5 <= h[i + 1] / h[i] <= 2.0:
            h0, h1 = h[i], h[i + 1]
            c = (h0 + h1) / 6.0
            w[i] += c * (2.0 - h1 / h0)
            w[i + 1] += c * (h0 + h1) ** 2 / (h0 * h1)
            w[i + 2] += c * (2.0 - h0 / h1)
            i += 2
        else:
            w[i] += 0.5 * h[i]
            w[i + 1] += 0.5 * h[i]
            i += 1
    return w


def integration_weights(x: np.ndarray, rule: str = "trapezoid") -> np.ndarray:
    """Quadrature weights on the nodes x: ``"trapezoid"`` or ``"simpson"``."""
    if rule == "trapezoid":
        return trapezoid_weights(x)
    if rule == "simpson":
        return simpson_weights(x)
    raise ValueError(f"integration must be one of {', '.join(INTEGRATIONS)}")


def flap_moment_matrix(arc: np.ndarray) -> np.ndarray:
    """Matrix M with (M @ f)[j] = ∫_{s_j}^{R} f(η) (η − s_j) dη by the trapezoid rule (A.80).

    The integrand f is given at the nodes ``arc`` (including the end nodes).
    """
    x = np.asarray(arc, float)
    n = x.size
    out = np.zeros((n, n))
    for j in range(n):
        xs = x[j:]
        w = trapezoid_weights(xs)
        out[j, j:] = w * (xs - x[j])
    return out


def rotor_totals(Np: Expr, Tp: Expr, *, n_blades: int, w_thrust: np.ndarray,
                 w_torque: np.ndarray, w_flap: np.ndarray | None, xi: Expr,
                 omega: Expr) -> tuple[Expr, Expr, Expr, Expr]:
    """Thrust, torque, power and root flap moment from the distributed loads (A.77–A.81).

    T = B Σ w_T N', Q = B Σ w_Q T', P = Ω Q, M_flap = Σ w_M (N' cos ξ + T' sin ξ), with
    the quadrature weights of the stations (w_T includes cos δ, w_Q the radius, w_M the
    lever arm of :func:`flap_moment_matrix`'s root row; all include the sector mean) and
    ξ = β₀ + β_e + θ at the root (A.81). The loads are a CasADi column (one solve) or a
    numpy array with one row per operating point (``xi`` and ``omega`` then one per row,
    ``xi`` as a column). ``w_flap`` None: no flap moment (returned as None).

    >>> T, Q, P, M = rotor_totals(np.array([1.0, 2.0]), np.array([0.5, 0.5]), n_blades=3,
    ...     w_thrust=np.array([1.0, 1.0]), w_torque=np.array([2.0, 4.0]),
    ...     w_flap=np.array([3.0, 1.0]), xi=0.0, omega=2.0)
    >>> float(T), float(Q), float(P), float(M)
    (9.0, 9.0, 18.0, 5.0)
    """
    T = n_blades * weighted_sum(w_thrust, Np)
    Q = n_blades * weighted_sum(w_torque, Tp)
    if w_flap is None:  # a caller that takes the flap moment from its spanwise distribution
        return T, Q, omega * Q, None
    m = ops(Np, Tp, xi, omega)
    Mf = weighted_sum(w_flap, Np * m.cos(xi) + Tp * m.sin(xi))
    return T, Q, omega * Q, Mf


def rotor_coefficients(power: Expr, thrust: Expr, torque: Expr, *, rho: float, wind: Expr,
                       area: float, radius: float) -> tuple[Expr, Expr, Expr]:
    """C_P = P / (q V), C_T = T / q, C_Q = Q / (q R) with q = ½ ρ V² A (A.78).

    The one normalisation of every table, schedule and design result: the swept area
    and radius are the rotor's (precone and prebend included). Works on floats, arrays
    (one entry per operating point) and CasADi expressions.

    >>> cp, ct, cq = rotor_coefficients(0.5, 1.0, 0.25, rho=1.0, wind=1.0, area=2.0,
    ...                                 radius=0.5)
    >>> float(cp), float(ct), float(cq)
    (0.5, 1.0, 0.5)
    """
    q = 0.5 * rho * area * wind**2
    return power / (q * wind), thrust / q, torque / (q * radius)
