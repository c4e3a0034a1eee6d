"""Write the ideal (Glauert) rotor's polar and turbine file.

    python airfoils/ideal/generate.py

writes

* ``airfoils/ideal/thin_2pi.csv`` — a full-range (−180…180°) thin-aerofoil polar:
  C_L = 2π α, attached from −60° to 60° (so that no design point of the Glauert
  problem comes near stall), blended over a few degrees into flat-plate lift
  2 sin α cos α beyond; C_D = 0.01 + flat-plate drag 2 sin²α post-stall (the
  problem sets ``frictionless = true``, which makes C_D exactly 0: the table's
  drag only keeps the log-drag spline fit finite). Physically absurd past ~15°,
  which does not matter for an ideal-rotor check: only c·C_L enters the
  momentum balance.
* ``problems/turbines/glauert_ideal.toml`` — a three-bladed, 50 m rotor with no
  precone, tilt, precurve or shear: 200 stations clustered towards the tip
  (s = R_hub + (R − R_hub) sin(πt/2)), one more 1e-8 R inside the tip (the
  zero-load tip node then loses < 1e-8 of C_P), and the two end stations at the
  hub (0.05 m) and tip radius that AeroDyn blade files have.
  The twist, frozen in the Glauert problem, is Glauert's inflow angle at λ = 7.5
  minus 8°, so that the angle of attack stays in the attached range at every λ in
  1…10; the chord is Glauert's optimum at λ = 7.5 for that twist (the starting
  blade).

With these stations the composite Simpson sum of Glauert's integrand (the C_P the
model can reach with ``integration = "simpson"``) lies 1e-8..5e-8 below the exact
C_P,max(λ) at λ = 1..10 (the hub 0 < r < 0.05 m, left out, and the zero-load end
nodes); the trapezoid sum (CCBlade's rule) lies about 5e-6 above it.
Clustering the stations at the hub as well (a cosine mapping) halves that error
but puts stations at λ_r ~ 0.002, where IPOPT did not converge (the residual
scales like 1/λ_r and the objective hardly depends on those chords).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.optimize import brentq

HERE = Path(__file__).resolve().parent
TURBINE = HERE.parents[1] / "problems" / "turbines" / "glauert_ideal.toml"
POLAR = HERE / "thin_2pi.csv"

B, R_HUB, R_TIP = 3, 0.05, 50.0
#: The last station lies this fraction of R inside the tip (the zero-load tip node then
#: takes < 1e-8 of C_P).
TIP_GAP = 1e-8
N_STATIONS = 200
TWIST_TSR, TWIST_ALPHA_DEG = 7.5, 8.0
CHORD_TSR = 7.5
STALL_DEG, WIDTH_DEG = 60.0, 2.0


def glauert_a(lam_r: float) -> float:
    """Glauert's optimum axial induction: the root in [1/4, 1/3] of his cubic."""
    def f(a):
        return 16 * a**3 - 24 * a**2 + a * (9 - 3 * lam_r**2) - 1 + lam_r**2

    return brentq(f, 0.25, 1.0 / 3.0, xtol=1e-16, rtol=1e-15)


def glauert_phi(lam_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inflow angle φ and a of the optimum annulus at each local speed ratio."""
    a = np.array([glauert_a(x) for x in lam_r])
    ap = (1 - 3 * a) / (4 * a - 1)
    return np.arctan((1 - a) / (lam_r * (1 + ap))), a


def polar_table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    alpha_deg = np.arange(-180.0, 180.0 + 1e-9, 1.0)
    a = np.radians(alpha_deg)
    w = 1.0 / (1.0 + np.exp((np.abs(alpha_deg) - STALL_DEG) / WIDTH_DEG))
    cl = w * 2.0 * np.pi * a + (1.0 - w) * 2.0 * np.sin(a) * np.cos(a)
    cd = 0.01 + (1.0 - w) * 2.0 * np.sin(a) ** 2
    return alpha_deg, cl, cd


def stations() -> np.ndarray:
    t = np.arange(1, N_STATIONS + 1) / (N_STATIONS + 1)
    inner = R_HUB + (R_TIP - R_HUB) * np.sin(0.5 * np.pi * t)
    return np.concatenate([[R_HUB], inner, [R_TIP * (1 - TIP_GAP)], [R_TIP]])


def blade() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = stations()
    inner = s[1:-1]
    phi10, _ = glauert_phi(TWIST_TSR * inner / R_TIP)
    twist = phi10 - np.radians(TWIST_ALPHA_DEG)
    phi, a = glauert_phi(CHORD_TSR * inner / R_TIP)
    cl = 2 * np.pi * (phi - twist)
    k = a / (1 - a)
    sigma = 4 * k * np.sin(phi) ** 2 / (cl * np.cos(phi))
    chord = sigma * 2 * np.pi * inner / B
    chord = np.concatenate([[chord[0]], chord, [chord[-1]]])
    twist_deg = np.degrees(np.concatenate([[twist[0]], twist, [twist[-1]]]))
    return s, chord, twist_deg


def _array(key: str, values) -> list[str]:
    vals = [repr(float(v)) for v in values]
    lines = [f"{key} = ["]
    for i in range(0, len(vals), 4):
        lines.append("    " + ", ".join(vals[i:i + 4]) + ",")
    lines.append("]")
    return lines


def main() -> None:
    alpha, cl, cd = polar_table()
    rows = ["# Thin-aerofoil polar for the ideal (Glauert) rotor, written by airfoils/ideal/"
            "generate.py.",
            f"# C_L = 2 pi alpha attached over +-{STALL_DEG:g} deg, flat plate beyond; C_D is "
            "set to 0 by frictionless = true.",
            "alpha_deg, cl, cd"]
    rows += [f"{a:.1f}, {float(l)!r}, {float(d)!r}" for a, l, d in zip(alpha, cl, cd)]
    POLAR.write_text("\n".join(rows) + "\n", encoding="utf-8")

    s, chord, twist = blade()
    lines = [
        "# Ideal rotor for the Glauert check (problems/glauert_ideal.toml), written by",
        "# airfoils/ideal/generate.py: do not edit by hand, rerun the script.",
        f"# {N_STATIONS} stations clustered towards the tip, one {TIP_GAP:g} R inside the tip, and",
        "# end stations at the hub and tip radius. Twist = Glauert's inflow angle at TSR 7.5",
        "# minus 8 deg (held in the design); chord = Glauert's optimum at TSR 7.5 for that twist.",
        "format_version = 1",
        'name = "Glauert ideal rotor"',
        'description = "B = 3, R = 50 m, no precone/tilt/precurve, thin-aerofoil polar"',
        "",
        "[rotor]",
        f"blades = {B}",
        f"hub_radius = {R_HUB!r}",
        f"tip_radius = {R_TIP!r}",
        "precone_deg = 0.0",
        "tilt_deg = 0.0",
        "hub_height = 100.0",
        "",
        "[environment]",
        "rho = 1.225",
        "mu = 1.81206e-5",
        "shear_exponent = 0.0",
        "",
        "[blade]",
    ]
    lines += _array("span", s)
    lines += _array("chord", chord)
    lines += _array("twist_deg", twist)
    lines.append("airfoil = [" + ", ".join(['"thin-2pi"'] * s.size) + "]")
    lines += [
        "",
        "[[airfoils]]",
        'name = "thin-2pi"',
        'file = "../../airfoils/ideal/thin_2pi.csv"',
        "relative_thickness = 0.12",
        "",
        "[polars]",
        'extrapolation = "none"  # the table covers -180..180 deg',
    ]
    TURBINE.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {POLAR.name} and {TURBINE.name}")


if __name__ == "__main__":
    main()
