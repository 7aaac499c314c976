"""Events within a step: the flow's stop at a tank limit or at the scenario's amount (x is
set to the bound exactly, the flow stops, an impulse where the parts carry momentum, and the
event is logged), and the switches of the parts that switch in time (``sim._switching``:
objects with ``next_switch(sim)`` and ``switches(sim)``, as simulation/thrusting.py)."""
import math

from . import impulses


def next_switch(sim):
    """Sim time of the next switch of any part (inf for none)."""
    return min((s.next_switch(sim) for s in sim._switching), default=math.inf)


def switches(sim):
    """Apply the switches due now."""
    for s in sim._switching:
        s.switches(sim)


def stop_at_bound(sim, rate, t):
    """The flow just reached its limit at t (it ran at rate kg/s)."""
    bound = sim.limits.high if rate > 0.0 else sim.limits.low
    sim._state = sim._state[:7] + (bound,) + sim._state[8:]
    impulses.jump(sim, -rate)
    sim.events.append((t, sim.flow_stop_reason or sim.limits.reason(rate)))
