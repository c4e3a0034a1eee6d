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
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from rotoropt.errors import EnvironmentFault
from rotoropt.runtime import interrupts

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_text", "register_hook"]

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


def atomic_write(path: str | os.PathLike, write: Callable[[str], None]) -> Path:
    """Write ``path`` by ``write(tmp_name)`` and an atomic rename; returns the path."""
    path = Path(path)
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
            raise EnvironmentFault("write the file", path, exc) from None
        with interrupts.held():
            interrupts.check()
            for hook in _hooks:
                hook(path)
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise EnvironmentFault("write the file", path, exc) from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()

    return atomic_write(path, write)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write text (UTF-8, newlines as given) whole or not at all."""
    return atomic_write_bytes(path, text.encode("utf-8"))
