"""What a study reports: ``study.csv``, the ε-constraint fronts and their checks, the summary.

:func:`study_table` gives the table (one row per point in sweep order),
:func:`front_data` the fronts (objective or power against the cap's bound, the shadow
price as the slope, the central finite-difference slope beside it),
:func:`study_summary` the ``summary.json`` record and :func:`describe_summary` its text
for the terminal. Everything here reads the point records of
:mod:`rotoropt.study.points`.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rotoropt.files.jsonsafe import json_safe
from rotoropt.runs.records import GOOD_STATUSES
from rotoropt.study.points import OBJECTIVE_UNITS
from rotoropt.study.spec import Study

__all__ = ["bound_unit", "constraint_report", "describe_summary", "front_data", "read_table",
           "study_summary", "study_table"]

#: Lower-bound constraint kinds (a larger bound tightens them); the others are caps.
_LOWER_KINDS = ("power_min", "min_chord", "solidity_min", "stall_margin")


def _unit_tag(unit: str) -> str:
    return {"N m": "Nm", "-": "", "m/s": "m_s", "m/m": "m_per_m", "deg/m": "deg_per_m",
            "rad": "rad"}.get(unit, unit.replace(" ", "_").replace("/", "_per_"))


def bound_unit(rep: Mapping) -> str:
    u = rep.get("shadow_price_unit") or ""
    return u.split(" per ", 1)[1] if " per " in u else "-"


def _sweep_header(study: Study) -> list[str]:
    return [s.label for s in study.sweeps]


def _constraint_names(records: Sequence[Mapping | None]) -> list[tuple[str, str]]:
    """(name, bound unit) of every constraint report, in order of first appearance."""
    seen: dict[str, str] = {}
    for r in records:
        for c in (r or {}).get("constraints", []):
            seen.setdefault(c["name"], bound_unit(c))
    return list(seen.items())


def study_table(study: Study, records: Sequence[Mapping | None]) -> tuple[list[str], list[list]]:
    """study.csv: header and rows (sweep order) from the records (None: not solved)."""
    obj_unit = OBJECTIVE_UNITS[study.objective]
    obj_tag = _unit_tag(obj_unit)
    sched = study.kind != "design"
    n_op = 1 if sched else \
        (max((len((r or {}).get("points", [])) for r in records), default=1) or 1)
    point_cols = _TOTAL_COLUMNS if sched else ("CP", "CT", "power_W", "thrust_N",
                                               "root_flap_moment_Nm", "tsr",
                                               "rotor_speed_rpm", "pitch_deg")
    header = ["index"] + (["i", "j"] if len(study.sweeps) == 2 else []) + _sweep_header(study)
    header += ["status", "solver_status", "verified", "delta_cp", f"objective_{obj_tag}"]
    for k in range(n_op):
        header += [c if n_op == 1 else f"{c}.point{k}" for c in point_cols]
    cnames = _constraint_names(records)
    for name, unit in cnames:
        u = _unit_tag(unit)
        sfx = f"_{u}" if u else ""
        header += [f"{name}.value{sfx}", f"{name}.bound{sfx}", f"{name}.active",
                   f"{name}.shadow_price_{obj_tag}" + (f"_per_{u}" if u else "")]
        if study.objective == "max_cp":
            header.append(f"{name}.shadow_price_W" + (f"_per_{u}" if u else ""))
    header += ["iterations", "solve_time_s", "build_time_s", "warm_start_from", "started_from",
               "violated", "active", "message"]
    rows = []
    for p, r in zip(study.points, records):
        row: list[Any] = [p.index] + (list(p.ij) if len(study.sweeps) == 2 else []) + \
            list(p.values)
        if r is None:
            row += ["not solved"] + [""] * (len(header) - len(row) - 1)
            rows.append(row)
            continue
        good = r["status"] in GOOD_STATUSES
        ver = r.get("verification") or {}
        row += [r["status"], r.get("solver_status", ""), ver.get("passed", ""),
                _num(ver.get("delta_cp")), _num(r.get("objective")) if good else ""]
        pts = [r.get("totals", {})] if sched else r.get("points", [])
        for k in range(n_op):
            pk = pts[k] if k < len(pts) else {}
            row += [(_num(pk.get(c)) if good else "") for c in point_cols]
        by = {c["name"]: c for c in r.get("constraints", [])}
        for name, _unit in cnames:
            c = by.get(name)
            if c is None:
                row += [""] * (5 if study.objective == "max_cp" else 4)
                continue
            row += [_num(c["value"]), _num(c["bound"]), bool(c["active"]),
                    _num(c["shadow_price"]) if good else ""]
            if study.objective == "max_cp":
                row.append(_num(c.get("shadow_price_power")) if good else "")
        row += [r.get("iterations", ""), _num(r.get("solve_time_s")), _num(r.get("build_time_s")),
                "" if r.get("warm_start_from") is None else r["warm_start_from"],
                r.get("started_from", ""), ";".join(r.get("violated", [])), ";".join(r.get("active", [])),
                r.get("message", "")]
        rows.append(row)
    return header, rows


#: study.csv columns of a schedule study point (instead of the operating-point columns).
_TOTAL_COLUMNS = ("aep_GWh", "capacity_factor", "rated_wind_speed_m_s", "max_thrust_N",
                  "max_thrust_wind_m_s", "max_root_flap_moment_Nm")


def _num(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v) if isinstance(v, (float, np.floating)) else int(v)
    return v


def read_table(path: str | os.PathLike) -> list[dict[str, str]]:
    """study.csv as a list of rows (column name → text)."""
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# --------------------------------------------------------------------------- the front


def constraint_report(rec: Mapping, name: str) -> Mapping | None:
    """The report of constraint ``name`` in a point record (its first row's, for a
    constraint of several rows), or None."""
    for c in rec.get("constraints", []):
        if c["name"] == name or c["name"].startswith(name + " ["):
            return c
    return None


def front_data(study: Study, records: Sequence[Mapping | None]) -> list[dict]:
    """The ε-constraint fronts: one per line of the grid along the front constraint's sweep.

    Each: label, and per point index, status, x (the cap's bound, physical units), y
    (objective or power), slope (the shadow price in y per unit of x), fd (the central
    finite-difference slope of the front, where both neighbours and the point are good
    and the cap binding at all three), active (binding: at its bound within a relative
    1e-6).
    """
    name = study.front_constraint
    if name is None:
        return []
    axis = next((a for a, s in enumerate(study.sweeps) if s.constraint == name), 0)
    other = 1 - axis if len(study.sweeps) == 2 else None
    lines = []
    groups = range(len(study.sweeps[other].values)) if other is not None else [None]
    for g in groups:
        pts = [p for p in study.points if other is None or p.ij[other] == g]
        pts.sort(key=lambda p: p.ij[axis])
        line = {"label": "" if other is None else
                f"{study.sweeps[other].label} = {study.sweeps[other].values[g]!r}",
                "index": [], "status": [], "x": [], "y": [], "slope": [], "active": [],
                "swept": [], "price_W": []}
        for p in pts:
            r = records[p.index]
            rep = constraint_report(r, name) if r else None
            good = bool(r) and r["status"] in GOOD_STATUSES and rep is not None
            line["index"].append(p.index)
            line["status"].append(r["status"] if r else "not solved")
            line["swept"].append(p.values[axis])
            line["x"].append(float(rep["bound"]) if rep is not None else float("nan"))
            if good and study.front_y == "power":
                y = float(r["points"][0]["power_W"])
                slope = float(rep.get("shadow_price_power") or 0.0) \
                    if study.objective == "max_cp" else float(rep["shadow_price"])
            elif good:
                y = float(r["objective"])
                slope = float(rep["shadow_price"])
            else:
                y = slope = float("nan")
            if good and r["status"] != "optimal":
                slope = float("nan")  # IPOPT's multipliers are prices only at an optimum
            line["y"].append(y)
            line["slope"].append(slope)
            pw = rep.get("shadow_price_power") if good else None
            line["price_W"].append(float(pw) if pw is not None else float("nan"))
            # binding: at its bound (relative 1e-6) or past it; a multiplier of ~1e-8 at a
            # finite slack (IPOPT's barrier) makes a report "active" but not binding
            line["active"].append(bool(rep and rep["active"] and good and (
                (rep.get("violation") or 0.0) > 0
                or abs(rep["value"] - rep["bound"]) <= 1e-6 * max(1.0, abs(rep["bound"])))))
        x = np.array(line["x"])
        y = np.array(line["y"])
        fd = np.full(x.size, np.nan)
        act = np.array(line["active"], bool)
        for i in range(1, x.size - 1):
            ok = np.isfinite(y[i - 1:i + 2]).all() and act[i - 1:i + 2].all()
            if ok and x[i + 1] != x[i - 1]:
                fd[i] = (y[i + 1] - y[i - 1]) / (x[i + 1] - x[i - 1])
        line["fd"] = fd.tolist()
        lines.append(line)
    return lines


def _front_checks(study: Study, fronts: list[dict]) -> dict:
    """Monotonicity and shadow price against the finite-difference slope."""
    upper = study.front_kind not in _LOWER_KINDS
    worst_rel = 0.0
    worst_abs = 0.0
    n_cmp = 0
    mono = True
    viol = []
    for ln in fronts:
        x = np.array(ln["x"])
        y = np.array(ln["y"])
        ok = np.isfinite(x) & np.isfinite(y)
        order = np.argsort(x[ok])
        xs, ys = x[ok][order], y[ok][order]
        idx = np.array(ln["index"])[ok][order]
        tol = 1e-7 * max(1.0, float(np.nanmax(np.abs(ys)))) if ys.size else 0.0
        for a in range(ys.size - 1):
            d = ys[a + 1] - ys[a]
            if (upper and d < -tol) or (not upper and d > tol):
                mono = False
                viol.append({"points": [int(idx[a]), int(idx[a + 1])], "bounds": [xs[a], xs[a + 1]],
                             "values": [ys[a], ys[a + 1]]})
        s = np.array(ln["slope"])
        fd = np.array(ln["fd"])
        m = np.isfinite(fd) & np.isfinite(s)
        if m.any():
            rel = np.abs(s[m] - fd[m]) / np.maximum(np.abs(fd[m]), 1e-300)
            worst_rel = max(worst_rel, float(rel.max()))
            scale = float(np.nanmax(np.abs(s))) or 1.0
            worst_abs = max(worst_abs, float(np.max(np.abs(s[m] - fd[m]))) / scale)
            n_cmp += int(m.sum())
    return {"monotone": mono, "monotone_violations": viol,
            "direction": "a looser cap never lowers the optimum" if upper else
            "a lower bound: a larger bound never raises the optimum",
            "price_vs_fd_points": n_cmp,
            "price_vs_fd_max_rel_diff": worst_rel if n_cmp else None,
            "price_vs_fd_max_diff_per_max_price": worst_abs if n_cmp else None}


def _fmt_bound(x: float, unit: str) -> str:
    if unit in ("N", "N m", "W") and abs(x) >= 1e3:
        for f, p in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
            if abs(x) >= f:
                return f"{x / f:.4g} {p}{unit}"
    return f"{x:.4g} {unit}"


def describe_summary(s: Mapping) -> str:
    """A few lines for the terminal."""
    c = s["counts"]
    lines = [f"{s['study']}: {s['status']} — {c['optimal']}/{s['n_points']} optimal"
             + (f", {c['acceptable']} acceptable" if c.get("acceptable") else "")
             + (f", {c['infeasible']} infeasible" if c.get("infeasible") else "")
             + (f", {c['failed']} failed" if c.get("failed") else "")
             + f" ({s['executor']}, {s['chunks']} chunk(s); {s['solved']} solved, "
             f"{s['reused']} reused from the store; {s['wall_time_s']:.1f} s, "
             f"{s['iterations_total']} IPOPT iterations)"]
    f = s.get("front")
    if f and f.get("points"):
        pts = [p for p in f["points"] if p.get("y") is not None]
        if pts:
            lo = min(pts, key=lambda p: p["x"])
            hi = max(pts, key=lambda p: p["x"])
            unit = f.get("x_unit", "")
            lines.append(f"  front ({f['method']}): {f['y_label']} {lo['y']:.6g} at "
                         f"{f['constraint']} = {_fmt_bound(lo['x'], unit)} ... {hi['y']:.6g} at "
                         f"{_fmt_bound(hi['x'], unit)}")
            pw = [p["shadow_price_W"] for p in pts if p.get("shadow_price_W") is not None]
            prices = [p["slope"] for p in pts if p.get("slope") is not None]
            if pw and f.get("y_unit") != "W":
                lines.append(f"  shadow price of {f['constraint']}: {min(pw):.4g} ... "
                             f"{max(pw):.4g} W of power per {unit}")
            elif prices:
                lines.append(f"  shadow price of {f['constraint']}: {min(prices):.4g} ... "
                             f"{max(prices):.4g} {f['slope_unit']}")
        chk = f.get("checks", {})
        mono = "yes" if chk.get("monotone") else "NO"
        fd = chk.get("price_vs_fd_max_rel_diff")
        lines.append(f"  monotone ({chk.get('direction', '')}): {mono}"
                     + (f"; shadow price vs finite-difference slope: max rel. diff "
                        f"{100 * fd:.2f} % over {chk['price_vs_fd_points']} points"
                        if fd is not None else ""))
    for p in s.get("not_optimal", []):
        vals = ", ".join(f"{k} = {v!r}" for k, v in p["values"].items())
        inv = p.get("violated") or []
        act = p.get("active") or []
        what = (f"violated: {', '.join(inv)}" if inv else "") + \
            ("; " if inv and act else "") + (f"active: {', '.join(act)}" if act else "")
        lines.append(f"  point {p['index']} ({vals}): {p['status']}"
                     + (f" — {what}" if what else "") )
    for m in s.get("messages", []):
        lines.append(f"  note: {m}")
    if s.get("files"):
        lines.append(f"  results: {s['out_dir']}/ ({', '.join(s['files'])})")
    return "\n".join(lines)


def study_summary(study: Study, records, fronts, *, out: Path, executor: str, workers: int,
                  chunks: int, solved: int, reused: int, wall: float, messages: list[str],
                  files: list[str]) -> dict:
    """The study's ``summary.json`` (JSON-safe): status, counts, the front and its checks,
    the points that are not optimal, times."""
    counts = {k: 0 for k in ("optimal", "acceptable", "infeasible", "failed")}
    for r in records:
        st = r["status"] if r else "failed"
        counts[st if st in counts else "failed"] += 1
    n = len(records)
    status = "complete" if counts["optimal"] == n else (
        "failed" if counts["optimal"] == 0 else "partial")
    not_opt = []
    for p, r in zip(study.points, records):
        if r and r["status"] == "optimal":
            continue
        not_opt.append({"index": p.index, "ij": list(p.ij),
                        "values": {s.label: v for s, v in zip(study.sweeps, p.values)},
                        "status": r["status"] if r else "not solved",
                        "solver_status": (r or {}).get("solver_status"),
                        "violated": (r or {}).get("violated", []),
                        "active": (r or {}).get("active", []),
                        "message": (r or {}).get("message", "")})
    front = None
    if fronts:
        checks = _front_checks(study, fronts)
        rep = next((constraint_report(r, study.front_constraint) for r in records if r and
                    constraint_report(r, study.front_constraint)), None)
        x_unit = bound_unit(rep) if rep else ""
        obj_unit = OBJECTIVE_UNITS[study.objective]
        if study.front_y == "power":
            y_label, y_unit = "power", "W"
        elif study.objective == "max_aep":
            y_label, y_unit = "AEP", "Wh"
        elif study.objective == "max_cp":
            y_label, y_unit = "C_P", "CP"
        else:
            y_label, y_unit = f"objective ({study.objective})", obj_unit
        pts = []
        for ln in fronts:
            for i in range(len(ln["x"])):
                pts.append({"index": ln["index"][i], "line": ln["label"],
                            "swept": ln["swept"][i], "status": ln["status"][i],
                            "x": ln["x"][i], "y": ln["y"][i], "slope": ln["slope"][i],
                            "fd_slope": ln["fd"][i], "active": ln["active"][i],
                            "shadow_price_W": ln["price_W"][i]})
        front = {"method": study.front_method, "constraint": study.front_constraint,
                 "x": f"bound of {study.front_constraint}", "x_unit": x_unit,
                 "y_label": y_label, "y_unit": y_unit,
                 "slope_unit": f"{y_unit} per {x_unit}", "points": pts, "checks": checks}
    good = [r for r in records if r]
    s = {
        "study": study.name, "description": study.description,
        "study_file": Path(study.source).name, "base_problem": study.base,
        "kind": study.kind, "objective": study.objective,
        "status": status, "exit_code": 0 if status == "complete" else 1,
        "n_points": n, "counts": counts, "solved": solved, "reused": reused,
        "sweeps": [{"parameter": sw.parameter, "path": sw.canonical, "label": sw.label,
                    "values": list(sw.values)} for sw in study.sweeps],
        "shape": list(study.shape),
        "executor": executor, "workers": workers, "chunks": chunks,
        "wall_time_s": wall,
        "solve_time_s_total": float(sum((r.get("solve_time_s") or 0.0) for r in good)),
        "iterations_total": int(sum(max(int(r.get("iterations") or 0), 0) for r in good)),
        "front": front, "not_optimal": not_opt,
        "messages": messages, "out_dir": os.fspath(out), "files": files,
    }
    anchors = [r["unconstrained"] for r in good if r.get("unconstrained")]
    if anchors:
        s["unconstrained"] = anchors[0]
        s["messages"] = list(s["messages"]) + _anchor_notes(study, records, anchors[0])
    return json_safe(s)


def _anchor_notes(study: Study, records, anchor: Mapping) -> list[str]:
    """Points below the unconstrained optimum although it satisfies their cap.

    Such a point is a different (lower) local optimum of the capped problem: the
    unconstrained optimum is feasible there and better.
    """
    key = {"thrust": "thrust_N", "root_flap_moment": "root_flap_moment_Nm"}.get(
        study.front_kind or "")
    vals = anchor.get(key) if key else None
    if study.kind != "design" or not vals or len(vals) != 1 or anchor.get("objective") is None:
        return []
    a_val, a_obj = float(vals[0]), float(anchor["objective"])
    out = []
    for p, r in zip(study.points, records):
        rep = constraint_report(r, study.front_constraint) if r and r["status"] in GOOD_STATUSES else None
        if rep is None or r.get("objective") is None:
            continue
        gap = a_obj - float(r["objective"])
        if rep["bound"] >= a_val * (1 - 1e-9) and gap > 1e-7 * max(1.0, abs(a_obj)):
            out.append(f"point {p.index}: objective {float(r['objective']):.9g} is {gap:.2g} "
                       f"below the unconstrained optimum ({a_obj:.9g}), which satisfies this "
                       f"cap: IPOPT found another local optimum (started from "
                       f"{r.get('started_from', '?')})")
    return out
