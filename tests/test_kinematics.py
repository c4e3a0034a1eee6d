"""Blade reference-axis geometry: the local cone with precone and precurve (CCBlade's frame)."""

from __future__ import annotations

import numpy as np

from rotoropt.bemt import curvature, wind_components


def test_downwind_precurve_slope_reduces_the_local_cone():
    s = np.linspace(2.0, 60.0, 30)
    precone = np.radians(2.5)
    slope = 0.05  # precurve grows downwind along the span
    x_az, y_az, z_az, cone, arc = curvature(s, slope * (s - s[0]), np.zeros_like(s), precone)
    np.testing.assert_allclose(cone, precone - np.arctan(slope), atol=1e-12)
    # x_az is downwind: positive precone moves the blade upwind, downwind precurve back
    assert x_az[-1] == np.clip(x_az[-1], -s[-1] * np.sin(precone) + 0.0, np.inf)
    np.testing.assert_allclose(arc - arc[0], (s - s[0]) * np.hypot(1.0, slope), rtol=1e-12)


def test_straight_coned_blade_sees_v_cos_cone():
    s = np.linspace(2.0, 60.0, 10)
    precone = np.radians(4.0)
    x_az, y_az, z_az, cone, _ = curvature(s, np.zeros_like(s), np.zeros_like(s), precone)
    np.testing.assert_allclose(cone, precone, atol=1e-14)
    vx, vy = wind_components(10.0, 1.0, 0.0, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone)
    np.testing.assert_allclose(vx, 10.0 * np.cos(precone), rtol=1e-14)
    np.testing.assert_allclose(vy, s * np.cos(precone), rtol=1e-14)
