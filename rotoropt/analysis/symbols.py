"""The CasADi symbols a :class:`~rotoropt.analysis.operating.BEMTModel` builds its functions on.

:class:`SymbolicStations` is the model's stations with chord and twist (and so the
solidity) replaced by symbols; :class:`ModelSymbols` holds those symbols, the parameter
vector p = (V, Ω, θ, chord, twist) and the station state
(:func:`rotoropt.bemt.station_state`) at them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from rotoropt.bemt import StationState, solidity

__all__ = ["ModelSymbols", "SymbolicStations"]


@dataclass(frozen=True)
class ModelSymbols:
    """The CasADi symbols of a model's functions: φ (every point), p = (V, Ω, θ, chord,
    twist), the station state at them, and the pieces the totals read."""

    phi: ca.MX
    p: ca.MX
    state: StationState
    chord_pts: ca.MX
    twist: ca.MX
    pitch: ca.MX
    omega: ca.MX


class SymbolicStations:
    """Stations with chord and twist replaced by CasADi symbols."""

    def __init__(self, st: Any, chord: ca.MX, twist: ca.MX) -> None:
        self.B, self.R, self.R_hub = st.B, st.R, st.R_hub
        self.s = st.s
        self.chord = chord
        self.twist = twist
        self.elastic_twist = st.elastic_twist
        self.sigma = solidity(st.B, chord, st.s)
        self.cone = st.cone
        self.alpha_stall = st.alpha_stall
        self.thickness = st.thickness
