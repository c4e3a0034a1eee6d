"""The station record of an analysis: per (sector, station) data as the float solvers read it.

:class:`Stations` holds what :func:`rotoropt.bemt.station_state` reads of a blade besides
φ, the pitch and the inflow — built by :class:`rotoropt.analysis.operating.BEMTModel`
(which re-exports it), one entry per (sector, station) point.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class Stations:
    """Per-point station data in the form :func:`rotoropt.bemt.station_state` reads."""

    B: int
    R: float
    R_hub: float
    s: np.ndarray
    chord: np.ndarray
    twist: np.ndarray
    elastic_twist: np.ndarray
    sigma: np.ndarray
    cone: np.ndarray
    alpha_stall: np.ndarray
    thickness: np.ndarray

    def subset(self, mask: ArrayLike) -> Stations:
        sel = {k: getattr(self, k)[mask] for k in
               ("s", "chord", "twist", "elastic_twist", "sigma", "cone", "alpha_stall",
                "thickness")}
        return replace(self, **sel)
