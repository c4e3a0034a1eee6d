"""The documented bounds of what rotoropt accepts as an operating point or a model option.

Values outside them are typos or unit slips (``--rpm 1e4``, ``--wind 1e5``, ``tsr =
1e6``); they are refused with the option named before anything is solved, on the command
line and in problem files alike.
"""

from __future__ import annotations

import math

import numpy as np

from rotoropt.errors import InputError

#: Hub-height wind speed (m/s): from a breath of air to well past any survival wind.
MIN_WIND, MAX_WIND = 0.1, 100.0
#: Rotor speed (rpm): model rotors in wind tunnels spin at a few thousand rpm at most.
MAX_RPM = 2000.0
#: Tip-speed ratio: rotors run below ~15; 30 leaves room for a surface's far corner.
MAX_TSR = 30.0
#: Azimuth sectors and resampled blade stations.
MAX_SECTORS = 360
MAX_STATIONS = 1000
#: Smoothing-spline lambda of a polar fit, and the Viterna aspect ratio.
MAX_SMOOTHING = 1e6
MAX_ASPECT_RATIO = 1e4


def check_operating_point(wind: float, rpm: float, pitch_deg: float) -> None:
    """Refuse a non-finite, non-positive wind, a negative rotor speed, a pitch beyond ±180°."""
    for name, v in (("wind", wind), ("rotor speed", rpm), ("pitch", pitch_deg)):
        # integers are finite; math.isfinite on floats (np.isfinite costs a ufunc call)
        if not (isinstance(v, (int, np.integer)) or (
                isinstance(v, (float, np.floating)) and math.isfinite(v))):
            raise InputError(f"{name} must be a finite number", field=name, value=v)
    if wind <= 0:
        raise InputError("wind speed must be > 0 m/s", field="wind", value=wind)
    if rpm < 0:
        raise InputError("rotor speed must be >= 0 rpm", field="rotor speed", value=rpm)
    if abs(pitch_deg) > 180:
        raise InputError("pitch must lie within ±180 deg", field="pitch", value=pitch_deg)
