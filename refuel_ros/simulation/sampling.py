"""The output record: every derived quantity of one state (a Sample), a Trajectory of them,
and what the sensors sense at a point of the structure. The parts fill in their own outputs,
loads and energy (dynamics/parts.py): none is named here."""
import numpy as np

from ..dynamics.generic import is_scalar
from ..dynamics.output import Trajectory, Sample
from ..dynamics.parts import total
from ..dynamics.rotation import (
    euler321_of_rows, quat_rows, times_vector, transpose_times, transpose_times_vector)
from ..dynamics.vec import ZERO, add, cross, norm, scale, sub
from ..environment.orbit import gravity, lvlh_rows
from ..sensors.suite import Truth
from . import rhs
from .state import rows, unit


def sensor_truth(sim, point=ZERO, sample=None):
    """What sensors sense now (sensors.suite.Truth): ω, q, the Sun direction, and the
    specific force at point (m, stack coordinates, fixed in the structure):

        f = a_ng + ω̇ × ρ + ω × (ω × ρ) − 2 ω × ċ − c̈ − R_NBᵀ (g(r + R_NB ρ) − g(r))

    with ρ = point − c: the COM's non-gravitational acceleration, the point's motion
    relative to the moving COM, and the tidal difference of gravity between them. sample:
    this instant's ``sample()``, whose environment is then not evaluated again."""
    t, s = sim.t, sim._state
    rate, slope, _ = sim.flow.segment(t, s[7])
    inst = rhs.instant(sim, s, rate, slope)
    sim._coupling.adjust(inst, s[sim._eff:])
    q = unit(s[:4])
    r_nb = quat_rows(q)
    env = None
    if sim.environment is not None and sample is not None:
        env = rhs.environment_of(sim, sample)
    d = rhs.rhs(sim, t, s, rate, slope, env)
    push = total(sim._coupling.loads(inst)[0].values())
    if sim.environment is not None:
        push = env[1] if env is not None else rhs.environment(
            sim, t, s, r_nb, rows(inst.inertia), inst.com, inst.mass, push)[1]
    w, w_dot = s[4:7], d[4:7]
    c_rate = inst.com_rate
    c_accel = add(inst.com_accel, scale(slope, inst.com_accel_m))
    c_accel = sim._coupling.com_accel(inst, s[sim._eff:], d[sim._eff:], c_accel)
    rho = sub(point, inst.com)
    force = add(add(cross(w_dot, rho), cross(w, cross(w, rho))),
                scale(-1.0, add(scale(2.0, cross(w, c_rate)), c_accel)))
    force = add(force, scale(1.0 / inst.mass, push))
    sun = None
    if sim.environment is not None:
        r = s[8:11]
        at_point = add(r, times_vector(r_nb, rho))
        j2 = sim.scenario.orbit.j2
        tidal = transpose_times_vector(r_nb, sub(gravity(at_point, j2=j2), gravity(r, j2=j2)))
        force = sub(force, tidal)
        to_sun = sub(sim.environment.sun(t), r)
        sun = scale(1.0 / norm(to_sun), to_sun)
    return Truth(omega=tuple(w), specific_force=force, quaternion=q, r_nb=r_nb, sun=sun)


def sample(sim):
    """The current state and every derived output (a Sample)."""
    return sample_of(sim, sim.t, sim._state, sim.flow_rate, sim.control_torque)


def trajectory(sim, t, states, flows, controls, modes=None):
    """Trajectory of sampled times (N,), states, applied flows (N,), torques and the parts'
    modes at each sample (which thrusters fired). Without parts, every sample at once: the
    same lines on arrays (``sample_of``), about 30 times cheaper per sample
    (bench/bench_sampling.py)."""
    if not sim.parts and len(t) > 1:
        columns = sample_of(sim, np.array(t, dtype=float),
                            tuple(np.array(states, dtype=float).T),
                            np.array(flows, dtype=float), tuple(np.array(controls, dtype=float).T))
        return Trajectory.from_columns(columns, len(t))
    now = sim._coupling.mode()
    out = []
    for i, (ti, y, r, u) in enumerate(zip(t, states, flows, controls)):
        if modes:
            sim._coupling.set_mode(modes[i])
        out.append(sample_of(sim, float(ti), tuple(float(c) for c in y), float(r), tuple(u)))
    sim._coupling.set_mode(now)
    return Trajectory.from_samples(out)


def sample_of(sim, t, state, rate, control):
    """Outputs for one state; plain floats throughout (see rotation.py for why). Without
    parts the same lines take arrays for t, rate, each state and control component (many
    samples at once: ``trajectory``; dynamics/generic.py)."""
    q = unit(state[:4])
    omega, x = state[4:7], state[7]
    i6, idot6, _ = sim._poly.at(x, rate)
    inertia, inertia_rate, com = rows(i6), rows(idot6), rhs.com(sim, x)
    internal = ZERO
    kinetic_extra = potential = 0.0
    mass = sim.total_mass
    y = state[sim._eff:]
    torques = {'mass_flow': None, 'control': tuple(control)}
    forces = {'mass_flow': ZERO, 'control': ZERO}
    outputs = {}
    if not sim._fast:
        inst = rhs.instant(sim, state, rate, 0.0)
        sim._coupling.adjust(inst, y)
        inertia, inertia_rate, com = rows(inst.inertia), rows(inst.inertia_rate), inst.com
        mass = inst.mass
        internal = sim._coupling.internal(inst, y)
        kinetic_extra, potential = sim._coupling.energy(inst, y)
        outputs = sim._coupling.outputs(inst, y)
        part_forces, part_torques = sim._coupling.loads(inst)
        torques.update(part_torques)
        forces.update(part_forces)
    h_body = times_vector(inertia, omega)
    flow_rate = inertia_rate if sim._fast else rows(tuple(
        a - b for a, b in zip(inst.inertia_rate, inst.motion_rate)))  # the flow's share
    torques['mass_flow'] = tuple(-c for c in times_vector(flow_rate, omega))
    r_nb = quat_rows(q)
    shadow = 0.0
    if sim.environment is not None:
        position, velocity = tuple(state[8:11]), tuple(state[11:14])
        env_forces, env_torques, shadow = sim.environment.evaluate(
            t, position, velocity, r_nb, inertia, com, rhs.plumes(sim),
            sim._coupling.turned(y))
        torques.update(env_torques)
        forces.update(env_forces)
        r_frame = transpose_times(lvlh_rows(position, velocity), r_nb)
    else:
        position = velocity = ZERO
        r_frame = r_nb
    torques['total'] = tuple(sum(parts) for parts in zip(*torques.values()))
    forces['total'] = tuple(sum(parts) for parts in zip(*forces.values()))
    rotational = 0.5 * sum(w * h for w, h in zip(omega, h_body))
    return Sample(
        t=t, quaternion=q, omega=tuple(omega), euler_321=euler321_of_rows(r_frame),
        mass=mass, com=com, inertia=inertia, fuel=sim._fuel_of(state),
        flow_rate=rate, transferred=x, torques=torques, forces=forces,
        angular_momentum=times_vector(r_nb, tuple(a + b for a, b in zip(h_body, internal))),
        rotational_energy=rotational, kinetic_energy=rotational + kinetic_extra,
        potential_energy=potential, position=position, velocity=velocity,
        in_shadow=float(shadow) if is_scalar(shadow) else shadow, tank_names=sim.tank_names,
        euler_frame='lvlh' if sim.environment is not None else 'eci',
        **{'line_momentum': ZERO, 'slosh': (), **outputs})


def append(sim, samples, t, y, rate):
    for store, value in zip(samples, (t, y, rate, sim.control_torque, sim._coupling.mode())):
        store.append(value)


def extend(sim, samples, t, y, rates):
    """append for k samples at once: times t (k,), states y (k, n), flows (k,), with this
    instant's control and modes (they hold over a solve)."""
    k = len(t)
    for store, values in zip(samples, (t.tolist(), list(y), rates.tolist(),
                                       [sim.control_torque] * k, [sim._coupling.mode()] * k)):
        store.extend(values)
