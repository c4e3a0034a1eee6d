"""Errors that reach the user.

Every problem with input data is raised as :class:`InputError`, which names the
source (file or object), the field or row, and the offending value, so that the
command line can print one clear line instead of a traceback.
"""

from __future__ import annotations

from typing import Any


class RotoroptError(Exception):
    """Base class of every error rotoropt raises on purpose."""


class InputError(RotoroptError, ValueError):
    """Bad input: a file, a field or a value that cannot be used.

    Parameters
    ----------
    message
        What is wrong, in words a rotor engineer understands.
    source
        The file name (or object description) the value came from.
    field
        The key, column or keyword concerned.
    value
        The offending value (shown with ``repr``).
    row
        1-based line or row number in the source, where known.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        field: str | None = None,
        value: Any = None,
        row: int | None = None,
    ) -> None:
        self.message = message
        self.source = None if source is None else str(source)
        self.field = field
        self.value = value
        self.row = row
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.source:
            where.append(self.source)
        if self.row is not None:
            where.append(f"line {self.row}")
        if self.field:
            where.append(f"field '{self.field}'")
        head = ", ".join(where)
        text = self.message
        if self.value is not None:
            text = f"{text} (got {self.value!r})"
        return f"{head}: {text}" if head else text


class SolverError(RotoroptError):
    """A solve that did not succeed, with the solver's own status."""

    def __init__(self, message: str, *, status: str | None = None) -> None:
        self.status = status
        super().__init__(message if status is None else f"{message} [solver status: {status}]")


class EnvironmentFault(RotoroptError):
    """The machine refused: a read-only or full disk, a missing folder, no permission.

    Names the path and the operating system's reason (exit status 1, not 2: the
    input was fine).
    """

    def __init__(self, action: str, path, exc: OSError | None = None) -> None:
        self.path = str(path)
        reason = ""
        if exc is not None:
            reason = exc.strerror or str(exc)
        super().__init__(f"{self.path}: cannot {action}" + (f" ({reason})" if reason else ""))
