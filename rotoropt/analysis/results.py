"""Result records and their tables: what a solve returns and what a run writes.

Output names carry their units (``power_W``, ``r_m``, ``phi_deg``) so a table
read months later still says what it holds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields

import numpy as np

#: Station columns of a table: (result key, column name, scale).
STATION_COLUMNS = (
    ("r", "r_m", 1.0),
    ("a", "a", 1.0),
    ("ap", "a_prime", 1.0),
    ("phi", "phi_deg", 180.0 / np.pi),
    ("alpha", "alpha_deg", 180.0 / np.pi),
    ("cl", "cl", 1.0),
    ("cd", "cd", 1.0),
    ("F", "F", 1.0),
    ("W", "W_m_s", 1.0),
    ("Np", "Np_N_m", 1.0),
    ("Tp", "Tp_N_m", 1.0),
    ("local_ct", "local_CT", 1.0),
    ("flap_moment", "flap_moment_Nm", 1.0),
)

#: Rotor totals: (result attribute, name in the files and ``to_dict``).
TOTAL_COLUMNS = (
    ("wind", "wind_m_s"), ("rotor_speed_rpm", "rotor_speed_rpm"), ("pitch_deg", "pitch_deg"),
    ("tsr", "tsr"), ("power", "power_W"), ("thrust", "thrust_N"), ("torque", "torque_Nm"),
    ("cp", "CP"), ("ct", "CT"), ("cq", "CQ"), ("root_flap_moment", "root_flap_moment_Nm"),
)
_TOTAL_ALIASES = {col: key for key, col in TOTAL_COLUMNS if col != key}


@dataclass(frozen=True, eq=False)
class StationResults:
    """The per-station arrays of a result, one entry per blade station (end nodes included),
    in SI and radians under the solver's names.

    ``r`` span (m); ``a``, ``ap`` axial and tangential induction; ``phi``, ``alpha``
    inflow angle and angle of attack (rad); ``cl``, ``cd``; ``F`` loss factor; ``W``
    relative speed (m/s); ``Np``, ``Tp`` normal and tangential load per unit span (N/m);
    ``local_ct``; ``flap_moment`` (N m); ``region`` the branch of each station
    (``windmill``, ``propeller-brake``, ``reversed``, ``no-root``, ``parked``, ``end``).
    :meth:`columns` gives them under the files' names and units (``a_prime``, ``phi_deg``).
    """

    r: np.ndarray
    a: np.ndarray
    ap: np.ndarray
    phi: np.ndarray
    alpha: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    F: np.ndarray
    W: np.ndarray
    Np: np.ndarray
    Tp: np.ndarray
    local_ct: np.ndarray
    flap_moment: np.ndarray
    region: np.ndarray

    @classmethod
    def deferred(cls, build: Callable[[], StationResults]) -> StationResults:
        """A record whose arrays ``build()`` makes on first access of any of them (a solve
        whose caller reads only the totals does not pay for the full-span arrays). The same
        record as ``build()`` in every use: attributes, :func:`dataclasses.fields`, copies
        and pickles (which make the arrays first)."""
        out = object.__new__(cls)
        object.__setattr__(out, "_build", build)
        return out

    def __getattr__(self, name: str):
        # called only for attributes not set: a deferred record makes its arrays now
        build = self.__dict__.get("_build")
        if build is None or name.startswith("__"):
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        made = build()
        for f in fields(self):
            object.__setattr__(self, f.name, getattr(made, f.name))
        self.__dict__.pop("_build", None)
        return getattr(self, name)

    def __reduce__(self):
        return (type(self), tuple(getattr(self, f.name) for f in fields(self)))

    def arrays(self) -> dict[str, np.ndarray]:
        """Every numeric array under its solver name (``region`` left out)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "region"}

    def columns(self) -> dict[str, np.ndarray]:
        """Every station column under its file name and unit (as ``blade.csv``, ``--json``)."""
        out = {col: np.asarray(getattr(self, key)) * scale for key, col, scale in STATION_COLUMNS}
        out["region"] = np.asarray(self.region, dtype=object)
        return out

    def __repr__(self) -> str:
        return f"StationResults({len(self.r)} stations)"


@dataclass(frozen=True)
class OperatingPointResult:
    """One analysed operating point.

    Rotor totals are SI (W, N, N m); ``stations`` holds per-station arrays in SI
    and radians (``r, a, ap, phi, alpha, cl, cd, F, W, Np, Tp, local_ct,
    flap_moment``) and ``region`` (``windmill``, ``propeller-brake``,
    ``reversed``, ``no-root``, ``parked``, ``end``). ``converged`` is False if any station
    has no root; ``windmill`` is True only if every interior station is on the
    windmill branch.
    """

    wind: float
    rotor_speed_rpm: float
    pitch_deg: float
    tsr: float
    power: float
    thrust: float
    torque: float
    cp: float
    ct: float
    cq: float
    root_flap_moment: float
    converged: bool
    windmill: bool
    parked: bool
    solve_time: float
    fallback: bool
    stations: StationResults = field(repr=False)
    phi_points: np.ndarray = field(repr=False)

    @classmethod
    def assemble(cls, values: dict) -> OperatingPointResult:
        """The result of ``values`` (every field, by name): the record ``cls(**values)``
        makes, set in one step rather than field by field (a solve builds one per point)."""
        out = object.__new__(cls)
        out.__dict__.update(values)
        return out

    def __getattr__(self, name):
        # the files' names of the totals (``power_W``, ``CP``) as read-only aliases
        if name in _TOTAL_ALIASES:
            return getattr(self, _TOTAL_ALIASES[name])
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def rpm(self) -> float:
        return self.rotor_speed_rpm

    def failed_stations(self) -> list[tuple[float, str]]:
        """(r, region) of every station not on the windmill branch (ends excluded)."""
        reg = self.stations.region
        return [(float(r), str(g)) for r, g in zip(self.stations.r, reg)
                if g not in ("windmill", "end", "parked")]

    def to_dict(self) -> dict:
        """The JSON record the CLI prints."""
        s = self.stations
        return {
            "converged": bool(self.converged),
            "windmill_state": bool(self.windmill),
        "parked": bool(self.parked),
            "wind_m_s": self.wind,
            "rotor_speed_rpm": self.rotor_speed_rpm,
            "pitch_deg": self.pitch_deg,
            "tsr": self.tsr,
            "power_W": self.power,
            "thrust_N": self.thrust,
            "torque_Nm": self.torque,
            "CP": self.cp,
            "CT": self.ct,
            "CQ": self.cq,
            "root_flap_moment_Nm": self.root_flap_moment,
            "solve_time_s": self.solve_time,
            "failed_stations": [{"r_m": r, "region": g} for r, g in self.failed_stations()],
            "stations": {
                **{col: (np.asarray(getattr(s, key)) * scale).tolist() for key, col, scale in
                   STATION_COLUMNS},
                "region": [str(x) for x in s.region],
            },
        }


@dataclass(frozen=True)
class BatchResult:
    """Rotor totals of many operating points (arrays, one entry per point)."""

    wind: np.ndarray
    rpm: np.ndarray
    pitch_deg: np.ndarray
    power: np.ndarray
    thrust: np.ndarray
    torque: np.ndarray
    root_flap_moment: np.ndarray
    cp: np.ndarray
    ct: np.ndarray
    cq: np.ndarray
    converged: np.ndarray
    windmill: np.ndarray
    rechecked: int  # points that failed the batch check and were re-solved one by one


class RunOutcome:
    """The shared part of what a run returns (:class:`~rotoropt.runs.design.DesignOutcome`,
    :class:`~rotoropt.runs.schedule.ScheduleOutcome`): a subclass has ``status``,
    ``summary`` and ``describe()``."""

    @property
    def optimal(self) -> bool:
        return self.status == "optimal"

    @property
    def exit_code(self) -> int:
        """0 for an optimal run (a schedule: every wind speed optimal and re-analysed),
        1 otherwise (acceptable, infeasible, failed)."""
        return 0 if self.optimal else 1


def stations_table(result: OperatingPointResult) -> tuple[list[str], list[list]]:
    s = result.stations
    header = [col for _, col, _ in STATION_COLUMNS] + ["region"]
    cols = [np.asarray(getattr(s, k)) * sc for k, _, sc in STATION_COLUMNS]
    rows = [[float(c[i]) for c in cols] + [str(s.region[i])] for i in range(len(s.r))]
    return header, rows
