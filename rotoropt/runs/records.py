"""The records of a design run: verdicts, the float check of a design, one design.

A run's status is its worst design's (:data:`STATUS_ORDER`, :func:`worst_status`);
:class:`Verification` is what :func:`rotoropt.runs.verify.verify_design` finds;
:class:`DesignRecord` collects one SAND design of a run as it goes through the steps
of :class:`rotoropt.runs.design.DesignRun` (solved, verified, written).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from rotoropt.analysis.results import OperatingPointResult
from rotoropt.nlp.records import Constraint, DesignResult, OperatingSpec
from rotoropt.rotor import Rotor

__all__ = ["CP_TOLERANCE", "GOOD_STATUSES", "STATUS_ORDER", "DesignRecord", "Verification", "worst_status"]

#: Largest |C_P(NLP) − C_P(float solver)| a design may show and still be optimal.
CP_TOLERANCE = 1e-6
#: Verdicts from best to worst; a run's status is its worst design's.
STATUS_ORDER = ("optimal", "acceptable", "infeasible", "failed")
#: The verdicts of a usable result: its files are written, a study's neighbour starts from it.
GOOD_STATUSES = ("optimal", "acceptable")


def worst_status(statuses: Iterable[str]) -> str:
    """The worst of the verdicts (an unknown one counts as worst); none at all: failed."""
    statuses = list(statuses)
    if not statuses:
        return "failed"
    return max(statuses, key=lambda s: STATUS_ORDER.index(s) if s in STATUS_ORDER else 99)


@dataclass
class Verification:
    """The float re-analysis of a design (see :func:`rotoropt.runs.verify.verify_design`)."""

    passed: bool
    delta_cp: float
    points: list[dict] = field(default_factory=list)
    message: str = ""
    tolerance: float = CP_TOLERANCE

    def as_dict(self) -> dict:
        return {"passed": self.passed, "delta_cp": self.delta_cp, "tolerance": self.tolerance,
                "points": self.points, "message": self.message}


@dataclass
class DesignRecord:
    """One SAND design of a run, its check and what was written for it."""

    label: str
    point_indices: list[int]
    points: list[OperatingSpec]
    constraints: list[Constraint]
    status: str
    result: DesignResult | None = None
    verification: Verification | None = None
    unconstrained: DesignResult | None = None
    rotor: Rotor | None = None
    analyses: list[OperatingPointResult] = field(default_factory=list)
    reference: list[OperatingPointResult] = field(default_factory=list)
    folder: Path | None = None
    files: list[str] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)
    bound_notes: dict[str, str] = field(default_factory=dict)
    aerodyn_airfoils: tuple[str, ...] = ()
    fresh_polars_identical: bool | None = None
