"""RCS thrusters firing: on-times, switches at their ends or when a tank runs dry, and the
impulse each switch is (ṁ_j steps, and with it the feed lines' momentum). The integrators
reach it through simulation/events.py (``next_switch``, ``switches``)."""
import math

from ..dynamics.vec import ZERO, add, cross, scale, sub
from ..errors import InputError
from . import impulses, rhs
from .bounds import finite_vector


def fire(sim, on_times):
    """Fire the RCS thrusters (``rcs_names`` order) from now for on_times s each (0: not);
    each stops at the end of its on-time or when its tank runs dry, whichever is first.
    Returns the on-times applied (0 for a thruster whose tank is empty)."""
    if sim.rcs is None:
        raise InputError('this scenario has no thrusters (actuators.thrusters)')
    times = finite_vector(on_times, 'thruster on-times', len(sim.rcs_names))
    if min(times) < 0.0:
        raise InputError(f'thruster on-times must be >= 0 s, got {list(times)}')
    fuel = sim.fuel
    applied = tuple(v if v > 0.0 and fuel[sim.rcs.tanks[k]] > 0.0 else 0.0
                    for v, k in zip(times, sim.rcs.tank_of))
    sim.firings += sum(1 for v in applied if v > 0.0)
    switch(sim, [v > 0.0 for v in applied])
    sim._offs = sorted((sim.t + v, j) for j, v in enumerate(applied) if v > 0.0)
    return applied


def firing_plan(sim):
    """[(thruster index, sim time its firing ends)] of the thrusters firing now."""
    return [(j, t) for t, j in sim._offs]


def thruster_torques(sim):
    """Each RCS thruster's torque when it fires (N·m about the COM now, stack axes)."""
    s = sim._state
    inst = rhs.instant(sim, s, sim.flow_rate, 0.0)
    sim._coupling.adjust(inst, s[sim._eff:])
    return [cross(sub(spec.position, inst.com), scale(-spec.thrust, spec.direction))
            for spec in sim.rcs.specs]


def switch(sim, firing):
    """Set which thrusters fire. ṁ_j steps, and with it the feed lines' momentum: applied
    as the impulse that keeps the whole momentum continuous (``_kick``)."""
    old = sim.rcs.firing
    if list(firing) == list(old):
        return
    s = sim._state
    inst = rhs.instant(sim, s, sim.flow_rate, 0.0)
    sim._coupling.adjust(inst, s[sim._eff:])
    com = inst.com
    dh = ZERO
    for j, (was, now) in enumerate(zip(old, firing)):
        if was != now:
            dh = add(dh, scale(1.0 if now else -1.0, sim.rcs.feed_momentum(com, j)))
    sim.rcs.firing = list(firing)
    impulses.kick(sim, dh)


def next_switch(sim):
    """Sim time of the next thruster switch: an on-time's end or a tank running dry."""
    if sim.rcs is None or not any(sim.rcs.firing):
        return math.inf
    t = sim._offs[0][0] if sim._offs else math.inf
    fuel = sim.fuel
    for k, m in zip(sim.rcs.tanks, sim.rcs.tank_flows()):
        if m > 0.0:
            t = min(t, sim.t + fuel[k] / m)
    return t


def switches(sim):
    """At a thruster switch: end the on-times due now, stop the thrusters of a dry tank
    (its burned mass set to exactly what it held) and log it."""
    if sim.rcs is None or not any(sim.rcs.firing):
        return
    firing = list(sim.rcs.firing)
    while sim._offs and sim._offs[0][0] <= sim.t + 1e-12:
        firing[sim._offs.pop(0)[1]] = False
    fuel = sim.fuel
    burned = list(sim.part_state(sim.rcs))
    for i, (k, m) in enumerate(zip(sim.rcs.tanks, sim.rcs.tank_flows())):
        if m > 0.0 and fuel[k] <= 1e-12 * max(1.0, sim._fuel0[k]):
            burned[i] = sim._fuel0[k]
            firing = [f and sim.rcs.tank_of[j] != i for j, f in enumerate(firing)]
            sim.rcs_events.append((sim.t, f'thruster tank {sim.tank_names[k]!r} empty'))
    start, stop = sim._coupling.span(sim.rcs)
    at = sim._eff
    sim._state = sim._state[:at + start] + tuple(burned) + sim._state[at + stop:]
    sim._offs = [(t, j) for t, j in sim._offs if firing[j]]
    switch(sim, firing)
