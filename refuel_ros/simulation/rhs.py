"""The right-hand side: d/dt of the stack's state at one instant.

Three forms of one set of equations, chosen by what the stack holds: the thesis's rigid
equations (eom.rates) when nothing moves inside and ṁ is constant; the gyrostat's when every
part is a rotor (reaction wheels); else the coupled rows of every state part
(dynamics/parts.py). Disturbance torques are evaluated at every stage, about the moving COM.
Only the Coupling is asked: no part is named here.
"""
from ..dynamics.eom import inverse6, quaternion_rate, rates
from ..dynamics.parts import Instant, total
from ..dynamics.rotation import quat_rows, times_vector
from ..dynamics.vec import ZERO, add, sub
from ..environment.orbit import gravity
from .state import rows, unit


def com(sim, x):
    return tuple(c + x * s for c, s in zip(sim._com0, sim._com_shift))


def instant(sim, state, mdot, mddot):
    """The hub (effectors.Instant) for state at flow mdot, mddot, before the effectors."""
    x = state[7]
    inertia, inertia_dot, _ = sim._poly.at(x, mdot)
    return Instant(x=x, mdot=mdot, mddot=mddot, omega=tuple(state[4:7]),
                   mass=sim.total_mass, com=com(sim, x),
                   com_rate=tuple(mdot * c for c in sim._com_shift), com_accel=ZERO,
                   com_accel_m=sim._com_shift, inertia=inertia, inertia_rate=inertia_dot)


def derivative(sim, t, state, xdot, env=None):
    """d/dt of the full state (with an orbit): attitude, x, then r and v in eci. env:
    the environment stage (``_environment``) when known already."""
    x = state[7]
    inertia, inertia_dot, inverse = sim._poly.at(x, xdot)
    torque, _, orbit = env or environment(sim, t, state, quat_rows(unit(state[:4])),
                                          rows(inertia), com(sim, x))
    return rates(state, inertia, inertia_dot, inverse, torque) + (xdot,) + orbit


def rhs(sim, t, state, mdot, slope, env=None):
    """d/dt of the state at flow ṁ and m̈ = slope: the rigid equations when nothing else
    moves (the thesis's), the gyrostat's with rotors alone, else the coupled rows."""
    if sim._fast and slope == 0.0:
        if sim.environment is not None:
            return derivative(sim, t, state, mdot, env)
        inertia, inertia_dot, inverse = sim._poly.at(state[7], mdot)
        return rates(state, inertia, inertia_dot, inverse, sim.control_torque) + (mdot,)
    if sim._gyrostat and slope == 0.0:
        return gyrostat_derivative(sim, t, state, mdot, env)
    return coupled(sim, t, state, mdot, slope, env)


def gyrostat_derivative(sim, t, state, xdot, env=None):
    """d/dt of the state when rotors are the only parts and ṁ is constant: the rigid
    ``rates`` with the rotors' spin inertia taken out of I_C and their momentum and torques
    on the right-hand side (actuators/wheels.py). The same equations as ``coupled``
    (test_wheels.py checks them equal) at less than half its cost."""
    x = state[7]
    inertia, inertia_dot, _ = sim._poly.at(x, xdot)
    torque, orbit = sim.control_torque, ()
    if sim.environment is not None:
        torque, _, orbit = env or environment(
            sim, t, state, quat_rows(unit(state[:4])), rows(inertia), com(sim, x))
    rotors = tuple(zip(sim._coupling.effectors, sim._coupling.split(state[sim._eff:])))
    free, nets = inertia, []
    for rotor, y in rotors:
        shift, net = rotor.gyrostat(state[4:7], y)
        torque = (torque[0] + shift[0], torque[1] + shift[1], torque[2] + shift[2])
        free = tuple(a - b for a, b in zip(free, rotor.spin_inertia))
        nets.append(net)
    body = rates(state, inertia, inertia_dot, inverse6(free), torque)
    out = body + (xdot,) + orbit
    for (rotor, y), net in zip(rotors, nets):
        out += rotor.rates(body[4:7], y, net)
    return out


def environment(sim, t, state, r_nb, inertia_rows, com, mass=None, push=ZERO):
    """(control + environment torque, total force (both stack axes), ṙ and v̇ in eci) at
    one integrator stage of a run with an orbit; push: the thrusters' force (N, stack),
    mass: what the stack weighs now (kg)."""
    r, v = state[8:11], state[11:14]
    forces, torques, _ = sim.environment.evaluate(t, r, v, r_nb, inertia_rows, com,
                                                  plumes(sim),
                                                  sim._coupling.turned(state[sim._eff:]))
    torque, force = sim.control_torque, push
    for name in torques:
        torque = tuple(a + b for a, b in zip(torque, torques[name]))
        force = tuple(a + b for a, b in zip(force, forces[name]))
    f_eci = times_vector(r_nb, force)
    inverse = 1.0 / (mass or sim.total_mass)
    return torque, force, tuple(v) + tuple(
        a + f * inverse for a, f in zip(gravity(r, j2=sim.scenario.orbit.j2), f_eci))


def plumes(sim):
    """The thrusters firing now (their plumes impinge with ``plume``)."""
    return sim._coupling.plumes()


def environment_of(sim, sample):
    """``_environment``'s result from a Sample of this instant (its torques and forces)."""
    torque = sub(sample.torques['total'], sample.torques['mass_flow'])
    force = sample.forces['total']
    r, v = sample.position, sample.velocity
    f_eci = times_vector(quat_rows(sample.quaternion), force)
    g = gravity(r, j2=sim.scenario.orbit.j2)
    return torque, force, tuple(v) + tuple(a + f / sample.mass for a, f in zip(g, f_eci))


def coupled(sim, t, state, mdot, mddot, env=None):
    """d/dt of the state with effectors (or a ramp): the coupled rows of dynamics/parts.py."""
    inst = instant(sim, state, mdot, mddot)
    y = state[sim._eff:]
    sim._coupling.adjust(inst, y)
    q = unit(state[:4])
    torque, orbit = sim.control_torque, ()
    forces, torques = sim._coupling.loads(inst)
    push, extra = total(forces.values()), total(torques.values())
    if env is not None:  # a Sample's torques: the thrusters' already in
        torque, force, orbit = env
    elif sim.environment is not None:
        torque, force, orbit = environment(sim, t, state, quat_rows(q), rows(inst.inertia),
                                           inst.com, inst.mass, push)
    if sim.environment is not None:
        inst.accel = tuple(f / inst.mass for f in force)
    if env is None:
        torque = add(torque, extra)
    terms = sim._coupling.terms(inst, y)
    w_dot, accelerations = sim._coupling.accelerations(inst, terms, torque)
    effector_rates = ()
    for e, ye, a in zip(sim._coupling.effectors, sim._coupling.split(y), accelerations):
        effector_rates += e.derivative(ye, a)
    return quaternion_rate(q, state[4:7]) + w_dot + (mdot,) + orbit + effector_rates
