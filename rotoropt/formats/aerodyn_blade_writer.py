"""AeroDyn v15 blade definition files, written from a rotor (the reader is in :mod:`.aerodyn`).

The file holds the seven columns every AeroDyn 15 version reads::

    BlSpn    BlCrvAC  BlSwpAC  BlCrvAng  BlTwist  BlChord  BlAFID
    (m)      (m)      (m)      (deg)     (deg)    (m)      (-)

with ``BlSpn = span − hub radius`` (AeroDyn measures along the blade from its
root), ``BlCrvAC = precurve`` (out of plane, positive downwind), ``BlSwpAC =
presweep``, ``BlCrvAng = atan(d BlCrvAC / d BlSpn)`` (deg), ``BlTwist =
twist`` (deg, positive toward feather) and ``BlAFID`` the 1-based index of the
station's airfoil in a list the caller keeps (AeroDyn's ``AFNames``). A station
blended between two airfoils (windIO's way) gets the airfoil with the larger
weight: AeroDyn has no blending. Numbers are written with 17 significant
digits, so :func:`~rotoropt.formats.aerodyn.read_aerodyn_blade` gives back the
same doubles.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from rotoropt.analysis.results import atomic_write_text
from rotoropt.errors import InputError
from rotoropt.rotor import Rotor

__all__ = ["blade_airfoil_ids", "write_aerodyn_blade", "write_rotor_aerodyn_blade"]

_COLUMNS = ("BlSpn", "BlCrvAC", "BlSwpAC", "BlCrvAng", "BlTwist", "BlChord", "BlAFID")
_UNITS = ("(m)", "(m)", "(m)", "(deg)", "(deg)", "(m)", "(-)")
_WIDTH = 24


def _column(values, name: str, n: int | None) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if n is not None and arr.size != n:
        raise InputError(f"{name} has {arr.size} values, expected {n} (one per node)",
                         field=name, value=arr.size)
    if not np.all(np.isfinite(arr)):
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InputError(f"{name} is not finite at node {i + 1}", field=name,
                         value=float(arr[i]))
    return arr


def write_aerodyn_blade(
    path: str | os.PathLike[str],
    *,
    bl_span,
    chord,
    twist_deg,
    af_id,
    curve_ac=None,
    sweep_ac=None,
    curve_angle_deg=None,
    title: str = "",
) -> Path:
    """Write an AeroDyn v15 blade file from its columns (the file is replaced atomically).

    Parameters
    ----------
    path
        Output ``.dat`` file.
    bl_span
        BlSpn (m from the blade root), strictly increasing.
    chord, twist_deg
        BlChord (m, > 0) and BlTwist (deg).
    af_id
        BlAFID, whole numbers >= 1.
    curve_ac, sweep_ac
        BlCrvAC and BlSwpAC (m); default zero.
    curve_angle_deg
        BlCrvAng (deg); default ``atan(d curve_ac / d bl_span)``.
    title
        The free-text title line (one line; newlines are replaced by spaces).

    Returns
    -------
    Path
        The file written.
    """
    span = _column(bl_span, "BlSpn", None)
    n = span.size
    if n < 2:
        raise InputError("a blade file needs at least 2 nodes", field="BlSpn", value=n)
    if np.any(np.diff(span) <= 0):
        i = int(np.flatnonzero(np.diff(span) <= 0)[0]) + 1
        raise InputError(f"BlSpn must increase from node to node (node {i + 1})",
                         field="BlSpn", value=float(span[i]))
    c = _column(chord, "BlChord", n)
    if np.any(c <= 0):
        i = int(np.flatnonzero(c <= 0)[0])
        raise InputError(f"chord must be > 0 (node {i + 1})", field="BlChord", value=float(c[i]))
    tw = _column(twist_deg, "BlTwist", n)
    crv = np.zeros(n) if curve_ac is None else _column(curve_ac, "BlCrvAC", n)
    swp = np.zeros(n) if sweep_ac is None else _column(sweep_ac, "BlSwpAC", n)
    ang = (np.degrees(np.arctan(np.gradient(crv, span))) if curve_angle_deg is None
           else _column(curve_angle_deg, "BlCrvAng", n))
    ids = np.asarray(af_id).reshape(-1)
    if ids.size != n:
        raise InputError(f"BlAFID has {ids.size} values, expected {n} (one per node)",
                         field="BlAFID", value=ids.size)
    if not all(float(x).is_integer() and x >= 1 for x in ids):
        raise InputError("BlAFID must be whole numbers >= 1 (1-based airfoil indices)",
                         field="BlAFID", value=[x for x in ids if not x >= 1][:1] or ids[:1])
    ids = ids.astype(int)

    title = " ".join(title.split()) or "blade written by rotoropt"
    lines = [
        "------- AERODYN v15.00.* BLADE DEFINITION INPUT FILE -------------------------------------",
        title,
        "======  Blade Properties =================================================================",
        f"{n:<11d} NumBlNds    - Number of blade nodes used in the analysis (-)",
        "".join(f"{name:>{_WIDTH}s}" for name in _COLUMNS),
        "".join(f"{unit:>{_WIDTH}s}" for unit in _UNITS),
    ]
    for row in zip(span, crv, swp, ang, tw, c, ids):
        # %.16e is 17 significant digits: every double reads back exactly
        lines.append("".join(f"{float(v):{_WIDTH}.16e}" for v in row[:6]) + f"{row[6]:{_WIDTH}d}")
    atomic_write_text(path, "\n".join(lines) + "\n")
    return Path(path)


def blade_airfoil_ids(rotor: Rotor) -> tuple[np.ndarray, tuple[str, ...]]:
    """BlAFID of every station and the airfoil names they index (1-based), in order of use.

    A blended station takes its largest-weight airfoil.
    """
    dominant = rotor.blade.dominant_airfoil()
    names: list[str] = []
    for nm in dominant:
        if nm not in names:
            names.append(nm)
    ids = np.array([names.index(nm) + 1 for nm in dominant], dtype=int)
    return ids, tuple(names)


def write_rotor_aerodyn_blade(rotor: Rotor, path: str | os.PathLike[str], *, title: str = ""
                              ) -> tuple[Path, tuple[str, ...]]:
    """Write a rotor's blade as an AeroDyn v15 blade file.

    Returns the path and the airfoil names in BlAFID order (AeroDyn's ``AFNames``
    list must give the polar files in that order). The names are also listed on
    the title line.
    """
    b = rotor.blade
    ids, names = blade_airfoil_ids(rotor)
    listing = ", ".join(f"{i + 1} = {nm}" for i, nm in enumerate(names))
    head = title or f"{rotor.name} blade written by rotoropt"
    write_aerodyn_blade(
        path, bl_span=b.span - rotor.hub_radius, chord=b.chord, twist_deg=b.twist_deg, af_id=ids,
        curve_ac=b.precurve, sweep_ac=b.presweep, title=f"{head}; BlAFID: {listing}",
    )
    return Path(path), names
