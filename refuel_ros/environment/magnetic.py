"""Earth's magnetic field as a tilted dipole, and the torque on the stack's dipole.

Coefficients: IGRF-13, epoch 2020.0 (Alken et al., Earth Planets Space 73:49, 2021), degree 1
only: g10 = −29404.8 nT, g11 = −1450.9 nT, h11 = 4652.5 nT, reference radius 6371.2 km. The
dipole axis is fixed in the Earth (ECEF) and turned into ``eci`` by the Greenwich mean sidereal
time (Meeus, Astronomical Algorithms, Eq. 12.4); precession, nutation and secular variation
are left out (degrees of error over decades, far below the dipole model's own ~10 % error).

    B(r) = B0 (R/|r|)³ [3 (m̂·r̂) r̂ − m̂],   B0 = √(g10² + g11² + h11²),  m̂ = (g11, h11, g10)/B0
    τ = m × B                               (m: the stack's dipole, A·m²; B in tesla)
"""
import math

from ..dynamics.generic import cos, radians, sin, sqrt

G10, G11, H11 = -29404.8e-9, -1450.9e-9, 4652.5e-9  # T (IGRF-13, 2020.0)
R_REFERENCE = 6371.2e3  # m
B0 = math.sqrt(G10 ** 2 + G11 ** 2 + H11 ** 2)  # T, field at the reference radius's equator


def gmst(jd):
    """Greenwich mean sidereal angle (rad) at Julian date jd (UT1 ≈ UTC)."""
    d = jd - 2451545.0
    t = d / 36525.0
    deg = 280.46061837 + 360.98564736629 * d + 0.000387933 * t * t - t ** 3 / 38710000.0
    return radians(deg % 360.0)


def dipole_axis_eci(jd):
    """m̂ (unit, eci) of the Earth's dipole at Julian date jd."""
    x, y, z = G11 / B0, H11 / B0, G10 / B0
    theta = gmst(jd)
    c, s = cos(theta), sin(theta)
    return (c * x - s * y, s * x + c * y, z)


def dipole_field(r, axis):
    """B (T, eci) at position r (m, eci) for the dipole axis m̂ (unit, eci)."""
    d = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    u = (r[0] / d, r[1] / d, r[2] / d)
    scale = B0 * (R_REFERENCE / d) ** 3
    along = 3.0 * (axis[0] * u[0] + axis[1] * u[1] + axis[2] * u[2])
    return tuple(scale * (along * ui - ai) for ui, ai in zip(u, axis))


def magnetic_torque(dipole, field_body):
    """τ = m × B (N·m) for the dipole m (A·m²) and the field B (T), both in stack axes."""
    m, b = dipole, field_body
    return (m[1] * b[2] - m[2] * b[1], m[2] * b[0] - m[0] * b[2], m[0] * b[1] - m[1] * b[0])
