"""The strict reader shared by every TOML input file (problem, turbine, study).

A file kind is described by pydantic models built from :class:`Table`: each key is
declared once with :func:`key` (type, default, allowed range, unit, meaning,
example), and that declaration is what checks the file, fills the defaults and
writes the reference pages (:func:`reference_markdown`). :func:`validate` turns
pydantic's errors into one :class:`~rotoropt.errors.InputError` naming the file,
the key as a path into the file (``points[0].wind``, ``control.max_tip_speed``)
and the offending value:

* an unknown key: ``unknown key 'rotor.tip_radious'; did you mean 'tip_radius'? known: ...``
* a wrong type: ``must be a number (got '8')`` -- a bool is no number, a quoted number
  is no number, a float is no whole number;
* a value out of range: ``must be > 0 m/s (got -8.0)``;
* a missing required key or table: ``missing key``, ``missing table [rotor]``.

When a file has several faults the message names an unknown key first (a misspelt key
also makes the one meant "missing"), else the first fault in the order of the keys.
Checks that tie several keys together are model validators (or the file kind's
reader) raising :class:`Invalid` with the key they blame.
"""

from __future__ import annotations

import difflib
import types
import typing
from collections.abc import Mapping
from typing import Annotated, Any, Literal, TypeVar

import annotated_types as at
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict, ValidationError
from pydantic.fields import FieldInfo

from rotoropt.errors import InputError

__all__ = [
    "Bool",
    "Int",
    "Invalid",
    "Num",
    "Str",
    "Table",
    "checked",
    "field_rows",
    "key",
    "key_path",
    "reference_markdown",
    "table_fields",
    "validate",
]

#: A number: TOML int or float, finite; a bool or a quoted number is refused.
Num = Annotated[float, Strict(), Field(allow_inf_nan=False)]
#: A whole number (a float, even 4.0, is refused).
Int = Annotated[int, Strict()]
#: true or false.
Bool = Annotated[bool, Strict()]
#: A string.
Str = Annotated[str, Strict()]

M = TypeVar("M", bound=BaseModel)


class Invalid(ValueError):
    """Raised by a validator: ``message`` about ``key`` (relative to the table checked;
    None: the key the validator belongs to) and the offending ``value``."""

    def __init__(self, message: str, key: str | None = None, value: Any = None) -> None:
        super().__init__(message)
        self.message = message
        self.key = key
        self.value = value


class Table(BaseModel):
    """A TOML table: unknown keys refused, values frozen once read."""

    # defer_build: a model's validator is built when a file of its kind is first read,
    # not when rotoropt is imported (the command line starts faster)
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False,
                              arbitrary_types_allowed=True, defer_build=True)

    def given(self) -> set[str]:
        """The keys the file gave (the others hold their defaults)."""
        return set(self.model_fields_set)


def key(default: Any = ..., doc: str = "", *, unit: str | None = None, example: Any = None,
        kind: str | None = None, default_text: str | None = None, missing: str | None = None,
        **constraints: Any) -> Any:
    """One key of a table: its default (``...``: required), meaning, unit and example.

    ``kind`` overrides the type shown in the reference pages; ``default_text`` the
    default shown (for defaults that depend on other keys or files); ``missing`` is
    the hint added to "missing key". ``constraints`` are pydantic's (``gt``, ``ge``,
    ``lt``, ``le``, ``min_length``, ...).
    """
    extra = {k: v for k, v in (("unit", unit), ("example", example), ("kind", kind),
                               ("default_text", default_text), ("missing", missing))
             if v is not None}
    if "default_factory" in constraints:
        return Field(description=doc, json_schema_extra=extra or None, **constraints)
    return Field(default, description=doc, json_schema_extra=extra or None, **constraints)


def checked(check) -> AfterValidator:
    """An after-validator from ``check(value) -> value`` raising :class:`Invalid`."""
    return AfterValidator(check)


# --------------------------------------------------------------------------- errors


def key_path(prefix: str, loc: tuple) -> str:
    """``points[0].wind`` from the prefix and a pydantic location."""
    out = prefix
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out = f"{out}.{part}" if out else str(part)
    return out


def _inner_model(annotation: Any) -> type[BaseModel] | None:
    """The first model class inside an annotation (list[M], M | None, Annotated[M, ...])."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _inner_model(arg)
        if found is not None:
            return found
    return None


def _locate(model: type[BaseModel], loc: tuple) -> tuple[type[BaseModel] | None,
                                                          FieldInfo | None]:
    """The model holding the last key of ``loc`` and that key's field (None if unknown)."""
    cur: type[BaseModel] | None = model
    info: FieldInfo | None = None
    parts = [p for p in loc if isinstance(p, str)]
    for i, part in enumerate(parts):
        if cur is None:
            return None, None
        info = cur.model_fields.get(part)
        if i == len(parts) - 1:
            return cur, info
        cur = _inner_model(info.annotation) if info is not None else None
    return cur, None


def _extra(info: FieldInfo | None, name: str) -> Any:
    extra = info.json_schema_extra if info is not None else None
    return extra.get(name) if isinstance(extra, dict) else None


def _unit(info: FieldInfo | None) -> str:
    unit = _extra(info, "unit")
    return f" {unit}" if unit and unit not in ("-",) else ""


def _message(err: Mapping, model: type[BaseModel], where: str) -> tuple[str, str, Any]:
    """(message, key path, value) of one pydantic error."""
    typ, loc = err["type"], tuple(err["loc"])
    # a union or a tagged type adds its member names to the location: drop them
    loc = tuple(p for p in loc if isinstance(p, int) or not _looks_like_tag(p))
    owner, info = _locate(model, loc)
    value = err.get("input")
    ctx = err.get("ctx") or {}
    if typ == "value_error" and isinstance(ctx.get("error"), Invalid):
        inv: Invalid = ctx["error"]
        path = where if inv.key is None else key_path(where, tuple(_split(inv.key)))
        return inv.message, path, inv.value if inv.value is not None else (
            value if inv.key is None and not isinstance(value, (dict, BaseModel)) else None)
    if typ == "extra_forbidden":
        known = list(owner.model_fields) if owner is not None else []
        name = str(loc[-1])
        near = difflib.get_close_matches(name, known, n=1)
        hint = f"did you mean '{near[0]}'? " if near else ""
        return f"unknown key '{where}'; {hint}known: {', '.join(known)}", where, None
    if typ == "missing":
        hint = _extra(info, "missing")
        hint = f" ({hint})" if hint else ""
        if _inner_model(info.annotation if info is not None else None) is not None:
            if typing.get_origin(info.annotation) is list:
                return f"missing [[{where}]]{hint}", where, None
            return f"missing table [{where}]{hint}", where, None
        return "missing key" + hint, where, None
    if typ in ("model_type", "dict_type", "model_attributes_type"):
        return f"[{where}] must be a table", where, value
    if typ in ("list_type", "tuple_type"):
        inner = _inner_model(info.annotation) if info is not None else None
        if inner is not None:
            return f"must be an array of tables [[{where}]]", where, value
        return "must be an array", where, value
    if typ in ("float_type", "float_parsing"):
        return "must be a number", where, value
    if typ in ("int_type", "int_from_float", "int_parsing"):
        return "must be a whole number", where, value
    if typ == "bool_type":
        return "must be true or false", where, value
    if typ == "string_type":
        return "must be a string", where, value
    if typ == "finite_number":
        return "must be a finite number", where, value
    if typ == "literal_error":
        return f"must be one of {ctx.get('expected', '').replace(chr(39), '')}".replace(
            " or ", ", "), where, value
    bounds = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="),
              "less_than": ("lt", "<"), "less_than_equal": ("le", "<=")}
    if typ in bounds:
        name, sign = bounds[typ]
        return f"must be {sign} {_num(ctx.get(name))}{_unit(info)}", where, value
    if typ == "too_short":
        n = ctx.get("min_length", 1)
        inner = _inner_model(info.annotation) if info is not None else None
        what = f"[[{where}]] table" if inner is not None else "entry"
        return f"needs at least {n} {what}{'s' if n != 1 else ''}", where, value
    if typ == "too_long":
        return f"has more than {ctx.get('max_length')} entries", where, value
    return err["msg"], where, value  # pragma: no cover - a pydantic error type not mapped yet


def _num(x: Any) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x)


def _looks_like_tag(part: Any) -> bool:
    # pydantic names union members 'float', 'list[float]', "literal['a']", 'function-after[...]'
    return isinstance(part, str) and ("[" in part or part in (
        "float", "int", "str", "bool", "list", "dict", "tuple"))


def _split(path: str) -> list:
    out: list = []
    for part in path.replace("]", "").split("."):
        head, *idx = part.split("[")
        if head:
            out.append(head)
        out.extend(int(i) for i in idx)
    return out


def validate(model: type[M], data: Any, *, source: str, prefix: str = "") -> M:
    """``data`` checked against ``model``; the first error as one :class:`InputError`."""
    if not isinstance(data, Mapping):
        raise InputError(f"{'[' + prefix + '] ' if prefix else ''}must be a table",
                         source=source, field=prefix or None, value=data)
    try:
        return model.model_validate(dict(data))
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        # an unknown key first: a misspelt key also makes the one meant "missing"
        err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        loc = tuple(p for p in err["loc"] if isinstance(p, int) or not _looks_like_tag(p))
        message, where, value = _message(err, model, key_path(prefix, loc))
        raise InputError(message, source=source, field=where or None, value=value) from None


# --------------------------------------------------------------------------- reference


def table_fields(model: type[BaseModel]) -> dict[str, FieldInfo]:
    return dict(model.model_fields)


def _type_text(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is Annotated:
        return _type_text(args[0])
    if origin is Literal:
        return " | ".join(f'"{a}"' if isinstance(a, str) else str(a).lower() for a in args)
    if origin in (typing.Union, types.UnionType):
        parts = [_type_text(a) for a in args if a is not type(None)]
        return " or ".join(parts)
    if origin in (list, tuple):
        inner = [a for a in args if a is not Ellipsis]
        if inner and _inner_model(inner[0]) is not None:
            return "array of tables"
        if origin is tuple and len(inner) == 2:
            return f"[{_type_text(inner[0])}, {_type_text(inner[1])}]"
        return f"array of {_type_text(inner[0])}s" if inner else "array"
    if origin is dict:
        return "table"
    if isinstance(annotation, type):
        if issubclass(annotation, BaseModel):
            return "table"
        return {float: "number", int: "integer", bool: "boolean", str: "string"}.get(
            annotation, annotation.__name__)
    return "any"


def _range_text(info: FieldInfo) -> str:
    signs = {at.Gt: (">", "gt"), at.Ge: (">=", "ge"), at.Lt: ("<", "lt"), at.Le: ("<=", "le")}
    parts = []
    for m in info.metadata:
        for cls, (sign, attr) in signs.items():
            if isinstance(m, cls):
                parts.append(f"{sign} {_num(getattr(m, attr))}")
    return ", ".join(parts)


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    return repr(value) if isinstance(value, float) else str(value)


def field_rows(model: type[BaseModel]) -> list[dict[str, str]]:
    """One row per key: key, type, unit, default, allowed, meaning, example."""
    rows = []
    for name, info in model.model_fields.items():
        kind = _extra(info, "kind") or _type_text(info.annotation)
        if info.is_required():
            default = "required"
        elif _extra(info, "default_text"):
            default = _extra(info, "default_text")
        elif info.default is None:
            default = "none"
        elif info.default_factory is not None:
            made = info.default_factory()
            default = "all defaults" if isinstance(made, BaseModel) else f"`{_toml(made)}`"
        else:
            default = f"`{_toml(info.default)}`"
        example = _extra(info, "example")
        rows.append({"key": name, "type": kind, "unit": _extra(info, "unit") or "",
                     "default": default, "allowed": _range_text(info),
                     "meaning": info.description or "",
                     "example": "" if example is None else f"`{name} = {_toml(example)}`"})
    return rows


def reference_markdown(sections: list[tuple[str, type[BaseModel], str]]) -> str:
    """Markdown tables of the keys of each (heading, model, intro) section."""
    out = []
    for heading, model, intro in sections:
        out += [f"### {heading}", ""]
        if intro:
            out += [intro, ""]
        out += ["| key | type | unit | default | allowed | meaning | example |",
                "|---|---|---|---|---|---|---|"]
        for r in field_rows(model):
            out.append("| " + " | ".join(_cell(r[c]) for c in (
                "key", "type", "unit", "default", "allowed", "meaning", "example")) + " |")
        out.append("")
    return "\n".join(out)
