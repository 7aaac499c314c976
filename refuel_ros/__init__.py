"""refuel_ros: attitude dynamics of two docked spacecraft during propellant transfer."""
__version__ = '0.1.0'
