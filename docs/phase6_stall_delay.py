"""Phase VI torque against wind speed per stall-delay option: docs/phase6_stall_delay.png.

    python docs/phase6_stall_delay.py [SHARED_DATA]

Reads the NREL Phase VI rotor (``blade.csv``, ``S809.dat``) from the shared reference
data (default ``../shared/data/phase6`` beside the checkout): 2 blades, R 5.029 m, hub
0.432 m, 71.9 rpm, pitch 4.815° (tip at 3°), ρ 1.246, S809 from r/R 0.25 (the cylinder and
transition sections carry no lift). Default model (CCBlade conventions); each stall delay
at the operating point, Du–Selig also preprocessed at the TSR of 10 m/s (correction3D).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rotoropt.analysis.operating import RPM, AnalysisOptions, BEMTModel  # noqa: E402
from rotoropt.formats.aerodyn_polar import read_aerodyn_polar  # noqa: E402
from rotoropt.polars.options import PolarOptions
from rotoropt.polars.table import Airfoil, Polar  # noqa: E402
from rotoropt.rotor import Blade, Environment, Rotor  # noqa: E402
from rotoropt.sections import stall_delay_model  # noqa: E402

HERE = Path(__file__).resolve().parent
RPM_, PITCH, R, R_HUB, RHO = 71.9, 4.815, 5.029, 0.432, 1.246


def phase6(folder: Path) -> Rotor:
    with open(folder / "blade.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    s809 = read_aerodyn_polar(folder / "S809.dat", name="S809")
    a = np.arange(-180.0, 180.1, 10.0)
    cyl = Airfoil("cylinder", (Polar(a, 0 * a, 0.5 + 0 * a, source="cylinder"),),
                  relative_thickness=1.0)
    names = tuple((("S809" if r["section"] == "S809" else "cylinder", 1.0),) for r in rows)
    blade = Blade(span=[float(r["r_m"]) for r in rows], chord=[float(r["chord_m"]) for r in rows],
                  twist_deg=[float(r["twist_deg"]) for r in rows], airfoils=names)
    return Rotor(n_blades=2, hub_radius=R_HUB, tip_radius=R, blade=blade,
                 airfoils={"S809": s809, "cylinder": cyl}, hub_height=12.2,
                 environment=Environment(rho=RHO), name="NREL Phase VI")


def main(argv: list[str]) -> int:
    folder = Path(argv[0]) if argv else HERE.parents[1] / "shared" / "data" / "phase6"
    rotor = phase6(folder)
    V = np.arange(5.0, 25.01, 0.5)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cases = [("none", "operating-point", "2-D polars (none)"),
             ("snel", "operating-point", "Snel"),
             ("du-selig", "operating-point", "Du–Selig at the operating point"),
             ("du-selig", "preprocessed", "Du–Selig preprocessed at TSR(10 m/s)"),
             ("du-selig-eggers", "operating-point", "Du–Selig–Eggers at the operating point")]
    for name, form, label in cases:
        polars = PolarOptions(stall_delay=stall_delay_model(name), stall_delay_form=form,
                              design_tsr=RPM_ * RPM * R / 10.0, design_wind=10.0)
        out = BEMTModel(rotor, AnalysisOptions(polars=polars)).solve_many(
            V, np.full(V.size, RPM_), np.full(V.size, PITCH))
        assert out.converged.all(), name
        ax.plot(V, out.torque / 1e3, "--" if form == "preprocessed" else "-", label=label)
        print(f"{label:42s} " + " ".join(f"{v:g}:{q / 1e3:.2f}" for v, q in
                                          zip(V[::10], out.torque[::10])))
    ax.set_xlabel("wind speed (m/s)")
    ax.set_ylabel("rotor torque (kN m)")
    ax.set_title("NREL Phase VI, 71.9 rpm, 3° tip pitch: stall delay options")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "phase6_stall_delay.png", dpi=110)
    print(f"wrote {HERE.name}/phase6_stall_delay.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
