"""Blade reference-axis geometry: the local cone with precone and precurve (CCBlade's frame),
and the inflow components of a coned, tilted rotor in a power-law shear, each against its
closed form."""

from __future__ import annotations

import numpy as np

from rotoropt.bemt import curvature, wind_components


def test_downwind_precurve_slope_reduces_the_local_cone():
    """A straight blade at precone δ with a constant downwind precurve slope p: the reference
    axis is the rotation by δ of the line (x_pc, s) = (p (s − s₀), s), so
    x_az = −s sin δ + p (s − s₀) cos δ, z_az = s cos δ + p (s − s₀) sin δ (CCBlade's
    ``defineCurvature``), every segment makes the angle δ − atan p with the rotor plane,
    and the arc length grows by sqrt(1 + p²) per metre of span."""
    s = np.linspace(2.0, 60.0, 30)
    precone = np.radians(2.5)
    slope = 0.05  # precurve grows downwind along the span
    pc = slope * (s - s[0])
    x_az, y_az, z_az, cone, arc = curvature(s, pc, np.zeros_like(s), precone)
    np.testing.assert_allclose(cone, precone - np.arctan(slope), rtol=0, atol=1e-12)
    np.testing.assert_allclose(x_az, -s * np.sin(precone) + pc * np.cos(precone), rtol=0,
                               atol=1e-13)
    np.testing.assert_allclose(z_az, s * np.cos(precone) + pc * np.sin(precone), rtol=1e-15)
    np.testing.assert_array_equal(y_az, 0.0)
    # the tip: 60 m at 2.5° puts it 2.6172 m upwind, 2.9 m of precurve brings it back
    # 2.8972 m: net 0.2801 m downwind (hand-computed)
    assert abs(x_az[-1] - 0.2801) < 5e-5
    np.testing.assert_allclose(arc - arc[0], (s - s[0]) * np.hypot(1.0, slope), rtol=1e-12)
    assert arc[0] == s[0]


def test_straight_coned_blade_sees_v_cos_cone():
    s = np.linspace(2.0, 60.0, 10)
    precone = np.radians(4.0)
    x_az, y_az, z_az, cone, _ = curvature(s, np.zeros_like(s), np.zeros_like(s), precone)
    np.testing.assert_allclose(cone, precone, atol=1e-14)
    vx, vy = wind_components(10.0, 1.0, 0.0, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone)
    np.testing.assert_allclose(vx, 10.0 * np.cos(precone), rtol=1e-14)
    np.testing.assert_allclose(vy, s * np.cos(precone), rtol=1e-14)


def test_tilt_and_shear_inflow_at_the_four_azimuths():
    """Precone δ, shaft tilt τ, shear exponent α, hub height H, no yaw. A blade point at span
    s has height H + s cos δ cos ψ cos τ + s sin δ sin τ above the ground (ψ from the blade
    pointing up; the coned point sits s sin δ upwind, and the tilt lifts upwind points) and
    sees V_z = V (height / H)^α. Its normal and tangential components follow from the
    rotor-frame wind direction (sin τ cos ψ sin δ + cos τ cos δ, sin τ sin ψ):
    up ψ = 0: V_z cos(τ − δ); sideways ψ = 90°: V_z cos τ cos δ with V_z sin τ in plane."""
    s = np.array([5.0, 30.0, 61.5])
    precone, tilt, shear, H, V, omega = np.radians(2.5), np.radians(5.0), 0.2, 90.0, 11.0, 1.2
    x_az, y_az, z_az, cone, _ = curvature(s, np.zeros_like(s), np.zeros_like(s), precone)
    for psi in (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi):
        vx, vy = wind_components(V, omega, psi, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone,
                                 tilt=tilt, hub_height=H, shear=shear)
        height = H + s * np.cos(precone) * np.cos(psi) * np.cos(tilt) + s * np.sin(precone) * np.sin(tilt)
        Vz = V * (height / H) ** shear
        n_x = np.sin(tilt) * np.cos(psi) * np.sin(precone) + np.cos(tilt) * np.cos(precone)
        np.testing.assert_allclose(vx, Vz * n_x, rtol=1e-14)
        np.testing.assert_allclose(vy, Vz * np.sin(tilt) * np.sin(psi)
                                   + omega * s * np.cos(precone), rtol=1e-14)
    vx_up, _ = wind_components(V, omega, 0.0, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone,
                               tilt=tilt, hub_height=H, shear=0.0)
    np.testing.assert_allclose(vx_up, V * np.cos(tilt - precone), rtol=1e-15)
    # shear 0 is exactly the uniform inflow, whatever the hub height
    for H0 in (90.0, 1e6):
        a = wind_components(V, omega, 1.0, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone, tilt=tilt,
                            hub_height=H0, shear=0.0)
        b = wind_components(V, omega, 1.0, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone, tilt=tilt)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
