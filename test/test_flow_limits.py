"""Flow commands: clamping to the scenario's limits and stopping at tank limits."""
import math

import pytest

from refuel_ros.simulation import Simulator
from refuel_ros.errors import InputError

from helpers import two_tank


def test_command_is_clamped_to_scenario_rate_limits():
    sim = Simulator(two_tank(rate=1.0))  # max_rate 10, min_rate 0
    assert sim.set_flow_rate(25.0) == 10.0
    assert sim.set_flow_rate(-3.0) == 0.0
    assert sim.flow_rate == 0.0


def test_non_finite_flow_and_torque_are_rejected_and_state_kept():
    sim = Simulator(two_tank(rate=1.0))
    for bad in (math.nan, math.inf):
        with pytest.raises(InputError, match='flow rate must be finite'):
            sim.set_flow_rate(bad)
    with pytest.raises(InputError, match='control torque'):
        sim.set_control_torque((0.0, math.nan, 0.0))
    with pytest.raises(InputError, match='control torque'):
        sim.set_control_torque((1.0, 2.0))
    assert sim.flow_command == 1.0 and sim.control_torque == (0.0, 0.0, 0.0)


def test_full_receiver_stops_the_flow_and_says_why():
    sim = Simulator(two_tank(800.0, 200.0, rate=5.0, capacity=250.0))
    sim.run_fixed(20.0, 0.1, 1.0)
    assert sim.fuel[1] == 250.0
    assert sim.flow_rate == 0.0
    assert sim.flow_stop_reason == 'receiver full'
    assert sim.events[0] == (pytest.approx(10.0, abs=1e-12), 'receiver full')


def test_reverse_flow_needs_a_negative_min_rate():
    sim = Simulator(two_tank(rate=0.0, min_rate=-2.0))
    assert sim.set_flow_rate(-5.0) == -2.0
    sim.run_fixed(10.0, 0.5, 10.0)
    assert sim.transferred == pytest.approx(-20.0, rel=1e-12)


def test_flow_rate_can_change_every_step():
    sim = Simulator(two_tank(rate=0.0))
    for k in range(10):
        sim.set_flow_rate(0.1 * k)
        sim.step(1.0)
    assert sim.transferred == pytest.approx(sum(0.1 * k for k in range(10)), rel=1e-12)
