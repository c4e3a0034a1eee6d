"""Kinematics of the blade (A.10–A.17), extended to tilt, shear, precurve and presweep.

The reference axis in the azimuthal frame (:func:`curvature`) and the inflow normal and
tangential to the blade at each station (:func:`wind_components`; its geometric part,
:func:`inflow_geometry`, can be kept per model). Re-exported by :mod:`rotoropt.bemt`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rotoropt.symbolic import Expr


def curvature(span: np.ndarray, precurve: np.ndarray, presweep: np.ndarray,
              precone: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                       np.ndarray]:
    """Blade reference-axis geometry in the azimuthal frame (as CCBlade models it).

    Returns ``x_az`` (downwind), ``y_az`` (in-plane, sweep), ``z_az``
    (radial in the rotor plane), the local cone angle (precone plus the local
    slope of the precurve) and the arc length along the curved axis. With no
    precurve: z_az = s cos δ (the rotor-plane radius r of A.13) and cone = δ.
    """
    s = np.asarray(span, float)
    pc = np.asarray(precurve, float)
    sw = np.asarray(presweep, float)
    x_az = -s * np.sin(precone) + pc * np.cos(precone)
    z_az = s * np.cos(precone) + pc * np.sin(precone)
    y_az = sw
    # local cone: the angle of the reference axis from the rotor plane, averaged over the two
    # segments at each node (CCBlade's rule); a downwind precurve slope *reduces* the cone,
    # since precone is positive upwind: cone = δ − atan(d precurve / ds) for small slopes
    if s.size > 1:
        seg = np.arctan2(-np.diff(x_az), np.diff(z_az))
        cone = np.empty_like(s)
        cone[0], cone[-1] = seg[0], seg[-1]
        cone[1:-1] = 0.5 * (seg[:-1] + seg[1:])
    else:
        cone = np.full_like(s, precone)
    ds = np.sqrt(np.diff(s) ** 2 + np.diff(pc) ** 2 + np.diff(sw) ** 2)
    arc = s[0] + np.concatenate([[0.0], np.cumsum(ds)])
    return x_az, y_az, z_az, cone, arc


@dataclass(frozen=True)
class InflowGeometry:
    """What :func:`wind_components` takes from the geometry, the azimuth and the rotor's
    attitude only (numpy arrays, one entry per station): kept, it leaves a handful of
    operations per operating point.

    ``shear`` the factor (z/z_hub)^shear of the hub wind, or None without shear (then
    ``zero`` = 0 · height is added to V instead, as the formula has it); ``normal`` and
    ``tangential`` the hub wind's direction cosines normal and tangential to the blade;
    ``y_az``, ``sin_cone``, ``z_az`` the arms of the rotation's share. ``sweep_free``:
    y_az = ±0 at every station and the normal cosines positive (then Ω y_az sin δ is ±0
    and subtracting it from Vx ≥ +0 changes no float); ``axial``: the tangential cosines
    ±0 and every z_az positive (then adding V·(±0) to Ω z_az > 0 changes none);
    :func:`wind_components` leaves such a term out on positive finite V and Ω (the shear
    factor and the heights bounded: V·factor finite).
    """

    shear: np.ndarray | None
    zero: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    y_az: np.ndarray
    sin_cone: np.ndarray
    z_az: np.ndarray
    sweep_free: bool = False
    axial: bool = False


def inflow_geometry(azimuth: float | np.ndarray, *, x_az: np.ndarray, y_az: np.ndarray,
                    z_az: np.ndarray, cone: np.ndarray, tilt: float = 0.0, yaw: float = 0.0,
                    hub_height: float = 100.0, shear: float = 0.0) -> InflowGeometry:
    """The geometric part of :func:`wind_components` (same arguments but V and Ω)."""
    sy, cy = np.sin(yaw), np.cos(yaw)
    st, ct = np.sin(tilt), np.cos(tilt)
    sa, ca_ = np.sin(azimuth), np.cos(azimuth)
    sc, cc = np.sin(cone), np.cos(cone)
    height = (y_az * sa + z_az * ca_) * ct - x_az * st
    factor = None
    if shear != 0.0:
        # clip: a blade tip sweeping near the ground must not take a negative power of z
        ratio = np.maximum(1.0 + height / hub_height, 1e-3)
        factor = ratio**shear
    normal = (cy * st * ca_ + sy * sa) * sc + cy * ct * cc
    tangential = cy * st * sa - sy * ca_
    # the terms wind_components may leave out (see InflowGeometry); only where Vx and Vy
    # keep their shape without them (the normal cosines and z_az span every station)
    shape = np.broadcast_shapes(*(np.shape(x) for x in (height, normal, tangential, y_az, sc,
                                                        z_az)))
    whole = np.shape(normal) == np.shape(z_az) == shape
    # bounded: V·factor finite for V < 1e100, and V + 0·height = V
    finite = whole and bool(np.all(np.isfinite(height)) and (
        factor is None or np.all(factor < 1e100)))
    sweep_free = finite and bool(np.all(y_az == 0.0) and np.all(np.isfinite(sc))
                                 and np.all(normal > 0.0) and np.all(np.isfinite(normal)))
    axial = finite and bool(np.all(tangential == 0.0) and np.all(z_az > 0.0)
                            and np.all(np.isfinite(z_az)))
    return InflowGeometry(shear=factor, zero=0.0 * height, normal=normal, tangential=tangential,
                          y_az=y_az, sin_cone=sc, z_az=z_az, sweep_free=sweep_free, axial=axial)


def wind_components(V: Expr, omega: Expr, azimuth: float, *, x_az: np.ndarray,
                    y_az: np.ndarray, z_az: np.ndarray, cone: np.ndarray, tilt: float = 0.0,
                    yaw: float = 0.0, hub_height: float = 100.0,
                    shear: float = 0.0, geometry: InflowGeometry | None = None
                    ) -> tuple[Expr, Expr]:
    """Inflow normal (Vx) and tangential (Vy) to the blade at each station.

    The exact kinematics of a coned, tilted, yawed rotor in a power-law shear,
    ``V(z) = V_hub (z / z_hub)^shear`` (CCBlade's and AeroDyn's model). With
    tilt = 0 and shear = 0 it reduces to the seed's A.11 (yaw) and A.16 (no yaw)
    without its small-δ approximation: Vx = V cos γ cos δ, Vy = Ω r − V sin γ cos ψ.
    ``azimuth`` ψ is measured from the blade pointing up. ``geometry``: the
    :func:`inflow_geometry` of these arguments, if kept (the rest are then not read).
    """
    g = geometry if geometry is not None else inflow_geometry(
        azimuth, x_az=x_az, y_az=y_az, z_az=z_az, cone=cone, tilt=tilt, yaw=yaw,
        hub_height=hub_height, shear=shear)
    if ((g.sweep_free or g.axial) and isinstance(V, float) and isinstance(omega, float)
            and 0.0 < V < 1e100 and 0.0 < omega < math.inf):
        # numbers: the terms that are ±0 at every station left out, the same floats (see
        # InflowGeometry); V + (±0) is V for V > 0
        Vs = V * g.shear if g.shear is not None else V
        vx = Vs * g.normal
        if not g.sweep_free:
            vx = vx - omega * g.y_az * g.sin_cone
        vy = omega * g.z_az if g.axial else Vs * g.tangential + omega * g.z_az
        return vx, vy
    Vs = V * g.shear if g.shear is not None else V + g.zero
    vx = Vs * g.normal
    vy = Vs * g.tangential
    vx = vx - omega * g.y_az * g.sin_cone
    vy = vy + omega * g.z_az
    return vx, vy
