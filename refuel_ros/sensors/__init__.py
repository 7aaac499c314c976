"""Sensors a controller reads (no ROS): rate gyro and accelerometer (imu.py), star tracker
(star_tracker.py), seeded together (suite.py)."""
