"""The one way rotoropt writes a result file: whole or not at all.

A file is written to a temporary name beside its target and renamed over it
(:func:`os.replace` is atomic), so an interrupted run never leaves half a table.
Before the rename the writer asks :func:`rotoropt.runtime.interrupts.check` whether a
signal arrived (perhaps swallowed by CasADi): a result computed after Ctrl-C is
never put in place. The rename itself runs with signals held, and a file is
registered with the output folder being written (:mod:`rotoropt.files.outfolder`), which
lists it in its manifest. An operating-system refusal (read-only or full disk, a
missing folder) becomes an :class:`~rotoropt.errors.EnvironmentFault` naming the
path.

:func:`write_json` and :func:`write_csv` are the result tables' two formats on top of
:func:`atomic_write_text`. The folder's own bookkeeping (its manifest, written after a
Ctrl-C too) goes through the same writer with ``bookkeeping=True``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rotoropt.errors import EnvironmentFault
from rotoropt.runtime import interrupts

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_text", "register_hook",
           "write_csv", "write_json"]

_hooks: list[Callable[[Path], None]] = []


def register_hook(hook: Callable[[Path], None] | None, *, remove: bool = False) -> None:
    """Call ``hook(path)`` before each file is put in place (the output folder's manifest)."""
    if remove:
        if hook in _hooks:
            _hooks.remove(hook)
    elif hook is not None:
        _hooks.append(hook)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, write: Callable[[str], None], *,
                 bookkeeping: bool = False, what: str = "write the file") -> Path:
    """Write ``path`` by ``write(tmp_name)`` and an atomic rename; returns the path.

    ``bookkeeping``: a file that records the state of a folder (its manifest) rather
    than a result: written after a Ctrl-C too (no interrupt check) and not announced
    to the hooks. ``what`` names the action in an :class:`EnvironmentFault`.
    """
    path = Path(path)
    if not bookkeeping:
        interrupts.check()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EnvironmentFault("create the folder", path.parent, exc) from None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise EnvironmentFault("write in the folder", path.parent, exc) from None
    os.close(fd)
    try:
        try:
            write(tmp)
            # mkstemp makes the file private (0600); results are ordinary files
            os.chmod(tmp, 0o666 & ~_umask())
        except OSError as exc:
            raise EnvironmentFault(what, path, exc) from None
        with interrupts.held(check_after=not bookkeeping):
            if not bookkeeping:
                interrupts.check()
                for hook in _hooks:
                    hook(path)
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise EnvironmentFault(what, path, exc) from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_bytes(path: str | os.PathLike, data: bytes, **kwargs: Any) -> Path:
    """Write bytes whole or not at all (keywords as :func:`atomic_write`)."""
    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()

    return atomic_write(path, write, **kwargs)


def atomic_write_text(path: str | os.PathLike, text: str, **kwargs: Any) -> Path:
    """Write text (UTF-8, newlines as given) whole or not at all."""
    return atomic_write_bytes(path, text.encode("utf-8"), **kwargs)


def write_json(path: str | os.PathLike, data: Any) -> Path:
    """``data`` as indented JSON (pass it through :func:`rotoropt.files.jsonsafe.json_safe`
    first if it may hold NaN or numpy values)."""
    return atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def write_csv(path: str | os.PathLike, header: list[str], rows) -> Path:
    """A CSV table: the header, then the rows; floats with 10 significant digits."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for row in rows:
        w.writerow([f"{x:.10g}" if isinstance(x, (float, np.floating)) else x for x in row])
    return atomic_write_text(path, buf.getvalue())
