"""A study's store of solved points (``points.jsonl``): a cache that cannot go stale.

One JSON record per line, appended and flushed with signals held, so a killed run
loses at most the point it was solving (fsynced at most once a second and at the end of
a run: an operating-system crash may lose the last second's points, which the next run
solves again). Each record carries the key of
its point: a hash of everything that determines it (:func:`point_key`): the
resolved problem table (model options included), the *contents* of every turbine,
polar and blade file the problem reads, the store version and rotoropt's version.
Editing a polar file therefore changes the key and the point is solved again.

Records are checked when read (:func:`check_record`: schema version, types, finite
numbers, a usable warm-start state); a bad or foreign line is moved to
``points.set-aside.jsonl`` with a note, and its point is solved again.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rotoropt.files.atomicfile import atomic_write_bytes
from rotoropt.runtime import interrupts
from rotoropt.version import __version__

__all__ = ["STATUSES", "STORE_VERSION", "PointStore", "check_record", "point_key", "read_store"]

#: Version of the records in points.jsonl (part of every point's key).
STORE_VERSION = 2
STATUSES = ("optimal", "acceptable", "infeasible", "failed")
SET_ASIDE_NAME = "points.set-aside.jsonl"


def point_key(kind: str, doc: Mapping, inputs: Mapping[str, str] | None = None) -> str:
    """The key of a point: problem kind and table, input file contents, versions.

    ``inputs`` maps each file the problem reads to the sha256 of its bytes (paths
    are reduced to their names so that a moved checkout keeps its store).
    """
    files = sorted((Path(p).name, h) for p, h in (inputs or {}).items())
    blob = json.dumps({"v": STORE_VERSION, "rotoropt": __version__, "kind": kind, "doc": doc,
                       "files": files}, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:20]


def _finite_tree(obj: Any, where: str) -> str | None:
    """Where a non-finite number hides in ``obj`` (None if nowhere)."""
    if isinstance(obj, float):
        return None if math.isfinite(obj) else where
    if isinstance(obj, dict):
        for k, v in obj.items():
            bad = _finite_tree(v, f"{where}.{k}")
            if bad:
                return bad
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            bad = _finite_tree(v, f"{where}[{i}]")
            if bad:
                return bad
    return None


def _numbers(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                       for x in v)


def check_record(rec: Any) -> str | None:
    """What is wrong with a stored record (None if it can be used)."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    if rec.get("v") != STORE_VERSION:
        return f"not a point record of store version {STORE_VERSION}"
    if not isinstance(rec.get("key"), str) or not rec["key"]:
        return "no key"
    if rec.get("status") not in STATUSES:
        return f"unknown status {rec.get('status')!r}"
    idx = rec.get("index")
    if isinstance(idx, bool) or not isinstance(idx, int) or idx < 0:
        return f"bad index {idx!r}"
    ij = rec.get("ij")
    if not isinstance(ij, list) or not all(isinstance(x, int) and not isinstance(x, bool)
                                           for x in ij):
        return "bad ij"
    if not isinstance(rec.get("values"), list):
        return "bad values"
    obj = rec.get("objective")
    if obj is not None and (isinstance(obj, bool) or not isinstance(obj, (int, float))):
        return f"objective is not a number ({obj!r})"
    for k in ("iterations", "solve_time_s"):
        v = rec.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            return f"{k} is not a number ({v!r})"
    bad = _finite_tree(rec, "record")
    if bad:
        return f"non-finite number at {bad}"
    state = rec.get("state")
    if state is not None:
        if not isinstance(state, dict):
            return "warm-start state is not an object"
        phi = state.get("phi")
        if not isinstance(phi, list) or not phi or not all(_numbers(p) and p for p in phi):
            return "warm-start state: bad phi"
        if not _numbers(state.get("pitch_deg")) or len(state["pitch_deg"]) != len(phi):
            return "warm-start state: bad pitch_deg"
        for k in ("chord_ctrl", "twist_ctrl", "tsr"):
            if state.get(k) is not None and not _numbers(state[k]):
                return f"warm-start state: bad {k}"
    return None


def read_store(path: str | os.PathLike) -> tuple[dict[str, dict], list[str]]:
    """The usable records of a store by key (the last wins) and notes on the rest.

    A truncated last line (an interrupted write) is discarded; any other bad line is
    moved to ``points.set-aside.jsonl`` beside the store (:func:`check_record` says why)
    and the store is rewritten without it.
    """
    path = Path(path)
    records: dict[str, dict] = {}
    notes: list[str] = []
    if not path.is_file():
        return records, notes
    try:
        raw = path.read_bytes()
    except OSError as exc:
        from rotoropt.errors import EnvironmentFault

        raise EnvironmentFault("read the study store", path, exc) from None
    lines = raw.split(b"\n")
    tail = lines.pop()  # after the last newline: empty, or an unfinished line
    if tail.strip():
        notes.append("discarded a truncated last line of the store (an interrupted write)")
    good: list[bytes] = []
    bad: list[bytes] = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
            why = "not readable JSON"
            rec = None
        else:
            why = check_record(rec)
        if why:
            notes.append(f"set aside line {n} of the store ({why}) in {SET_ASIDE_NAME}; its "
                         "point is solved again")
            bad.append(line)
            continue
        records[rec["key"]] = rec
        good.append(line)
    if bad:
        aside = path.with_name(SET_ASIDE_NAME)
        try:
            with interrupts.held(check_after=False):
                with open(aside, "ab") as f:
                    f.write(b"".join(x + b"\n" for x in bad))
                atomic_write_bytes(path, b"".join(x + b"\n" for x in good))
        except OSError as exc:
            from rotoropt.errors import EnvironmentFault

            raise EnvironmentFault("set aside bad store lines", aside, exc) from None
    return records, notes


#: Seconds between two fsyncs of the store: every record is written to the file (the OS)
#: as it arrives, so a killed run loses nothing; an fsync a point (~2-10 ms on a busy disk)
#: would cost more than a warm re-solve, and what an operating-system crash can lose of
#: the last second is a resumable cache's points, solved again on the next run.
SYNC_INTERVAL = 1.0


class PointStore:
    """points.jsonl: append one record per line, flushed as it arrives, fsynced at most
    every :data:`SYNC_INTERVAL` seconds and at :meth:`sync`; signals held back."""

    def __init__(self, path: str | os.PathLike, sync_interval: float = SYNC_INTERVAL) -> None:
        self.path = Path(path)
        self.sync_interval = sync_interval
        self._synced = -math.inf
        self._dirty = False

    def repair(self) -> None:
        """Cut off an unfinished last line so that the next record starts a line."""
        if not self.path.is_file():
            return
        with open(self.path, "r+b") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            if size == 0:
                return
            f.seek(size - 1)
            if f.read(1) == b"\n":
                return
            f.seek(0)
            data = f.read()
            cut = data.rfind(b"\n") + 1
            f.truncate(cut)
            f.flush()
            os.fsync(f.fileno())

    def append(self, record: Mapping, *, after_interrupt: bool = False) -> None:
        """Store a record; refused once a signal arrived, unless ``after_interrupt`` (a
        record a pool worker finished before the signal reached the parent)."""
        if not after_interrupt:
            interrupts.check()  # a point whose solve CasADi stopped on Ctrl-C is no result
        line = (json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n").encode()
        with interrupts.held(check_after=not after_interrupt):
            new = not self.path.exists()
            try:
                with open(self.path, "ab") as f:
                    f.write(line)
                    f.flush()
                    now = time.monotonic()
                    self._dirty = now - self._synced < self.sync_interval
                    if not self._dirty:
                        os.fsync(f.fileno())
                        self._synced = now
            except OSError as exc:
                from rotoropt.errors import EnvironmentFault

                raise EnvironmentFault("append to the study store", self.path, exc) from None
            if new:
                _fsync_dir(self.path.parent)


    def sync(self) -> None:
        """fsync what was appended since the last fsync (the end of a run)."""
        if not self._dirty or not self.path.is_file():
            return
        try:
            with open(self.path, "ab") as f:
                os.fsync(f.fileno())
        except OSError as exc:
            from rotoropt.errors import EnvironmentFault

            raise EnvironmentFault("fsync the study store", self.path, exc) from None
        self._dirty = False
        self._synced = time.monotonic()


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)
