"""Sun direction and Earth shadow (PHYSICS.md §3.5).

Low-precision Sun: Vallado Algorithm 29, 1950–2050 to about 0.01 deg, in the mean-equator
inertial frame, which refuel_ros takes as ``eci``. Shadow: cylindrical (the thesis-level
default) or conical with penumbra (Montenbruck & Gill, Satellite Orbits, §3.4.2).
"""
import math
from datetime import datetime, timezone

from ..dynamics.generic import acos, asin, clip, cos, is_scalar, minimum, radians, sin, sqrt, where

AU = 149_597_870_700.0  # m
R_EARTH = 6378.137e3  # m
R_SUN = 6.957e8  # m (IAU 2015 nominal solar radius)
SOLAR_PRESSURE_1AU = 4.56e-6  # N/m² (PHYSICS.md §3.3, Vallado-based value)


def julian_date(when):
    """Julian date of a timezone-aware datetime (UTC; UT1 − UTC < 1 s is ignored)."""
    j2000 = datetime(2000, 1, 1, 12, tzinfo=timezone.utc)
    return 2451545.0 + (when - j2000).total_seconds() / 86400.0


def sun_position(jd):
    """(unit vector from Earth to Sun in eci, distance in AU) at Julian date jd."""
    t = (jd - 2451545.0) / 36525.0
    mean_longitude = 280.4606184 + 36000.77005361 * t
    anomaly = radians(357.5277233 + 35999.05034 * t)
    ecliptic = radians(mean_longitude + 1.914666471 * sin(anomaly)
                       + 0.019994643 * sin(2.0 * anomaly))
    obliquity = radians(23.439291 - 0.0130042 * t)
    distance = 1.000140612 - 0.016708617 * cos(anomaly) - 0.000139589 * cos(2.0 * anomaly)
    direction = (cos(ecliptic), cos(obliquity) * sin(ecliptic), sin(obliquity) * sin(ecliptic))
    return direction, distance


def in_shadow(r, sun_unit):
    """True if position r (m, eci) is inside Earth's cylindrical shadow (for arrays of runs:
    an array of bools)."""
    along = r[0] * sun_unit[0] + r[1] * sun_unit[1] + r[2] * sun_unit[2]
    if is_scalar(along) and along >= 0.0:
        return False
    perp2 = _square_off(r, along, sun_unit)
    return (along < 0.0) & (perp2 < R_EARTH ** 2)


def _square_off(r, along, sun_unit):
    """|r − along·ŝ|²: x·x, not x ** 2 (pow() on a float, x·x on an array: generic.py)."""
    d = tuple(c - along * s for c, s in zip(r, sun_unit))
    return d[0] * d[0] + d[1] * d[1] + d[2] * d[2]


def cylinder_boundary(r, sun_unit):
    """Signed distance (m) outside the shadow cylinder: < 0 inside. Continuous, for events."""
    along = r[0] * sun_unit[0] + r[1] * sun_unit[1] + r[2] * sun_unit[2]
    one = is_scalar(along)
    if not one or along >= 0.0:
        outside = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) - R_EARTH
        if one:
            return outside
    perp2 = _square_off(r, along, sun_unit)
    inside = sqrt(perp2) - R_EARTH
    return inside if one else where(along >= 0.0, outside, inside)


def cone_angles(r, sun):
    """(a, b, c) rad: apparent radii of the Sun and the Earth seen from r (m, eci) and their
    angular separation; sun is the Sun's position (m, eci)."""
    to_sun = tuple(s - p for s, p in zip(sun, r))
    d_sun = sqrt(sum(c * c for c in to_sun))
    d = sqrt(sum(c * c for c in r))
    a = asin(minimum(1.0, R_SUN / d_sun))
    b = asin(minimum(1.0, R_EARTH / d))
    cos_c = -sum(p * s for p, s in zip(r, to_sun)) / (d * d_sun)
    return a, b, acos(clip(cos_c, -1.0, 1.0))


def sunlit_fraction(r, sun):
    """Fraction ν of the solar disc visible from r (m, eci): 1 in sunlight, 0 in umbra, the
    uncovered area of two overlapping discs in penumbra (Montenbruck & Gill Eq. 3.87)."""
    a, b, c = cone_angles(r, sun)
    one = is_scalar(c)
    if one and c >= a + b:
        return 1.0
    if one and c <= b - a:
        return 0.0
    annular = 1.0 - b * b / (a * a)  # the Earth inside the Sun's disc
    if one and c <= a - b:
        return annular
    x = (c * c + a * a - b * b) / (2.0 * c)
    y = sqrt(clip(a * a - x * x, 0.0, math.inf))
    area = a * a * acos(clip(x / a, -1.0, 1.0)) + b * b * acos(clip((c - x) / b, -1.0, 1.0)) \
        - c * y
    partial = clip(1.0 - area / (math.pi * a * a), 0.0, 1.0)
    if one:
        return partial
    return where(c >= a + b, 1.0, where(c <= b - a, 0.0, where(c <= a - b, annular, partial)))
