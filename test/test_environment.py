"""Disturbance models (PHYSICS.md §3): hand values, closed forms and the momentum budget."""
import math
from datetime import datetime, timezone

import numpy as np
import pytest
from scipy.integrate import quad, simpson

from refuel_ros.simulation import Simulator
from refuel_ros.environment.atmosphere import TABLE, density
from refuel_ros.environment.drag import drag_force_torque
from refuel_ros.environment.facets import Facet, body_facets
from refuel_ros.environment.gravity_gradient import gravity_gradient_torque
from refuel_ros.environment.orbit import MU_EARTH, R_EARTH, mean_motion
from refuel_ros.environment.plume import momentum_flux, plume_force_torque
from refuel_ros.environment.srp import srp_force_torque
from refuel_ros.environment.sun import in_shadow, julian_date, sun_position
from refuel_ros.scenario import Thruster, load_scenario, scenario_from_dict

from helpers import mission

DIAG = ((100.0, 0.0, 0.0), (0.0, 300.0, 0.0), (0.0, 0.0, 250.0))


def _cube_facets(edge=1.0, specular=0.0, diffuse=0.0):
    from refuel_ros.scenario import Body, Shape
    return body_facets([Body('c', 1.0, Shape('box', size=(edge,) * 3), (0.0, 0.0, 0.0),
                             specular, diffuse)])


# ----------------------------------------------------------------------------- gravity gradient

def test_gravity_gradient_zero_with_principal_axes_along_lvlh():
    """Check 14: r along a principal axis gives τ_gg = 0 (1e-15 N·m)."""
    for axis in np.eye(3):
        tau = gravity_gradient_torque(MU_EARTH, tuple(-(R_EARTH + 400e3) * axis), DIAG)
        assert max(abs(c) for c in tau) <= 1e-15


def test_gravity_gradient_hand_value_and_magnitude_bound():
    r = R_EARTH + 400e3
    n2 = MU_EARTH / r ** 3
    c = (math.cos(0.3), math.sin(0.3), 0.0)  # 0.3 rad from x in the x-y plane
    tau = gravity_gradient_torque(MU_EARTH, tuple(r * k for k in c), DIAG)
    expected = 3 * n2 * (300.0 - 100.0) * math.cos(0.3) * math.sin(0.3)  # 3n² (Iy − Ix) cx cy
    assert tau[2] == pytest.approx(expected, rel=1e-13) and tau[0] == tau[1] == 0.0
    rng = np.random.default_rng(1)
    for _ in range(200):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        assert np.linalg.norm(gravity_gradient_torque(MU_EARTH, tuple(r * u), DIAG)) \
            <= 1.5 * n2 * (300.0 - 100.0) * (1 + 1e-12)


def _libration_scenario(pitch_deg):
    """A long-in-z box: with x along track and z to nadir, I_x > I_z and pitch is stable."""
    return scenario_from_dict({
        'version': 1, 'name': 'libration',
        'bodies': [{'name': 'boom', 'mass': 500.0,
                    'shape': {'type': 'box', 'size': [1.0, 2.0, 6.0]}, 'position': [0, 0, 0]}],
        'tanks': [{'name': 'a', 'body': 'boom', 'position': [-0.5, 0, 0], 'capacity': 10.0,
                   'fuel': 5.0},
                  {'name': 'b', 'body': 'boom', 'position': [0.5, 0, 0], 'capacity': 10.0,
                   'fuel': 5.0}],
        'transfer': {'from': 'a', 'to': 'b', 'rate': 0.0, 'max_rate': 1.0},
        'orbit': {'altitude': 400e3, 'inclination_deg': 51.6},
        'attitude': {'frame': 'lvlh', 'euler_321_deg': [0.0, pitch_deg, 0.0],
                     'angular_velocity': [0.0, 0.0, 0.0], 'rate_frame': 'lvlh'},
        'environment': {'gravity_gradient': True},
    })


def test_small_pitch_libration_frequency_matches_analytic():
    """Check 15: θ̈ + 3n² (I_x − I_z)/I_y θ = 0, frequency to 1e-4."""
    sim = Simulator(_libration_scenario(0.5))
    i = np.array(sim.sample().inertia)
    n = mean_motion(R_EARTH + 400e3)
    omega_p = math.sqrt(3 * n * n * (i[0, 0] - i[2, 2]) / i[1, 1])
    period = 2 * math.pi / omega_p
    tr = sim.advance(2.2 * period, 5.0, rtol=1e-11, atol=1e-13)
    pitch = tr.euler_321[:, 1]
    crossings = []  # interpolated upward zero crossings
    for k in range(len(pitch) - 1):
        if pitch[k] < 0.0 <= pitch[k + 1]:
            crossings.append(tr.t[k] - pitch[k] * (tr.t[k + 1] - tr.t[k])
                             / (pitch[k + 1] - pitch[k]))
    assert len(crossings) == 2
    assert crossings[1] - crossings[0] == pytest.approx(period, rel=1e-4)
    assert np.abs(pitch).max() == pytest.approx(math.radians(0.5), rel=1e-3)


# ----------------------------------------------------------------------------- drag

def test_density_table_and_continuity_at_band_edges():
    assert len(TABLE) == 28
    assert density(400e3) == pytest.approx(3.725e-12, rel=1e-12)
    assert density(350e3) == pytest.approx(9.518e-12, rel=1e-12)  # GMAT's corrected value
    assert density(402e3) == pytest.approx(3.60e-12, rel=5e-3)    # PHYSICS.md worked value
    for h0, _, _ in TABLE[1:]:
        below, above = density(h0 * 1e3 - 1e-6), density(h0 * 1e3)
        assert abs(below / above - 1.0) < 2e-3, h0


def test_drag_on_a_cube_matches_hand_computation():
    """1 m cube, flow along +x at 7660 m/s, 400 km, C_D 2.2, COM 0.3 m off along y."""
    rho = density(400e3)
    force, torque = drag_force_torque(rho, (7660.0, 0.0, 0.0), _cube_facets(), (0.0, 0.3, 0.0),
                                      2.2)
    fx = -0.5 * rho * 2.2 * 1.0 * 7660.0 ** 2
    assert force == pytest.approx((fx, 0.0, 0.0), rel=1e-14)
    assert torque == pytest.approx((0.0, 0.0, 0.3 * fx), rel=1e-14)
    assert fx == pytest.approx(-2.404e-4, rel=1e-3)


def test_drag_lever_arm_follows_the_com_linearly():
    """τ(c) = τ(0) − c × F for a fixed attitude, so the torque drifts linearly with the COM."""
    facets = body_facets(load_scenario('oe_astro_nextsat').bodies)
    wind = (5000.0, 3000.0, -1200.0)
    force, tau0 = drag_force_torque(3e-12, wind, facets, (0.0, 0.0, 0.0), 2.2)
    for shift in (-0.05, 0.02, 0.1):
        com = (shift, 0.0, 0.0)
        _, tau = drag_force_torque(3e-12, wind, facets, com, 2.2)
        np.testing.assert_allclose(tau, np.array(tau0) - np.cross(com, force), rtol=1e-12,
                                   atol=1e-22)


def test_docking_faces_in_contact_are_not_exposed():
    facets = body_facets(load_scenario('oe_astro_nextsat').bodies)
    at_interface = [f for f in facets if f.centroid == (0.0, 0.0, 0.0)]
    assert [(f.body, f.area) for f in at_interface] == [('astro', pytest.approx(1.8 ** 2 - 1.0))]
    frontal = sum(f.area for f in facets if f.normal == (1.0, 0.0, 0.0))
    assert frontal == pytest.approx(1.8 ** 2)


# ----------------------------------------------------------------------------- SRP and Sun

@pytest.mark.parametrize('when, vector_au, distance', [
    (datetime(2000, 1, 1, 12, tzinfo=timezone.utc), (0.17711, -0.88741, -0.38474), 0.98331),
    (datetime(2007, 4, 1, tzinfo=timezone.utc), (0.98110, 0.17316, 0.07507), 0.99909),
])
def test_sun_vector_matches_physics_test_vectors(when, vector_au, distance):
    """PHYSICS.md §3.5's "unit vector" column has norm r: it is r_sun in AU."""
    direction, dist = sun_position(julian_date(when))
    assert dist == pytest.approx(distance, abs=1e-5)
    np.testing.assert_allclose(np.array(direction) * dist, vector_au, atol=6e-5)
    assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-15)


def test_eclipse_fraction_of_a_circular_orbit():
    """Sun in the orbit plane (β = 0): shadowed fraction = asin(R_E / r) / π."""
    r = R_EARTH + 400e3
    sun = (1.0, 0.0, 0.0)
    angles = np.linspace(0.0, 2 * np.pi, 200001)[:-1]
    shadow = [in_shadow((r * math.cos(a), r * math.sin(a), 0.0), sun) for a in angles]
    assert np.mean(shadow) == pytest.approx(math.asin(R_EARTH / r) / math.pi, abs=2e-5)
    beta = math.radians(75.0)  # r sin β > R_E: the orbit never enters the shadow
    tilted = (math.cos(beta), 0.0, math.sin(beta))
    assert not any(in_shadow((r * math.cos(a), r * math.sin(a), 0.0), tilted)
                   for a in angles[::100])


def test_flat_plate_srp_absorbing_and_specular_limits():
    p, theta = 4.56e-6, math.radians(30.0)
    sun = (math.cos(theta), math.sin(theta), 0.0)  # plate normal +x
    plate = [Facet(2.0, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), 'p', 0.0, 0.0)]
    force, torque = srp_force_torque(p, sun, plate, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(force, -p * 2.0 * math.cos(theta) * np.array(sun), rtol=1e-14)
    np.testing.assert_allclose(torque, np.cross((0, 0, 1.0), force), rtol=1e-14)
    mirror = [Facet(2.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 'p', 1.0, 0.0)]
    force, _ = srp_force_torque(p, sun, mirror, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(force, (-2 * p * 2.0 * math.cos(theta) ** 2, 0, 0), atol=1e-20)
    assert srp_force_torque(p, (-1.0, 0.0, 0.0), plate, (0, 0, 0)) == ((0, 0, 0), (0, 0, 0))


def test_no_srp_in_shadow():
    sim = Simulator(mission('oe_astro_nextsat', srp=True))
    tr = sim.advance(5700.0, 10.0)
    lit, dark = tr.in_shadow == 0.0, tr.in_shadow == 1.0
    assert dark.any() and lit.any()
    assert np.abs(tr.forces['srp'][dark]).max() == 0.0
    assert np.abs(tr.forces['srp'][lit]).min(axis=1).max() >= 0.0
    assert np.linalg.norm(tr.forces['srp'][lit], axis=1).min() > 1e-6


# ----------------------------------------------------------------------------- plume

def test_plume_momentum_flux_over_a_hemisphere_is_the_thrust():
    for n in (2.0, 5.0, 10.0):
        total, _ = quad(lambda phi: momentum_flux(3.0, n, 2.0, math.cos(phi))
                        * 2 * math.pi * 4.0 * math.sin(phi), 0.0, math.pi / 2)
        assert total == pytest.approx(3.0, rel=1e-10)


def test_plume_reaction_and_a_far_plate_feels_nothing():
    jet = Thruster('t', 'a', (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), 10.0, 5.0, 0.0, ((0.0, 10.0),))
    near = [Facet(1.0, (-1.0, 0.0, 0.0), (2.0, 0.0, 1.0), 'b', 0.0, 0.0)]
    far = [Facet(1.0, (-1.0, 0.0, 0.0), (2000.0, 0.0, 1.0), 'b', 0.0, 0.0)]
    force, torque = plume_force_torque(5.0, [jet], [], (0.0, 0.0, 0.0))
    assert force == (-10.0, 0.0, 0.0) and torque == pytest.approx((0.0, -10.0, 0.0))
    near_force, _ = plume_force_torque(5.0, [jet], near, (0.0, 0.0, 0.0))
    far_force, _ = plume_force_torque(5.0, [jet], far, (0.0, 0.0, 0.0))
    assert near_force[0] - force[0] == pytest.approx(10.0 * 6 / (2 * math.pi * 4.0), rel=1e-12)
    assert abs(far_force[0] - force[0]) < 1e-5
    assert plume_force_torque(20.0, [jet], near, (0, 0, 0)) == ((0, 0, 0), (0, 0, 0))


# ----------------------------------------------------------------------------- the whole budget

def test_inertial_momentum_changes_by_the_integral_of_external_torque():
    """dH/dt = R_NB τ_ext with every source on (mass flow, GG, drag, SRP, plume, control):
    ΔH = ∫ R τ_ext dt to 1e-8 relative."""
    jet = {'name': 'rcs', 'body': 'nextsat', 'position': [0.5, 0.5, 0.0],
           'direction': [-1.0, 0.3, 0.0], 'thrust': 0.02, 'schedule': [[0.0, 1e6]]}
    sc = mission('oe_astro_nextsat', thrusters=[jet], gravity_gradient=True, drag={'cd': 2.2},
                 srp=True, plume=True)
    scout = Simulator(sc).advance(6000.0, 10.0, rtol=1e-8)  # where are the eclipse edges?
    edge = scout.t[np.flatnonzero(np.diff(scout.in_shadow))[0] + 1]
    sim = Simulator(sc)
    sim.advance(edge + 30.0, edge + 30.0)  # start just after an edge: 600 s without one
    sim.set_control_torque((1e-3, -2e-3, 5e-4))
    tr = sim.advance(600.0, 0.25, rtol=1e-13, atol=1e-15)  # reached 7e-10 relative
    assert tr.in_shadow.min() == tr.in_shadow.max()
    external = tr.torques['total'] - tr.torques['mass_flow']
    from refuel_ros.dynamics.rotation import quat_to_matrix
    tau_eci = np.array([quat_to_matrix(q) @ t for q, t in zip(tr.quaternion, external)])
    integral = simpson(tau_eci, x=tr.t, axis=0)
    delta = tr.angular_momentum[-1] - tr.angular_momentum[0]
    assert np.linalg.norm(delta - integral) <= 1e-8 * np.linalg.norm(integral)
    assert np.linalg.norm(tr.torques['drag'], axis=1).min() > 0.0
    assert np.linalg.norm(tr.torques['plume'], axis=1).min() > 0.0


@pytest.mark.parametrize('name', ['oe_astro_nextsat', 'trmm_100', 'trmm_85', 'trmm_70',
                                  'trmm_55', 'centaur_0p5', 'centaur_1', 'centaur_2p5',
                                  'centaur_10'])
def test_mission_runs_a_full_orbit_with_every_source(name, recwarn):
    sc = load_scenario(name)
    assert set(sc.environment.enabled()) >= {'gravity_gradient', 'drag', 'srp'}
    sim = Simulator(sc)
    period = 2 * math.pi / mean_motion(sc.orbit.semi_major_axis)
    tr = sim.advance(period, 60.0, rtol=1e-9)
    assert all(np.isfinite(v).all() for v in tr.torques.values())
    assert np.isfinite(tr.quaternion).all() and np.isfinite(tr.position).all()
    assert len(recwarn) == 0
    altitude = np.linalg.norm(tr.position, axis=1) - R_EARTH
    assert np.ptp(altitude) < 5e3  # still the near-circular orbit it started in


# ----------------------------------------------------------------------------- orbit

def test_elements_give_the_right_energy_momentum_and_plane():
    from refuel_ros.environment.orbit import elements_to_state
    a, e, inc = 7.0e6, 0.1, math.radians(51.6)
    r, v = elements_to_state(a, e, inc, 0.3, 0.7, 1.1)
    r, v = np.array(r), np.array(v)
    energy = 0.5 * v @ v - MU_EARTH / np.linalg.norm(r)
    h = np.cross(r, v)
    assert energy == pytest.approx(-MU_EARTH / (2 * a), rel=1e-13)
    assert np.linalg.norm(h) == pytest.approx(math.sqrt(MU_EARTH * a * (1 - e * e)), rel=1e-13)
    assert math.acos(h[2] / np.linalg.norm(h)) == pytest.approx(inc, rel=1e-13)


def test_j2_acceleration_is_the_gradient_of_the_j2_potential():
    from refuel_ros.environment.orbit import J2_EARTH, gravity

    def potential(p):
        rn = np.linalg.norm(p)
        return MU_EARTH / rn * (1 - J2_EARTH / 2 * (R_EARTH / rn) ** 2 * (3 * p[2] ** 2 / rn ** 2
                                                                          - 1))
    p = np.array([4.0e6, -3.5e6, 4.2e6])
    grad = [(potential(p + d) - potential(p - d)) / 2.0 for d in np.eye(3)]
    np.testing.assert_allclose(gravity(tuple(p), j2=True), grad, rtol=1e-7)
