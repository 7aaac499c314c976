"""IMU and star tracker (issue 11): noise statistics against their specification, the specific
force against hand values, Sun outages, seeding, and the messages on the node and in logs.

Oracles: the white-noise σ = N √rate_hz and the Allan deviation N / √τ of angle random walk
(IEEE Std 952), the increments' variance K² Δ of rate random walk, the stationary variance of
a Gauss-Markov bias, the centripetal acceleration of a point on a spinning body, and the
error rotation of a measured attitude projected on the tracker's axes.
"""
import math

import numpy as np
import pytest
import yaml

from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.rotation import quat_multiply
from refuel_ros.errors import ScenarioError
from refuel_ros.messages import stamp_ns
from refuel_ros.scenario import load_scenario, parse_scenario
from refuel_ros.sensors.imu import BIAS_CORRELATION_S
from refuel_ros.sensors.star_tracker import boresight_axes
from refuel_ros.sensors.suite import SensorSuite

from helpers import two_tank

ARCSEC = math.pi / 180.0 / 3600.0


def with_sensors(scenario, **sensors):
    data = yaml.safe_load(scenario.text)
    data['sensors'] = sensors
    return parse_scenario(yaml.safe_dump(data), '<sensors test>')


def still(**sensors):
    """A torque-free stack at rest, nothing flowing."""
    return with_sensors(two_tank(rate=0.0, omega=(0.0, 0.0, 0.0)), **sensors)


def readings(scenario, steps, dt=0.01):
    sim = Simulator(scenario)
    suite = SensorSuite(scenario.sensors)
    out = []
    for _ in range(steps):
        sample = sim.sample()
        out.append(suite.read(sim.t, stamp_ns(sim.t),
                              lambda: sim.sensor_truth(suite.imu_position, sample)))
        sim.step(dt)
    return out, sim


def gyro_series(scenario, steps):
    got, _ = readings(scenario, steps)
    return np.array([r.gyro for r in got if r.gyro is not None])


def allan_deviation(rate, dt, m):
    """Overlapping Allan deviation at τ = m dt of a rate series (N, 3), per axis."""
    angle = np.concatenate([np.zeros((1, rate.shape[1])), np.cumsum(rate, axis=0) * dt])
    tau = m * dt
    d = angle[2 * m:] - 2.0 * angle[m:-m] + angle[:-2 * m]
    return np.sqrt(np.mean(d ** 2, axis=0) / (2.0 * tau ** 2))


def test_gyro_white_noise_sigma_and_allan_slope():
    """N = 1e-4 rad/s/√Hz at 100 Hz, still: σ = N √100 within ±5 %, and the Allan deviation
    falls as τ^(−1/2) with value N / √τ at short τ (slope −1/2 ± 0.05, value ±5 %)."""
    n_density = 1e-4
    gyro = gyro_series(still(seed=3, imu={'rate_hz': 100.0, 'gyro_noise_density': n_density}),
                       40000)
    assert len(gyro) == 40000
    sigma = gyro.std(axis=0)
    assert np.all(np.abs(sigma / (n_density * 10.0) - 1.0) < 0.05), sigma
    ms = np.array([1, 2, 4, 8, 16, 32])
    adev = np.array([allan_deviation(gyro, 0.01, m).mean() for m in ms])
    slope = np.polyfit(np.log(ms * 0.01), np.log(adev), 1)[0]
    assert abs(slope + 0.5) < 0.05, slope
    assert adev[3] == pytest.approx(n_density / math.sqrt(0.08), rel=0.05)


def test_rate_random_walk_increments_have_variance_k2_dt():
    k = 1e-5
    gyro = gyro_series(still(seed=4, imu={'rate_hz': 100.0, 'gyro_random_walk': k}), 40000)
    increments = gyro[10::10] - gyro[:-10:10]  # over 0.1 s
    assert increments.std() == pytest.approx(k * math.sqrt(0.1), rel=0.05)


def test_bias_instability_is_a_gauss_markov_process_of_sigma_b():
    """From zero, after Δ the Gauss-Markov bias has variance B² (1 − e^(−2Δ/T)): 300 seeds
    × 3 axes of one reading at Δ = 3 T, σ within ±10 %."""
    b = 2e-4
    spec = still(seed=0, imu={'rate_hz': 1.0, 'gyro_bias_instability': b}).sensors
    values = []
    for seed in range(300):
        suite = SensorSuite(type(spec)(seed, spec.imu, None))
        suite.imu.read(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        gyro, _ = suite.imu.read(3.0 * BIAS_CORRELATION_S, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        values.extend(gyro)
    expected = b * math.sqrt(1.0 - math.exp(-6.0))
    assert np.std(values) == pytest.approx(expected, rel=0.10)


def test_initial_bias_and_covariances():
    """The mean of 10 000 readings is the initial bias within 4σ/√n of the white noise; the
    message covariances are the white-noise variance plus B² (gyro) and A² rate (accel)."""
    bias = (1e-3, -2e-3, 3e-3)
    imu = {'rate_hz': 50.0, 'initial_bias': list(bias), 'gyro_noise_density': 1e-4,
           'accel_noise_density': 1e-3}
    got, _ = readings(still(seed=1, imu=imu), 20000)
    gyro = np.array([r.gyro for r in got if r.gyro is not None])
    assert len(gyro) == 10000  # 50 Hz on a 100 Hz run: every other step
    sigma = 1e-4 * math.sqrt(50.0)
    assert gyro.mean(axis=0) == pytest.approx(bias, abs=4.0 * sigma / math.sqrt(10000))
    suite = SensorSuite(still(seed=1, imu=dict(imu, gyro_bias_instability=1e-5)).sensors)
    assert suite.imu.covariances() == (pytest.approx(sigma ** 2 + 1e-10),
                                       pytest.approx((1e-3 * math.sqrt(50.0)) ** 2))


def test_specific_force_on_a_spinning_stack_is_centripetal():
    """ω = 0.5 rad/s about the principal z axis, nothing flowing, torque-free: a point ρ from
    the COM feels ω × (ω × ρ) = −ω² (ρx, ρy, 0), and a still IMU at the COM feels nothing."""
    point = (0.7, -0.4, 0.3)
    sc = with_sensors(two_tank(rate=0.0, omega=(0.0, 0.0, 0.5)),
                      imu={'rate_hz': 100.0, 'position': list(point)})
    sim = Simulator(sc)
    for _ in range(3):
        sim.step(0.1)
        rho = np.array(point) - np.array(sim.sample().com)
        force = sim.sensor_truth(point).specific_force
        assert np.allclose(force, (-0.25 * rho[0], -0.25 * rho[1], 0.0), rtol=0, atol=1e-15)
    sim = Simulator(with_sensors(two_tank(rate=0.0, omega=(0.0, 0.0, 0.0)), imu={'rate_hz': 1.0}))
    assert sim.sensor_truth(tuple(sim.sample().com)).specific_force == (0.0, 0.0, 0.0)


def test_specific_force_in_orbit_is_drag_over_mass_plus_tidal():
    """The mission stack with drag only, transferring, IMU 1 m off the COM along stack z:
    f = F_drag / M + ω × (ω × ρ) + ω̇ × ρ − 2 ω × ċ − (g(r + Rρ) − g(r)) (tidal, linearised
    here: μ/r³ (3 r̂ r̂·ρ − ρ)); within 1e-8 of |f|."""
    from helpers import mission
    from refuel_ros.environment.orbit import MU_EARTH
    sc = mission('oe_astro_nextsat', drag={'cd': 2.2})
    sim = Simulator(sc)
    sim.step(1.0)
    s = sim.sample()
    point = tuple(np.array(s.com) + (0.0, 0.0, 1.0))
    rho = np.array(point) - np.array(s.com)
    w = np.array(s.omega)
    r = np.array(s.position)
    r_nb = _rows(s.quaternion)
    r_hat = r / np.linalg.norm(r)
    rho_eci = r_nb @ rho
    tidal = MU_EARTH / np.linalg.norm(r) ** 3 * (3.0 * r_hat * (r_hat @ rho_eci) - rho_eci)
    inertia = np.array(s.inertia)
    w_dot = np.linalg.solve(inertia, np.array(s.torques['total']) - np.cross(w, inertia @ w))
    # the COM slides toward the receiver: ċ = ṁ (p_receiver − p_donor) / M, tanks at the
    # body centroids x = −0.9 and 0.5 m (uniform tanks)
    c_rate = np.array([s.flow_rate * 1.4 / s.mass, 0.0, 0.0])
    hand = np.array(s.forces['drag']) / s.mass + np.cross(w, np.cross(w, rho)) \
        + np.cross(w_dot, rho) - 2.0 * np.cross(w, c_rate) - r_nb.T @ tidal
    got = np.array(sim.sensor_truth(point, s).specific_force)
    # the linearised tidal term is off by ~ |ρ|/r of itself (4e-13 m/s² here)
    assert np.abs(got - hand).max() < 1e-8 * np.linalg.norm(hand)
    assert np.linalg.norm(got) > 1e-7


def _rows(q):
    from refuel_ros.dynamics.rotation import quat_to_matrix
    return np.array(quat_to_matrix(np.array(q)))


def _error_angles(q_true, q_meas):
    conj = np.array(q_true) * np.array([1.0, -1.0, -1.0, -1.0])
    dq = quat_multiply(conj, np.array(q_meas))
    return 2.0 * dq[1:] * np.sign(dq[0])


def test_star_tracker_error_rms_matches_the_specification():
    """5″ across and 35″ about a skewed boresight: the error rotation's components along the
    tracker's own axes have those RMS values within ±5 % (6000 readings)."""
    boresight = (1.0, 1.0, 0.0)
    sc = with_sensors(two_tank(rate=0.0, omega=(0.01, -0.02, 0.005)), seed=11,
                      star_tracker={'rate_hz': 100.0, 'noise_cross_arcsec': 5.0,
                                    'noise_roll_arcsec': 35.0, 'boresight': list(boresight)})
    sim = Simulator(sc)
    suite = SensorSuite(sc.sensors)
    axes = boresight_axes(boresight)
    errors = []
    for _ in range(6000):
        r = suite.read(sim.t, stamp_ns(sim.t), lambda: sim.sensor_truth())
        errors.append(axes @ _error_angles(sim.quaternion, r.attitude))
        sim.step(0.01)
    rms = np.sqrt(np.mean(np.array(errors) ** 2, axis=0)) / ARCSEC
    assert rms[0] == pytest.approx(5.0, rel=0.05) and rms[1] == pytest.approx(5.0, rel=0.05)
    assert rms[2] == pytest.approx(35.0, rel=0.05)


def test_star_tracker_is_blind_inside_the_sun_exclusion_cone():
    """Boresight turned onto the Sun: an outage (counted); 40° away with a 30° cone: a fix."""
    sc = with_sensors(load_scenario('oe_astro_nextsat'), seed=2,
                      star_tracker={'rate_hz': 1.0, 'boresight': [0.0, 0.0, 1.0],
                                    'sun_exclusion_deg': 30.0})
    sim = Simulator(sc)
    sun = np.array(sim.sensor_truth().sun)
    for angle, blind in ((0.0, True), (29.0, True), (31.0, False), (40.0, False)):
        # q turning stack z onto a direction `angle` away from the Sun
        target = _tilted(sun, math.radians(angle))
        sim.set_state(quaternion=_z_onto(target))
        suite = SensorSuite(sc.sensors)
        r = suite.read(sim.t, stamp_ns(sim.t), lambda: sim.sensor_truth())
        assert r.outage is blind and (r.attitude is None) is blind, angle
        assert suite.outages == int(blind)


def _tilted(v, angle):
    other = np.cross(v, (0.0, 0.0, 1.0))
    other /= np.linalg.norm(other)
    return math.cos(angle) * v + math.sin(angle) * other


def _z_onto(target):
    """A unit quaternion (w, x, y, z) rotating (0, 0, 1) onto target."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, target)
    s = np.linalg.norm(axis)
    angle = math.atan2(s, float(z @ target))
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis / s])


def test_same_seed_same_readings_other_seed_other_readings():
    spec = {'imu': {'rate_hz': 100.0, 'gyro_noise_density': 1e-4, 'gyro_random_walk': 1e-6,
                    'gyro_bias_instability': 1e-5, 'accel_noise_density': 1e-3},
            'star_tracker': {'rate_hz': 10.0, 'noise_cross_arcsec': 5.0}}
    base = with_sensors(two_tank(omega=(0.01, 0.02, -0.01)), seed=5, **spec)
    first, _ = readings(base, 500)
    again, _ = readings(base, 500)
    other, _ = readings(with_sensors(two_tank(omega=(0.01, 0.02, -0.01)), seed=6, **spec), 500)

    def flat(rs):
        return np.concatenate([np.concatenate([r.gyro, r.accel] + (
            [r.attitude] if r.attitude is not None else [])) for r in rs])
    assert np.array_equal(flat(first), flat(again))
    assert not np.any(flat(first) == flat(other)) or np.mean(flat(first) == flat(other)) < 0.5
    imu_only = with_sensors(two_tank(omega=(0.01, 0.02, -0.01)), seed=5, imu=spec['imu'])
    alone, _ = readings(imu_only, 500)  # the IMU's stream does not depend on the tracker
    assert np.array_equal(np.array([r.gyro for r in alone]), np.array([r.gyro for r in first]))


@pytest.mark.parametrize('sensors, problem', [
    ({'seed': -1}, r'seed: must be an integer'),
    ({'seed': 1.5}, r'seed: must be an integer'),
    ({'imu': {'rate_hz': 0.0}}, r'rate_hz: must be in \[0.001, 10000\]'),
    ({'imu': {'rate_hz': 10.0, 'gyro_noise_density': math.nan}}, 'must be finite'),
    ({'imu': {'rate_hz': 10.0, 'gyro_noise_density': -1.0}}, r'must be in \[0, 1\]'),
    ({'imu': {'rate_hz': 10.0, 'sample': 1}}, 'unknown key'),
    ({'star_tracker': {'rate_hz': 1.0, 'boresight': [0, 0, 0]}}, 'must not be zero'),
    ({'star_tracker': {'rate_hz': 1.0, 'sun_exclusion_deg': 120.0}}, r'must be in \[0, 90\]'),
    ({'star_tracker': {'rate_hz': 1.0, 'sun_exclusion': 30.0}}, 'use sun_exclusion_deg'),
])
def test_bad_sensor_blocks_are_refused_with_the_key(sensors, problem):
    with pytest.raises(ScenarioError, match=problem):
        with_sensors(two_tank(), **sensors)


def test_offline_logs_of_one_seed_are_byte_identical_and_resimulate(tmp_path):
    from refuel_ros.cli import main
    from refuel_ros.resim import resimulate
    for name in ('a', 'b'):  # the log's own name is in it: one name, two directories
        assert main(['simulate', 'oe_astro_nextsat_gnc', '--duration', '20', '--rate', '5',
                     '--out', str(tmp_path / name / 'log')]) == 0
    first = (tmp_path / 'a' / 'log' / 'log_0.mcap').read_bytes()
    assert first == (tmp_path / 'b' / 'log' / 'log_0.mcap').read_bytes()
    deviations, _ = resimulate(tmp_path / 'a' / 'log')
    by_topic = {d.topic: d for d in deviations}
    assert by_topic['refuel/imu'].compared == 100 and by_topic['refuel/star_tracker'].compared
    assert max(d.max_abs for d in deviations) == 0.0
    assert all(d.unmatched == 0 for d in deviations)


@pytest.mark.ros
def test_node_publishes_imu_and_star_tracker_at_their_rates_and_resimulates(harness, tmp_path):
    """sim_node at 100 Hz for 1 s on the GNC scenario: refuel/imu every step (100 Hz),
    refuel/star_tracker every 0.2 s, stamped like /clock, with the sensor_msgs/Imu
    conventions for what each one does not measure; the recording resimulates exactly."""
    from refuel_ros.resim import resimulate
    from ros_harness import stamp
    log = tmp_path / 'log'
    h = harness(scenario='oe_astro_nextsat_gnc', real_time_factor=0.0, duration_s=1.0,
                record=str(log))
    h.wait_for_discovery()
    h.spin_until(lambda: h.node.done and len(h.received['refuel/imu']) == 101
                 and len(h.received['refuel/star_tracker']) == 6)
    imu, tracker = h.received['refuel/imu'], h.received['refuel/star_tracker']
    assert [stamp(m) for m in imu] == [round(k * 1e7) for k in range(101)]
    assert [stamp(m) for m in tracker] == [round(k * 2e8) for k in range(6)]
    suite = SensorSuite(load_scenario('oe_astro_nextsat_gnc').sensors)
    rate_var, accel_var = suite.imu.covariances()
    m = imu[-1]
    assert m.header.frame_id == 'stack' and m.orientation_covariance[0] == -1.0
    assert list(m.angular_velocity_covariance) == pytest.approx(
        list((np.eye(3) * rate_var).ravel()))
    assert list(m.linear_acceleration_covariance) == pytest.approx(
        list((np.eye(3) * accel_var).ravel()))
    t = tracker[-1]
    assert t.angular_velocity_covariance[0] == -1.0 and t.linear_acceleration_covariance[0] == -1
    assert list(t.orientation_covariance) == pytest.approx(list(suite.tracker.covariance.ravel()))
    q = h.node.sim.quaternion
    measured = (t.orientation.w, t.orientation.x, t.orientation.y, t.orientation.z)
    assert np.linalg.norm(_error_angles(q, measured)) < 1e-3  # arcseconds, not degrees, off
    h.node.close()
    deviations, _ = resimulate(log)
    by_topic = {d.topic: d for d in deviations}
    assert by_topic['refuel/imu'].compared >= 101 and by_topic['refuel/star_tracker'].compared >= 6
    assert max(d.max_abs for d in deviations) == 0.0
    assert all(d.unmatched == 0 for d in deviations)


def test_sensor_rates_below_the_minimum_are_refused():
    with pytest.raises(ScenarioError, match=r'imu.rate_hz: must be in \[0.001, 10000\]'):
        still(imu={'rate_hz': 1e-300})
    with pytest.raises(ScenarioError, match=r'star_tracker.rate_hz: must be in \[0.001'):
        still(star_tracker={'rate_hz': 1e-300})
