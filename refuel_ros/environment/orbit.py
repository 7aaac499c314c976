"""Orbit of the stack COM: initial state from elements, two-body (+ optional J2) gravity, LVLH.

Frames: ``eci`` (Earth-centred inertial, J2000-like axes) and ``lvlh`` of the stack's orbit:
x completes the triad (along the velocity for a circular orbit), z toward nadir (−r̂), y the
negative orbit normal (−ĥ), so y = z × x (the ISS/Fehse convention). Vectors are float tuples
(m, m/s): these functions run inside the integrator, where numpy's call overhead dominates.
The COM moves only under external forces (PHYSICS.md §1.2): internal transfer never enters.
"""
import math

import numpy as np

from ..dynamics.generic import sqrt

MU_EARTH = 3.986004418e14  # m³/s² (PHYSICS.md §4)
R_EARTH = 6378.137e3  # m, equatorial radius
J2_EARTH = 1.08262668e-3  # EGM-96 / WGS-84 value
OMEGA_EARTH = 7.292115e-5  # rad/s (PHYSICS.md §4)


def elements_to_state(a, e, inclination, raan, arg_perigee, true_anomaly, mu=MU_EARTH):
    """(r, v) in eci (m, m/s) from classical elements (m and rad)."""
    p = a * (1.0 - e * e)
    radius = p / (1.0 + e * math.cos(true_anomaly))
    r_pf = (radius * math.cos(true_anomaly), radius * math.sin(true_anomaly), 0.0)
    k = math.sqrt(mu / p)
    v_pf = (-k * math.sin(true_anomaly), k * (e + math.cos(true_anomaly)), 0.0)
    co, so = math.cos(raan), math.sin(raan)
    cw, sw = math.cos(arg_perigee), math.sin(arg_perigee)
    ci, si = math.cos(inclination), math.sin(inclination)
    rot = ((co * cw - so * sw * ci, -co * sw - so * cw * ci, so * si),
           (so * cw + co * sw * ci, -so * sw + co * cw * ci, -co * si),
           (sw * si, cw * si, ci))
    return (tuple(row[0] * r_pf[0] + row[1] * r_pf[1] for row in rot),
            tuple(row[0] * v_pf[0] + row[1] * v_pf[1] for row in rot))


def gravity(r, mu=MU_EARTH, j2=False):
    """Gravitational acceleration (m/s², eci) at r: point mass, plus the J2 term if asked."""
    x, y, z = r
    r2 = x * x + y * y + z * z
    rn = sqrt(r2)
    k = -mu / (r2 * rn)
    a = (k * x, k * y, k * z)
    if not j2:
        return a
    f = 1.5 * J2_EARTH * mu * R_EARTH ** 2 / (r2 * r2 * rn)
    zz = 5.0 * z * z / r2
    return (a[0] + f * x * (zz - 1.0), a[1] + f * y * (zz - 1.0), a[2] + f * z * (zz - 3.0))


def lvlh_rows(r, v):
    """Rows of R_{eci<-lvlh}: its columns are the LVLH axes in eci for position r, velocity v."""
    rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    z = (-r[0] / rn, -r[1] / rn, -r[2] / rn)
    h = (r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0])
    hn = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
    y = (-h[0] / hn, -h[1] / hn, -h[2] / hn)
    x = (y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0])
    return tuple((x[i], y[i], z[i]) for i in range(3))


def lvlh_to_eci(r, v):
    """R_{eci<-lvlh} (3, 3) for position r and velocity v (eci)."""
    return np.array(lvlh_rows(r, v))


def mean_motion(a, mu=MU_EARTH):
    """Mean motion n (rad/s) of an orbit of semi-major axis a (m)."""
    return math.sqrt(mu / a ** 3)
