"""Parsed input documents cached on disk, keyed by the bytes they were parsed from.

Parsing a large text document can cost more than the work done with it: the IEA-15
windIO file (0.26 MB, 14 000 numbers) takes about 0.25 s in PyYAML's C loader, most of it
building Python objects, while the same data read back with :mod:`marshal` takes 2 ms.
:func:`cached_parse` returns ``parse(raw)`` and keeps the result in the user cache
(:func:`cache_folder`: ``parsed/`` in ``ROTOROPT_CACHE_DIR``, which holds the compiled
libraries too, or in the platform's user cache), keyed by a SHA-256 of

* the raw bytes (a changed file is a new key, whatever its name or date),
* the parser's name and version (``what``: e.g. ``yaml-CSafeLoader 6.0.2``),
* Python's version and :data:`marshal.version` (the stored format).

An entry holds the SHA-256 of its payload, checked on every read: a truncated, corrupted
or foreign file is ignored and replaced. Entries are written to a temporary name and
renamed (two processes may write the same entry at once: either rename wins, both are
whole). A document :mod:`marshal` cannot store (a YAML date, a custom class) is parsed
every time. A folder that cannot be written only means no caching. Parse errors pass
through and nothing is stored. At most :data:`MAX_ENTRIES` entries are kept (the least
recently used go first). ``ROTOROPT_PARSE_CACHE=0`` turns the cache off.

The returned object is a fresh copy on every call (the caller may change it).
"""

from __future__ import annotations

import contextlib
import hashlib
import marshal
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["MAX_ENTRIES", "cache_folder", "cached_parse", "enabled"]

_FALSE = {"0", "false", "no", "off"}
_MAGIC = b"rotoropt-parsed-1\n"
#: Entries kept at most; writing one more removes the least recently used ones.
MAX_ENTRIES = 128


def enabled() -> bool:
    """Whether parsed documents are cached (``ROTOROPT_PARSE_CACHE``, default on)."""
    return os.environ.get("ROTOROPT_PARSE_CACHE", "1").strip().lower() not in _FALSE


def cache_folder() -> Path:
    """The folder of cached documents: ``ROTOROPT_CACHE_DIR/parsed`` (the folder of the
    compiled libraries, :func:`rotoropt.compiled.cache_dir`), else ``parsed/`` in the
    platform's user cache (no CasADi import for reading a file)."""
    env = os.environ.get("ROTOROPT_CACHE_DIR")
    if env:
        return Path(env).expanduser() / "parsed"
    import platformdirs

    return Path(platformdirs.user_cache_dir("rotoropt")) / "parsed"


def _key(raw: bytes, what: str) -> str:
    head = "\0".join([what, sys.version, str(marshal.version)]).encode()
    return hashlib.sha256(head + b"\0" + raw).hexdigest()


def _read(path: Path, key: str) -> tuple[bool, Any]:
    """(True, data) from an intact entry for ``key``; (False, None) otherwise."""
    try:
        blob = path.read_bytes()
    except OSError:
        return False, None
    n = len(_MAGIC)
    head, digest, payload = blob[:n], blob[n:n + 32], blob[n + 32:]
    if head != _MAGIC or hashlib.sha256(payload).digest() != digest:
        return False, None
    try:
        stored_key, data = marshal.loads(payload)
    except (EOFError, ValueError, TypeError):
        return False, None
    if stored_key != key:
        return False, None
    with contextlib.suppress(OSError):
        os.utime(path)  # recently used: the last to be removed
    return True, data


def _prune(folder: Path, keep: int) -> None:
    """Remove the least recently used entries beyond ``keep``."""
    try:
        entries = [(e.stat().st_mtime, e) for e in folder.glob("*.marshal")]
    except OSError:
        return
    if len(entries) <= keep:
        return
    entries.sort(key=lambda t: t[0])
    for _, e in entries[:len(entries) - keep]:
        with contextlib.suppress(OSError):
            e.unlink()


def _write(path: Path, key: str, data: Any) -> None:
    try:
        payload = marshal.dumps((key, data))
    except ValueError:  # a type marshal does not store: no entry
        return
    blob = _MAGIC + hashlib.sha256(payload).digest() + payload
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(blob)
        os.replace(tmp, path)
        tmp = None
        _prune(path.parent, MAX_ENTRIES)
    except OSError:  # a read-only or full cache: parse every time
        pass
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def cached_parse(raw: bytes, parse: Callable[[bytes], Any], what: str) -> Any:
    """``parse(raw)``, from the disk cache when these bytes were parsed before.

    ``what`` names the parser and its version (part of the key): a different parser,
    or another version of it, never reads another's entries.
    """
    if not enabled():
        return parse(raw)
    key = _key(raw, what)
    path = cache_folder() / f"{key[:32]}.marshal"
    hit, data = _read(path, key)
    if hit:
        return data
    data = parse(raw)
    _write(path, key, data)
    return data
