"""sensors: the IMU, the star tracker and their seed."""
import math

from .bodies import unit_vector
from .fields import show
from .model import Imu, Sensors, StarTracker


SEED_MAX = 2 ** 63 - 1
SENSOR_RATE_MIN = 1e-3  # Hz: a reading every 1000 s at least
ARCSEC = math.pi / (180.0 * 3600.0)


def read_sensors(top):
    """sensors: {seed, imu, star_tracker}."""
    sec = top.section('sensors', None)
    if sec is None:
        return Sensors()
    seed = sec.raw('seed', 0)
    if type(seed) is not int or not 0 <= seed <= SEED_MAX:
        sec.fail(f'must be an integer in [0, 2^63 - 1], got {show(seed)}', 'seed')
    imu = sec.section('imu', None)
    if imu is not None:
        density = dict(low=0.0, high=1.0)
        imu_spec = Imu(
            imu.number('rate_hz', low=SENSOR_RATE_MIN, high=1e4, unit='Hz'),
            imu.number('gyro_noise_density', 0.0, unit='rad/s/√Hz', **density),
            imu.number('gyro_bias_instability', 0.0, unit='rad/s', **density),
            imu.number('gyro_random_walk', 0.0, unit='rad/s²/√Hz', **density),
            imu.vector('initial_bias', (0.0, 0.0, 0.0), unit='rad/s', high=1.0),
            imu.number('accel_noise_density', 0.0, low=0.0, high=10.0, unit='m/s²/√Hz'),
            imu.vector('position', (0.0, 0.0, 0.0)))
        imu.done()
        imu = imu_spec
    tracker = sec.section('star_tracker', None)
    if tracker is not None:
        spec = StarTracker(
            tracker.number('rate_hz', low=SENSOR_RATE_MIN, high=1e3, unit='Hz'),
            tracker.number('noise_cross_arcsec', 0.0, low=0.0, high=3600.0,
                           unit='arcsec') * ARCSEC,
            tracker.number('noise_roll_arcsec', 0.0, low=0.0, high=3600.0,
                           unit='arcsec') * ARCSEC,
            unit_vector(tracker, 'boresight', (0.0, 0.0, 1.0)),
            math.radians(tracker.number('sun_exclusion_deg', 0.0, low=0.0, high=90.0,
                                        unit='deg')))
        tracker.done()
        tracker = spec
    sec.done()
    return Sensors(seed, imu, tracker)
