"""Reading a TOML file into a dict, every failure an :class:`~rotoropt.errors.InputError`
naming the file (and the line, for invalid TOML)."""

from __future__ import annotations

import os
import re
import sys

from rotoropt.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 uses the tomli backport (pyproject dependency)
    import tomli as tomllib

__all__ = ["read_toml"]


def read_toml(path: str | os.PathLike[str], source: str | None = None, *,
              what: str = "file") -> dict:
    """The TOML document at ``path``; errors name ``source`` (default: the path).

    ``what`` names the file in the messages ("file not found", "is a directory, not
    a file").
    """
    src = os.fspath(path) if source is None else source
    from rotoropt.files.inputfile import read_input_bytes

    raw = read_input_bytes(path, src, what=what)  # regular files of sane size only
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError("not a UTF-8 text file", source=src) from exc
    except tomllib.TOMLDecodeError as exc:
        # tomllib words its messages "... (at line 3, column 7)"; pull the line out.
        m = re.search(r"line (\d+)", str(exc))
        raise InputError(f"not valid TOML: {exc}", source=src,
                         row=int(m.group(1)) if m else None) from exc
