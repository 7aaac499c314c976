"""Scenario files: schema (DESIGN.md §5), loading, validation with messages for people.

A scenario is YAML with ``version: 1``. Every key is checked: unknown keys, wrong types,
non-finite or out-of-range numbers, inconsistent tanks and singular inertia are reported as
``ScenarioError("<file>: <key path>: <problem>")``. Units are SI; angles are in degrees only in
keys ending in ``_deg`` and are stored here in radians.
"""
from ..errors import ScenarioError
from .builtin import builtin_names, load_scenario, read_text_file, scenario_dir
from .loader import parse_scenario, scenario_data, scenario_from_dict
from .model import (
    DEFAULT_SCENARIO, Attitude, Body, Environment, Hinge, Imu, Orbit, Panel, RcsThruster,
    Scenario, Sensors, Shape, SloshSpec, StarTracker, Tank, Thruster, Transfer, Wheel)

__all__ = ['Attitude', 'Body', 'DEFAULT_SCENARIO', 'Environment', 'Hinge', 'Imu', 'Orbit', 'Panel',
           'RcsThruster', 'Scenario', 'ScenarioError', 'Sensors', 'Shape', 'SloshSpec',
           'StarTracker', 'Tank', 'Thruster', 'Transfer', 'Wheel', 'builtin_names',
           'load_scenario', 'parse_scenario', 'read_text_file', 'scenario_data',
           'scenario_dir', 'scenario_from_dict']
