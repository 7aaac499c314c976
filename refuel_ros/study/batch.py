"""Which runs of a sweep are batched: simulation/batched.py integrates many adaptive runs at
once, each with its own steps, events and samples, so that each equals its run alone bit for
bit; this module says which sweeps it takes (the rest run one at a time)."""
from ..sensors.suite import SensorSuite
from ..simulation import batched
from ..simulation.batched import BatchFailed, advance_many, stackable  # noqa: F401


def unbatchable(sim, loop=None, step=None):
    """Why the run of Simulator sim cannot join a batch (a short phrase), or None."""
    if loop:
        return 'a controller in the loop'
    if step:
        return 'a fixed --step, and the batch is adaptive'
    if SensorSuite(sim.scenario.sensors).present:
        return 'sensors'
    return batched.unbatchable(sim)
