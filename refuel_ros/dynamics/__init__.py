"""Variable-mass attitude dynamics of the docked stack (numpy/scipy only, no ROS)."""

__all__ = ['Simulator', 'Trajectory']


def __getattr__(name):
    # Lazy, so that refuel_ros.environment can use dynamics.rotation without an import cycle.
    if name == 'Simulator':
        from .simulator import Simulator
        return Simulator
    if name == 'Trajectory':
        from .output import Trajectory
        return Trajectory
    raise AttributeError(name)
