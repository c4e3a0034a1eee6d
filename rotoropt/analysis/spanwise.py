"""The spanwise station record of one operating point: every blade station, end nodes
included, from the interior stations' quantities (A.46–A.49, A.80), and the bound that lets
a point's record wait for its first access (:meth:`StationResults.deferred`).

Built once per model (:class:`SpanwiseRecord`) from its geometry, polars and quadrature;
:meth:`BEMTModel.solve` forms the station array and the flap moments' quadratures, and the
record here makes the rest: the sector means, the spanwise flap moment, local C_T and the
end nodes (zero load, no induction, the geometric inflow and the polars there).
"""

from __future__ import annotations

import numpy as np

from rotoropt.analysis import reference
from rotoropt.analysis.floatpolar import PiecewiseCubic
from rotoropt.analysis.results import StationResults

#: The rows of a point's station array, one column per (sector, interior station).
ROWS = ("a", "ap", "phi", "alpha", "cl", "cd", "F", "W", "Np", "Tp", "vx", "vy")
_NAMES = ("a", "ap", "phi", "alpha", "cl", "cd", "F", "W", "Np", "Tp", "local_ct")


class SpanwiseRecord:
    """Makes the :class:`StationResults` of a point on one model.

    ``span`` every blade station (m) and ``interior`` those solved; ``full_span`` the
    quadrature's nodes (hub, interior stations, tip); ``twist`` β₀ + β_e of every station
    (rad); ``pieces`` the polars of every station; ``flap`` the flap-moment quadrature
    (rows: full nodes; columns: interior stations); ``cone`` and ``z_az`` of the interior
    stations. ``lazy``: whether a record may wait at all (see :meth:`deferrable`).
    """

    def __init__(self, *, span: np.ndarray, interior: np.ndarray, full_span: np.ndarray,
                 twist: np.ndarray, pieces: PiecewiseCubic, flap: np.ndarray, cone: np.ndarray,
                 z_az: np.ndarray, n_sectors: int, n_blades: int) -> None:
        self.span, self.interior, self.full_span = span, interior, full_span
        self.ends = np.flatnonzero(~interior)
        self.twist, self.pieces = twist, pieces
        self.cos_cone = np.cos(cone)  # local C_T
        self.z_az = z_az
        self.n_sectors, self.n_interior = n_sectors, int(np.count_nonzero(interior))
        self.n_blades = n_blades
        # bounded: the end nodes finite at any angle, the quadrature's row sums below 1e100,
        # every z_az positive (the smallest kept for local C_T's denominator)
        self.z_min = float(np.min(z_az))
        self.lazy = (bool(np.isfinite(twist).all() and pieces.finite)
                     and bool(np.all(np.abs(flap).sum(axis=1) < 1e100))
                     and 0.0 < self.z_min < np.inf)

    def deferrable(self, squares: float, scale: float) -> bool:
        """Whether a windmill point's record is finite everywhere, so it can wait for its
        first access: ``squares`` the sum of squares of the station array (below 1e300:
        every entry finite, of magnitude below 1e150), ``scale`` local C_T's denominator
        over z_az. Then the sector means are as bounded, so are the flap moments (the
        quadrature's row sums below 1e100), local C_T is finite (its denominator at least
        ``scale`` times the smallest z_az) and so are the end nodes' values."""
        return squares < 1e300 and self.lazy and scale * self.z_min > 1e-100  # NaN fails

    def build(self, pitch, X, fN, fT, cos_xi, sin_xi, q, region, out: dict) -> StationResults:
        """The record from the station array ``X`` (rows :data:`ROWS`), the flap moments'
        quadratures of the normal and tangential loads ``fN``, ``fT`` with cos ξ, sin ξ
        over the full span, the dynamic pressure ``q`` and the stations' ``region`` (None:
        every station windmill): non-finite entries zeroed, their stations no-root and
        ``out["converged"]`` False."""
        nsec, n = self.n_sectors, self.n_interior
        if nsec > 1:
            X = X.reshape(len(ROWS), nsec, n).mean(axis=1)
        flap = fN * cos_xi + fT * sin_xi
        local_ct = self.n_blades * X[8] * self.cos_cone / (q * 2 * np.pi * self.z_az)
        interior, ends, s_all = self.interior, self.ends, self.span
        regions_all = np.full(s_all.size, reference.END, dtype=object)
        regions_all[interior] = (reference.WINDMILL if region is None else
                                 reference.worst_region(region.reshape(nsec, n)))
        # full span: interior from the solve; end nodes: zero load, no induction, geometric
        # inflow, and the polars there
        full = np.zeros((11, s_all.size))
        full[:10, interior] = X[:10]
        full[10, interior] = local_ct
        s_in, s_end = s_all[interior], s_all[ends]
        phi_end = np.arctan2(np.interp(s_end, s_in, X[10]), np.interp(s_end, s_in, X[11]))
        alpha_end = phi_end - self.twist[ends] - pitch
        full[2, ends], full[3, ends] = phi_end, alpha_end
        full[4, ends], full[5, ends] = self.pieces(alpha_end, ends)
        bad = ~np.isfinite(full)
        if bad.any():
            full[bad] = 0.0
            regions_all[bad.any(axis=0)] = reference.NO_ROOT
            out["converged"] = False
        flap_all = np.interp(s_all, self.full_span, flap)
        if not np.isfinite(flap_all).all():
            regions_all[~np.isfinite(flap_all)] = reference.NO_ROOT
            flap_all = np.where(np.isfinite(flap_all), flap_all, 0.0)
            out["converged"] = False
        return StationResults(r=s_all, region=regions_all, flap_moment=flap_all,
                              **dict(zip(_NAMES, full)))
