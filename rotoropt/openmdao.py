"""OpenMDAO components: the BEMT analysis with analytic partials, for WISDEM-style workflows.

Needs the optional extra: ``pip install -e ".[openmdao]"``.

:class:`BEMTAnalysis` is an ``ExplicitComponent`` built on one
:class:`~rotoropt.analysis.operating.BEMTModel` (polars fitted once, CasADi functions built
once). Inputs and outputs, with the units declared to OpenMDAO (which converts to
whatever the connected components use):

========  ==========  =====================================================
name      units       meaning
========  ==========  =====================================================
V         m/s         hub-height wind speed (input)
Omega     rpm         rotor speed (input)
pitch     deg         blade pitch, positive toward feather (input)
chord     m           chord at the n stations strictly between hub and tip
twist     deg         twist at those stations, positive toward feather
P         W           aerodynamic power (output)
T         N           rotor thrust
Q         N*m         rotor torque
M_flap    N*m         root flap bending moment of one blade
C_P       (none)      power coefficient P / (½ ρ V³ π R²)
========  ==========  =====================================================

The partials are exact (implicit-function theorem through the BEMT solve,
:func:`rotoropt.analysis.derivatives.evaluate`), computed in the same call as the outputs and
reused by ``compute_partials``. The hub and tip nodes carry no load and are not
inputs; the polars stay those fitted for the model's blade (as in the design NLP).
Each evaluation starts Newton from the previous solution, so an optimiser that moves
the geometry in steps stays on the windmill branch; a failed solve raises
``openmdao.api.AnalysisError``, which drivers treat as a failed point.
"""

from __future__ import annotations

import numpy as np

try:
    import openmdao.api as om
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError('rotoropt.openmdao needs OpenMDAO: pip install -e ".[openmdao]"') from exc

from rotoropt.analysis.derivatives import OUTPUTS, evaluate
from rotoropt.analysis.operating import RPM, BEMTModel
from rotoropt.errors import RotoroptError

__all__ = ["BEMTAnalysis"]

#: Output name of the component for each row of :data:`rotoropt.analysis.derivatives.OUTPUTS`.
_OUT = {"power": ("P", "W"), "thrust": ("T", "N"), "torque": ("Q", "N*m"),
        "root_flap_moment": ("M_flap", "N*m"), "cp": ("C_P", None)}
_DEG = np.pi / 180.0


class BEMTAnalysis(om.ExplicitComponent):
    """One operating point of a rotor: (V, Ω, θ, chord, twist) → (P, T, Q, M_flap, C_P).

    Options
    -------
    model
        The :class:`~rotoropt.analysis.operating.BEMTModel` (required).
    """

    def initialize(self) -> None:
        self.options.declare("model", types=BEMTModel, desc="rotoropt BEMTModel of the rotor")
        self._cache: tuple | None = None
        self._phi: np.ndarray | None = None

    @property
    def stations_span(self) -> np.ndarray:
        """Span (m) of the stations the chord and twist inputs refer to."""
        m = self.options["model"]
        return m.rotor.blade.span[m.interior]

    def setup(self) -> None:
        m: BEMTModel = self.options["model"]
        b = m.rotor.blade
        n = int(np.count_nonzero(m.interior))
        self.add_input("V", val=10.0, units="m/s", desc="hub-height wind speed")
        self.add_input("Omega", val=7.0, units="rpm", desc="rotor speed")
        self.add_input("pitch", val=0.0, units="deg", desc="blade pitch, + toward feather")
        self.add_input("chord", val=b.chord[m.interior], shape=n, units="m",
                       desc="chord at the stations strictly between hub and tip")
        self.add_input("twist", val=b.twist_deg[m.interior], shape=n, units="deg",
                       desc="twist at the stations strictly between hub and tip")
        for name, _ in OUTPUTS:
            out, unit = _OUT[name]
            self.add_output(out, val=0.0, units=unit)
        self.declare_partials("*", "*", method="exact")

    def _evaluate(self, inputs):
        key = np.concatenate([np.ravel(inputs[k]) for k in ("V", "Omega", "pitch", "chord",
                                                             "twist")])
        if self._cache is not None and np.array_equal(self._cache[0], key):
            return self._cache[1]
        m: BEMTModel = self.options["model"]
        b = m.rotor.blade
        same = (np.array_equal(inputs["chord"], b.chord[m.interior])
                and np.array_equal(inputs["twist"], b.twist_deg[m.interior]))
        try:
            d = evaluate(m, float(inputs["V"][0]), float(inputs["Omega"][0]),
                         float(inputs["pitch"][0]),
                         chord=None if same else inputs["chord"],
                         twist_deg=None if same else inputs["twist"], warm_start=self._phi)
        except RotoroptError as exc:
            raise om.AnalysisError(f"rotoropt: {exc}") from exc
        self._phi = d.phi_points
        self._cache = (key, d)
        return d

    def compute(self, inputs, outputs) -> None:
        d = self._evaluate(inputs)
        for name, _ in OUTPUTS:
            outputs[_OUT[name][0]] = getattr(d, name)

    def compute_partials(self, inputs, partials) -> None:
        d = self._evaluate(inputs)
        n = d.span.size
        J = d.jacobian_si  # SI and radians; the inputs are in rpm and degrees
        for i, (name, _) in enumerate(OUTPUTS):
            out = _OUT[name][0]
            partials[out, "V"] = J[i, 0]
            partials[out, "Omega"] = J[i, 1] * RPM
            partials[out, "pitch"] = J[i, 2] * _DEG
            partials[out, "chord"] = J[i, 3:3 + n]
            partials[out, "twist"] = J[i, 3 + n:3 + 2 * n] * _DEG
