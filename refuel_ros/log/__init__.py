"""rosbag2-compatible MCAP logs, written and read without rclpy (DESIGN.md §4)."""
from .bag import BagReader, BagWriter
from .offline import write_trajectory

__all__ = ['BagReader', 'BagWriter', 'write_trajectory']
