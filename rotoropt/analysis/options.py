"""One options object for an analysis: :class:`Options`, with every choice as a flat keyword.

An analysis has three groups of choices, each a small frozen dataclass of its own
module: the momentum/loss closure (:class:`~rotoropt.bemt.Closure`), how raw polar
tables become the fitted polars (:class:`~rotoropt.sections.PolarOptions`) and the
rest (yaw, sectors, tilt, shear, air density; :class:`~rotoropt.analysis.operating.AnalysisOptions`).
:class:`~rotoropt.analysis.operating.AnalysisOptions` already holds the other two, so it *is*
the one object a model takes; :class:`Options` is one built from flat keywords, each
sent to the group it belongs to (:func:`options` does the same and returns a plain
``AnalysisOptions``)::

    import rotoropt as ro
    opts = ro.Options(drag_in_induction=True, precone_closure="ccblade", yaw_deg=10.0,
                      extrapolation="flat-plate")
    model = ro.BEMTModel(rotor, opts)

Unset keys keep the defaults of their dataclass (so they follow any change of the
defaults). Setting any polar key starts from :class:`PolarOptions` defaults rather than
the turbine file's ``[polars]`` table; pass ``polars=`` to start from another one.
Building the three objects by hand keeps working.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

from rotoropt.analysis.operating import AnalysisOptions
from rotoropt.bemt import Closure, model_preset
from rotoropt.errors import InputError
from rotoropt.polars.options import PolarOptions

__all__ = ["Options", "flatten", "options"]


_GROUPS = (("closure", Closure), ("polars", PolarOptions))
_KEYS: dict[str, str] = {}
for _group, _cls in _GROUPS:
    for _f in fields(_cls):
        _KEYS[_f.name] = _group
for _f in fields(AnalysisOptions):
    if _f.name not in ("closure", "polars"):
        _KEYS[_f.name] = "analysis"


def options(*, preset: str | None = None, closure: Closure | None = None,
            polars: PolarOptions | None = None, base: AnalysisOptions | None = None,
            **keys: Any) -> AnalysisOptions:
    """An :class:`~rotoropt.analysis.operating.AnalysisOptions` from flat keywords.

    Parameters
    ----------
    preset
        A named model preset (:data:`rotoropt.bemt.MODEL_PRESETS`: ``"ccblade"``, the
        default, or ``"seed"``): the closure the other closure keys then modify.
    closure, polars
        Starting objects for the closure and polar groups (default: their defaults;
        for ``polars``: ``None``, i.e. the turbine file's table, unless a polar key is set).
    base
        Starting analysis options (default :class:`AnalysisOptions()`).
    **keys
        Any field of :class:`~rotoropt.bemt.Closure` (``momentum``, ``loss``,
        ``drag_in_induction``, ``precone_closure``, ``wake_rotation``, ``cascade``), of
        :class:`~rotoropt.sections.PolarOptions` (``extrapolation``, ``aspect_ratio``,
        ``stall_delay``, ``reynolds``, ``smoothing``, ``blend``, ``frictionless``, …) or
        of :class:`AnalysisOptions` (``yaw_deg``, ``n_sectors``, ``tilt``, ``shear``,
        ``precurve``, ``shear_exponent``, ``rho``, ``verify``, ``residual_tol``).

    Raises
    ------
    InputError
        A key no group knows (the message lists the known ones).
    """
    base = base or AnalysisOptions()
    groups: dict[str, dict[str, Any]] = {"closure": {}, "polars": {}, "analysis": {}}
    for k, v in keys.items():
        g = _KEYS.get(k)
        if g is None:
            raise InputError(f"unknown analysis option '{k}' (known: {', '.join(sorted(_KEYS))})",
                             field=k, value=v)
        groups[g][k] = v
    if preset is not None and closure is not None:
        raise InputError("give a preset or a closure, not both", field="preset", value=preset)
    if preset is not None:
        try:
            closure = model_preset(preset).closure
        except ValueError as exc:
            raise InputError(str(exc), field="preset", value=preset) from exc
    cl = closure if closure is not None else base.closure
    if groups["closure"]:
        try:
            cl = replace(cl, **groups["closure"])
        except ValueError as exc:
            raise InputError(str(exc), field="closure") from exc
    po = polars if polars is not None else base.polars
    if groups["polars"]:
        po = replace(po or PolarOptions(), **groups["polars"])
    return replace(base, closure=cl, polars=po, **groups["analysis"])


@dataclass(frozen=True, init=False)
class Options(AnalysisOptions):
    """The one options object: an :class:`~rotoropt.analysis.operating.AnalysisOptions` built
    from flat keywords, ``Options(drag_in_induction=True, yaw_deg=10, smoothing=0.5)``.

    It *is* an ``AnalysisOptions`` (a :class:`BEMTModel` takes it as one, and
    ``dataclasses.replace`` works on it); the keywords are those of :func:`options`.
    """

    def __init__(self, *, preset: str | None = None, closure: Closure | None = None,
                 polars: PolarOptions | None = None, **keys: Any) -> None:
        built = options(preset=preset, closure=closure, polars=polars, **keys)
        for f in fields(AnalysisOptions):
            object.__setattr__(self, f.name, getattr(built, f.name))


def flatten(opts: AnalysisOptions) -> dict[str, Any]:
    """Every choice of ``opts`` as one flat dict (the inverse of :func:`options`)."""
    out: dict[str, Any] = {f.name: getattr(opts.closure, f.name) for f in fields(Closure)}
    po = opts.polars or PolarOptions()
    out.update({f.name: getattr(po, f.name) for f in fields(PolarOptions)})
    out.update({f.name: getattr(opts, f.name) for f in fields(AnalysisOptions)
                if f.name not in ("closure", "polars")})
    return out
