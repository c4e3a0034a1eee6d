"""The float reference solver: Ning's bracketing on the φ residual, vectorised over stations.

This is the independent check of every CasADi solve and its fallback. For each
station it looks for a sign change of R(φ) (:func:`rotoropt.bemt.station_state`)

1. in the windmill region 0 < φ ≤ π/2 — the physical branch; where several
   roots exist (stalled stations can have three) the one at the *largest* φ,
   i.e. the lowest induction, is taken, which keeps away from the spurious
   a → 1, φ → 0 branch;
2. failing that, in the propeller-brake region −π/4 ≤ φ < 0 (CCBlade's
   residual sin φ (1 − k) − cos φ (1 − k')/λ_r);
3. failing that, in the reversed-flow region π/2 < φ < π;

and refines the bracket with the Anderson–Björck variant of regula falsi to a
tolerance of 1e-13 rad. Stations where no bracket exists are reported with
region ``"no-root"``; nothing is silently zeroed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rotoropt.bemt import StationContext, StationState, ning_residual

EPS = 1e-7
#: Region codes, as stored in results.
WINDMILL, BRAKE, REVERSED, NO_ROOT, END = "windmill", "propeller-brake", "reversed", "no-root", "end"
#: A parked (Ω = 0) rotor: no induction, geometric inflow.
PARKED = "parked"


@dataclass(frozen=True)
class PhiSolution:
    """φ of every station (rad) and the region its root lies in (one string each)."""

    phi: np.ndarray
    region: np.ndarray


@dataclass(frozen=True)
class NewtonSolution:
    """φ of every station (rad) after :func:`newton_phi` and the float residual there."""

    phi: np.ndarray
    residual: np.ndarray


def brake_residual(phi: np.ndarray, state: StationState, vx: np.ndarray,
                   vy: np.ndarray) -> np.ndarray:
    """CCBlade's propeller-brake residual: sin φ (1 − k) − cos φ (1 − k')/λ_r."""
    frac = state.kp
    return np.sin(phi) * (1.0 - state.k) - np.cos(phi) * (1.0 - frac) / (vy / vx)


def _residual(region, phi, ctx):
    with np.errstate(all="ignore"):
        # scans cross poles of R(φ) (cos φ → 0, F → 0); non-finite values are discarded
        stt = ctx.state(phi)
        if region == BRAKE:
            return brake_residual(phi, stt, ctx.vx, ctx.vy)
        return stt.residual


def _scan(region, lo, hi, n, ctx, pick_largest=True):
    """Find a bracket per station on a grid of n angles; return (found, a, b, fa, fb)."""
    grid = np.linspace(lo, hi, n)
    m = ctx.vx.size
    vals = np.empty((n, m))
    for i, g in enumerate(grid):
        vals[i] = _residual(region, np.full(m, g), ctx)
    vals = np.where(np.isfinite(vals), vals, np.nan)
    sign_change = (np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0) & np.isfinite(vals[:-1]) & \
        np.isfinite(vals[1:])
    found = sign_change.any(axis=0)
    if pick_largest:
        idx = n - 2 - np.argmax(sign_change[::-1], axis=0)
    else:
        idx = np.argmax(sign_change, axis=0)
    cols = np.arange(m)
    return found, grid[idx], grid[idx + 1], vals[idx, cols], vals[idx + 1, cols]


def _refine(region, a, b, fa, fb, ctx, tol=1e-13, maxiter=200):
    """Anderson–Björck regula falsi, vectorised; every station keeps a valid bracket."""
    a, b, fa, fb = a.copy(), b.copy(), fa.copy(), fb.copy()
    x = 0.5 * (a + b)
    for _ in range(maxiter):
        done = (np.abs(b - a) < tol) | (fa == 0) | (fb == 0)
        if done.all():
            break
        denom = fb - fa
        x = np.where(denom != 0, b - fb * (b - a) / np.where(denom != 0, denom, 1.0), 0.5 * (a + b))
        # guard: stay strictly inside the bracket, else bisect
        inside = (x > np.minimum(a, b)) & (x < np.maximum(a, b))
        x = np.where(inside, x, 0.5 * (a + b))
        fx = _residual(region, x, ctx)
        same = np.sign(fx) == np.sign(fb)
        # root between a and x when f(x) has the sign of f(b)
        m_ab = 1.0 - fx / np.where(fb != 0, fb, 1.0)
        m_ab = np.where(m_ab > 0, m_ab, 0.5)
        fa_new = np.where(same, fa * m_ab, fb)
        a_new = np.where(same, a, b)
        b_new, fb_new = x, fx
        a = np.where(done, a, a_new)
        fa = np.where(done, fa, fa_new)
        b = np.where(done, b, b_new)
        fb = np.where(done, fb, fb_new)
    pick_a = np.abs(fa) < np.abs(fb)
    return np.where(pick_a, a, b)


def solve_phi(ctx: StationContext, *, n_scan: int = 48) -> PhiSolution:
    """Solve every station's φ by bracketing.

    Returns ``phi`` and ``region`` (one string per station).
    """
    m = ctx.vx.size
    phi = np.zeros(m)
    region = np.full(m, NO_ROOT, dtype=object)
    todo = np.ones(m, dtype=bool)
    for reg, lo, hi, largest in (
        (WINDMILL, EPS, np.pi / 2, True),
        (BRAKE, -np.pi / 4, -EPS, True),
        (REVERSED, np.pi / 2 + EPS, np.pi - EPS, False),
    ):
        if not todo.any():
            break
        sub = ctx.subset(todo)
        found, a, b, fa, fb = _scan(reg, lo, hi, n_scan, sub, pick_largest=largest)
        if found.any():
            sub2 = sub.subset(found)
            root = _refine(reg, a[found], b[found], fa[found], fb[found], sub2)
            idx = np.flatnonzero(todo)[found]
            phi[idx] = root
            region[idx] = reg
        todo[np.flatnonzero(todo)[found]] = False
    return PhiSolution(phi=phi, region=region)


def is_windmill_root(ctx: StationContext, phi: np.ndarray, *, tol: float = 1e-9,
                     n_check: int = 8) -> np.ndarray:
    """Per station: φ is a root of the float residual on the windmill branch, the largest one.

    The cheap check of a solution found elsewhere (a CasADi solve): |R(φ)| < tol,
    0 < φ ≤ π/2, a < 1, and no sign change of R between φ and π/2 on ``n_check``
    angles. Stations that fail it need the full bracketing of :func:`solve_phi`.
    """
    phi = np.asarray(phi, float)
    with np.errstate(all="ignore"):
        st = ctx.state(phi)
        ok = (np.abs(st.residual) < tol) & (phi > 0) & (phi <= np.pi / 2) & (st.a < 1.0)
        gap = np.pi / 2 - phi
        base = np.sign(ctx.state(phi + 1e-3 * gap + 1e-9).residual)
        for f in np.linspace(0.05, 0.999, n_check):
            r = ctx.state(phi + f * gap).residual
            ok &= ~(np.sign(r) * base < 0)
    return ok


def worst_region(reg2d: np.ndarray) -> np.ndarray:
    """Per column (station) of a (sector, station) array of region codes, the worst one."""
    order = [NO_ROOT, REVERSED, BRAKE, PARKED, WINDMILL]
    out = np.full(reg2d.shape[1], WINDMILL, dtype=object)
    for j in range(reg2d.shape[1]):
        col = set(reg2d[:, j])
        out[j] = next((r for r in order if r in col), WINDMILL)
    return out


#: Up to this many stations the proof evaluates the roots and the points above them in
#: one call (the same floats: every operation is per station).
_ONE_CALL_MAX = 1024

#: Offset (rad) above a root where the sign of R(φ) that the scan compares with is taken.
ABOVE_ROOT = 1e-6


def largest_root_check(ctx: StationContext, phi: np.ndarray, *, tol: float = 1e-9, n_scan: int = 48,
                       groups: np.ndarray | None = None,
                       prefix: tuple[np.ndarray, ...] | None = None,
                       last: np.ndarray | None = None, values=None) -> np.ndarray:
    """Per station: φ is a windmill root of the float residual, the one bracketing picks.

    The proof that a root found elsewhere (a CasADi Newton solve) is the largest-φ
    windmill root: |R(φ)| < ``tol``, 0 < φ ≤ π/2, a < 1, and no sign change of R
    between φ and π/2 on the angles :func:`solve_phi` scans — the sign just above φ
    (``ABOVE_ROOT``) followed by every angle of its ``n_scan``-point grid that lies
    above φ, compared pairwise as the scan compares them. If bracketing finds a sign
    change above φ, so does this check, however close the roots lie to each other
    (the scan of fixed fractions of π/2 − φ it replaces stepped over a pair of roots
    0.66° and 2.3° above the smallest, on the Phase VI blade at 19 m/s).

    Vectorised: one float evaluation of every (station, angle) pair at once.
    Stations that fail need the full bracketing of :func:`solve_phi`.

    ``groups`` (optional, one integer per station) labels stations with the same
    station data and pitch, which may differ only in the inflow (vx, vy) — the points
    of a C_P surface at one pitch. Without cascade correction and operating-point stall
    delay, everything in R(φ) but its last term is then the same within a group at a
    grid angle, so it is evaluated once per (group, angle) (:func:`_grid_residuals`).

    ``prefix`` (optional, same condition) is :func:`grid_prefix` of these stations — the
    inflow-free parts (A, C) of R = A − C/λ_r on the whole grid, one row per station, which
    an analysis keeps per pitch: the grid residuals are then A − C/λ_r, the same floats
    as a fresh evaluation, and only the root and the point above it are evaluated. A third
    entry (optional) gives each station's row of A and C (stations sharing data and pitch
    share a row); without it, row i is station i. ``last`` (optional, with ``prefix``) is
    :attr:`GridScan.last` of :func:`grid_changes` on the same prefix, if already computed.

    ``values`` (optional, with ``prefix``) is a
    :class:`~rotoropt.analysis.floatstate.RootValues` of ``ctx``'s stations taken twice: the
    roots and the points above them are then evaluated by it (the same floats as
    :func:`~rotoropt.bemt.station_state`, in fewer numpy calls); ignored where it does not
    match ``ctx``.
    """
    phi = np.asarray(phi, float)
    m = phi.size
    if (prefix is not None and values is not None and m <= _ONE_CALL_MAX
            and values.size == 2 * m and values.matches(ctx)):
        return _prefix_check(ctx, phi, tol, n_scan, prefix, last, values)
    grid = _scan_grid(n_scan)
    x0 = np.minimum(np.where(np.isfinite(phi), phi, 0.0) + ABOVE_ROOT, np.pi / 2)
    shared = groups is not None and ctx.shares_prefix
    if prefix is not None:
        if not ctx.shares_prefix:
            raise ValueError("a grid prefix needs R(φ) to depend on the inflow only through λ_r")
        shared = False
        jj = gg = np.zeros(0, int)
    else:
        jj, gg = np.nonzero(grid[None, :] > x0[:, None])
    # one float evaluation: the roots, the points just above them, the grid above them
    idx = np.concatenate([np.arange(m), np.arange(m)] + ([] if shared else [jj]))
    x = np.concatenate([phi, x0] + ([] if shared else [grid[gg]]))
    with np.errstate(all="ignore"):
        if prefix is not None and m > _ONE_CALL_MAX:
            # only the roots and the points above them: two evaluations, no gathered copy
            st = ctx.state(phi)
            res, a, r0 = st.residual, st.a, ctx.state(x0).residual
        elif prefix is not None:
            # few stations: numpy's cost per call dominates, one call on both is cheaper
            st = ctx.subset(idx).state(x)
            res, a, r0 = st.residual, st.a, st.residual[m:2 * m]
        else:
            st = ctx.subset(idx).state(x)
            res, a, r0 = st.residual, st.a, st.residual[m:2 * m]
        ok = (np.isfinite(phi) & (phi > 0) & (phi <= np.pi / 2) & (np.abs(res[:m]) < tol)
              & (a[:m] < 1.0))
        if prefix is not None:
            rows = prefix[2] if len(prefix) > 2 else np.arange(m)
            lam = ctx.vy / ctx.vx
            if last is None:
                last = grid_changes(prefix[0], prefix[1], rows, lam, n_scan).last
            changed = _prefix_changes(prefix[0], prefix[1], rows, lam, x0, r0, grid, last)
        else:
            vals = np.repeat(r0[:, None], n_scan, axis=1)
            vals[jj, gg] = (_grid_residuals(ctx, grid, jj, gg, np.asarray(groups), n_scan)
                            if shared else res[2 * m:])
            # as _scan: a change between neighbours that are both finite (poles of R are no
            # roots)
            fin = np.isfinite(vals)
            change = ((np.sign(vals[:, :-1]) * np.sign(vals[:, 1:]) <= 0) & fin[:, :-1]
                      & fin[:, 1:])
            changed = change.any(axis=1)
    ok &= ~changed & np.isfinite(r0) & (r0 != 0)
    return ok if m else np.zeros(0, bool)


_MIN, _MAX = np.minimum.reduce, np.maximum.reduce


def all_largest_roots(ctx: StationContext, phi: np.ndarray, *, tol: float = 1e-9,
                      n_scan: int = 48, prefix: tuple[np.ndarray, ...] | None = None,
                      values=None) -> bool:
    """``largest_root_check(ctx, phi, ...).all()``: every station's φ is proven the largest-φ
    windmill root (the proof of one operating point).

    With a kept ``prefix`` and ``values`` (as :func:`largest_root_check` takes them) the
    same tests are made as reductions over all stations, in fewer numpy calls, and stop
    at the first that fails: φ in (0, π/2], then |R(φ)| < ``tol`` and a < 1, then R finite
    and non-zero just above φ, then no sign change above φ. Elsewhere the per-station
    check, reduced.
    """
    phi = np.asarray(phi, float)
    m = phi.size
    if not (m and prefix is not None and values is not None and m <= _ONE_CALL_MAX
            and values.size == 2 * m and ctx.shares_prefix and values.matches(ctx)):
        return bool(largest_root_check(ctx, phi, tol=tol, n_scan=n_scan, prefix=prefix,
                                       values=values).all())
    if not (_MIN(phi) > 0.0 and _MAX(phi) <= np.pi / 2):  # NaN fails both
        return False
    # φ finite: the point above each root as largest_root_check takes it
    x0 = np.minimum(phi + ABOVE_ROOT, np.pi / 2)
    with np.errstate(all="ignore"):
        lam, res, a = _at_roots_and_above(ctx, phi, x0, values)
        if not (_MAX(np.abs(res[:m])) < tol and _MAX(a[:m]) < 1.0):
            return False
        r0 = res[m:]
        size = np.abs(r0)
        if not (_MIN(size) > 0.0 and _MAX(size) < np.inf):
            return False
        # every R(x0) finite and non-zero: where _changes_above's answer is the proof's
        rows = prefix[2] if len(prefix) > 2 else None
        prod = _sign_products(prefix[0], prefix[1], rows, lam, x0, r0, _scan_grid(n_scan))
        # no product ≤ 0 anywhere; fmin passes over NaN (pairs not both finite), and is NaN
        # only if every product is
        return not (prod.size and np.fmin.reduce(prod, axis=None) <= 0)


def _at_roots_and_above(ctx, phi, x0, values):
    """λ_r, and R and a at the roots φ and at the points x0 above them (one evaluation of
    ``values``, a RootValues of the stations taken twice)."""
    lam = ctx.vy / ctx.vx
    pitch = ctx.pitch
    if np.ndim(pitch):
        pitch = np.concatenate([pitch, pitch])
    res, a = values(np.concatenate([phi, x0]), pitch, np.concatenate([lam, lam]))
    return lam, res, a


def _prefix_check(ctx, phi, tol, n_scan, prefix, last, values):
    """:func:`largest_root_check` from a kept grid prefix with the roots and the points above
    them evaluated by ``values`` (a RootValues of the stations taken twice): the same
    decisions, the same floats."""
    if not ctx.shares_prefix:
        raise ValueError("a grid prefix needs R(φ) to depend on the inflow only through λ_r")
    m = phi.size
    grid = _scan_grid(n_scan)
    x0 = np.minimum(np.where(np.isfinite(phi), phi, 0.0) + ABOVE_ROOT, np.pi / 2)
    with np.errstate(all="ignore"):
        lam, res, a = _at_roots_and_above(ctx, phi, x0, values)
        r0 = res[m:]
        # NaN fails every comparison: (φ > 0) & (φ ≤ π/2) also says φ is finite
        ok = (phi > 0) & (phi <= np.pi / 2) & (np.abs(res[:m]) < tol) & (a[:m] < 1.0)
        rows = prefix[2] if len(prefix) > 2 else None
        if last is None:
            changed = _changes_above(prefix[0], prefix[1], rows, lam, x0, r0, grid)
        else:
            changed = _prefix_changes(prefix[0], prefix[1], rows, lam, x0, r0, grid, last)
    ok &= ~changed & np.isfinite(r0) & (r0 != 0)
    return ok


def _sign_products(A, C, rows, lam, x0, r0, grid):
    """:func:`_prefix_changes` in one pass over the grid, for the stations whose R(x0) =
    ``r0`` is finite and non-zero (the proof refuses the others whatever this says): the
    scan's values with every grid angle at or below x0 replaced by r0 — neighbours both r0
    do not change sign, the pair straddling x0 compares r0 with R at the first angle above,
    and the pairs above are the grid's own — as the products of their neighbours' signs
    (≤ 0: a change, as :func:`grid_changes` compares them; NaN: not both finite)."""
    if rows is None:
        v = A - C / lam[:, None]
    else:
        v = A.take(rows, axis=0) - C.take(rows, axis=0) / lam[:, None]
    # (x0 is finite: at or below it is "not above it"; v is a fresh array)
    np.copyto(v, r0[:, None], where=grid[None, :] <= x0[:, None])
    # sign(v), NaN where v is not finite (v − v is 0 for finite v, NaN for ±inf and NaN):
    # neighbours change sign iff the product of their signs is ≤ 0 — false for NaN, so both
    # must be finite — in fewer operations on the (stations, n_scan) arrays than booleans
    sg = np.sign(v)
    sg += v - v
    return sg[:, :-1] * sg[:, 1:]


def _changes_above(A, C, rows, lam, x0, r0, grid):
    """Per station: a change of sign above x0 (:func:`_sign_products` ≤ 0)."""
    return (_sign_products(A, C, rows, lam, x0, r0, grid) <= 0).any(axis=1)


_GRIDS: dict[int, np.ndarray] = {}


def _scan_grid(n_scan: int) -> np.ndarray:
    """The windmill grid of :func:`solve_phi`'s scan, np.linspace(EPS, π/2, n_scan), made
    once per size (read-only)."""
    g = _GRIDS.get(n_scan)
    if g is None:
        g = np.linspace(EPS, np.pi / 2, n_scan)
        g.setflags(write=False)
        g = _GRIDS[n_scan] = g
    return g


#: Stations per block of :func:`grid_changes` (its (block, n_scan) arrays stay in cache).
_PREFIX_BLOCK = 2048


@dataclass(frozen=True)
class GridScan:
    """The bracketing scan of stations from a kept grid prefix (:func:`grid_changes`).

    ``last``: per station, the index j of the last pair of neighbouring grid angles
    (j, j + 1) between which R changes sign (both values finite, as :func:`_scan`
    compares them), −1 if none; ``guess``: the regula-falsi point of that pair (the
    largest-φ bracket), NaN where there is none.
    """

    last: np.ndarray
    guess: np.ndarray


def grid_changes(A: np.ndarray, C: np.ndarray, rows: np.ndarray, lam: np.ndarray,
                 n_scan: int = 48) -> GridScan:
    """The scan of :func:`solve_phi`'s windmill grid for stations whose R = A − C/λ_r on it
    is kept (:func:`grid_prefix`; ``rows``: each station's row of A and C, ``lam``: its λ_r).

    The values A − C/λ_r are the same floats as a fresh evaluation of R. For finite values
    sign(u)·sign(v) ≤ 0 is "not both > 0 and not both < 0", so the comparison runs on
    booleans; block by block, so the (block, n_scan) arrays stay in cache.
    """
    grid = np.linspace(EPS, np.pi / 2, n_scan)
    m = lam.size
    last = np.full(m, -1, int)
    guess = np.full(m, np.nan)
    with np.errstate(all="ignore"):
        for s in range(0, m, _PREFIX_BLOCK):
            e = min(m, s + _PREFIX_BLOCK)
            r = rows[s:e]
            v = A.take(r, axis=0) - C.take(r, axis=0) / lam[s:e, None]
            pos, neg = v > 0, v < 0
            fin = np.isfinite(v)
            change = (fin[:, :-1] & fin[:, 1:]
                      & ~((pos[:, :-1] & pos[:, 1:]) | (neg[:, :-1] & neg[:, 1:])))
            has = change.any(axis=1)
            j = n_scan - 2 - np.argmax(change[:, ::-1], axis=1)
            last[s:e] = np.where(has, j, -1)
            i = np.arange(e - s)
            fa, fb = v[i, j], v[i, j + 1]
            a, b = grid[j], grid[j + 1]
            guess[s:e] = np.where(has & (fa != fb), a - fa * (b - a) / (fb - fa), np.nan)
    return GridScan(last=last, guess=guess)


def _prefix_changes(A, C, rows, lam, x0, r0, grid, last):
    """Per station: a sign change of the scan's values above the root — R(x0) = ``r0``
    at the grid angles at or below x0, R = A − C/λ_r above — between finite neighbours.

    The pairs of grid angles both above x0 change sign iff ``last`` (:func:`grid_changes`)
    lies among them; the one pair that straddles x0 compares r0 with R at the first angle
    above x0.
    """
    n = grid.size
    J = np.searchsorted(grid, x0, side="right")  # the first grid angle above x0
    changed = last >= J
    mid = np.flatnonzero((J >= 1) & (J < n))
    if mid.size:
        jm = J[mid]
        rm = mid if rows is None else rows[mid]
        v = A[rm, jm] - C[rm, jm] / lam[mid]
        u = r0[mid]
        same = ((u > 0) & (v > 0)) | ((u < 0) & (v < 0))
        changed[mid] |= np.isfinite(u) & np.isfinite(v) & ~same
    return changed


def grid_prefix(ctx: StationContext, n_scan: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """(A, C), each (stations, n_scan): R = A − C/λ_r at every angle of the bracketing grid,
    A = sin φ/(1 − a) and C = cos φ (1 − a'/(1 + a')) as :func:`rotoropt.bemt.ning_residual`
    forms them (so A − C/λ_r is its float exactly). Needs ``ctx.shares_prefix``: A and C
    then depend on the station data and pitch only, not on the inflow."""
    m = ctx.size
    grid = np.linspace(EPS, np.pi / 2, n_scan)
    x = np.tile(grid, m)
    with np.errstate(all="ignore"):
        su = ctx.subset(np.repeat(np.arange(m), n_scan)).state(x)
        mom = ctx.closure.momentum
        inv_1ma = mom.one_minus_a_inverse(su.k, su.F)
        frac = (mom.swirl_fraction(su.kp, su.a, su.F) if ctx.closure.wake_rotation
                else 0.0 * su.kp)
        A = np.sin(x) * inv_1ma
        C = np.cos(x) * (1.0 - frac)
    return A.reshape(m, n_scan), C.reshape(m, n_scan)


class PrefixCache:
    """:func:`grid_prefix` of one set of stations per pitch, the last ``size`` pitches kept:
    ``context_at(pitch)`` gives the stations' context at a pitch (any inflow)."""

    def __init__(self, context_at: Callable[[float], StationContext], size: int = 256) -> None:
        self.context_at = context_at
        self.size = size
        self._kept: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def __call__(self, pitch: float) -> tuple[np.ndarray, np.ndarray]:
        out = self._kept.get(pitch)
        if out is None:
            if len(self._kept) >= self.size:
                self._kept.pop(next(iter(self._kept)))
            out = self._kept[pitch] = grid_prefix(self.context_at(pitch))
        return out


def _grid_residuals(ctx, grid, jj, gg, groups, n_scan):
    """R(grid[gg]) at stations jj, the inflow-free part evaluated once per (group, angle):
    k, k', a and F of the group's first station, then :func:`rotoropt.bemt.ning_residual`
    with each station's own λ_r."""
    key = groups[jj] * n_scan + gg
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    su = ctx.subset(jj[first]).state(grid[gg[first]])
    lam = ctx.vy[jj] / ctx.vx[jj]
    x = grid[gg]
    res, _ = ning_residual(np.sin(x), np.cos(x), su.k[inv], su.kp[inv], su.a[inv], su.F[inv],
                           ctx.closure, lam)
    return res


#: Largest Newton step (rad) of :func:`newton_phi`: a step past a nearby pole of R(φ) is cut.
MAX_STEP = 0.2


def newton_phi(ctx: StationContext, phi0: np.ndarray, *, tol: float = 1e-13,
               max_iter: int = 30, h: float = 1e-7) -> NewtonSolution:
    """Float Newton on every station's windmill residual at once, from ``phi0``.

    Each station's R(φ) depends on its own φ only, so the Jacobian is diagonal;
    dR/dφ is a forward difference (one extra vectorised evaluation per iteration).
    The step is limited to ``MAX_STEP`` and kept inside (0, π/2] by halving the
    distance to the nearer end. Stations leave the iteration once |R| < ``tol``
    (or the step falls below 1e-15 rad); a non-finite residual or slope stops
    that station. Nothing here proves the branch: the caller checks the roots
    with :func:`largest_root_check` and brackets whatever fails.

    Returns ``phi`` and ``residual`` (the float residual at ``phi``).
    """
    x = np.asarray(phi0, float).copy()
    x = np.clip(np.where(np.isfinite(x), x, np.pi / 4), EPS, np.pi / 2)
    res = np.full(x.size, np.inf)
    active = np.arange(x.size)
    sub = ctx
    r = _residual(WINDMILL, x, ctx)
    for it in range(max_iter + 1):
        res[active] = r
        keep = np.isfinite(r) & ~(np.abs(r) < tol)
        if not keep.any() or it == max_iter:
            break
        if not keep.all():
            active, r = active[keep], r[keep]
            sub = sub.subset(keep)
        xa = x[active]
        dh = np.where(xa + h <= np.pi / 2, h, -h)
        with np.errstate(all="ignore"):
            slope = (_residual(WINDMILL, xa + dh, sub) - r) / dh
            dx = np.clip(-r / slope, -MAX_STEP, MAX_STEP)
        bad = ~np.isfinite(dx)
        dx = np.where(bad, 0.0, dx)
        xn = xa + dx
        xn = np.where(xn <= 0.0, 0.5 * xa, xn)
        xn = np.where(xn > np.pi / 2, 0.5 * (xa + np.pi / 2), xn)
        x[active] = xn
        r = _residual(WINDMILL, xn, sub)
        # a station with no usable slope, or whose step has vanished, stops here
        r = np.where(bad, np.nan, r)
        tiny = np.abs(dx) < 1e-15
        if tiny.any():
            res[active[tiny]] = r[tiny]
            keep = ~tiny
            if not keep.any():
                break
            active, r = active[keep], r[keep]
            sub = sub.subset(keep)
    return NewtonSolution(phi=x, residual=res)


def batch_roots(ctx: StationContext, guess: np.ndarray | None, per_point: int, *,
                prefix: tuple[np.ndarray, ...] | None, residual_tol: float, tol: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`newton_phi` on the unknowns of many points (``per_point`` consecutive
    unknowns each), then the proof of :func:`largest_root_check`: (φ, per point: every
    residual below ``residual_tol`` and every root the largest-φ windmill root).

    ``guess``: the start of each unknown; None: with ``prefix`` (rows of :func:`grid_prefix`,
    as in :func:`largest_root_check`) the regula-falsi point of the largest-φ bracket of the
    proof's own grid scan (:func:`grid_changes`, done once for both), else and where there
    is no bracket the a = 1/3 inflow. Invalid entries of ``guess`` take the a = 1/3 inflow.
    """
    m = per_point
    k = ctx.size // m
    with np.errstate(all="ignore"):
        cold = np.arctan2(ctx.vx * (2.0 / 3.0), ctx.vy)
        scan = None
        if guess is None and prefix is not None:
            scan = grid_changes(*prefix[:3], ctx.vy / ctx.vx)
            guess = scan.guess
        guess = cold if guess is None else np.where(
            np.isfinite(guess) & (guess > 0) & (guess <= np.pi / 2), guess, cold)
    sol = newton_phi(ctx, guess)
    with np.errstate(invalid="ignore"):
        ok = (np.abs(sol.residual) < residual_tol).reshape(k, m).all(axis=1)
    if ok.any():
        cols = np.flatnonzero(ok)
        sel = (cols[:, None] * m + np.arange(m)[None, :]).ravel()
        if ok.all():  # every point: no gathered copy
            sel = slice(None)
        sub = None if prefix is None else (prefix[0], prefix[1], prefix[2][sel])
        good = largest_root_check(ctx if ok.all() else ctx.subset(sel), sol.phi[sel], tol=tol,
                                  prefix=sub, last=None if scan is None else scan.last[sel])
        ok[cols] = good.reshape(cols.size, m).all(axis=1)
    return sol.phi, ok
