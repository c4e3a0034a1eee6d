"""Reading an input file: only regular files of sane size, and a record of what was read.

Every reader of turbine, polar, blade, problem and study files gets its bytes from
:func:`read_input_bytes`, which

* refuses a FIFO, a device (``/dev/zero``), a socket by its type before opening it
  (a FIFO would block, ``/dev/zero`` never ends);
* refuses a file larger than :data:`MAX_INPUT_BYTES`;
* names the file in every refusal (:class:`~rotoropt.errors.InputError`);
* reports the bytes read to any active :func:`tracking` block, so that a study can
  key its stored points by the *contents* of every file a problem reads.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
from collections.abc import Iterator
from pathlib import Path

from rotoropt.errors import InputError

__all__ = ["MAX_INPUT_BYTES", "read_input_bytes", "tracking"]

#: The largest input file read (bytes). The IEA-22 windIO file is 0.7 MB; a polar file
#: a few kB.
MAX_INPUT_BYTES = 64 * 1024 * 1024

_trackers: list[dict[str, str]] = []


@contextlib.contextmanager
def tracking() -> Iterator[dict[str, str]]:
    """Collect ``{absolute path: sha256 of its bytes}`` of every input file read in the block."""
    seen: dict[str, str] = {}
    _trackers.append(seen)
    try:
        yield seen
    finally:
        _trackers.remove(seen)


def read_input_bytes(path: str | os.PathLike[str], source: str | None = None, *,
                     what: str = "file") -> bytes:
    """The bytes of a regular input file; refusals name ``source`` (default: the path)."""
    src = os.fspath(path) if source is None else source
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError as exc:
        raise InputError(f"{what} not found", source=src) from exc
    except NotADirectoryError as exc:
        raise InputError(f"{what} not found (a part of the path is not a folder)",
                         source=src) from exc
    except OSError as exc:
        raise InputError(f"cannot read the file ({exc.strerror or exc})", source=src) from exc
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"is a directory, not a {what}", source=src)
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else
                "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise InputError(f"is {kind}, not a regular {what}", source=src)
    if st.st_size > MAX_INPUT_BYTES:
        raise InputError(f"is {st.st_size / 1e6:.0f} MB, larger than the {MAX_INPUT_BYTES >> 20} "
                         f"MiB an input {what} may have", source=src)
    try:
        with open(p, "rb") as f:
            raw = f.read(MAX_INPUT_BYTES + 1)
    except IsADirectoryError as exc:  # pragma: no cover - raced
        raise InputError(f"is a directory, not a {what}", source=src) from exc
    except OSError as exc:
        raise InputError(f"cannot read the file ({exc.strerror or exc})", source=src) from exc
    if len(raw) > MAX_INPUT_BYTES:  # pragma: no cover - grew while read
        raise InputError(f"larger than the {MAX_INPUT_BYTES >> 20} MiB an input {what} may have",
                         source=src)
    if _trackers:
        digest = hashlib.sha256(raw).hexdigest()
        for t in _trackers:
            t[os.path.abspath(p)] = digest
    return raw
