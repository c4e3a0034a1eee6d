"""The airfoils of a windIO file (v1 and v2): polar tables read into :class:`~rotoropt.polars.table.Airfoil`.

Only polars of the ``configuration`` asked for (``"default"``, else the first set)
are read; each Reynolds-number table becomes one :class:`~rotoropt.polars.table.Polar`.
v2 grids are in degrees, v1 grids in radians (converted); cl, cd and cm on different
angle grids are merged onto their union (see :func:`read_windio_airfoil`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rotoropt.formats.windio_yaml import YamlContext, child, gridded, join_key, number
from rotoropt.polars.table import Airfoil, Polar

__all__ = ["airfoil_index", "read_windio_airfoil"]


def _polar_grid(
    coeffs: dict[str, tuple[np.ndarray, np.ndarray]], path: str, ctx: YamlContext
) -> tuple[np.ndarray, dict[str, np.ndarray], list[str]]:
    """Put cl, cd, cm on one angle grid.

    windIO gives each coefficient its own grid. When they differ, the union is
    used and each coefficient is interpolated linearly onto it (the data's own
    piecewise-linear reading, so no value changes at the file's points). A
    table with fewer than 4 angles (the IEA turbines' ``circular`` airfoil has
    two, at ±180°) is refined by inserting midpoints, which is exact for the
    same reason.
    """
    notes: list[str] = []
    grids = [g for g, _ in coeffs.values()]
    same = all(g.size == grids[0].size and np.array_equal(g, grids[0]) for g in grids)
    if same:
        alpha = grids[0]
        table = {k: v for k, (_, v) in coeffs.items()}
    else:
        alpha = grids[0]
        for g in grids[1:]:
            alpha = np.union1d(alpha, g)
        table = {k: np.interp(alpha, g, v) for k, (g, v) in coeffs.items()}
        notes.append(f"{ctx.source} ({path}): cl/cd/cm have different angle grids; merged onto "
                     f"their union ({alpha.size} angles) by linear interpolation")
    while alpha.size < 4:
        mid = 0.5 * (alpha[:-1] + alpha[1:])
        new = np.sort(np.concatenate([alpha, mid]))
        table = {k: np.interp(new, alpha, v) for k, v in table.items()}
        alpha = new
        if not notes or "refined" not in notes[-1]:
            notes.append(f"{ctx.source} ({path}): only {len(grids[0])} angles; refined to "
                         f">= 4 by linear interpolation (values unchanged)")
    return alpha, table, notes


def _angles_deg(grid: np.ndarray, radians: bool, path: str, ctx: YamlContext) -> np.ndarray:
    if radians:
        if np.max(np.abs(grid)) > np.pi + 1e-6:
            raise ctx.error(
                "a windIO v1 polar grid is in radians, but it goes beyond ±π "
                "(degrees written into a v1 file?)", path, float(np.max(np.abs(grid))))
        grid = np.degrees(grid)
    # Round-off at the ends ("3.14159265359" rad) must not push α past ±180°.
    near = np.abs(np.abs(grid) - 180.0) < 1e-6
    grid = np.where(near, np.sign(grid) * 180.0, grid)
    return grid


def _read_polar_set(entry: Mapping, path: str, ctx: YamlContext, *, version: int, name: str
                    ) -> tuple[list[Polar], list[str]]:
    """All Reynolds-number tables of one polar configuration."""
    notes: list[str] = []
    if version == 2:
        tables = child(entry, "re_sets", path, ctx)
        if not isinstance(tables, list) or not tables:
            raise ctx.error("must be a non-empty list of Reynolds-number tables",
                            join_key(path, "re_sets"))
        items = [(t, join_key(join_key(path, "re_sets"), k)) for k, t in enumerate(tables)]
        keys = {"cl": "cl", "cd": "cd", "cm": "cm"}
    else:
        items = [(entry, path)]
        keys = {"cl": "c_l", "cd": "c_d", "cm": "c_m"}
    polars: list[Polar] = []
    for table, tpath in items:
        re_raw = table.get("re") if isinstance(table, Mapping) else None
        re = None if re_raw is None else number(re_raw, join_key(tpath, "re"), ctx)
        if re is not None and re <= 0:
            raise ctx.error("Reynolds number must be positive", join_key(tpath, "re"), re)
        coeffs: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for ours, theirs in keys.items():
            node = child(table, theirs, tpath, ctx, required=(ours != "cm"))
            if node is None:
                continue
            cpath = join_key(tpath, theirs)
            g, v = gridded(node, cpath, ctx)
            coeffs[ours] = (_angles_deg(g, version == 1, join_key(cpath, "grid"), ctx), v)
        alpha, cols, grid_notes = _polar_grid(coeffs, tpath, ctx)
        notes.extend(grid_notes)
        polar, dup_notes = Polar.from_rows(
            alpha, cols["cl"], cols["cd"], cols.get("cm"), re=re,
            source=f"{ctx.source} ({tpath}, airfoil '{name}')", duplicates="drop",
        )
        notes.extend(dup_notes)
        polars.append(polar)
    return polars, notes


def read_windio_airfoil(entry: Mapping, path: str, ctx: YamlContext, *, version: int,
                        configuration: str) -> Airfoil:
    """One entry of the file's ``airfoils`` list (at key path ``path``) as an :class:`Airfoil`.

    ``version`` is the windIO major version (1: ``c_l``/``c_d``/``c_m`` in radians;
    2: ``re_sets`` of ``cl``/``cd``/``cm`` in degrees).
    """
    name = str(child(entry, "name", path, ctx))
    tc_key = "rthick" if version == 2 else "relative_thickness"
    tc_raw = child(entry, tc_key, path, ctx, required=False)
    tc = None if tc_raw is None else number(tc_raw, join_key(path, tc_key), ctx)
    sets = child(entry, "polars", path, ctx)
    if not isinstance(sets, list) or not sets:
        raise ctx.error("must be a non-empty list of polar sets", join_key(path, "polars"))
    # Pick the configuration asked for (case-insensitive), else the file's first set.
    configs = [str(s.get("configuration", "")) if isinstance(s, Mapping) else "" for s in sets]
    wanted = [k for k, c in enumerate(configs) if c.lower() == configuration.lower()]
    notes: list[str] = []
    if wanted:
        chosen = wanted
    else:
        first = configs[0]
        chosen = [k for k, c in enumerate(configs) if c == first]
        notes.append(f"{ctx.source} ({path}): airfoil '{name}' has no '{configuration}' polars; "
                     f"using configuration '{first}'")
    polars: list[Polar] = []
    for k in chosen:
        ps, pnotes = _read_polar_set(sets[k], join_key(join_key(path, "polars"), k), ctx,
                                     version=version, name=name)
        polars.extend(ps)
        notes.extend(pnotes)
    if tc is not None and not 0.0 < tc <= 1.0:
        raise ctx.error("relative thickness must be a fraction in (0, 1]", join_key(path, tc_key),
                        tc)
    return Airfoil(name=name, polars=tuple(polars), relative_thickness=tc,
                   source=f"{ctx.source} ({path})", notes=tuple(notes))


def airfoil_index(data: Mapping, ctx: YamlContext) -> dict[str, tuple[int, Mapping]]:
    """Name -> (position, entry) of the file's ``airfoils`` list; a name given twice is refused."""
    entries = child(data, "airfoils", "", ctx)
    if not isinstance(entries, list) or not entries:
        raise ctx.error("must be a non-empty list of airfoils", "airfoils")
    index: dict[str, tuple[int, Mapping]] = {}
    for i, entry in enumerate(entries):
        name = str(child(entry, "name", join_key("airfoils", i), ctx))
        if name in index:
            raise ctx.error(f"airfoil name defined twice (airfoils[{index[name][0]}] and "
                            f"airfoils[{i}])", join_key(join_key("airfoils", i), "name"), name)
        index[name] = (i, entry)
    return index
