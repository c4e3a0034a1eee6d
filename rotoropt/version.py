"""rotoropt's version, in one place (``rotoropt.__version__`` re-exports it).

Submodules that record the version (the results folder's manifest, the study store's
keys, ``--version``) import it from here, not from the top-level package, whose
``__init__`` imports the public API and would close a cycle through the package.
"""

__all__ = ["__version__"]

__version__ = "0.1.0"
