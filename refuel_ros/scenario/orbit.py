"""orbit and attitude: the elements and epoch, the initial attitude and rate."""
import math
from datetime import datetime, timezone

from . import spec
from .fields import RATE_MAX, show
from .model import Attitude, DEFAULT_EPOCH, Orbit, R_EARTH

ANGLE = dict(low=-360.0, high=360.0, doc='deg')
ORBIT = spec.Block({
    'altitude': spec.number(spec.MAYBE, low=100e3, high=100000e3, unit='m',
                            doc='m above the equatorial radius (circular reference)'),
    'semi_major_axis': spec.number(spec.MAYBE, low=R_EARTH + 100e3,
                                   high=R_EARTH + 100000e3, unit='m'),
    'eccentricity': spec.number(0.0, low=0.0, high=0.9),
    'inclination_deg': spec.number(low=0.0, high=180.0, doc='deg'),
    'raan_deg': spec.number(0.0, **ANGLE),
    'arg_perigee_deg': spec.number(0.0, **ANGLE),
    'arg_latitude_deg': spec.number(0.0, **ANGLE),
    'epoch': spec.raw({'type': 'string', 'format': 'date-time'}, DEFAULT_EPOCH,
                      doc='ISO 8601 UTC, e.g. 2007-04-01T00:00:00Z'),
    'j2': spec.flag(),
}, optional=True, rules=({'oneOf': [spec.present('altitude'),
                                    spec.present('semi_major_axis')]},),
    doc='the COM orbit: exactly one of altitude or semi_major_axis')
FRAMES = ('eci', 'lvlh')
ATTITUDE = spec.Block({
    'frame': spec.string('eci', choices=FRAMES),
    'euler_321_deg': spec.Key('vector', (0.0, 0.0, 0.0), unit='deg', high=360.0, schema={
        'type': 'array', 'minItems': 3, 'maxItems': 3,
        'items': spec.number_schema(-360.0, 360.0),
        'prefixItems': [{}, {'exclusiveMinimum': -90.0, 'exclusiveMaximum': 90.0}]},
        doc='deg (roll, pitch, yaw), pitch within (-90, 90)'),
    'angular_velocity': spec.vector((0.0, 0.0, 0.0), unit='rad/s', high=RATE_MAX),
    'rate_frame': spec.string('eci', choices=FRAMES),
})


def read_orbit(top):
    sec = top.section('orbit', None)
    if sec is None:
        return None
    if ('altitude' in sec.data) == ('semi_major_axis' in sec.data):
        sec.fail('give exactly one of altitude (m, circular reference) or semi_major_axis (m)')
    if 'altitude' in sec.data:
        a = R_EARTH + sec.get('altitude')
    else:
        a = sec.get('semi_major_axis')
    e = sec.get('eccentricity')
    if a * (1.0 - e) < R_EARTH + 100e3:
        sec.fail(f'perigee altitude {(a * (1 - e) - R_EARTH) / 1e3:.1f} km is below 100 km',
                 'eccentricity')
    arg_perigee = math.radians(sec.get('arg_perigee_deg'))
    arg_latitude = math.radians(sec.get('arg_latitude_deg'))
    orbit = Orbit(a, e, math.radians(sec.get('inclination_deg')),
                  math.radians(sec.get('raan_deg')),
                  arg_perigee, arg_latitude - arg_perigee, read_epoch(sec), sec.get('j2'))
    sec.done()
    return orbit


def read_epoch(sec):
    value = sec.get('epoch')
    if isinstance(value, datetime):  # YAML parsed an unquoted timestamp
        when = value
    else:
        try:
            when = datetime.fromisoformat(str(value).replace('Z', '+00:00'))
        except ValueError:
            sec.fail(f'must be an ISO 8601 UTC time like 2007-04-01T00:00:00Z, got {show(value)}',
                     'epoch')
    return when if when.tzinfo else when.replace(tzinfo=timezone.utc)


def read_attitude(top, orbit):
    sec = top.section('attitude')
    frame = sec.get('frame')
    if frame == 'lvlh' and orbit is None:
        sec.fail('frame lvlh needs an orbit block; without one use frame: eci', 'frame')
    angles = sec.get('euler_321_deg')
    if abs(angles[1]) >= 90.0:
        sec.fail('pitch must be within (-90, 90) deg (3-2-1 singularity)', 'euler_321_deg')
    omega = sec.get('angular_velocity')
    rate_frame = sec.get('rate_frame')
    if rate_frame == 'lvlh' and orbit is None:
        sec.fail('rate_frame lvlh needs an orbit block', 'rate_frame')
    sec.done()
    return Attitude(frame, tuple(math.radians(a) for a in angles), omega, rate_frame)
