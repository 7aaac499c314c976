"""The scenario's sensors, seeded together, read on their own schedules.

One numpy SeedSequence from ``sensors.seed`` spawns one PCG64 stream per device, so adding a
star tracker does not change the IMU's noise, and a reset starts every stream again. A device
is read at the first call at or after each multiple of its period (at steps of sim_node or
samples of an offline run): at a coarser call rate it is decimated, its noise per reading
unchanged (imu.py). The schedule runs on integer nanosecond stamps (``Schedule``), so a
controller that sees only the stamps knows which readings belong to a step. Readings are plain
arrays; ros/ and log/ turn them into messages.
"""
from dataclasses import dataclass

import numpy as np

from .imu import Imu
from .star_tracker import StarTracker


class Schedule:
    """When each device reads: at the first stamp at or after each multiple of its period
    (periods rounded to whole nanoseconds)."""

    def __init__(self, spec):
        self.periods = {}
        if spec.imu is not None:
            self.periods['imu'] = round(1e9 / spec.imu.rate_hz)
        if spec.star_tracker is not None:
            self.periods['star_tracker'] = round(1e9 / spec.star_tracker.rate_hz)
        self.reset()

    def reset(self):
        self.next = {device: 0 for device in self.periods}

    def due(self, stamp_ns):
        """The devices that read at this stamp (without taking them)."""
        return tuple(d for d, at in self.next.items() if stamp_ns >= at)

    def take(self, stamp_ns):
        """The devices that read at this stamp, their next readings scheduled."""
        devices = self.due(stamp_ns)
        for d in devices:
            period = self.periods[d]
            self.next[d] = (stamp_ns // period + 1) * period
        return devices


@dataclass(frozen=True)
class Truth:
    """What the sensors sense (stack axes unless said): ω (rad/s), specific force at the
    IMU (m/s²), q_{eci<-stack} (w, x, y, z), its rotation matrix rows, and the unit vector to
    the Sun in eci (None without an orbit)."""

    omega: tuple
    specific_force: tuple
    quaternion: tuple
    r_nb: tuple
    sun: tuple = None


@dataclass(frozen=True)
class Readings:
    """One call's readings at sim time t: gyro (rad/s) and accelerometer (m/s²) arrays or
    None (not due); the star tracker's q̃ (w, x, y, z) or None; ``outage`` when it was due
    but blinded by the Sun."""

    t: float
    gyro: np.ndarray = None
    accel: np.ndarray = None
    attitude: np.ndarray = None
    outage: bool = False

    @property
    def empty(self):
        return self.gyro is None and self.attitude is None and not self.outage


class SensorSuite:
    """The IMU and star tracker of a scenario's ``sensors`` block (either may be absent)."""

    def __init__(self, spec):
        self.spec = spec
        self.imu_position = spec.imu.position if spec.imu else (0.0, 0.0, 0.0)
        self.schedule = Schedule(spec)
        self.reset()

    @property
    def present(self):
        return self.spec.imu is not None or self.spec.star_tracker is not None

    def reset(self):
        """Back to t = 0: the noise streams restart from the seed."""
        imu_seed, tracker_seed = np.random.SeedSequence(self.spec.seed).spawn(2)
        self.imu = Imu(self.spec.imu, _stream(imu_seed)) if self.spec.imu else None
        self.tracker = StarTracker(self.spec.star_tracker, _stream(tracker_seed)) \
            if self.spec.star_tracker else None
        self.schedule.reset()
        self.outages = 0

    def read(self, t, stamp_ns, truth_of):
        """Readings at sim time t (stamp_ns its stamp); truth_of() -> Truth is called only
        when a device is due."""
        devices = self.schedule.take(stamp_ns)
        if not devices:
            return Readings(t)
        truth = truth_of()
        gyro = accel = attitude = None
        outage = False
        if 'imu' in devices:
            gyro, accel = self.imu.read(t, truth.omega, truth.specific_force)
        if 'star_tracker' in devices:
            attitude = self.tracker.read(truth.quaternion, truth.r_nb, truth.sun)
            outage = attitude is None
            self.outages += outage
        return Readings(t, gyro, accel, attitude, outage)


def _stream(seed_sequence):
    return np.random.Generator(np.random.PCG64(seed_sequence))
