"""rotoropt: wind-turbine rotor design and operating points by BEMT-constrained NLP.

The flow of the package: a problem or turbine file (:mod:`rotoropt.formats`) gives a
:class:`~rotoropt.rotor.Rotor` with its :class:`~rotoropt.polar.Airfoil` tables; the
polars are corrected and fitted (:mod:`rotoropt.poststall`, :mod:`rotoropt.stall_delay`,
:mod:`rotoropt.polarfit`); the BEMT equations (:mod:`rotoropt.bemt`) are solved by
:mod:`rotoropt.operating`; results go to tables and figures.
"""

from .errors import InputError, RotoroptError, SolverError
from .polar import Airfoil, Polar
from .rotor import Blade, Environment, Rotor

__all__ = [
    "Airfoil",
    "Blade",
    "Environment",
    "InputError",
    "Polar",
    "Rotor",
    "RotoroptError",
    "SolverError",
]
__version__ = "0.1.0"
