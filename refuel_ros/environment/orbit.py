"""Orbit of the stack COM and the LVLH frame.

Frames: ``eci`` (Earth-centred inertial, J2000-like axes) and ``lvlh`` of the stack's orbit:
x along the velocity (for a circular orbit), z toward nadir (−r̂), y = z × x, which is the
negative orbit normal (the ISS/Fehse convention).
"""
import math

import numpy as np

MU_EARTH = 3.986004418e14  # m³/s² (PHYSICS.md §4)
R_EARTH = 6378.137e3  # m, equatorial radius


class CircularOrbit:
    """Two-body circular orbit: position and velocity (m, m/s, eci) in closed form."""

    def __init__(self, orbit, mu=MU_EARTH):
        self.radius = R_EARTH + orbit.altitude
        self.mean_motion = math.sqrt(mu / self.radius ** 3)  # rad/s
        ci, si = math.cos(orbit.inclination), math.sin(orbit.inclination)
        co, so = math.cos(orbit.raan), math.sin(orbit.raan)
        # Perifocal-like basis: p toward the ascending node, w in the orbit plane 90 deg ahead.
        self._p = np.array([co, so, 0.0])
        self._w = np.array([-so * ci, co * ci, si])
        self._u0 = orbit.arg_latitude

    def state(self, t):
        """(r, v) of the COM at t seconds (scalar or (N,)): m and m/s in eci, (..., 3)."""
        u = self._u0 + self.mean_motion * np.asarray(t, dtype=float)[..., None]
        cu, su = np.cos(u), np.sin(u)
        r = self.radius * (cu * self._p + su * self._w)
        v = self.radius * self.mean_motion * (-su * self._p + cu * self._w)
        return r, v


def lvlh_to_eci(r, v):
    """R_{eci<-lvlh} (..., 3, 3): columns are the LVLH axes in eci for r, v of shape (..., 3)."""
    z = -r / np.linalg.norm(r, axis=-1, keepdims=True)
    h = np.cross(r, v)
    y = -h / np.linalg.norm(h, axis=-1, keepdims=True)
    x = np.cross(y, z)
    return np.stack((x, y, z), axis=-1)
