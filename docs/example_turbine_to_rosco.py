"""Worked example: turbine file → operating point → optimal schedule → ROSCO Cp/Ct/Cq table.

Run from the checkout root::

    python docs/example_turbine_to_rosco.py [TURBINE] [--out DIR] [--fast]

TURBINE is a bundled name (default ``IEA-15-240-RWT``) or a windIO/TOML file. ``--fast``
resamples the blade at 25 stations, drops tilt and shear (one azimuth sector) and uses
coarse grids: a few seconds, for a first look (the test suite runs it so). Without it the
file's stations, its geometry and CCBlade's four sectors are used.

Every step is the flat API (``import rotoropt as ro``) plus the schedule optimiser:

1. ``ro.load_turbine`` and ``ro.BEMTModel`` with one options object (``ro.Options``);
2. one operating point (``model.solve``) and its exact derivatives (``ro.evaluate``);
3. many points at once (``ro.solve`` over arrays);
4. Ω(V), θ(V) from cut-in to cut-out with the limits of the windIO ``control`` section
   (``ScheduleOptimizer``), the AEP in an IEC class I wind;
5. the C_P/C_T/C_Q surface and the ROSCO ``Cp_Ct_Cq.txt`` (``ro.surface``,
   ``surface_to_rosco``), with the figures of each step.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import rotoropt as ro
from rotoropt.formats.rosco import read_rosco_table, surface_to_rosco
from rotoropt.plots.operating import plot_operating_point, plot_surface
from rotoropt.plots.schedule import plot_power_curve, plot_speed_pitch
from rotoropt.problem.records import control_spec_from_turbine, turbine_metadata
from rotoropt.schedule.aep import annual_energy, iec_class
from rotoropt.schedule.optimal import ScheduleOptimizer


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("turbine", nargs="?", default="IEA-15-240-RWT")
    ap.add_argument("--out", default="results/example_turbine_to_rosco")
    ap.add_argument("--fast", action="store_true", help="coarse settings, a few seconds")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    # 1. the turbine and the model (polars fitted and CasADi functions built once)
    rotor = ro.load_turbine(args.turbine, n_stations=25 if args.fast else None)
    print(rotor)
    opts = ro.Options(tilt=not args.fast, shear=not args.fast)
    model = ro.BEMTModel(rotor, opts)

    # 2. one operating point and its derivatives (SI inside; rpm and degrees at the edges)
    r = model.solve(9.0, 7.0, 0.0)  # V (m/s), Ω (rpm), θ (deg)
    print(f"9 m/s, 7 rpm, 0°: P = {r.power_W / 1e6:.3f} MW, C_P = {r.CP:.4f}, "
          f"C_T = {r.CT:.4f}")
    plot_operating_point(r, out / "operating_point.png", title=rotor.name, rotor=rotor)
    d = ro.evaluate(model, 9.0, 7.0, 0.0)
    print(f"  dP/dθ = {d.d['power']['pitch_deg'] / 1e3:.1f} kW/deg, "
          f"dP/dΩ = {d.d['power']['rpm'] / 1e3:.1f} kW/rpm, "
          f"dT/dV = {d.d['thrust']['wind'] / 1e3:.1f} kN per m/s")

    # 3. arrays: C_P along λ at three pitch angles in one batch
    lam = np.arange(4.0, 13.0, 1.0 if args.fast else 0.5)
    grid = ro.solve(model, 9.0, tsr=lam[:, None], pitch_deg=np.array([-1.0, 0.0, 1.0]))
    i, j = np.unravel_index(int(np.argmax(grid.cp)), grid.shape)
    print(f"best of the grid: C_P = {grid.cp[i, j]:.4f} at λ = {grid.tsr[i, j]:g}, "
          f"θ = {grid.pitch_deg[i, j]:g}°")

    # 4. the schedule, with the limits the windIO file gives (rated power, rotor speeds,
    #    fine pitch); no induction bound on a fixed blade (a_max=None)
    control = rotor.control
    if control is None:
        print("the turbine file has no control section: give the limits to ControlSpec",
              file=sys.stderr)
        return 2
    spec = control_spec_from_turbine(turbine_metadata(rotor), cut_in=3.0, cut_out=25.0, a_max=None,
                                     efficiency=1.0, max_tip_speed=None)
    winds = np.arange(3.0, 25.0 + 1e-9, 2.0 if args.fast else 0.5)
    sched = ScheduleOptimizer(model, spec).run(winds)
    if not sched.ok:
        print("some wind speeds are not optimal:",
              [p.wind for p in sched.points if p.status != "optimal"], file=sys.stderr)
    P = sched.column("power") * spec.efficiency
    aep = annual_energy(sched.wind, P, iec_class("I"))
    print(f"schedule: {len(sched.points)} wind speeds, rated at "
          f"{sched.rated_wind or float('nan'):.2f} m/s, AEP {aep / 1e9:.2f} GWh (IEC class I)")
    print(" V (m/s)  region  Ω (rpm)  θ (deg)    λ    P (MW)   C_P")
    for p in sched.points:
        print(f" {p.wind:7.2f}  {p.region:>6}  {p.rpm:7.3f}  {p.pitch_deg:7.3f}  {p.tsr:5.2f}"
              f"  {p.power / 1e6:7.3f}  {p.cp:.4f}")
    plot_power_curve(sched.points, out / "power_curve.png", rated_power=spec.rated_power,
                     efficiency=spec.efficiency, title=f"{rotor.name}: power curve")
    om_lo, om_hi = spec.rpm_min, spec.rpm_max
    plot_speed_pitch(sched.points, out / "rotor_speed_pitch.png", rpm_limits=(om_lo, om_hi),
                     pitch_limits=(spec.pitch_min_deg, spec.pitch_max_deg),
                     rotor_radius=model.rotor_radius, max_tip_speed=spec.max_tip_speed,
                     title=f"{rotor.name}: schedule")

    # 5. the performance surface and the ROSCO table
    tsr = np.arange(2.0, 14.0 + 1e-9, 1.0 if args.fast else 0.5)
    pitch = np.arange(-5.0, 30.0 + 1e-9, 2.5 if args.fast else 1.0)
    surf = ro.surface(model, tsr, pitch, 8.0)
    path = out / "Cp_Ct_Cq.txt"
    surface_to_rosco(surf, path, title=rotor.name)
    plot_surface(surf, out / "surface.png", title=rotor.name)
    table = read_rosco_table(path)  # read back: what ROSCO will see
    print(f"wrote {path} ({len(table.tsr)} TSR × {len(table.pitch_deg)} pitch, C_P,max "
          f"{np.max(table.cp):.4f}) and the figures in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
