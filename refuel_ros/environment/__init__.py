"""Orbit and environment of the stack (numpy only, no ROS)."""
