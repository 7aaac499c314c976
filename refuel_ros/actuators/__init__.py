"""Actuators the controller commands (no ROS): reaction wheels (wheels.py)."""
