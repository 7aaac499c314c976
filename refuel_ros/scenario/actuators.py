"""actuators: reaction wheels and RCS thrusters that burn propellant."""
from . import spec
from .bodies import unit_vector
from .fields import THRUST_MAX
from .model import RcsThruster, Wheel


WHEEL_SPEED_MAX = 1e4  # rad/s (flywheels reach 6e3; momentum wheels 600)
ISP_MAX = 1e4  # s (ion engines reach 5e3)
ON_TIME_MAX = 10.0  # s, minimum impulse bit's on-time
WHEEL = spec.Block({
    'name': spec.name(),
    'axis': spec.direction(doc='spin axis (stack axes)'),
    'inertia': spec.number(low=0.0, low_open=True, high=1e3, unit='kg·m²',
                           doc="kg·m², the rotor's about its axis"),
    'max_torque': spec.number(low=0.0, low_open=True, high=1e4, unit='N·m'),
    'max_speed': spec.number(low=0.0, low_open=True, high=WHEEL_SPEED_MAX, unit='rad/s'),
    'initial_speed': spec.number(0.0, low=-WHEEL_SPEED_MAX, high=WHEEL_SPEED_MAX,
                                 unit='rad/s', doc='rad/s relative to the body, within '
                                 '±max_speed'),
    'friction': spec.Block({
        'coulomb': spec.number(0.0, low=0.0, high=1e4, unit='N·m',
                               doc='N·m, at most max_torque'),
        'viscous': spec.number(0.0, low=0.0, high=1e3, unit='N·m·s/rad'),
    }, optional=True),
})
RCS = spec.Block({
    'name': spec.name(),
    'body': spec.string(doc='a bodies[].name'),
    'tank': spec.string(doc='a tanks[].name of its own (not the transfer\'s)'),
    'position': spec.vector(),
    'direction': spec.direction(doc='exhaust direction (stack axes)'),
    'thrust': spec.number(low=0.0, low_open=True, high=THRUST_MAX, unit='N'),
    'isp': spec.number(low=0.0, low_open=True, high=ISP_MAX, unit='s'),
    'min_on_s': spec.number(0.0, low=0.0, high=ON_TIME_MAX, unit='s'),
    'exponent': spec.number(5.0, low=0.0, high=50.0, doc='plume cosine exponent'),
    'specular': spec.number(0.0, low=0.0, high=1.0),
})
ACTUATORS = spec.Block({'reaction_wheels': spec.Items(WHEEL, optional=True),
                        'thrusters': spec.Items(RCS, optional=True)}, optional=True)


def read_actuators(top, bodies, tanks, transfer):
    """actuators: {reaction_wheels, thrusters}."""
    sec = top.section('actuators', None)
    if sec is None:
        return (), ()
    wheels = []
    for w in sec.items('reaction_wheels') if 'reaction_wheels' in sec.data else ():
        friction = w.section('friction', None)
        max_torque = w.get('max_torque')
        max_speed = w.get('max_speed')
        wheel = Wheel(w.get('name'), unit_vector(w, 'axis'), w.get('inertia'),
                      max_torque, max_speed,
                      w.get('initial_speed', low=-max_speed, high=max_speed),
                      friction.get('coulomb', high=max_torque) if friction else 0.0,
                      friction.get('viscous') if friction else 0.0)
        if friction:
            friction.done()
        w.done()
        from ..actuators.wheels import FRICTION_TIME_MIN, friction_time
        if friction_time(wheel) < FRICTION_TIME_MIN:
            w.fail(f'friction stops this rotor within {friction_time(wheel):.3g} s (inertia / '
                   f'(coulomb / 0.01 rad/s + viscous)), faster than {FRICTION_TIME_MIN:g} s: '
                   'lower the friction or raise the inertia', 'friction')
        if wheel.name in [o.name for o in wheels]:
            w.fail(f'duplicate wheel name {wheel.name!r}', 'name')
        wheels.append(wheel)
    rcs = read_rcs(sec, bodies, tanks, transfer) if 'thrusters' in sec.data else ()
    sec.used.update(('reaction_wheels', 'thrusters'))  # the allowed keys, for the message
    sec.done()
    return tuple(wheels), rcs


def read_rcs(sec, bodies, tanks, transfer):
    """actuators.thrusters: RCS thrusters that burn propellant from a tank of their own."""
    body_names = [b.name for b in bodies]
    tank_names = [t.name for t in tanks]
    out = []
    for th in sec.items('thrusters'):
        body = th.reference('body', body_names, 'body', 'bodies')
        tank = th.reference('tank', tank_names, 'tank', 'tanks')
        if tank in (transfer.source, transfer.target):
            th.fail(f'tank {tank!r} feeds the transfer; thrusters draw from a tank of their own '
                    '(add one, e.g. an RCS tank on the same body)', 'tank')
        if any(t.slosh is not None for t in tanks):
            th.fail('thrusters with slosh masses in the scenario are not supported yet',
                    'tank')
        thruster = RcsThruster(
            th.get('name'), body, th.get('position'), unit_vector(th, 'direction'),
            th.get('thrust'), th.get('isp'), tank, th.get('min_on_s'), th.get('exponent'),
            th.get('specular'))
        th.done()
        if thruster.name in [o.name for o in out]:
            th.fail(f'duplicate thruster name {thruster.name!r}', 'name')
        out.append(thruster)
    return tuple(out)
