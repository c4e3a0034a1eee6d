"""rotoropt: wind-turbine rotor design and operating points by BEMT-constrained NLP.

The flat public API, ``import rotoropt as ro``::

    rotor = ro.load_turbine("IEA-15-240-RWT")
    model = ro.BEMTModel(rotor, ro.Options(drag_in_induction=True))
    r = model.solve(10.59, 7.56, 0.0)               # one point: V (m/s), Ω (rpm), θ (deg)
    grid = ro.solve(model, 10.0, tsr=[[7], [8], [9]], pitch_deg=[0, 1, 2])  # arrays
    d = ro.evaluate(model, 10.0, 7.0, 0.0)          # totals and exact derivatives

The flow of the package: a problem or turbine file (:mod:`rotoropt.formats`) gives a
:class:`~rotoropt.rotor.Rotor` with its :class:`~rotoropt.polar.Airfoil` tables; the
polars are corrected and fitted (:mod:`rotoropt.poststall`, :mod:`rotoropt.stall_delay`,
:mod:`rotoropt.polarfit`); the BEMT equations (:mod:`rotoropt.bemt`) are solved by
:mod:`rotoropt.operating`; results go to tables and figures. OpenMDAO components live
in :mod:`rotoropt.openmdao` (``pip install -e ".[openmdao]"``), imported on demand.
"""

from .bemt import Classical, Closure, NoLoss, Prandtl, WilsonWalker, Xu
from .derivatives import Derivatives, evaluate
from .errors import InputError, RotoroptError, SolverError
from .formats.turbine import load_turbine
from .operating import AnalysisOptions, BEMTModel, Surface, surface
from .options import Options, options
from .polar import Airfoil, Polar
from .results import OperatingPointResult
from .rotor import Blade, Environment, Rotor
from .sections import PolarOptions
from .vectorised import ArrayResult, solve

__all__ = [
    "Airfoil",
    "AnalysisOptions",
    "ArrayResult",
    "BEMTModel",
    "Blade",
    "Classical",
    "Closure",
    "Derivatives",
    "Environment",
    "InputError",
    "NoLoss",
    "OperatingPointResult",
    "Options",
    "Polar",
    "PolarOptions",
    "Prandtl",
    "Rotor",
    "RotoroptError",
    "SolverError",
    "Surface",
    "WilsonWalker",
    "Xu",
    "evaluate",
    "load_turbine",
    "options",
    "solve",
    "surface",
]
__version__ = "0.1.0"
