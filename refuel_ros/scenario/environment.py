"""environment: the torque sources in orbit, and the scheduled (plume) thrusters."""
import math

from . import spec
from .fields import DIPOLE_MAX, Section, THRUST_MAX, TIME_MAX, show
from .model import Environment, Thruster

DRAG = spec.Block({
    'cd': spec.number(2.2, low=0.0, low_open=True, high=10.0, doc='drag coefficient'),
    'cd_model': spec.string('constant', choices=('constant', 'altitude')),
})
SRP = spec.Block({'shadow': spec.string('cylindrical', choices=('cylindrical', 'conical'))})
ENVIRONMENT = spec.Block({
    'gravity_gradient': spec.flag(),
    'drag': spec.raw({'anyOf': [{'type': 'boolean'}, DRAG.json()]}, False,
                     doc='true, false or {cd, cd_model}'),
    'srp': spec.raw({'anyOf': [{'type': 'boolean'}, SRP.json()]}, False,
                    doc='true, false or {shadow: cylindrical|conical}'),
    'magnetic': spec.Block({'dipole': spec.vector(unit='A·m², stack axes', high=DIPOLE_MAX)},
                           optional=True),
    'plume': spec.flag(doc='thruster plumes impinging on the stack'),
}, optional=True, doc='torque sources in orbit (each needs the orbit block)')
WINDOWS_MAX = 1000  # per thruster: each window restarts the integrator twice (~50 ms here)
WINDOW = {'type': 'array', 'minItems': 2, 'maxItems': 2,
          'items': spec.number_schema(0.0, TIME_MAX)}
THRUSTER = spec.Block({
    'name': spec.name(),
    'body': spec.string(doc='a bodies[].name'),
    'position': spec.vector(),
    'direction': spec.direction(unit='unit vector, exhaust direction',
                                doc='exhaust direction (stack axes)'),
    'thrust': spec.number(low=0.0, low_open=True, high=THRUST_MAX, unit='N'),
    'exponent': spec.number(5.0, low=0.0, high=50.0, doc='plume cosine exponent'),
    'specular': spec.number(0.0, low=0.0, high=1.0),
    'schedule': spec.raw({'type': 'array', 'items': WINDOW, 'maxItems': WINDOWS_MAX},
                         doc='[start_s, end_s] firing windows, start < end'),
})


def read_environment(top, orbit):
    sec = top.section('environment', None)
    if sec is None:
        return Environment()
    drag = sec.get('drag')
    cd, cd_model = 2.2, 'constant'
    if isinstance(drag, dict):
        inner = Section(drag, sec.where('drag'), sec.source, DRAG)
        cd = inner.get('cd')
        cd_model = inner.get('cd_model')
        inner.done()
        drag = True
    elif not isinstance(drag, bool):
        sec.fail(f'must be true, false or {{cd: <number>}}, got {show(drag)}', 'drag')
    srp, shadow = sec.get('srp'), 'cylindrical'
    if isinstance(srp, dict):
        inner = Section(srp, sec.where('srp'), sec.source, SRP)
        shadow = inner.get('shadow')
        inner.done()
        srp = True
    elif not isinstance(srp, bool):
        sec.fail(f'must be true, false or {{shadow: cylindrical|conical}}, got {show(srp)}',
                 'srp')
    magnetic = sec.section('magnetic', None)
    dipole = None
    if magnetic is not None:
        dipole = magnetic.get('dipole')
        magnetic.done()
    env = Environment(sec.get('gravity_gradient'), drag, cd, cd_model, srp,
                      sec.get('plume'), shadow, dipole)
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
        body = sec.reference('body', names, 'body', 'bodies')
        direction = sec.get('direction')
        length = math.sqrt(sum(c * c for c in direction))
        if length < 1e-9:
            sec.fail('must not be zero', 'direction')
        schedule = sec.get('schedule')
        if isinstance(schedule, list) and len(schedule) > WINDOWS_MAX:  # 10 000 took hours
            sec.fail(f'{len(schedule)} firing windows; at most {WINDOWS_MAX} (each one '
                     'restarts the integrator)', 'schedule')
        if not isinstance(schedule, list) or not all(read_window(w) for w in schedule):
            sec.fail(f'must be a list of [start_s, end_s] firing windows with 0 <= start < end '
                     f'<= {TIME_MAX:g} s', 'schedule')
        out.append(Thruster(sec.get('name'), body, sec.get('position'),
                            tuple(c / length for c in direction), sec.get('thrust'),
                            sec.get('exponent'), sec.get('specular'),
                            tuple((float(a), float(b)) for a, b in schedule)))
        sec.done()
    return tuple(out)


def read_window(w):
    """A thruster firing window [start_s, end_s] within [0, TIME_MAX]."""
    return (isinstance(w, list) and len(w) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in w)
            and 0.0 <= w[0] < w[1] <= TIME_MAX)
