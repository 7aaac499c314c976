"""orbit and attitude: the elements and epoch, the initial attitude and rate."""
import math
from datetime import datetime, timezone

from .fields import RATE_MAX, show
from .model import Attitude, DEFAULT_EPOCH, Orbit, R_EARTH


def read_orbit(top):
    sec = top.section('orbit', None)
    if sec is None:
        return None
    if ('altitude' in sec.data) == ('semi_major_axis' in sec.data):
        sec.fail('give exactly one of altitude (m, circular reference) or semi_major_axis (m)')
    if 'altitude' in sec.data:
        a = R_EARTH + sec.number('altitude', low=100e3, high=100000e3, unit='m')
    else:
        a = sec.number('semi_major_axis', low=R_EARTH + 100e3, high=R_EARTH + 100000e3,
                       unit='m')
    e = sec.number('eccentricity', 0.0, low=0.0, high=0.9)
    if a * (1.0 - e) < R_EARTH + 100e3:
        sec.fail(f'perigee altitude {(a * (1 - e) - R_EARTH) / 1e3:.1f} km is below 100 km',
                 'eccentricity')
    arg_perigee = math.radians(sec.number('arg_perigee_deg', 0.0, low=-360.0, high=360.0))
    arg_latitude = math.radians(sec.number('arg_latitude_deg', 0.0, low=-360.0, high=360.0))
    orbit = Orbit(a, e, math.radians(sec.number('inclination_deg', low=0.0, high=180.0)),
                  math.radians(sec.number('raan_deg', 0.0, low=-360.0, high=360.0)),
                  arg_perigee, arg_latitude - arg_perigee, read_epoch(sec), sec.flag('j2'))
    sec.done()
    return orbit


def read_epoch(sec):
    value = sec.raw('epoch', DEFAULT_EPOCH)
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
    frame = sec.string('frame', 'eci', choices=('eci', 'lvlh'))
    if frame == 'lvlh' and orbit is None:
        sec.fail('frame lvlh needs an orbit block; without one use frame: eci', 'frame')
    angles = sec.vector('euler_321_deg', (0.0, 0.0, 0.0), unit='deg', high=360.0)
    if abs(angles[1]) >= 90.0:
        sec.fail('pitch must be within (-90, 90) deg (3-2-1 singularity)', 'euler_321_deg')
    omega = sec.vector('angular_velocity', (0.0, 0.0, 0.0), unit='rad/s', high=RATE_MAX)
    rate_frame = sec.string('rate_frame', 'eci', choices=('eci', 'lvlh'))
    if rate_frame == 'lvlh' and orbit is None:
        sec.fail('rate_frame lvlh needs an orbit block', 'rate_frame')
    sec.done()
    return Attitude(frame, tuple(math.radians(a) for a in angles), omega, rate_frame)
