"""rotoropt: wind-turbine rotor design and operating points by BEMT-constrained NLP.

The flat public API, ``import rotoropt as ro``::

    rotor = ro.load_turbine("IEA-15-240-RWT")
    model = ro.BEMTModel(rotor, ro.Options(drag_in_induction=True))
    r = model.solve(10.59, 7.56, 0.0)               # one point: V (m/s), Ω (rpm), θ (deg)
    grid = ro.solve(model, 10.0, tsr=[[7], [8], [9]], pitch_deg=[0, 1, 2])  # arrays
    d = ro.evaluate(model, 10.0, 7.0, 0.0)          # totals and exact derivatives

The flow of the package: a problem or turbine file (:mod:`rotoropt.formats`) gives a
:class:`~rotoropt.rotor.Rotor` with its :class:`~rotoropt.polars.table.Airfoil` tables; the
polars are corrected and fitted (:mod:`rotoropt.polars.poststall`, :mod:`rotoropt.polars.stall_delay`,
:mod:`rotoropt.polars.fit`); the BEMT equations (:mod:`rotoropt.bemt`) are solved by
:mod:`rotoropt.analysis.operating`; results go to tables and figures. OpenMDAO components live
in :mod:`rotoropt.openmdao` (``pip install -e ".[openmdao]"``), imported on demand.
"""

from rotoropt.analysis.derivatives import Derivatives, evaluate
from rotoropt.analysis.operating import AnalysisOptions, BEMTModel, Surface, surface
from rotoropt.analysis.options import Options, options
from rotoropt.analysis.results import OperatingPointResult
from rotoropt.analysis.vectorised import ArrayResult, solve
from rotoropt.bemt import Classical, Closure, NoLoss, Prandtl, WilsonWalker, Xu
from rotoropt.errors import InputError, RotoroptError, SolverError
from rotoropt.formats.turbine import load_turbine
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.table import Airfoil, Polar
from rotoropt.rotor import Blade, Environment, Rotor
from rotoropt.version import __version__ as __version__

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
