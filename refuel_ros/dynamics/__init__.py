"""Variable-mass attitude dynamics of the docked stack (numpy/scipy only, no ROS)."""
from .output import Trajectory
from .simulator import Simulator

__all__ = ['Simulator', 'Trajectory']
