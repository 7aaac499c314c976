"""The floor of the house: variable-mass attitude dynamics of the docked stack, numpy and
scipy only. It imports nothing else of refuel_ros; the Simulator that composes it with the
environment, actuators and sensors is refuel_ros.simulation (docs/design.md)."""
