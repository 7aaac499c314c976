"""Magnetic torque from a tilted dipole, the conical shadow and shadow events (issue 10)."""
import math

import numpy as np
import pytest

from refuel_ros.simulation import Simulator
from refuel_ros.environment.magnetic import (
    G10, G11, H11, R_REFERENCE, dipole_axis_eci, dipole_field, gmst, magnetic_torque)
from refuel_ros.environment.sun import R_EARTH, R_SUN, sunlit_fraction

from helpers import mission


def _potential_field(r_ecef):
    """B = −∇V of the degree-1 IGRF potential V = a (a/r)² [g10 cos θ + (g11 cos φ + h11 sin φ)
    sin θ] (θ colatitude, φ longitude), by central differences: a different route from the
    dipole formula."""
    def v(p):
        x, y, z = p
        r = math.sqrt(x * x + y * y + z * z)
        cos_t, sin_t = z / r, math.sqrt(x * x + y * y) / r
        phi = math.atan2(y, x)
        return R_REFERENCE * (R_REFERENCE / r) ** 2 * (
            G10 * cos_t + (G11 * math.cos(phi) + H11 * math.sin(phi)) * sin_t)
    h = 1.0
    grad = []
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        grad.append((v(r_ecef + e) - v(r_ecef - e)) / (2 * h))
    return -np.array(grad)


@pytest.mark.parametrize('point', [(7000e3, 0.0, 0.0), (0.0, 0.0, 6800e3),
                                   (3000e3, -4000e3, 5000e3), (-6778e3, 100e3, -300e3)])
def test_dipole_field_matches_the_potential_gradient(point):
    """At GMST = 0 (eci = ECEF) the dipole formula equals −∇V to 1e-7 relative."""
    jd0 = 2451545.0 - 280.46061837 / 360.98564736629  # GMST = 0 there
    assert gmst(jd0) == pytest.approx(0.0, abs=1e-9) or gmst(jd0) == pytest.approx(
        2 * math.pi, abs=1e-9)
    field = np.array(dipole_field(point, dipole_axis_eci(jd0)))
    expected = _potential_field(np.array(point))
    assert np.linalg.norm(field - expected) <= 1e-7 * np.linalg.norm(expected)


def test_field_hand_values_at_the_poles_and_equator():
    """|B| = B0 at the reference radius on the magnetic equator and 2 B0 at the poles, with
    B0 = √(g10² + g11² + h11²) = 29 805 nT (IGRF-13 2020.0): 30 µT at the equator."""
    b0 = math.sqrt(G10 ** 2 + G11 ** 2 + H11 ** 2)
    assert b0 == pytest.approx(29805.0e-9, rel=1e-4)
    axis = np.array(dipole_axis_eci(2451545.0))
    pole = R_REFERENCE * axis
    assert np.linalg.norm(dipole_field(pole, axis)) == pytest.approx(2 * b0, rel=1e-12)
    equator = R_REFERENCE * np.cross(axis, [1.0, 0.0, 0.0]) / np.linalg.norm(
        np.cross(axis, [1.0, 0.0, 0.0]))
    b = np.array(dipole_field(equator, axis))
    assert np.linalg.norm(b) == pytest.approx(b0, rel=1e-12)
    assert np.dot(b, axis) / np.linalg.norm(b) == pytest.approx(-1.0, abs=1e-12)  # northward
    assert axis[2] < -0.97  # the dipole points to the geographic south (11° tilt)


def test_gmst_hand_value_at_j2000_midnight():
    """GMST at 2000-01-01 0h UT (JD 2451544.5) is 6h 39m 52.27s = 99.9678°."""
    assert math.degrees(gmst(2451544.5)) == pytest.approx(99.96779469, abs=1e-6)


def test_magnetic_torque_is_m_cross_b():
    assert magnetic_torque((1.0, 0.0, 0.0), (0.0, 2e-5, 0.0)) == (0.0, 0.0, 2e-5)
    assert magnetic_torque((0.0, 3.0, 0.0), (0.0, 0.0, -1e-5)) == pytest.approx((-3e-5, 0.0, 0.0))


def test_magnetic_torque_on_a_mission_is_logged_and_sized():
    """A 10 A·m² dipole at 400 km: |τ| ≤ |m| |B| with |B| ≤ 2 B0 (a/r)³, and non-zero."""
    sim = Simulator(mission('centaur_10', magnetic={'dipole': [0.0, 10.0, 0.0]}))
    tr = sim.advance(600.0, 60.0)
    tau = np.linalg.norm(tr.torques['magnetic'], axis=1)
    bound = 10.0 * 2 * 29805e-9 * (R_REFERENCE / np.linalg.norm(tr.position, axis=1)) ** 3
    assert np.all(tau <= bound * (1 + 1e-12)) and tau.min() > 0.0
    assert 'magnetic' in tr.torques


def _sun_at(distance, along):
    """A Sun position (m) far along -x ... and an observer r at `along` metres on +x."""
    return np.array([-distance, 0.0, 0.0]), np.array([along, 0.0, 0.0])


def _grid_fraction(r, sun, n=1500):
    """Visible fraction of the solar disc by counting points of a grid over it (independent of
    the two-disc area formula)."""
    to_sun = sun - r
    d_sun = np.linalg.norm(to_sun)
    u = to_sun / d_sun
    a = math.asin(R_SUN / d_sun)
    b = math.asin(R_EARTH / np.linalg.norm(r))
    c = math.acos(np.dot(-r, to_sun) / (np.linalg.norm(r) * d_sun))
    del u
    x, y = np.meshgrid(np.linspace(-a, a, n), np.linspace(-a, a, n))
    disc = x ** 2 + y ** 2 <= a * a
    earth = (x - c) ** 2 + y ** 2 <= b * b
    return np.count_nonzero(disc & ~earth) / np.count_nonzero(disc)


def test_conical_shadow_penumbra_fraction_matches_a_grid_count():
    """Sunlit fraction through the penumbra at 400 km: 1 outside, 0 in umbra, and the
    two-disc overlap equal to a grid count of the disc (1e-3 absolute)."""
    au = 149_597_870_700.0
    sun = np.array([au, 0.0, 0.0])
    radius = R_EARTH + 400e3
    values = []
    for angle_deg in np.linspace(108.0, 112.0, 9):  # behind the Earth, across the boundary
        a = math.radians(angle_deg)
        r = radius * np.array([math.cos(a), math.sin(a), 0.0])
        got = sunlit_fraction(tuple(r), tuple(sun))
        values.append(got)
        assert got == pytest.approx(_grid_fraction(r, sun), abs=1e-3)
    assert sunlit_fraction((-radius, 0.0, 0.0), tuple(sun)) == 0.0
    assert sunlit_fraction((radius, 0.0, 0.0), tuple(sun)) == 1.0
    assert np.all(np.diff(values) <= 1e-15)  # deeper into the shadow: less Sun
    assert 0.0 < min(v for v in values if v > 0) < 1.0  # penumbra is sampled


@pytest.mark.parametrize('shadow, kinds', [('cylindrical', {'shadow entry', 'shadow exit'}),
                                           ('conical', {'penumbra entry', 'umbra entry',
                                                        'umbra exit', 'penumbra exit'})])
def test_shadow_boundaries_are_events_of_the_adaptive_run(shadow, kinds):
    """Over two orbits every boundary is crossed, as an event: the sampled shadow fraction
    changes between the samples that bracket each event time, and nowhere else."""
    sim = Simulator(mission('oe_astro_nextsat', srp={'shadow': shadow}))
    tr = sim.advance(2 * 5650.0, 5.0)
    names = [what for _, what in sim.shadow_events]
    assert set(names) == kinds
    assert len(names) == 2 * len(kinds)
    lit = tr.in_shadow
    changed = set(np.flatnonzero(np.diff(lit) != 0.0))
    bracketing = set()
    for t, what in sim.shadow_events:
        k = int(np.searchsorted(tr.t, t)) - 1
        bracketing.add(k)
        if shadow == 'cylindrical':
            assert lit[k] == (0.0 if 'entry' in what else 1.0)
            assert lit[k + 1] == (1.0 if 'entry' in what else 0.0)
    if shadow == 'cylindrical':
        assert changed == bracketing
    else:
        umbra = [t for t, what in sim.shadow_events if what.startswith('umbra')]
        inside = (tr.t > umbra[0]) & (tr.t < umbra[1])
        assert np.all(lit[inside] == 1.0)


@pytest.mark.parametrize('environment, problem', [
    ({'magnetic': {'dipole': [0, 1e9, 0]}}, 'dipole'), ({'magnetic': {'dipole': 3}}, 'dipole'),
    ({'magnetic': {'dipole': [0, 1, 0], 'epoch': 1}}, 'unknown key'),
    ({'srp': {'shadow': 'square'}}, 'conical'), ({'srp': 'yes'}, 'srp'),
])
def test_bad_environment_keys_are_rejected(environment, problem):
    from refuel_ros.scenario import ScenarioError
    with pytest.raises(ScenarioError, match=problem):
        mission('oe_astro_nextsat', **environment)
