"""One control cycle of the example controller, from measurements to actuator commands (no
ROS): used by ros/pd_controller.py over topics and by ``refuel simulate --controller pd`` in
process, so both compute the same commands from the same numbers.

Feedback ``truth`` takes the attitude and rate as sim_node publishes them; ``sensors`` takes
the IMU's gyro and the star tracker through the multiplicative EKF (mekf.py), which starts at
the first star tracker fix. The PD law (pd.py) gives a torque; the actuator ``torque`` sends it
as it is (the ideal refuel/control_torque), ``wheels`` allocates it to the reaction wheels,
``thrusters`` to on-times of the RCS thrusters over the control period (allocation.py; lever
arms about the COM of t = 0).
"""
from dataclasses import dataclass

import numpy as np

from ..dynamics.stack import mass_model
from ..errors import RefuelError
from .allocation import ThrusterAllocator, WheelAllocator
from .mekf import Mekf
from .pd import PdLaw

ACTUATORS = ('torque', 'wheels', 'thrusters')
FEEDBACKS = ('truth', 'sensors')
PD_DEFAULTS = {'kp': 2.0, 'kd': 200.0, 'k_null': 0.1}  # N·m/rad, N·m·s/rad, 1/s


@dataclass(frozen=True)
class Command:
    """What to send: a torque (N·m, stack axes) for refuel/control_torque, motor torques
    (N·m per wheel, in ``names`` order) for refuel/wheel_cmd, or on-times (s per thruster,
    in ``names`` order) for refuel/thruster_cmd."""

    torque: tuple = None
    wheels: tuple = None
    thrusters: tuple = None
    names: tuple = ()


class Gnc:
    """The example GNC loop for one scenario (its wheels and sensors)."""

    def __init__(self, scenario, actuator='torque', feedback='truth', kp=2.0, kd=200.0,
                 k_null=0.1, target=None, period=None):
        if actuator not in ACTUATORS:
            raise RefuelError(f'actuator must be one of {", ".join(ACTUATORS)}, got '
                              f'{actuator!r}')
        if feedback not in FEEDBACKS:
            raise RefuelError(f'feedback must be one of {", ".join(FEEDBACKS)}, got '
                              f'{feedback!r}')
        self.actuator, self.feedback = actuator, feedback
        self.law = PdLaw(kp, kd, target)
        self.allocator = None
        if actuator == 'wheels':
            if not scenario.wheels:
                raise RefuelError(f'actuator wheels: scenario {scenario.name} has no '
                                  'actuators.reaction_wheels')
            try:
                self.allocator = WheelAllocator(scenario.wheels, k_null)
            except ValueError as exc:
                raise RefuelError(f'actuator wheels: {exc}') from None
        self.thruster_allocator = None
        self.period = period
        if actuator == 'thrusters':
            if not scenario.rcs:
                raise RefuelError(f'actuator thrusters: scenario {scenario.name} has no '
                                  'actuators.thrusters')
            if not (period and period > 0.0):
                raise RefuelError('actuator thrusters needs the control period (the node\'s '
                                  'step, 1 / rate_hz)')
            fuel = np.array([t.fuel for t in scenario.tanks])
            com = mass_model(scenario).properties(fuel).com
            try:
                self.thruster_allocator = ThrusterAllocator(scenario.rcs, com)
            except ValueError as exc:
                raise RefuelError(f'actuator thrusters: {exc}') from None
        self.estimator = None
        if feedback == 'sensors':
            sensors = scenario.sensors
            if sensors.imu is None or sensors.star_tracker is None:
                raise RefuelError(f'feedback sensors: scenario {scenario.name} needs '
                                  'sensors.imu and sensors.star_tracker')
            bias = max(1e-5, max(abs(b) for b in sensors.imu.initial_bias))
            self.estimator = Mekf(sensors.imu.gyro_noise_density, sensors.imu.gyro_random_walk,
                                  bias_sigma=bias, rate_hz=sensors.imu.rate_hz)
        self.q = self.omega = None
        self.speeds = None
        self.unusable = False  # the last cycle's state gave no usable torque

    def observe_truth(self, q, omega):
        """Attitude q_{eci<-stack} (w, x, y, z) and rate (rad/s, stack axes) as published."""
        self.q, self.omega = tuple(q), tuple(omega)

    def observe_imu(self, t, gyro):
        self.estimator.propagate(t, gyro)

    def observe_star_tracker(self, t, q, covariance):
        """A star tracker fix q̃ (w, x, y, z; None in an outage: nothing to fuse) of
        covariance (3, 3) rad², stack axes."""
        if q is not None:
            self.estimator.update(t, np.asarray(q, dtype=float) / np.linalg.norm(q), covariance)

    def observe_wheels(self, speeds):
        """Wheel speeds relative to the body (rad/s), scenario order."""
        self.speeds = tuple(speeds)

    @property
    def ready(self):
        if self.feedback == 'sensors':
            return self.estimator.ready and self.estimator.omega is not None
        return self.q is not None

    def idle(self):
        """The command of a cycle with nothing to act on (no estimate yet, an unusable
        state): no torque, no wheel torque, no firing. Sent all the same, so that a lockstep
        node goes on and the loop over topics and in process stay one."""
        if self.thruster_allocator is not None:
            names = self.thruster_allocator.names
            return Command(thrusters=(0.0,) * len(names), names=names)
        if self.allocator is not None:
            return Command(wheels=(0.0,) * len(self.allocator.names), names=self.allocator.names)
        return Command(torque=(0.0, 0.0, 0.0))

    def command(self):
        """The Command for the latest measurements; ``idle()`` while there is no estimate or
        the measurements are not usable."""
        if not self.ready:
            return self.idle()
        if self.feedback == 'sensors':
            q, omega = tuple(self.estimator.q.tolist()), tuple(self.estimator.omega.tolist())
        else:
            q, omega = self.q, self.omega
        torque = self.law.torque(q, omega)
        self.unusable = torque is None
        if torque is None:
            return self.idle()
        if self.thruster_allocator is not None:
            times = self.thruster_allocator.on_times(torque, self.period)
            return Command(thrusters=tuple(float(t) for t in times),
                           names=self.thruster_allocator.names)
        if self.allocator is None:
            return Command(torque=torque)
        speeds = self.speeds if self.speeds is not None else (0.0,) * len(self.allocator.names)
        motor = self.allocator.motor_torques(torque, speeds)
        return Command(wheels=tuple(float(u) for u in motor), names=self.allocator.names)
