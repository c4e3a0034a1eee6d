"""YAML documents read with errors that name the file and the key path.

windIO files are YAML; the readers walk them with these helpers so that a missing
key, a value that is not a number or a bad ``{grid, values}`` pair is reported as
one :class:`~rotoropt.errors.InputError` naming the file and the full key path
(``components.blade.outer_shape.chord.values[3]``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import yaml

from rotoropt.errors import InputError
from rotoropt.files.inputfile import read_input_bytes
from rotoropt.files.parsecache import cached_parse

__all__ = [
    "YamlContext",
    "child",
    "first_present",
    "gridded",
    "join_key",
    "load_yaml",
    "lookup",
    "number",
    "plain",
    "vector",
]


@dataclass
class YamlContext:
    """What every helper needs to word an error: the file, and a note list."""

    source: str
    notes: list[str] = field(default_factory=list)

    def error(self, message: str, path: str, value: Any = None) -> InputError:
        return InputError(message, source=self.source, field=path, value=value)


def join_key(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def child(node: Any, key: str, path: str, ctx: YamlContext, *, required: bool = True) -> Any:
    """``node[key]`` with an error naming the full key path when it is missing."""
    if not isinstance(node, Mapping):
        raise ctx.error(f"expected a mapping with key '{key}'", path or "<top level>",
                        type(node).__name__)
    if key not in node or node[key] is None:
        if required:
            raise ctx.error("missing key", join_key(path, key))
        return None
    return node[key]


def lookup(data: Any, dotted: str, ctx: YamlContext, *, required: bool = True) -> Any:
    """Walk ``"a.b.c"`` from the top of the file."""
    node, path = data, ""
    for key in dotted.split("."):
        node = child(node, key, path, ctx, required=required)
        path = join_key(path, key)
        if node is None:
            return None
    return node


def first_present(data: Any, candidates: Sequence[str], ctx: YamlContext) -> tuple[Any, str | None]:
    """The first of several possible key paths that exists (windIO moved keys between versions)."""
    for dotted in candidates:
        value = lookup(data, dotted, ctx, required=False)
        if value is not None:
            return value, dotted
    return None, None


def number(value: Any, path: str, ctx: YamlContext) -> float:
    # PyYAML (YAML 1.1) reads "1e-5" without a decimal point as a string, so
    # numeric strings are accepted; booleans are not numbers here.
    if isinstance(value, bool):
        raise ctx.error("must be a number", path, value)
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise ctx.error("must be a number", path, value) from exc
    if not np.isfinite(out):
        raise ctx.error("must be a finite number", path, value)
    return out


def vector(value: Any, path: str, ctx: YamlContext) -> np.ndarray:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
        raise ctx.error("must be a list of numbers", path, type(value).__name__)
    out = np.empty(len(value))
    for i, item in enumerate(value):
        out[i] = number(item, join_key(path, i), ctx)
    return out


def gridded(node: Any, path: str, ctx: YamlContext) -> tuple[np.ndarray, np.ndarray]:
    """A windIO ``{grid, values}`` pair, checked: same length >= 2, grid increasing."""
    grid = vector(child(node, "grid", path, ctx), join_key(path, "grid"), ctx)
    values = vector(child(node, "values", path, ctx), join_key(path, "values"), ctx)
    if grid.size != values.size:
        raise ctx.error(f"grid has {grid.size} points but values has {values.size}",
                        join_key(path, "values"), values.size)
    if grid.size < 2:
        raise ctx.error("needs at least 2 points", join_key(path, "grid"), grid.size)
    steps = np.diff(grid)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ctx.error(f"grid must be strictly increasing (point {i + 1})",
                        join_key(path, "grid"), float(grid[i]))
    return grid, values


def load_yaml(path: str | os.PathLike[str], *, source: str | None = None) -> dict:
    """Read a YAML file into a dict, with errors that name the file and line.

    Parameters
    ----------
    path
        The YAML file.
    source
        Name used in messages (default: the path as given).

    Returns
    -------
    dict
        The top-level mapping.

    Raises
    ------
    InputError
        Missing or unreadable file, invalid YAML, or a top level that is not a
        mapping.
    """
    src = os.fspath(path) if source is None else source
    raw = read_input_bytes(path, src)  # regular files of sane size only
    # The C loader reads the 0.7 MB IEA-22 file in a quarter of the pure-Python time.
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    def parse(raw: bytes) -> Any:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError("not a UTF-8 text file", source=src) from exc
        try:
            return yaml.load(text, Loader=loader)  # noqa: S506 - a SafeLoader subclass
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark
            raise InputError(f"not valid YAML: {exc.problem}", source=src,
                             row=None if mark is None else mark.line + 1) from exc
        except yaml.YAMLError as exc:
            raise InputError(f"not valid YAML: {exc}", source=src) from exc

    # building the Python objects is most of the time (0.25 s for IEA-15): the parsed
    # document is kept on disk, keyed by these bytes and the loader
    data = cached_parse(raw, parse, f"yaml {loader.__name__} {yaml.__version__}")
    if not isinstance(data, dict):
        raise InputError("the top level of a windIO file must be a mapping", source=src,
                         value=type(data).__name__)
    return data


def plain(value: Any, *, string_keys: bool = False) -> Any:
    """YAML data (and NumPy arrays or scalars) as plain Python: dicts, lists, floats, ints.

    ``string_keys`` turns every mapping key into a string, as TOML (``Rotor.info`` is
    written into turbine files) needs; without it keys are kept, so a document written
    back with :func:`yaml.safe_dump` keeps its own keys.
    """
    if isinstance(value, Mapping):
        return {(str(k) if string_keys else k): plain(v, string_keys=string_keys)
                for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v, string_keys=string_keys) for v in value]
    if isinstance(value, np.ndarray):
        return [plain(v, string_keys=string_keys) for v in value.tolist()]
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value
