"""actuators: reaction wheels and RCS thrusters that burn propellant."""
from .bodies import unit_vector
from .fields import THRUST_MAX, show
from .model import RcsThruster, Wheel


WHEEL_SPEED_MAX = 1e4  # rad/s (flywheels reach 6e3; momentum wheels 600)


def read_actuators(top, bodies, tanks, transfer):
    """actuators: {reaction_wheels, thrusters}."""
    sec = top.section('actuators', None)
    if sec is None:
        return (), ()
    wheels = []
    for w in sec.items('reaction_wheels') if 'reaction_wheels' in sec.data else ():
        friction = w.section('friction', None)
        max_torque = w.number('max_torque', low=0.0, low_open=True, high=1e4, unit='N·m')
        max_speed = w.number('max_speed', low=0.0, low_open=True, high=WHEEL_SPEED_MAX,
                             unit='rad/s')
        wheel = Wheel(w.name('name'), unit_vector(w, 'axis'),
                      w.number('inertia', low=0.0, low_open=True, high=1e3, unit='kg·m²'),
                      max_torque, max_speed,
                      w.number('initial_speed', 0.0, low=-max_speed, high=max_speed,
                               unit='rad/s'),
                      friction.number('coulomb', 0.0, low=0.0, high=max_torque, unit='N·m')
                      if friction else 0.0,
                      friction.number('viscous', 0.0, low=0.0, high=1e3, unit='N·m·s/rad')
                      if friction else 0.0)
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


ISP_MAX = 1e4  # s (ion engines reach 5e3)
ON_TIME_MAX = 10.0  # s, minimum impulse bit's on-time


def read_rcs(sec, bodies, tanks, transfer):
    """actuators.thrusters: RCS thrusters that burn propellant from a tank of their own."""
    body_names = [b.name for b in bodies]
    tank_names = [t.name for t in tanks]
    out = []
    for th in sec.items('thrusters'):
        body = th.string('body')
        if body not in body_names:
            th.fail(f'no body named {show(body)} (bodies: {", ".join(body_names)})', 'body')
        tank = th.string('tank')
        if tank not in tank_names:
            th.fail(f'no tank named {show(tank)} (tanks: {", ".join(tank_names)})', 'tank')
        if tank in (transfer.source, transfer.target):
            th.fail(f'tank {tank!r} feeds the transfer; thrusters draw from a tank of their own '
                    '(add one, e.g. an RCS tank on the same body)', 'tank')
        if any(t.slosh is not None for t in tanks):
            th.fail('thrusters with slosh masses in the scenario are not supported yet',
                    'tank')
        thruster = RcsThruster(
            th.name('name'), body, th.vector('position'), unit_vector(th, 'direction'),
            th.number('thrust', low=0.0, low_open=True, high=THRUST_MAX, unit='N'),
            th.number('isp', low=0.0, low_open=True, high=ISP_MAX, unit='s'), tank,
            th.number('min_on_s', 0.0, low=0.0, high=ON_TIME_MAX, unit='s'),
            th.number('exponent', 5.0, low=0.0, high=50.0),
            th.number('specular', 0.0, low=0.0, high=1.0))
        th.done()
        if thruster.name in [o.name for o in out]:
            th.fail(f'duplicate thruster name {thruster.name!r}', 'name')
        out.append(thruster)
    return tuple(out)
