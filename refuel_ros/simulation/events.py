"""The flow's stop at a tank limit or at the scenario's amount: x is set to the bound
exactly, the flow stops (an impulse where the line or the slosh masses carry momentum) and
the event is logged."""
from . import impulses


def stop_at_bound(sim, rate, t):
    """The flow just reached its limit at t (it ran at rate kg/s)."""
    bound = sim.limits.high if rate > 0.0 else sim.limits.low
    sim._state = sim._state[:7] + (bound,) + sim._state[8:]
    impulses.jump(sim, -rate)
    sim.events.append((t, sim.flow_stop_reason or sim.limits.reason(rate)))
