"""The speed aims of the benchmarks and the verdict on a measurement ("met" / "not met").

The aims are those of the issue "one compiled, reusable BEMT/SAND core": measured on
a 2-core machine, compile time excluded, a cached compiled library reused. Each aim is
a ratio CCBlade / rotoropt (at least), an absolute time (below) or a cost exponent
(at most). Benchmarks, not tests: a verdict is printed, never asserted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Aim:
    key: str
    text: str
    kind: str  # "ratio" (value >= target), "time" (value < target, s), "exponent" (value <= target)
    target: float

    def verdict(self, value: float | None, *, extra_ok: bool = True) -> str:
        """"met", "not met", or "n/a" when nothing was measured (e.g. CCBlade missing).

        ``extra_ok`` carries a side condition of the aim (the design's same-or-better C_P).
        """
        if value is None or not math.isfinite(value):
            return "n/a"
        if self.kind == "ratio":
            ok = value >= self.target
        elif self.kind == "time":
            ok = value < self.target
        else:
            ok = value <= self.target
        return "met" if ok and extra_ok else "not met"

    def target_text(self) -> str:
        if self.kind == "ratio":
            return f">= {self.target:g}x"
        if self.kind == "time":
            return f"< {self.target:g} s"
        return f"<= {self.target:g}"


AIMS = {a.key: a for a in (
    Aim("point_flat", "one operating point, flat", "ratio", 10.0),
    Aim("point_tilted", "one operating point, tilt 6 + precone 4, 4 sectors", "ratio", 10.0),
    Aim("surface", "26 x 36 ROSCO C_P surface", "ratio", 20.0),
    Aim("design", "chord/twist design vs CCBlade + SLSQP, same or better C_P", "ratio", 50.0),
    Aim("schedule", "45-speed IEA-15 schedule, N = 30", "time", 0.3),
    Aim("study", "100-point thrust-cap study, serial", "time", 3.0),
    Aim("exponent", "design cost exponent in N (25 -> 400)", "exponent", 1.1),
)}

#: C_P tolerance of "same or better": the two codes' analyses of one blade differ by a few
#: 1e-6 (the polar splines are tabulated), so each optimum is judged by its own code
#: and rotoropt's may be lower by at most this much.
CP_TOLERANCE = 1e-5
