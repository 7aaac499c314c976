"""The example GNC loop over DDS in lockstep, sim_node and pd_controller in processes of their
own, as users start them (issue 11).

Oracle: the same loop run offline in process (``refuel simulate --controller pd``, RK4 at the
node's step, control at its rate) gives the same numbers bit for bit, because both run the same
Simulator, SensorSuite and control.gnc classes on the same float64 values; and the detumble
itself (|ω| falls).
"""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from processes import LineReader
from refuel_ros.analysis.arrays import load_log
from refuel_ros.simulation import Simulator
from refuel_ros.messages import stamps_ns
from refuel_ros.runs import simulate
from refuel_ros.scenario import load_scenario

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

SCENARIO = 'oe_astro_nextsat_gnc'
RATE_HZ = 10.0
DURATION_S = 60.0


def _start(name, ros_domain, *params):
    exe = shutil.which(name, path=os.path.dirname(sys.executable))
    if exe is None:
        pytest.skip(f'{name} console script not installed (pip install -e .)')
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain), PYTHONUNBUFFERED='1')
    args = [a for p in params for a in ('-p', p)]
    proc = subprocess.Popen([exe, '--ros-args', *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, stdin=subprocess.DEVNULL)
    proc.reader = LineReader(proc)
    return proc


def _offline(actuator, feedback):
    loop = {'controller': 'pd', 'actuator': actuator, 'feedback': feedback, 'kp': 2.0,
            'kd': 200.0, 'k_null': 0.1, 'control_hz': RATE_HZ, 'max_control_torque': 10.0}
    return simulate(Simulator(load_scenario(SCENARIO)), DURATION_S, RATE_HZ, 1.0 / RATE_HZ,
                    1e-11, lambda d, t: None, loop)


@pytest.mark.parametrize('actuator, feedback', [('wheels', 'sensors'), ('thrusters', 'truth'),
                                                ('torque', 'truth')])
def test_lockstep_loop_over_dds_detumbles_and_equals_the_offline_loop(
        ros_domain, tmp_path, actuator, feedback):
    log = tmp_path / 'loop'
    node = _start('sim_node', ros_domain, f'scenario:={SCENARIO}', 'lockstep:=true',
                  'real_time_factor:=0.0', f'rate_hz:={RATE_HZ}', f'duration_s:={DURATION_S}',
                  'lockstep_timeout_s:=30.0', f'record:={log}', 'status_period_s:=0.0')
    controller = _start('pd_controller', ros_domain, f'scenario:={SCENARIO}',
                        f'actuator:={actuator}', f'feedback:={feedback}',
                        f'period_s:={1.0 / RATE_HZ}')
    try:
        node.reader.wait_for('duration 60 s reached', timeout=240)
        node.wait(timeout=60)
    finally:
        for proc in (node, controller):
            if proc.poll() is None:
                proc.terminate()
                proc.wait(timeout=30)
    out = ''.join(node.reader.lines) + node.reader.rest()
    assert node.returncode == 0, out
    assert 'lockstep: no command' not in out, out
    arrays = load_log(log)
    omega = arrays['/refuel/angular_velocity']
    assert len(omega.t) >= DURATION_S * RATE_HZ + 1
    run = _offline(actuator, feedback)
    # the recording may hold step 0 more than once (republished until the controller answered)
    t, first = np.unique(omega.t, return_index=True)
    assert np.array_equal(stamps_ns(t), stamps_ns(run.trajectory.t))
    assert np.array_equal(omega.fields['vector'][first], run.trajectory.omega)
    w = np.linalg.norm(run.trajectory.omega, axis=1)
    assert w[-1] < 0.25 * w[0]
    if actuator == 'thrusters':
        fuel = arrays['/refuel/mass_properties'].fields['mass']
        assert fuel[-1] < fuel[0]  # propellant left through the nozzles
        assert np.array_equal(fuel[np.unique(arrays['/refuel/mass_properties'].t,
                                             return_index=True)[1]], run.trajectory.mass)
    if actuator == 'wheels':
        wheels = arrays['/refuel/wheels']
        assert np.array_equal(wheels.fields['velocity'][np.unique(wheels.t, return_index=True)[1]],
                              run.trajectory.wheel_speed)
