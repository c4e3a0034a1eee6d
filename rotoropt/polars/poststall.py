"""Polar corrections for finite aspect ratio and for angles beyond stall (A.60–A.70).

Every function here is pure: it takes a :class:`~rotoropt.polars.table.Polar` (or numpy
arrays) and returns a new object; the input is never modified. Angles inside the
formulas are radians (as in the seed); tables stay in degrees.

Three corrections, matching the seed's section A.4.1:

* :func:`aspect_ratio_correction` — Lanchester–Prandtl, pre-stall (A.60–A.62).
* :func:`viterna_extrapolate` — Viterna–Corrigan beyond stall (A.63–A.67), then
  reflection to −180…180° as in the seed's Figure A.11 (and AirfoilPrep/CCBlade).
* :func:`flat_plate_extrapolate` — flat-plate normal force beyond the data
  (A.68–A.70), scaled with the tip-loss factor F.

The pure laws are public too (:func:`viterna_coefficients`,
:func:`viterna_cd_max`, :func:`flat_plate_coefficients`, :func:`flat_plate_cn90`)
so that they can be checked against the equations directly.

Pitching moment: none of these models says anything about C_M, so an
extrapolated table is returned without a C_M column (``cm=None``) and the
returned polar's ``source`` says so. The aspect-ratio correction keeps C_M.

A.60–A.62 (finite aspect ratio) and a tip-loss factor both represent the tip
effect: use 2-D data with tip loss *or* aspect-ratio-corrected data without it,
never both (the seed offers them as alternatives).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from rotoropt.errors import InputError
from rotoropt.polars.table import Polar

#: Lift reduction of the reflected Viterna branches (AirfoilPrep / CCBlade value).
LIFT_REDUCTION = 0.7

#: Hoerner's flat-plate normal-force law C_N = 1 / (A + B / sin α) (A.70.a).
_HOERNER_A = 0.222
_HOERNER_B = 0.283  # the extraction prints 0.238; 0.283 gives 1/(A + B) = 1.98 at 90°
#: C_N at 90° for F ≥ 1 and for F ≤ 0.5 (A.70.a, A.70.c).
CN90_FULL = 1.98
CN90_LOW = 1.17
#: Constant of the tanh blend of A.70.b (printed "22.12", read as 12.22).
_CN90_K = 12.22

#: Where :func:`viterna_extrapolate` looks for the stall angle (deg).
STALL_SEARCH_DEG = (-5.0, 30.0)


# --------------------------------------------------------------------------- helpers


def smoothstep(t: np.ndarray) -> np.ndarray:
    """Cubic 0→1 ramp with zero slope at both ends (C¹ blends, no kinks at the joins)."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _unique_sorted(values: np.ndarray, tol: float = 1e-7) -> np.ndarray:
    """Sort and drop points closer than ``tol`` to their predecessor.

    Model segments share their end points and sometimes coincide with data angles;
    the Polar demands strictly increasing α, so near-duplicates are merged.
    """
    v = np.sort(np.asarray(values, dtype=float))
    keep = np.concatenate(([True], np.diff(v) > tol))
    return v[keep]


def _check_positive(value: float, name: str, source: str) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > 0.0):
        raise InputError(f"{name} must be a positive number", source=source, field=name,
                         value=value)
    return v


def _check_n_points(n_points: int, source: str) -> int:
    if int(n_points) != n_points or n_points < 2:
        raise InputError("n_points must be an integer >= 2", source=source, field="n_points",
                         value=n_points)
    return int(n_points)


def _unchanged(polar: Polar, what: str) -> Polar:
    return polar.with_table(polar.alpha_deg, polar.cl, polar.cd, polar.cm,
                            note=f"already -180..180 deg; {what} not applied")


# --------------------------------------------------------------------------- A.60–A.62


def aspect_ratio_correction(
    polar: Polar,
    aspect_ratio: float,
    *,
    alpha_max_deg: float = 15.0,
    fade_deg: float = 10.0,
) -> Polar:
    """Lanchester–Prandtl finite-aspect-ratio correction of 2-D data (A.60–A.62).

    With the 2-D ("infinite") data C_L', C_D', α' and angles in radians::

        C_L = C_L'                                   (A.60)
        C_D = C_D' + C_L² / (π AR)                   (A.61)
        α   = α'  + C_L  / (π AR)                    (A.62)

    Lifting-line theory holds for attached flow only, so the increments are
    multiplied by a weight w(α') that is 1 for |α'| ≤ ``alpha_max_deg`` and falls
    smoothly (cubic smoothstep) to 0 at |α'| = ``alpha_max_deg + fade_deg``; beyond
    that the table is unchanged (post-stall finite-span effects belong to the
    Viterna C_D,max of A.67 instead). Each row keeps its C_L and C_M and moves to
    its new angle.

    Do not combine with a tip-loss factor in the BEMT: the seed offers the two as
    alternative ways to account for the finite blade, and using both counts the
    tip effect twice.

    Parameters
    ----------
    polar
        2-D table.
    aspect_ratio
        Blade aspect ratio AR (> 0), e.g. R / c at 75 % span.
    alpha_max_deg
        |α'| up to which the full correction applies (deg).
    fade_deg
        Width of the fade to zero (deg, ≥ 0; 0 gives a hard cut).

    Returns
    -------
    Polar
        The corrected table (same rows, shifted α).

    Raises
    ------
    InputError
        If AR is not positive, the fade window is not inside ±180°, or the α shift
        would fold the table (α no longer strictly increasing: a very small AR
        with a steep lift curve).
    """
    src = polar.source
    ar = _check_positive(aspect_ratio, "aspect_ratio", src)
    if not (np.isfinite(alpha_max_deg) and alpha_max_deg > 0.0):
        raise InputError("alpha_max_deg must be positive", source=src, field="alpha_max_deg",
                         value=alpha_max_deg)
    if not (np.isfinite(fade_deg) and fade_deg >= 0.0):
        raise InputError("fade_deg must be >= 0", source=src, field="fade_deg", value=fade_deg)
    if alpha_max_deg + fade_deg >= 180.0:
        raise InputError("alpha_max_deg + fade_deg must stay below 180 deg", source=src,
                         field="alpha_max_deg", value=alpha_max_deg + fade_deg)

    a = polar.alpha_deg
    cl = polar.cl
    if fade_deg > 0.0:
        w = 1.0 - smoothstep((np.abs(a) - alpha_max_deg) / fade_deg)
    else:
        w = (np.abs(a) <= alpha_max_deg).astype(float)
    k = 1.0 / (np.pi * ar)
    cd = polar.cd + w * k * cl**2                       # A.61
    alpha = a + np.degrees(w * k * cl)                  # A.62 (shift computed in radians)

    steps = np.diff(alpha)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(
            f"the induced-angle shift C_L/(pi AR) folds the table at row {i + 1} "
            f"({a[i - 1]:g} -> {alpha[i - 1]:.4g} deg and {a[i]:g} -> {alpha[i]:.4g} deg); "
            "use a larger aspect ratio or a smaller alpha_max_deg",
            source=src, field="aspect_ratio", value=ar, row=polar._row(i),
        )
    return polar.with_table(alpha, cl.copy(), cd, None if polar.cm is None else polar.cm.copy(),
                            note=f"aspect ratio {ar:g} (A.60-A.62)")


# --------------------------------------------------------------------------- A.63–A.67


def viterna_cd_max(aspect_ratio: float | None) -> float:
    """C_D,max of the Viterna model from the aspect ratio (A.67).

    ``C_D,max = 1.11 + 0.018 AR`` for AR ≤ 50 and 2.01 for AR > 50 (the two
    branches meet at AR = 50). ``None`` stands for 2-D data (AR → ∞): 2.01.
    """
    if aspect_ratio is None:
        return 2.01
    ar = _check_positive(aspect_ratio, "aspect_ratio", "<viterna>")
    return 1.11 + 0.018 * ar if ar <= 50.0 else 2.01


def viterna_coefficients(
    alpha_rad: ArrayLike,
    cl_s: float,
    cd_s: float,
    alpha_s: float,
    cd_max: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Viterna–Corrigan post-stall lift and drag (A.63–A.66), vectorised.

    ::

        C_L = C_D,max sin α cos α + K_L cos²α / sin α                 (A.63)
        C_D = C_D,max sin²α      + K_D cos α                          (A.64)
        K_L = (C_L,s − C_D,max sin α_s cos α_s) sin α_s / cos²α_s     (A.65)
        K_D = (C_D,s − C_D,max sin²α_s) / cos α_s                     (A.66)

    The model is meant for α_s < α ≤ π/2; by construction it returns (C_L,s, C_D,s)
    at α = α_s and (0, C_D,max) at α = π/2.

    Parameters
    ----------
    alpha_rad
        Angle(s) of attack (rad), in (0, π/2] for the formula to be finite.
    cl_s, cd_s
        C_L and C_D at the stall (matching) angle.
    alpha_s
        Stall angle (rad), in (0, π/2).
    cd_max
        Drag at 90° (A.67, :func:`viterna_cd_max`).

    Returns
    -------
    cl, cd : numpy.ndarray
    """
    alpha = np.asarray(alpha_rad, dtype=float)
    ss, cs = np.sin(alpha_s), np.cos(alpha_s)
    k_l = (cl_s - cd_max * ss * cs) * ss / cs**2        # A.65
    k_d = (cd_s - cd_max * ss**2) / cs                  # A.66
    s, c = np.sin(alpha), np.cos(alpha)
    cl = cd_max * s * c + k_l * c**2 / s                # A.63
    cd = cd_max * s**2 + k_d * c                        # A.64
    return cl, cd


def _stall_angle(polar: Polar, window: tuple[float, float]) -> float:
    """Angle of maximum C_L among the rows inside ``window`` (deg)."""
    a = polar.alpha_deg
    inside = (a >= window[0]) & (a <= window[1]) & (a > 0.0)
    if not np.any(inside):
        raise InputError(
            f"no rows between {max(window[0], 0.0):g} and {window[1]:g} deg to find the stall "
            "angle in; pass alpha_stall_deg",
            source=polar.source, field="alpha", value=(float(a[0]), float(a[-1])),
        )
    idx = np.flatnonzero(inside)
    return float(a[idx[int(np.argmax(polar.cl[idx]))]])


def viterna_extrapolate(
    polar: Polar,
    *,
    aspect_ratio: float | None = None,
    cd_max: float | None = None,
    alpha_stall_deg: float | None = None,
    n_points: int = 30,
    lift_reduction: float = LIFT_REDUCTION,
    bridge_deg: float = 10.0,
    stall_search_deg: tuple[float, float] = STALL_SEARCH_DEG,
    alpha_min_deg: float | None = None,
    force: bool = False,
) -> Polar:
    """Extend a table to −180…180° with Viterna–Corrigan and reflection (A.63–A.67, Fig. A.11).

    Construction (α in degrees; U is the unreduced positive-side lift model):

    * **Data** are kept unchanged from their lowest angle up to the stall angle
      α_s (rows beyond α_s on the positive side are replaced: A.63–A.64 are the
      model for α_s < α ≤ 90°).
    * **α_s < α ≤ 90°** — Viterna (A.63, A.64) with C_L,s, C_D,s taken from the
      table at α_s: U(α) = C_L,V(α), C_D = C_D,V(α). Meets the data at α_s and
      gives C_D(90°) = C_D,max, C_L(90°) = 0.
    * **90° < α ≤ 180° − α_s** — lift mirrored and reduced, C_L = −k U(180° − α)
      with k = ``lift_reduction`` (0.7, as AirfoilPrep and CCBlade).
    * **180° − α_s < α ≤ 180°** — lift linear from −k C_L,s to 0 at 180°.
    * **Negative side** — lift is the odd reflection of the positive side, reduced:
      C_L(α) = −k U(−α) for −180° ≤ α ≤ α_b (the CCBlade rule, which also reduces
      the forward-flow branch −90°…−α_s).
    * **Drag everywhere outside the data** is the mirror image of the positive
      forward-flow curve P (data on 0…α_s, Viterna on α_s…90°) about 0° and about
      ±90°: C_D(α) = P(|α|) for |α| ≤ 90°, P(180° − |α|) beyond. So C_D is even,
      symmetric about ±90°, and C_D(±180°) = C_D,data(0°) (trailing edge first).
    * **Bridge** — between the lowest data angle α_low and α_b =
      min(−α_s, α_low − ``bridge_deg``) both coefficients are interpolated linearly
      (Figure A.11's "interpolation between limits"). Unlike CCBlade, which jumps
      when the data reach below −α_s, this always meets the data.

    Every piece meets its neighbours, so the table is continuous on −180…180°
    and periodic (C_L = 0 and the same C_D at ±180°).

    Parameters
    ----------
    polar
        The table; it must contain rows on both sides of 0° up to α_s (the drag
        mirror uses the data on 0…α_s).
    aspect_ratio
        AR for C_D,max (A.67). Ignored when ``cd_max`` is given.
    cd_max
        C_D at 90°; overrides ``aspect_ratio``. With neither, 2.01 (2-D, AR > 50).
    alpha_stall_deg
        Matching angle α_s (deg, 0 < α_s < 90). Default: the angle of the largest
        C_L among the rows in ``stall_search_deg`` (−5…30°) with α > 0; if the
        maximum sits on the window's edge that edge is used. Pass
        ``polar.alpha_deg[-1]`` to match at the last row and keep all data
        (CCBlade's rule). A value between rows is interpolated and added as a row.
    n_points
        Samples per extrapolated segment (≥ 2).
    lift_reduction
        Factor k on the reflected lift (0.7).
    bridge_deg
        Minimum width of the negative-side bridge (deg, > 0).
    stall_search_deg
        Window (deg) for the default α_s.
    alpha_min_deg
        Lowest data angle kept (deg); default all rows, or −30° when ``force``
        re-extrapolates a full-range table.
    force
        Re-extrapolate a table that already covers ±180° (otherwise it is
        returned unchanged with a note).

    Returns
    -------
    Polar
        Full-range table (α from −180 to 180°), ``cm=None``.

    Raises
    ------
    InputError
        Bad parameters, no data at 0°, α_s outside the data, or C_D,max < C_D,s.
    """
    src = polar.source
    if polar.is_full_range and not force:
        return _unchanged(polar, "Viterna extrapolation")
    n = _check_n_points(n_points, src)
    k = float(lift_reduction)
    if not (np.isfinite(k) and 0.0 <= k <= 1.0):
        raise InputError("lift_reduction must lie in [0, 1]", source=src, field="lift_reduction",
                         value=lift_reduction)
    bridge = _check_positive(bridge_deg, "bridge_deg", src)
    if cd_max is None:
        cdmax = viterna_cd_max(aspect_ratio)
    else:
        cdmax = _check_positive(cd_max, "cd_max", src)

    a_all, cl_all, cd_all = polar.alpha_deg, polar.cl, polar.cd
    if alpha_min_deg is None and polar.is_full_range:
        alpha_min_deg = -stall_search_deg[1]
    if alpha_min_deg is not None:
        keep = a_all >= alpha_min_deg
        a_all, cl_all, cd_all = a_all[keep], cl_all[keep], cd_all[keep]

    if alpha_stall_deg is None:
        a_s = _stall_angle(polar, stall_search_deg)
    else:
        a_s = float(alpha_stall_deg)
    if not (np.isfinite(a_s) and 0.0 < a_s < 90.0):
        raise InputError("the stall angle must lie strictly between 0 and 90 deg", source=src,
                         field="alpha_stall_deg", value=alpha_stall_deg)
    if a_all.size == 0 or a_all[0] > 0.0 or a_all[-1] < a_s:
        lo = float(a_all[0]) if a_all.size else float("nan")
        hi = float(a_all[-1]) if a_all.size else float("nan")
        raise InputError(
            f"the kept data must cover 0..{a_s:g} deg (the drag mirror and the matching point "
            "use them)",
            source=src, field="alpha", value=(lo, hi),
        )

    cl_s = float(np.interp(a_s, a_all, cl_all))
    cd_s = float(np.interp(a_s, a_all, cd_all))
    if cdmax < cd_s:
        raise InputError(
            f"cd_max = {cdmax:g} is below the drag at the stall angle ({cd_s:g} at {a_s:g} deg)",
            source=src, field="cd_max", value=cdmax,
        )

    # Kept data: rows below α_s, plus the matching point itself.
    below = a_all < a_s - 1e-9
    a_d = np.append(a_all[below], a_s)
    cl_d = np.append(cl_all[below], cl_s)
    cd_d = np.append(cd_all[below], cd_s)
    a_s_rad = np.radians(a_s)

    def viterna(x_deg):
        return viterna_coefficients(np.radians(x_deg), cl_s, cd_s, a_s_rad, cdmax)

    def forward_drag(x_deg):
        """P(x), 0 ≤ x ≤ 90: data up to α_s, Viterna beyond."""
        x = np.asarray(x_deg, dtype=float)
        out = np.interp(x, a_d, cd_d)
        hi = x > a_s
        if np.any(hi):
            out = np.where(hi, viterna(np.where(hi, x, 90.0))[1], out)
        return out

    def drag(alpha_deg):
        aa = np.abs(np.asarray(alpha_deg, dtype=float))
        return forward_drag(np.where(aa <= 90.0, aa, 180.0 - aa))

    def lift_u(x_deg):
        """U(x), α_s ≤ x ≤ 180: unreduced positive-side lift."""
        x = np.asarray(x_deg, dtype=float)
        xv = np.clip(np.where(x <= 90.0, x, 180.0 - x), a_s, 90.0)
        v = viterna(xv)[0]
        ramp = -cl_s * (180.0 - x) / a_s
        return np.where(x <= 90.0, v, np.where(x <= 180.0 - a_s, -v, ramp))

    def lift(alpha_deg):
        x = np.asarray(alpha_deg, dtype=float)
        pos = x >= a_s
        u = lift_u(np.where(pos, x, -x))
        return np.where(pos, np.where(x > 90.0, k * u, u), -k * u)

    def segments(edges):
        return np.concatenate([np.linspace(edges[i], edges[i + 1], n + 1)
                               for i in range(len(edges) - 1)])

    # Positive side: α_s … 180, with extra points at the mirrored data angles so that
    # the mirrored drag is reproduced exactly.
    mirror = a_d[(a_d >= 0.0) & (a_d < a_s)]
    pos_grid = _unique_sorted(np.concatenate((
        segments([a_s, 90.0, 180.0 - a_s, 180.0]), 180.0 - mirror)))
    pos_grid = pos_grid[pos_grid > a_s + 1e-7]

    # Negative side: −180 … α_b (model), α_b … α_low (bridge).
    a_low = float(a_d[0])
    if a_low <= -180.0 + 1e-9:
        neg_grid = np.empty(0)
        bridge_grid = np.empty(0)
        cl_b = cd_b = np.empty(0)
    else:
        a_b = max(-180.0, min(-a_s, a_low - bridge))
        model = _unique_sorted(np.concatenate((
            segments([-180.0, -180.0 + a_s, -90.0, -a_s]), mirror - 180.0, [-180.0])))
        neg_grid = np.append(model[model < a_b - 1e-7], a_b)
        # Bridge: linear between the model at α_b and the lowest data row.
        t = np.linspace(0.0, 1.0, n + 1)[1:-1]
        bridge_grid = a_b + t * (a_low - a_b)
        l_b, d_b = float(lift(a_b)), float(drag(a_b))
        cl_b = l_b + t * (cl_d[0] - l_b)
        cd_b = d_b + t * (cd_d[0] - d_b)

    alpha = np.concatenate((neg_grid, bridge_grid, a_d, pos_grid))
    cl = np.concatenate((lift(neg_grid), cl_b, cl_d, lift(pos_grid)))
    cd = np.concatenate((drag(neg_grid), cd_b, cd_d, drag(pos_grid)))
    cd = np.maximum(cd, 0.0)  # the pieces are non-negative; guard round-off only
    note = (f"Viterna (A.63-A.67) alpha_s={a_s:g} deg, cd_max={cdmax:g}, "
            f"reflected with lift x{k:g}; cm dropped")
    return polar.with_table(alpha, cl, cd, None, note=note)


# --------------------------------------------------------------------------- A.68–A.70


def flat_plate_cn90(F: ArrayLike = 1.0) -> np.ndarray:
    """Flat-plate normal force at 90° as a function of the tip-loss factor (A.70).

    ::

        C_N,90 = 1.98                                          F ≥ 1      (A.70.a)
        C_N,90 = 1.98 − 0.81 tanh(12.22 (1 − F)/(2F)) / T     0.5 < F < 1 (A.70.b)
        C_N,90 = 1.17                                          F ≤ 0.5    (A.70.c)

    Reading of A.70.b: the extraction prints the constant as "22.12" (its integer
    and fraction swapped, as "98.1" for 1.98) and the argument's pieces as
    (1 − F), F and 2; the argument 12.22 (1 − F)/(2F) is 0 at F = 1 (meets A.70.a)
    and 6.11 at F = 0.5. As printed, tanh(6.11) = 1 − 9.8e-6, so the law would end
    at 1.170008, a jump of 8e-6 against A.70.c. Dividing by T = tanh(6.11) makes
    the blend meet 1.17 exactly; it changes no value by more than 8e-6.

    Parameters
    ----------
    F
        Tip-loss factor(s), > 0 (scalar or array).
    """
    f = np.asarray(F, dtype=float)
    if np.any(~np.isfinite(f)) or np.any(f <= 0.0):
        raise InputError("the tip-loss factor F must be positive", field="F", value=F)
    fc = np.clip(f, 0.5, 1.0)
    arg = _CN90_K * (1.0 - fc) / (2.0 * fc)
    full = np.tanh(_CN90_K * 0.5 / (2.0 * 0.5))
    return CN90_FULL - (CN90_FULL - CN90_LOW) * np.tanh(arg) / full


def flat_plate_coefficients(alpha_rad: ArrayLike,
                            F: ArrayLike = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Flat-plate lift and drag over the full circle (A.68–A.70), vectorised.

    ::

        C_N = C_N,90(F) · g(α),   g(α) = (A + B) sin α / (A |sin α| + B)
        C_L = C_N cos α                                    (A.68)
        C_D = C_N sin α                                    (A.69)

    with Hoerner's A = 0.222, B = 0.283: for 0 < α < 180°, C_N,90 g(α) =
    1.98 / (A + B) / (A + B / sin α), i.e. Hoerner's law 1/(0.222 + 0.283/sin α)
    normalised so that C_N(90°) = C_N,90(F) exactly (Hoerner alone gives 1.9802;
    the seed's A.70.a caps it with min(·, 1.98), which clips only within ±1.1° of
    90° and leaves a kink). The |sin α| form makes C_N odd in α (the normal force
    changes sign with the side the flow comes from) and gives C_D = C_N sin α ≥ 0
    everywhere, C_L < 0 for 90° < α < 180° (flow from the trailing edge), and
    C_L = C_D = 0 at 0° and ±180°. The F dependence is the continuous form of
    A.70: C_N,90(F) from :func:`flat_plate_cn90`.

    Parameters
    ----------
    alpha_rad
        Angle(s) of attack (rad), any real value.
    F
        Tip-loss factor(s), broadcast against ``alpha_rad``.

    Returns
    -------
    cl, cd : numpy.ndarray
    """
    alpha = np.asarray(alpha_rad, dtype=float)
    s = np.sin(alpha)
    g = (_HOERNER_A + _HOERNER_B) * s / (_HOERNER_A * np.abs(s) + _HOERNER_B)
    cn = flat_plate_cn90(F) * g
    return cn * np.cos(alpha), cn * s


def flat_plate_extrapolate(
    polar: Polar,
    *,
    tip_loss_F: float = 1.0,
    blend_deg: float = 10.0,
    n_points: int = 30,
    alpha_range_deg: tuple[float, float] | None = None,
    force: bool = False,
) -> Polar:
    """Extend a table to −180…180° with flat-plate theory (A.68–A.70).

    The data are kept unchanged over their whole range. Beyond the last row on
    each side, the plate law of :func:`flat_plate_coefficients` takes over through
    a blend window of width w = ``blend_deg`` (shrunk if the gap to ±180° is
    smaller): with α_e the data end and t = (α − α_e)/w,

        C(α) = C_plate(α) + (1 − S(t)) · (C_data(α_e) − C_plate(α_e)),

    S the cubic smoothstep. So the result meets the data at α_e, follows the plate
    law's shape inside the window, and equals the plate law (value and slope)
    from α_e + w on. The plate law is periodic, so the table closes at ±180°
    (C_L = C_D = 0 there).

    Parameters
    ----------
    polar
        The table.
    tip_loss_F
        Tip-loss factor F (> 0) that sets C_N,90 (A.70).
    blend_deg
        Width of each blend window (deg, > 0).
    n_points
        Samples per extrapolated segment (≥ 2): the blend window, then up to ±90°,
        then to ±180° (so ±90° is always a row).
    alpha_range_deg
        Range (deg) of data rows to keep; default all rows, or (−30, 30) when
        ``force`` re-extrapolates a full-range table.
    force
        Re-extrapolate a table that already covers ±180° (otherwise it is
        returned unchanged with a note).

    Returns
    -------
    Polar
        Full-range table, ``cm=None``.
    """
    src = polar.source
    if polar.is_full_range and not force:
        return _unchanged(polar, "flat-plate extrapolation")
    n = _check_n_points(n_points, src)
    blend = _check_positive(blend_deg, "blend_deg", src)
    F = _check_positive(tip_loss_F, "tip_loss_F", src)

    a, cl_in, cd_in = polar.alpha_deg, polar.cl, polar.cd
    if alpha_range_deg is None and polar.is_full_range:
        alpha_range_deg = (-30.0, 30.0)
    if alpha_range_deg is not None:
        keep = (a >= alpha_range_deg[0]) & (a <= alpha_range_deg[1])
        a, cl_in, cd_in = a[keep], cl_in[keep], cd_in[keep]
        if a.size < 2:
            raise InputError("fewer than 2 rows inside alpha_range_deg", source=src,
                             field="alpha_range_deg", value=alpha_range_deg)

    def plate(x_deg):
        return flat_plate_coefficients(np.radians(x_deg), F)

    def side(a_end: float, c_end: tuple[float, float], sign: float):
        """Samples from the data end a_end outward to sign·180 (end itself excluded)."""
        limit = 180.0 * sign
        gap = abs(limit - a_end)
        if gap <= 1e-9:
            return np.empty(0), np.empty(0), np.empty(0)
        w = min(blend, gap)
        a_w = a_end + sign * w
        # Rest of the side split at ±90° so that the drag peak C_N,90 is a table row.
        edges = [a_w] + [e for e in (90.0 * sign,) if abs(e) > abs(a_w) + 1e-7] + [limit]
        rest = [np.linspace(edges[i], edges[i + 1], n + 1)[1:] for i in range(len(edges) - 1)]
        x = np.concatenate([np.linspace(a_end, a_w, n + 1)[1:]]
                           + (rest if gap > w + 1e-9 else []))
        t = np.abs(x - a_end) / w
        fade = 1.0 - smoothstep(t)
        pl_end = plate(a_end)
        pl_cl, pl_cd = plate(x)
        cl = pl_cl + fade * (c_end[0] - pl_end[0])
        cd = pl_cd + fade * (c_end[1] - pl_end[1])
        return x, cl, cd

    xh, clh, cdh = side(float(a[-1]), (float(cl_in[-1]), float(cd_in[-1])), +1.0)
    xl, cll, cdl = side(float(a[0]), (float(cl_in[0]), float(cd_in[0])), -1.0)
    alpha = np.concatenate((xl[::-1], a, xh))
    cl = np.concatenate((cll[::-1], cl_in, clh))
    cd = np.maximum(np.concatenate((cdl[::-1], cd_in, cdh)), 0.0)
    note = f"flat plate (A.68-A.70) F={F:g}, blend {blend:g} deg; cm dropped"
    return polar.with_table(alpha, cl, cd, None, note=note)


__all__ = [
    "LIFT_REDUCTION",
    "aspect_ratio_correction",
    "flat_plate_cn90",
    "flat_plate_coefficients",
    "flat_plate_extrapolate",
    "viterna_cd_max",
    "viterna_coefficients",
    "viterna_extrapolate",
]
