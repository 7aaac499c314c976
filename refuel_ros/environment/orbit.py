"""Orbit of the stack COM and the LVLH frame.

Frames: ``eci`` (Earth-centred inertial, J2000-like axes) and ``lvlh`` of the stack's orbit:
x along the velocity (for a circular orbit), z toward nadir (−r̂), y = z × x, which is the
negative orbit normal (the ISS/Fehse convention). Vectors are float tuples (m, m/s): they are
evaluated once per output sample, where numpy's call overhead would dominate.
"""
import math

import numpy as np

MU_EARTH = 3.986004418e14  # m³/s² (PHYSICS.md §4)
R_EARTH = 6378.137e3  # m, equatorial radius


class CircularOrbit:
    """Two-body circular orbit of the stack COM, in closed form."""

    def __init__(self, orbit, mu=MU_EARTH):
        self.radius = R_EARTH + orbit.altitude
        self.mean_motion = math.sqrt(mu / self.radius ** 3)  # rad/s
        ci, si = math.cos(orbit.inclination), math.sin(orbit.inclination)
        co, so = math.cos(orbit.raan), math.sin(orbit.raan)
        # In-plane basis: p toward the ascending node, w 90 deg ahead along the motion.
        self._p = (co, so, 0.0)
        self._w = (-so * ci, co * ci, si)
        self._u0 = orbit.arg_latitude

    def state(self, t):
        """(r, v) at t seconds: position (m) and velocity (m/s) in eci, as 3-tuples."""
        u = self._u0 + self.mean_motion * t
        cu, su = math.cos(u), math.sin(u)
        vr = self.radius * self.mean_motion
        r = tuple(self.radius * (cu * p + su * w) for p, w in zip(self._p, self._w))
        v = tuple(vr * (-su * p + cu * w) for p, w in zip(self._p, self._w))
        return r, v


def lvlh_rows(r, v):
    """Rows of R_{eci<-lvlh}: its columns are the LVLH axes in eci for position r, velocity v."""
    rn = math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    z = (-r[0] / rn, -r[1] / rn, -r[2] / rn)
    h = (r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0])
    hn = math.sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2)
    y = (-h[0] / hn, -h[1] / hn, -h[2] / hn)
    x = (y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0])
    return tuple((x[i], y[i], z[i]) for i in range(3))


def lvlh_to_eci(r, v):
    """R_{eci<-lvlh} (3, 3) for position r and velocity v (eci)."""
    return np.array(lvlh_rows(r, v))
