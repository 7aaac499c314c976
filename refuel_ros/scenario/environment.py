"""environment: the torque sources in orbit, and the scheduled (plume) thrusters."""
import math

from .fields import DIPOLE_MAX, Section, THRUST_MAX, TIME_MAX, show
from .model import Environment, Thruster


def read_environment(top, orbit):
    sec = top.section('environment', None)
    if sec is None:
        return Environment()
    drag = sec.raw('drag', False)
    cd, cd_model = 2.2, 'constant'
    if isinstance(drag, dict):
        inner = Section(drag, sec.where('drag'), sec.source)
        cd = inner.number('cd', 2.2, low=0.0, low_open=True, high=10.0)
        cd_model = inner.string('cd_model', 'constant', choices=('constant', 'altitude'))
        inner.done()
        drag = True
    elif not isinstance(drag, bool):
        sec.fail(f'must be true, false or {{cd: <number>}}, got {show(drag)}', 'drag')
    srp, shadow = sec.raw('srp', False), 'cylindrical'
    if isinstance(srp, dict):
        inner = Section(srp, sec.where('srp'), sec.source)
        shadow = inner.string('shadow', 'cylindrical', choices=('cylindrical', 'conical'))
        inner.done()
        srp = True
    elif not isinstance(srp, bool):
        sec.fail(f'must be true, false or {{shadow: cylindrical|conical}}, got {show(srp)}',
                 'srp')
    magnetic = sec.section('magnetic', None)
    dipole = None
    if magnetic is not None:
        dipole = magnetic.vector('dipole', unit='A·m², stack axes', high=DIPOLE_MAX)
        magnetic.done()
    env = Environment(sec.flag('gravity_gradient'), drag, cd, cd_model, srp,
                      sec.flag('plume'), shadow, dipole)
    sec.done()
    if env.enabled() and orbit is None:
        top.fail(f'environment torques ({", ".join(env.enabled())}) need an orbit block; '
                 'add one or switch them off', 'environment')
    return env


def read_thrusters(top, bodies, environment):
    if 'thrusters' not in top.data:
        actuators = top.data.get('actuators')
        rcs = isinstance(actuators, dict) and 'thrusters' in actuators
        if environment.plume and not rcs:
            top.fail('plume: true needs a thrusters list (scheduled, or actuators.thrusters)',
                     'environment')
        return ()
    names = [b.name for b in bodies]
    out = []
    for sec in top.items('thrusters'):
        body = sec.string('body')
        if body not in names:
            sec.fail(f'no body named {show(body)} (bodies: {", ".join(names)})', 'body')
        direction = sec.vector('direction', unit='unit vector, exhaust direction', high=1e3)
        length = math.sqrt(sum(c * c for c in direction))
        if length < 1e-9:
            sec.fail('must not be zero', 'direction')
        schedule = sec.raw('schedule')
        if not isinstance(schedule, list) or not all(read_window(w) for w in schedule):
            sec.fail(f'must be a list of [start_s, end_s] firing windows with 0 <= start < end '
                     f'<= {TIME_MAX:g} s', 'schedule')
        out.append(Thruster(sec.name('name'), body, sec.vector('position'),
                            tuple(c / length for c in direction),
                            sec.number('thrust', low=0.0, low_open=True, high=THRUST_MAX,
                                       unit='N'),
                            sec.number('exponent', 5.0, low=0.0, high=50.0),
                            sec.number('specular', 0.0, low=0.0, high=1.0),
                            tuple((float(a), float(b)) for a, b in schedule)))
        sec.done()
    return tuple(out)


def read_window(w):
    """A thruster firing window [start_s, end_s] within [0, TIME_MAX]."""
    return (isinstance(w, list) and len(w) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in w)
            and 0.0 <= w[0] < w[1] <= TIME_MAX)
