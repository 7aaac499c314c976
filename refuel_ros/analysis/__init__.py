"""Turning logs into arrays, figures and comparisons (no ROS; matplotlib only to draw)."""
