"""OpenMDAO example: twist of the IEA-15 blade for maximum C_P under a thrust cap.

Needs the extra: ``pip install -e ".[openmdao]"``. Run from the checkout root::

    python docs/example_openmdao_twist.py [--stations N] [--cap FRACTION]

The rotor analysis is one :class:`rotoropt.openmdao.BEMTAnalysis` component (inputs V,
Omega, pitch, chord, twist in m/s, rpm, deg, m, deg; outputs P, T, Q, M_flap, C_P with
exact partials through the BEMT solve). OpenMDAO's ``ScipyOptimizeDriver`` runs SLSQP
on the twist at every station strictly between hub and tip, maximising C_P at 8 m/s and
λ = 9 with the thrust held at or below ``--cap`` times the reference blade's. The polars
are those of the reference blade (as in rotoropt's own design NLP), so the comparison is
on one aerodynamic model. ``rotoropt run problems/iea15_thrust_capped.toml`` solves a
richer version of this problem (chord too, B-spline control points) as one IPOPT NLP.
"""

from __future__ import annotations

import argparse

import numpy as np
import openmdao.api as om

import rotoropt as ro
from rotoropt.openmdao import BEMTAnalysis

WIND, TSR = 8.0, 9.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stations", type=int, default=30, help="blade stations (resampled)")
    ap.add_argument("--cap", type=float, default=0.95,
                    help="thrust cap as a fraction of the reference blade's thrust")
    args = ap.parse_args(argv)

    rotor = ro.load_turbine("IEA-15-240-RWT", n_stations=args.stations)
    model = ro.BEMTModel(rotor, ro.Options(tilt=False, shear=False))  # axisymmetric: fast
    rpm = TSR * WIND / model.rotor_radius * 30.0 / np.pi

    ref = model.solve(WIND, rpm, 0.0)
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("rotor", BEMTAnalysis(model=model), promotes=["*"])
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-7, maxiter=200, disp=False)
    prob.model.add_design_var("twist", lower=-10.0, upper=30.0, units="deg")
    prob.model.add_objective("C_P", scaler=-1.0)
    prob.model.add_constraint("T", upper=args.cap * ref.thrust, ref=ref.thrust, units="N")
    prob.setup()
    prob.set_val("V", WIND, units="m/s")
    prob.set_val("Omega", rpm, units="rpm")
    prob.set_val("pitch", 0.0, units="deg")
    result = prob.run_driver()
    ok = result.success if hasattr(result, "success") else not result

    cp, thrust = float(prob.get_val("C_P")[0]), float(prob.get_val("T", units="kN")[0])
    print(f"reference blade: C_P = {ref.cp:.5f}, T = {ref.thrust / 1e3:.1f} kN")
    print(f"optimised twist: C_P = {cp:.5f}, T = {thrust:.1f} kN "
          f"(cap {args.cap * ref.thrust / 1e3:.1f} kN), SLSQP {'converged' if ok else 'FAILED'}")
    twist0 = rotor.blade.twist_deg[model.interior]
    for s, t0, t1 in zip(model.rotor.blade.span[model.interior], twist0, prob.get_val("twist")):
        print(f"  span {s:7.2f} m   twist {t0:7.3f} -> {t1:7.3f} deg")
    # the optimum re-checked by an independent call of the analysis
    d = ro.evaluate(model, WIND, rpm, 0.0, twist_deg=prob.get_val("twist"))
    assert abs(d.cp - cp) < 1e-9 and d.thrust <= args.cap * ref.thrust * (1 + 1e-5)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
