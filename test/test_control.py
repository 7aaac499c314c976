"""The example controller's parts (issue 11): wheel allocation, the MEKF, the GNC cycle, the
effort figures and ``refuel simulate --controller pd``.

Oracles: the allocation's body torque −A u against the commanded torque (exact) and the null
space's property A N = 0; the MEKF's error against the truth, judged by its own covariance
(normalised estimation error) and against the star tracker's own error; the detumble of the
closed loop; the effort integral against a hand sum.
"""
import math

import numpy as np
import pytest

from refuel_ros.control.allocation import WheelAllocator
from refuel_ros.control.effort import Effort
from refuel_ros.control.gnc import Gnc
from refuel_ros.control.mekf import Mekf
from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.rotation import quat_multiply
from refuel_ros.errors import RefuelError
from refuel_ros.messages import stamp_ns
from refuel_ros.runs import simulate
from refuel_ros.scenario import load_scenario
from refuel_ros.sensors.suite import SensorSuite

GNC = 'oe_astro_nextsat_gnc'


def test_allocation_gives_the_commanded_torque_and_moves_momentum_in_the_null_space():
    wheels = load_scenario(GNC).wheels
    alloc = WheelAllocator(wheels, k_null=0.5)
    torque = np.array([0.05, -0.1, 0.08])
    speeds = np.array([100.0, -30.0, 50.0, 10.0])
    u = alloc.motor_torques(torque, speeds)
    assert np.allclose(alloc.body_torque(u), torque, rtol=0, atol=1e-15)
    assert np.allclose(alloc.axes @ alloc.null, 0.0, atol=1e-15)
    # the null-space part drives J Ω toward the least-momentum distribution: its component
    # along the null direction opposes that of the wheel momenta
    n = alloc.null @ (alloc.inertia * speeds)
    nullspace_u = u + alloc.pinv @ torque
    assert float(nullspace_u @ n) < 0.0
    big = alloc.motor_torques(np.array([10.0, 0.0, 0.0]), np.zeros(4))
    assert np.max(np.abs(big)) == pytest.approx(0.2)  # scaled as a whole to max_torque
    direction = alloc.body_torque(big)
    assert np.allclose(direction / np.linalg.norm(direction), (1.0, 0.0, 0.0), atol=1e-12)


def test_allocation_refuses_coplanar_wheels():
    from refuel_ros.scenario import Wheel
    flat = [Wheel('a', (1.0, 0.0, 0.0), 0.1, 0.1, 100.0), Wheel('b', (0.0, 1.0, 0.0), 0.1, 0.1,
                                                                100.0)]
    with pytest.raises(ValueError, match='do not span'):
        WheelAllocator(flat)


def _error(q_true, q_est):
    dq = quat_multiply(np.array(q_true) * np.array([1, -1, -1, -1]), np.array(q_est))
    return 2.0 * dq[1:] * np.sign(dq[0])


def _open_loop_mekf(steps, dt, settle):
    """The MEKF on the GNC scenario's sensors, open loop, stepping dt: (filter, NEES and
    attitude errors after `settle` steps, the sensor suite)."""
    sc = load_scenario(GNC)
    sim = Simulator(sc)
    suite = SensorSuite(sc.sensors)
    imu = sc.sensors.imu
    mekf = Mekf(imu.gyro_noise_density, imu.gyro_random_walk, bias_sigma=2e-5,
                rate_hz=imu.rate_hz)
    nees, errors = [], []
    for k in range(steps):
        sample = sim.sample()
        point = suite.imu_position
        r = suite.read(sim.t, stamp_ns(sim.t), lambda: sim.sensor_truth(point, sample))
        mekf.propagate(r.t, r.gyro)
        if r.attitude is not None:
            mekf.update(r.t, r.attitude, suite.tracker.covariance)
        if k > settle:
            e = _error(sim.quaternion, mekf.q)
            errors.append(e)
            nees.append(float(e @ np.linalg.solve(mekf.P[:3, :3], e)))
        sim.step(dt)
    return mekf, nees, errors, suite


def test_mekf_tracks_attitude_and_bias_within_its_covariance():
    """Open loop on the GNC scenario (tumbling at 0.011 rad/s): after 60 s the estimate is
    better than one star tracker fix, the bias is found to 20 % of its size, and the
    normalised estimation error squared of the attitude averages 3 (±50 %) over the run."""
    mekf, nees, errors, suite = _open_loop_mekf(6000, 0.01, 1000)
    bias_true = np.array(load_scenario(GNC).sensors.imu.initial_bias)
    assert np.linalg.norm(mekf.bias - bias_true) < 0.2 * np.linalg.norm(bias_true)
    rms = np.sqrt(np.mean(np.array(errors) ** 2, axis=0))
    tracker = np.sqrt(np.diag(suite.tracker.covariance))
    assert np.all(rms < tracker)
    assert 1.5 < np.mean(nees) < 4.5


def test_gnc_refuses_what_the_scenario_lacks():
    with pytest.raises(RefuelError, match='no actuators.reaction_wheels'):
        Gnc(load_scenario('oe_astro_nextsat'), actuator='wheels')
    with pytest.raises(RefuelError, match='needs sensors.imu and sensors.star_tracker'):
        Gnc(load_scenario('oe_astro_nextsat'), feedback='sensors')
    with pytest.raises(RefuelError, match='actuator must be one of'):
        Gnc(load_scenario(GNC), actuator='magnets')


@pytest.mark.parametrize('actuator, feedback', [('torque', 'truth'), ('wheels', 'truth'),
                                                ('wheels', 'sensors'), ('torque', 'sensors')])
def test_closed_loop_detumbles_the_gnc_stack(actuator, feedback):
    """RK4 at 0.1 s, control at 10 Hz, 120 s: |ω| falls below a quarter of its start, every
    way; with the wheels, they hold the stack's momentum (peak wheel momentum ≈ I ω(0))."""
    sim = Simulator(load_scenario(GNC))
    loop = {'controller': 'pd', 'actuator': actuator, 'feedback': feedback, 'kp': 2.0,
            'kd': 200.0, 'k_null': 0.1, 'control_hz': 10.0, 'max_control_torque': 10.0}
    run = simulate(sim, 120.0, 1.0, 0.1, 1e-11, lambda d, t: None, loop)
    w = np.linalg.norm(run.trajectory.omega, axis=1)
    assert w[-1] < 0.25 * w[0]
    values = run.effort.values(wheels=True)
    assert values['torque_integral_nms'] > 0.5 * 910.0 * (w[0] - w[-1])
    if actuator == 'wheels':
        assert values['peak_wheel_momentum_nms'] == pytest.approx(
            np.linalg.norm(np.array(run.trajectory.inertia[0]) @ run.trajectory.omega[0]),
            rel=0.2)
        assert values['wheel_energy_j'] > 0.0


def test_effort_integrates_the_held_torque():
    sim = Simulator(load_scenario(GNC))
    effort = Effort()
    sim.set_control_torque((0.3, 0.4, 0.0))
    sim.set_wheel_torques((0.1, 0.0, 0.0, 0.0))
    for _ in range(10):
        effort.add_step(sim, 0.1)
        sim.step(0.1)
    # at the start the wheels rest, so no work; the torque is |(0.3, 0.4, 0) − 0.1 e1|
    e1 = np.array(sim.scenario.wheels[0].axis)
    first = np.linalg.norm(np.array([0.3, 0.4, 0.0]) - 0.1 * e1) * 0.1
    assert effort.torque_integral == pytest.approx(10 * first, rel=1e-3)
    assert effort.wheel_energy > 0.0 and effort.peak_wheel_momentum > 0.0
    assert math.isfinite(effort.torque_integral)


def test_simulate_controller_summary_reports_effort(capsys):
    from refuel_ros.cli import main
    assert main(['simulate', GNC, '--duration', '20', '--controller', 'pd', '--actuator',
                 'wheels', '--feedback', 'sensors']) == 0
    out = capsys.readouterr().out
    assert 'control       int |tau_c| dt' in out and 'peak wheel momentum' in out
    assert main(['simulate', GNC, '--duration', '20', '--controller', 'pd', '--kd',
                 'nan']) == 2
    assert '--kd must be a number in [0, 1e+09]' in capsys.readouterr().err


def test_allocation_never_exceeds_max_torque_by_round_off():
    alloc = WheelAllocator(load_scenario(GNC).wheels, k_null=0.3)
    rng = np.random.default_rng(1)
    for _ in range(2000):
        u = alloc.motor_torques(rng.normal(0.0, 0.5, 3), rng.normal(0.0, 300.0, 4))
        assert np.all(np.abs(u) <= alloc.max_torque)


def test_gnc_without_an_estimate_answers_with_an_idle_command():
    """No star tracker fix yet (an outage at the start): the cycle still answers, with no
    torque, so a lockstep node goes on (found by review: the loop over DDS hung at t = 0)."""
    gnc = Gnc(load_scenario(GNC), actuator='wheels', feedback='sensors')
    gnc.observe_imu(0.0, (0.01, 0.0, 0.0))
    command = gnc.command()
    assert command.wheels == (0.0,) * 4 and command.names == ('rw1', 'rw2', 'rw3', 'rw4')
    assert Gnc(load_scenario(GNC), actuator='thrusters', period=0.1).command().thrusters == \
        (0.0,) * 12
    assert Gnc(load_scenario(GNC)).command().torque == (0.0, 0.0, 0.0)


def test_mekf_stays_consistent_when_the_imu_is_read_slower_than_its_rate():
    """The IMU at 100 Hz read at 10 Hz (an offline loop's default): each reading's noise is
    held over 0.1 s, and the filter's covariance says so (NEES within [1.5, 4.5]; it was 17
    before the fix, found by review)."""
    _, nees, _, _ = _open_loop_mekf(4000, 0.1, 500)
    assert 1.5 < np.mean(nees) < 4.5


@pytest.mark.parametrize('args, problem', [
    (['--controller', 'pd', '--control-hz', '1e9'], 'at most'),
    (['--controller', 'pd', '--step', '0.03'], 'must divide the control period'),
    (['--actuator', 'wheels'], '--actuator: controller options, for --controller pd'),
    (['--controller', 'pd', '--kp', '1e308'], r'--kp must be a number in \[0, 1e\+09\]'),
])
def test_simulate_refuses_bad_controller_options(args, problem, capsys):
    from refuel_ros.cli import main
    assert main(['simulate', GNC, '--duration', '5'] + args) == 2
    err = capsys.readouterr().err
    assert __import__('re').search(problem, err), err
