"""Which runs of a sweep are batched: simulation/batched.py integrates many adaptive runs at
once, each with its own steps, events and samples, and study/closed_loop.py many closed
loops (ideal torque, true state), so that each equals its run alone bit for bit; this
module says which sweeps they take (the rest run one at a time)."""
from ..sensors.suite import SensorSuite
from ..simulation import batched
from ..simulation.batched import BatchFailed, advance_many, stackable  # noqa: F401
from .closed_loop import run_loops, unbatchable_loop  # noqa: F401


def unbatchable(sim, loop=None, step=None):
    """Why the run of Simulator sim cannot join a batch (a short phrase), or None."""
    if loop:
        why = unbatchable_loop(loop)
        if why:
            return why
    elif step:
        return 'a fixed --step without a controller, and that batch is adaptive'
    if SensorSuite(sim.scenario.sensors).present:
        return 'sensors'
    return batched.unbatchable(sim)
