"""OpenFAST decks as turbines: the AeroDyn 15 primary file, its ElastoDyn file, the ``.fst``.

:func:`read_aerodyn_primary` builds a :class:`~rotoropt.rotor.Rotor` from an
AeroDyn v15 primary input file:

* the blade is ``ADBlFile(1)`` (an AeroDyn v15 blade file) and node ``k`` uses
  the polar file ``AFNames[BlAFID[k] - 1]``; both paths are relative to the
  primary file, as AeroDyn reads them;
* ``AirDens`` and ``KinVisc`` give ρ and μ = ρ ν (``"default"``: the ``.fst``
  file's values when one is known, else rotoropt's defaults);
* ``AFTabMod = 1`` (AeroDyn's default: the first table of each file only) keeps
  the first table of every polar file, as AeroDyn does; 2 or 3 keep them all;
* the BEMT switches (``TipLoss``, ``HubLoss``, ``TanInd``, ``AIDrag``,
  ``TIDrag``, ``SkewMod`` ...) are kept in ``Rotor.info["aerodyn"]`` so a run
  can report them; the analysis options come from the command line or problem
  file as for any turbine.

AeroDyn files do not give the blade count, hub radius, precone, tilt or hub
height: ElastoDyn does (``NumBl``, ``HubRad``, ``TipRad``, ``PreCone(1)``,
``ShftTilt`` and ``HubHt = TowerHt + Twr2Shft + OverHang sin(ShftTilt)``, as
ElastoDyn computes it). The ElastoDyn file is the ``elastodyn`` argument, else
the ``EDFile`` of an ``.fst`` file in the same folder whose ``AeroFile`` is
this primary file, else the only file of the folder whose name contains
``ElastoDyn`` and that has a ``HubRad`` line. Without one the reader stops
with an error naming what is missing. ElastoDyn's signs are the opposite of
CCBlade's (rotoropt's): ``precone_deg = -PreCone(1)``, ``tilt_deg = -ShftTilt``.

:func:`read_openfast` reads an ``.fst`` file: its ``AeroFile`` and ``EDFile``.

OpenFAST input files are keyword files (``VALUE  NAME  - description``); the
reader looks values up by name, so the layouts of different OpenFAST versions
(3.x, 4.x) are read alike.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from rotoropt.errors import InputError
from rotoropt.formats.aerodyn_blade import read_aerodyn_blade
from rotoropt.formats.aerodyn_polar import read_aerodyn_polar
from rotoropt.formats.textfile import BOOL_WORDS, load_text, parse_float, parse_int, split_tokens, unquote
from rotoropt.polars.table import Airfoil
from rotoropt.rotor import Blade, Environment, Rotor

__all__ = [
    "ElastoDynRotor",
    "find_elastodyn",
    "is_aerodyn_primary",
    "read_aerodyn_primary",
    "read_elastodyn_rotor",
    "read_openfast",
]

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\(\d+\))?")
_BEMT_KEYS = ("WakeMod", "Wake_Mod", "BEM_Mod", "SkewMod", "Skew_Mod", "TipLoss", "HubLoss",
              "TanInd", "AIDrag", "TIDrag", "AFAeroMod", "UA_Mod", "AFTabMod")


class _KeywordFile:
    """The ``VALUE NAME`` lines of an OpenFAST input file, looked up by name (case-insensitive)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.text = load_text(path)
        self.source = self.text.source
        self.folder = Path(path).resolve().parent
        self.values: dict[str, tuple[str, int]] = {}
        self.line_index: dict[str, int] = {}
        for i, raw in enumerate(self.text.lines):
            s = raw.strip()
            # comments, section rules and the "------- AERODYN ..." title; a value
            # line may start with a minus sign
            if not s or s.startswith(("!", "=", "#", "---")):
                continue
            toks = split_tokens(s)
            if len(toks) >= 2 and _NAME.fullmatch(toks[1]):
                key = toks[1].lower()
                if key not in self.values:  # the first one counts (OutList repeats)
                    self.values[key] = (toks[0], i + 1)
                    self.line_index[key] = i

    def has(self, key: str) -> bool:
        return key.lower() in self.values

    def raw(self, key: str, *, required: bool = True) -> tuple[str, int] | None:
        item = self.values.get(key.lower())
        if item is None and required:
            raise InputError(f"missing line '{key}'", source=self.source, field=key)
        return item

    def number(self, key: str, *, required: bool = True, default: float | None = None
               ) -> float | None:
        item = self.raw(key, required=required)
        if item is None:
            return default
        tok, row = item
        if unquote(tok).lower() == "default":
            return default
        value = parse_float(unquote(tok), source=self.source, row=row, field=key)
        if not np.isfinite(value):
            raise InputError("must be a finite number", source=self.source, row=row, field=key,
                             value=tok)
        return value

    def integer(self, key: str, *, minimum: int | None = None) -> int:
        tok, row = self.raw(key)
        return parse_int(unquote(tok), source=self.source, row=row, field=key, minimum=minimum)

    def flag(self, key: str) -> bool | None:
        item = self.raw(key, required=False)
        if item is None:
            return None
        word = unquote(item[0]).lower()
        if word in BOOL_WORDS:
            return BOOL_WORDS[word]
        raise InputError("must be True or False", source=self.source, row=item[1], field=key,
                         value=item[0])

    def path(self, key: str, *, required: bool = True) -> Path | None:
        item = self.raw(key, required=required)
        if item is None:
            return None
        name = unquote(item[0])
        if not name or name.lower() in ("unused", "none"):
            if required:
                raise InputError("names no file", source=self.source, row=item[1], field=key,
                                 value=item[0])
            return None
        return self.file(name, key, item[1])

    def file(self, name: str, key: str, row: int) -> Path:
        p = Path(name)
        resolved = p if p.is_absolute() else self.folder / p
        if not resolved.is_file():
            raise InputError(f"file not found: {resolved} (paths are relative to this file)",
                             source=self.source, row=row, field=key, value=name)
        return resolved


def is_aerodyn_primary(path: str | os.PathLike[str]) -> bool:
    """True if the file has an ``ADBlFile(1)`` line (the AeroDyn 15 primary file's blade file)."""
    try:
        return _KeywordFile(path).has("ADBlFile(1)")
    except InputError:
        return False


@dataclass(frozen=True)
class ElastoDynRotor:
    """The rotor numbers of an ElastoDyn file, in ElastoDyn's signs (as written).

    ``hub_height`` is ``TowerHt + Twr2Shft + OverHang sin(ShftTilt)`` (None if a
    term is missing).
    """

    n_blades: int
    hub_radius: float
    tip_radius: float
    precone_deg: float
    shaft_tilt_deg: float
    hub_height: float | None
    source: str
    notes: tuple[str, ...] = ()


def read_elastodyn_rotor(path: str | os.PathLike[str]) -> ElastoDynRotor:
    """NumBl, HubRad, TipRad, PreCone(1), ShftTilt and the hub height of an ElastoDyn file."""
    f = _KeywordFile(path)
    if not f.has("HubRad"):
        raise InputError("not an ElastoDyn primary file: no 'HubRad' line", source=f.source,
                         field="HubRad")
    n_blades = f.integer("NumBl", minimum=1)
    precone = f.number("PreCone(1)", required=False, default=0.0)
    tilt = f.number("ShftTilt", required=False, default=0.0)
    parts = [f.number(k, required=False) for k in ("TowerHt", "Twr2Shft", "OverHang")]
    hub_height = (None if any(p is None for p in parts) else
                  parts[0] + parts[1] + parts[2] * float(np.sin(np.radians(tilt))))
    others = [f.number(k, required=False) for k in ("PreCone(2)", "PreCone(3)")]
    notes = ()
    if any(o is not None and o != precone for o in others[: n_blades - 1]):
        notes = (f"{f.source}: the blades have different PreCone; PreCone(1) is used",)
    return ElastoDynRotor(n_blades=n_blades, hub_radius=f.number("HubRad"),
                          tip_radius=f.number("TipRad"), precone_deg=precone,
                          shaft_tilt_deg=tilt, hub_height=hub_height, source=f.source,
                          notes=notes)


def find_elastodyn(primary: str | os.PathLike[str]) -> Path | None:
    """The ElastoDyn file that goes with an AeroDyn primary file (see the module notes), or None."""
    p = Path(primary).resolve()
    folder = p.parent
    for fst in sorted(folder.glob("*.fst")):
        try:
            f = _KeywordFile(fst)
            aero = f.path("AeroFile", required=False)
            if aero is not None and aero.resolve() == p:
                ed = f.path("EDFile", required=False)
                if ed is not None:
                    return ed
        except InputError:
            continue
    found = _elastodyn_candidates(p)
    if len(found) > 1:
        # several decks in one folder: the one named like the AeroDyn file
        prefix = re.sub(r"_?aerodyn(15)?$", "", p.stem, flags=re.I).lower()
        found = [c for c in found if prefix and c.name.lower().startswith(prefix)]
    return found[0] if len(found) == 1 else None


def _elastodyn_candidates(primary: Path) -> list[Path]:
    """Files beside ``primary`` whose name contains 'ElastoDyn' and that have a HubRad line."""
    found = []
    for cand in sorted(primary.parent.iterdir()):
        if cand.is_file() and "elastodyn" in cand.name.lower() and cand.resolve() != primary:
            try:
                if _KeywordFile(cand).has("HubRad"):
                    found.append(cand)
            except InputError:
                continue
    return found


def find_inflowwind_shear(primary: Path, fst: _KeywordFile | None) -> float | None:
    """``PLExp`` of the InflowWind file: the ``.fst``'s ``InflowFile``, else the one file
    beside ``primary`` named like ``*InflowWind*`` with a ``PLExp`` line; None without one."""
    cands: list[Path] = []
    if fst is not None:
        iw = fst.path("InflowFile", required=False)
        if iw is not None and iw.is_file():
            cands = [iw]
    if not cands:
        cands = [c for c in sorted(primary.parent.iterdir())
                 if c.is_file() and "inflowwind" in c.name.lower()]
    found = []
    for c in cands:
        try:
            f = _KeywordFile(c)
        except InputError:
            continue
        if f.has("PLExp"):
            found.append(f)
    if len(found) != 1:
        return None
    return found[0].number("PLExp")


def _fst_environment(fst: _KeywordFile | None) -> tuple[float | None, float | None]:
    if fst is None:
        return None, None
    return fst.number("AirDens", required=False), fst.number("KinVisc", required=False)


def _af_names(f: _KeywordFile) -> list[tuple[str, int]]:
    n = f.integer("NumAFfiles", minimum=1)
    if not f.has("AFNames"):
        raise InputError("missing line 'AFNames' (the first airfoil file)", source=f.source,
                         field="AFNames")
    first = f.line_index["afnames"]
    names = [(unquote(f.values["afnames"][0]), first + 1)]
    i = first + 1
    lines = f.text.lines
    while len(names) < n:
        if i >= len(lines):
            raise InputError(f"NumAFfiles = {n} but only {len(names)} airfoil file names follow",
                             source=f.source, row=first + 1, field="AFNames", value=n)
        s = lines[i].strip()
        i += 1
        if not s or s.startswith("!"):
            continue
        tok = split_tokens(s)[0]
        if s.startswith("=") or (len(split_tokens(s)) > 1 and _NAME.fullmatch(split_tokens(s)[1])
                                 and not tok.startswith(('"', "'"))):
            raise InputError(f"NumAFfiles = {n} but only {len(names)} airfoil file names follow",
                             source=f.source, row=i, field="AFNames", value=s[:60])
        names.append((unquote(tok), i))
    return names


def read_aerodyn_primary(
    path: str | os.PathLike[str],
    *,
    elastodyn: str | os.PathLike[str] | None = None,
    fst: str | os.PathLike[str] | None = None,
    name: str | None = None,
    airfoil_blend: str | None = None,
) -> Rotor:
    """Read an AeroDyn v15 primary input file (and its ElastoDyn file) as a rotor.

    Parameters
    ----------
    path
        The AeroDyn primary ``.dat`` file.
    elastodyn
        The ElastoDyn primary file; default: found as the module notes say.
    fst
        The OpenFAST ``.fst`` file (for ``AirDens``/``KinVisc`` = ``"default"``).
    name
        Rotor name; default the file stem.
    airfoil_blend
        Accepted for symmetry with the other readers; AeroDyn nodes use one
        airfoil each, so there is nothing to blend.

    Raises
    ------
    InputError
        Naming the file, line and key for missing keys or files, a blade file
        whose BlAFID exceeds ``NumAFfiles``, no ElastoDyn file, or anything the
        blade and polar readers refuse.
    """
    f = _KeywordFile(path)
    src = f.source
    if not f.has("ADBlFile(1)"):
        hint = ""
        if f.has("NumBlNds"):
            hint = " (this is an AeroDyn blade file; give the primary file that names it)"
        elif f.has("HubRad"):
            hint = " (this is an ElastoDyn file; give the AeroDyn primary file)"
        raise InputError(f"not an AeroDyn v15 primary file: no 'ADBlFile(1)' line{hint}",
                         source=src, field="ADBlFile(1)")
    notes: list[str] = []
    fst_file = _KeywordFile(fst) if fst is not None else None
    ed_path = Path(elastodyn) if elastodyn is not None else None
    if ed_path is None and fst_file is not None:
        ed_path = fst_file.path("EDFile", required=False)
    if ed_path is None:
        ed_path = find_elastodyn(path)
    if ed_path is None:
        several = _elastodyn_candidates(Path(path).resolve())
        if len(several) > 1:
            raise InputError(
                "several ElastoDyn files beside this AeroDyn file ("
                + ", ".join(c.name for c in several) + "): give the .fst file that names "
                "both as the turbine", source=src, field="ElastoDyn")
        raise InputError(
            "no ElastoDyn file found beside this AeroDyn file, and AeroDyn files do not give "
            "the blade count, hub radius, precone or tilt: put the ElastoDyn file (or an .fst "
            "naming both) in the same folder, or give the .fst file as the turbine",
            source=src, field="ElastoDyn")
    ed = read_elastodyn_rotor(ed_path)
    notes += ed.notes

    blade_path = f.path("ADBlFile(1)")
    for k in (2, 3)[: max(ed.n_blades - 1, 0)]:
        other = f.path(f"ADBlFile({k})", required=False)
        if other is not None and other.resolve() != blade_path.resolve():
            notes.append(f"{src}: ADBlFile({k}) differs from ADBlFile(1); rotoropt models "
                         "identical blades and uses ADBlFile(1)")
    table = read_aerodyn_blade(blade_path)
    notes += list(table.notes)

    tab_mod = f.integer("AFTabMod", minimum=1) if f.has("AFTabMod") else 1
    columns = {k: f.integer(k, minimum=0) for k in ("InCol_Alfa", "InCol_Cl", "InCol_Cd",
                                                     "InCol_Cm") if f.has(k)}
    expected = {"InCol_Alfa": 1, "InCol_Cl": 2, "InCol_Cd": 3, "InCol_Cm": 4}
    for key, col in columns.items():
        if col != expected[key] and not (key == "InCol_Cm" and col == 0):
            tok, row = f.raw(key)
            raise InputError(f"rotoropt reads polar tables as alpha, cl, cd, cm (columns 1-4); "
                             f"{key} = {col} is not supported", source=src, row=row, field=key,
                             value=tok)
    airfoils: list[Airfoil] = []
    used: dict[str, int] = {}
    for i, (fname, row) in enumerate(_af_names(f)):
        af = read_aerodyn_polar(f.file(fname, f"AFNames[{i + 1}]", row))
        nm = af.name
        if nm in used:
            nm = f"{nm}#{i + 1}"  # the same stem in two folders
        used[nm] = i
        if tab_mod == 1 and len(af.polars) > 1:
            notes.append(f"{af.source}: AFTabMod = 1, so only the first of {len(af.polars)} "
                         "tables is used (as AeroDyn does)")
            af = replace(af, polars=af.polars[:1])
        airfoils.append(replace(af, name=nm))
    top = int(table.af_id.max())
    if top > len(airfoils):
        raise InputError(f"the blade file {blade_path.name} uses BlAFID up to {top} but "
                         f"NumAFfiles is {len(airfoils)}", source=src, field="NumAFfiles",
                         value=len(airfoils))

    fst_rho, fst_nu = _fst_environment(fst_file)
    rho = f.number("AirDens", required=False, default=fst_rho)
    nu = f.number("KinVisc", required=False, default=fst_nu)
    env_kw = {}
    if rho is not None:
        env_kw["rho"] = rho
    if nu is not None:
        env_kw["mu"] = nu * (rho if rho is not None else Environment().rho)
    if rho is None or nu is None:
        notes.append(f"{src}: AirDens/KinVisc are 'default' and no .fst value is known; "
                     "rotoropt's air properties are used for what is missing")
    shear = find_inflowwind_shear(Path(path).resolve(), fst_file)
    if shear is not None:
        env_kw["shear_exponent"] = shear
    try:
        env = Environment(**env_kw)
    except InputError as exc:
        raise InputError(exc.message, source=src, field=exc.field, value=exc.value) from None

    hub = ed.hub_radius
    span = hub + np.asarray(table.span, dtype=float)
    tip = ed.tip_radius
    if abs(tip - span[-1]) > 1e-6 * tip:
        notes.append(f"{ed.source}: TipRad = {tip:g} m but the blade file ends at "
                     f"HubRad + BlSpn = {span[-1]:g} m")
    tcs = [af.relative_thickness for af in airfoils]
    thickness = (np.array([tcs[k - 1] for k in table.af_id]) if all(t is not None for t in tcs)
                 else None)
    stations = tuple(((airfoils[k - 1].name, 1.0),) for k in table.af_id)
    blade = Blade(span=span, chord=table.chord, twist_deg=table.twist_deg, airfoils=stations,
                  relative_thickness=thickness, precurve=table.curve_ac,
                  presweep=table.sweep_ac, source=os.fspath(blade_path))
    aerodyn = {}
    for key in _BEMT_KEYS:
        item = f.raw(key, required=False)
        if item is not None:
            aerodyn[key] = unquote(item[0])
    for af in airfoils:
        notes += list(af.notes)
    info = {"format": "aerodyn15", "file": Path(path).name, "source": src,
            "aerodyn_blade": os.fspath(blade_path), "elastodyn": ed.source,
            "aerodyn": aerodyn, "notes": notes}
    kw = {}
    if ed.hub_height is not None:
        kw["hub_height"] = ed.hub_height
    return Rotor(n_blades=ed.n_blades, hub_radius=hub, tip_radius=tip, blade=blade,
                 airfoils={af.name: af for af in airfoils}, precone_deg=-ed.precone_deg,
                 tilt_deg=-ed.shaft_tilt_deg, name=name or Path(path).stem, source=src,
                 environment=env, info=info, **kw)


def read_openfast(path: str | os.PathLike[str], *, name: str | None = None) -> Rotor:
    """Read the rotor of an OpenFAST ``.fst`` file: its ``AeroFile`` with its ``EDFile``."""
    f = _KeywordFile(path)
    aero = f.path("AeroFile")
    ed = f.path("EDFile")
    return read_aerodyn_primary(aero, elastodyn=ed, fst=path, name=name or Path(path).stem)
