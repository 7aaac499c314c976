"""sensors: the IMU, the star tracker and their seed."""
import math

from . import spec
from .bodies import unit_vector
from .fields import show
from .model import Imu, Sensors, StarTracker


SEED_MAX = 2 ** 63 - 1
SENSOR_RATE_MIN = 1e-3  # Hz: a reading every 1000 s at least
ARCSEC = math.pi / (180.0 * 3600.0)
DENSITY = dict(low=0.0, high=1.0)
ARCSEC_MAX = dict(low=0.0, high=3600.0, unit='arcsec')
IMU = spec.Block({
    'rate_hz': spec.number(low=SENSOR_RATE_MIN, high=1e4, unit='Hz'),
    'gyro_noise_density': spec.number(0.0, unit='rad/s/√Hz', **DENSITY),
    'gyro_bias_instability': spec.number(0.0, unit='rad/s', **DENSITY),
    'gyro_random_walk': spec.number(0.0, unit='rad/s²/√Hz', **DENSITY),
    'initial_bias': spec.vector((0.0, 0.0, 0.0), unit='rad/s', high=1.0),
    'accel_noise_density': spec.number(0.0, low=0.0, high=10.0, unit='m/s²/√Hz'),
    'position': spec.vector((0.0, 0.0, 0.0), doc='m, stack coordinates'),
}, optional=True)
STAR_TRACKER = spec.Block({
    'rate_hz': spec.number(low=SENSOR_RATE_MIN, high=1e3, unit='Hz'),
    'noise_cross_arcsec': spec.number(0.0, **ARCSEC_MAX),
    'noise_roll_arcsec': spec.number(0.0, **ARCSEC_MAX),
    'boresight': spec.direction((0.0, 0.0, 1.0), doc='boresight (stack axes)'),
    'sun_exclusion_deg': spec.number(0.0, low=0.0, high=90.0, unit='deg'),
}, optional=True)
SENSORS = spec.Block({
    'seed': spec.raw({'type': 'integer', 'minimum': 0, 'maximum': SEED_MAX}, 0),
    'imu': IMU,
    'star_tracker': STAR_TRACKER,
}, optional=True)


def read_sensors(top):
    """sensors: {seed, imu, star_tracker}."""
    sec = top.section('sensors', None)
    if sec is None:
        return Sensors()
    seed = sec.get('seed')
    if type(seed) is not int or not 0 <= seed <= SEED_MAX:
        sec.fail(f'must be an integer in [0, 2^63 - 1], got {show(seed)}', 'seed')
    imu = sec.section('imu', None)
    if imu is not None:
        imu_spec = Imu(**{key: imu.get(key) for key in IMU.keys})
        imu.done()
        imu = imu_spec
    tracker = sec.section('star_tracker', None)
    if tracker is not None:
        star = StarTracker(
            tracker.get('rate_hz'), tracker.get('noise_cross_arcsec') * ARCSEC,
            tracker.get('noise_roll_arcsec') * ARCSEC,
            unit_vector(tracker, 'boresight', (0.0, 0.0, 1.0)),
            math.radians(tracker.get('sun_exclusion_deg')))
        tracker.done()
        tracker = star
    sec.done()
    return Sensors(seed, imu, tracker)
