"""From a scenario to the stack's mass model and the limits of the propellant flow."""
import math
from dataclasses import dataclass

import numpy as np

from .mass import MassModel, box_inertia, cylinder_inertia, sphere_inertia


def shape_inertia(shape, mass):
    """Central inertia (3, 3) kg·m² of a Shape carrying mass kg spread uniformly."""
    if shape.kind == 'box':
        return box_inertia(mass, shape.size)
    if shape.kind == 'cylinder':
        return cylinder_inertia(mass, shape.radius, shape.length, shape.axis)
    return np.zeros((3, 3))


def tank_unit_inertia(tank, bodies):
    """Central inertia per kilogram of propellant (m²) for a tank model."""
    if tank.model == 'sphere':
        return sphere_inertia(1.0, tank.radius)
    if tank.model == 'uniform':
        host = next(b for b in bodies if b.name == tank.body)
        return shape_inertia(host.shape, 1.0)
    return np.zeros((3, 3))


def mass_model(scenario):
    """The MassModel (dry parts + tanks) of a Scenario."""
    bodies = scenario.bodies
    return MassModel(
        dry_mass=np.array([b.mass for b in bodies]),
        dry_position=np.array([b.position for b in bodies], dtype=float),
        dry_inertia=np.array([shape_inertia(b.shape, b.mass) for b in bodies]),
        tank_position=np.array([t.position for t in scenario.tanks], dtype=float),
        tank_unit_inertia=np.array([tank_unit_inertia(t, bodies) for t in scenario.tanks]))


def transfer_bounds(scenario):
    """(x_min, x_max) kg: how far the net transferred mass x may go in each direction."""
    tr = scenario.transfer
    donor = scenario.tanks[scenario.tank_index(tr.source)]
    receiver = scenario.tanks[scenario.tank_index(tr.target)]
    high = min(donor.fuel, receiver.capacity - receiver.fuel, tr.amount)
    low = 0.0
    if tr.min_rate < 0.0:
        low = -min(receiver.fuel, donor.capacity - donor.fuel, tr.amount)
    return low, high


@dataclass(frozen=True)
class FlowLimits:
    """Rate limits (kg/s) and transferred-mass bounds (kg) of the scenario's transfer."""

    min_rate: float
    max_rate: float
    low: float
    high: float
    high_reason: str
    low_reason: str

    @classmethod
    def from_scenario(cls, scenario):
        tr = scenario.transfer
        donor = scenario.tanks[scenario.tank_index(tr.source)]
        receiver = scenario.tanks[scenario.tank_index(tr.target)]
        low, high = transfer_bounds(scenario)
        reasons = {donor.fuel: 'donor empty', receiver.capacity - receiver.fuel: 'receiver full',
                   tr.amount: 'amount transferred'}
        back = {receiver.fuel: 'receiver empty', donor.capacity - donor.fuel: 'donor full',
                tr.amount: 'amount returned'}
        return cls(tr.min_rate, tr.max_rate, low, high, reasons[high],
                   back.get(-low, 'reverse flow not allowed'))

    def clamp(self, rate):
        """Command (kg/s) clamped to [min_rate, max_rate]."""
        return min(max(rate, self.min_rate), self.max_rate)

    def applied(self, rate, x):
        """Flow that can actually run at transferred mass x: 0 against a reached bound."""
        rate = self.clamp(rate)
        if (rate > 0.0 and x >= self.high) or (rate < 0.0 and x <= self.low):
            return 0.0
        return rate

    def time_to_bound(self, rate, x):
        """Seconds until x reaches the bound it flows toward (inf when not flowing)."""
        if rate > 0.0:
            return (self.high - x) / rate
        if rate < 0.0:
            return (self.low - x) / rate
        return math.inf

    def bound_reached(self, rate, x):
        """Why a flow of rate cannot run at x, or None if it can."""
        rate = self.clamp(rate)
        if rate > 0.0 and x >= self.high:
            return self.high_reason
        if rate < 0.0 and x <= self.low:
            return self.low_reason
        return None
