"""Inputs at the edges of floating point: saturation without overflow, a fuzz over the input
rules, and the simulator's refusal to integrate into NaN (no ROS needed here)."""
import math
import random
from decimal import Decimal, getcontext

import pytest

from refuel_ros.commands import Commands, saturate
from refuel_ros.dynamics import Simulator
from refuel_ros.errors import SimulationError

from helpers import two_tank

EXTREMES = [
    (1e308, 0.0, 0.0), (-1e308, 0.0, 0.0), (5e-324, 0.0, 0.0), (1e308, -1e308, 1e308),
    (-1e308, 1e308, -5e-324), (1.7976931348623157e308,) * 3, (5e-324, -5e-324, 5e-324),
    (1.3e154, 1.3e154, 0.0), (1e307, 1e-307, -1e307), (0.0, 0.0, 0.0),
]


def _exact_norm(values):
    getcontext().prec = 60
    return sum(Decimal(v) ** 2 for v in values).sqrt()


def _magnitude(rng):
    """A random float across every binade, subnormals included, or a non-finite one."""
    pick = rng.random()
    if pick < 0.05:
        return rng.choice([math.inf, -math.inf, math.nan])
    if pick < 0.1:
        return rng.choice([0.0, -0.0, 5e-324, -5e-324, 1.7976931348623157e308])
    return rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-323.0, 308.2)


@pytest.mark.parametrize('values', EXTREMES)
def test_saturation_keeps_direction_and_hits_the_limit_exactly(values):
    limit = 10.0
    out = saturate(values, limit)
    norm = _exact_norm(values)
    if norm <= limit:
        assert out == values
        return
    for v, o in zip(values, out):  # independent: exact decimal arithmetic, v * limit / |v|
        expected = float(Decimal(v) * Decimal(limit) / norm)
        assert o == pytest.approx(expected, rel=1e-15, abs=1e-300)
    assert float(_exact_norm(out)) == pytest.approx(limit, rel=1e-15)


def test_fuzz_saturation_against_exact_arithmetic():
    rng = random.Random(8)
    for _ in range(20000):
        values = tuple(_magnitude(rng) for _ in range(3))
        if not all(math.isfinite(v) for v in values):
            continue
        limit = 10.0 ** rng.uniform(-6.0, 6.0)
        out = saturate(values, limit)
        assert all(math.isfinite(o) for o in out), values
        assert float(_exact_norm(out)) <= limit * (1.0 + 4e-16), values


def test_fuzz_over_the_input_rules_keeps_the_state_finite():
    """Random finite and non-finite triples and flow commands across every magnitude: each is
    counted as applied, saturated or rejected, and the integrated state stays finite."""
    rng = random.Random(11)
    sim = Simulator(two_tank())
    commands = Commands(sim, max_torque=10.0, control_timeout=1.0, lockstep=False)
    sent = 0
    for _ in range(3000):
        values = tuple(_magnitude(rng) for _ in range(3))
        commands.torque('stack', values, 0)
        commands.flow(_magnitude(rng))
        sent += 1
        sim.step(0.01)
        assert all(math.isfinite(c) for c in sim.omega) and math.isfinite(sim.transferred)
        assert math.sqrt(sum(c * c for c in sim.control_torque)) <= 10.0 * (1 + 1e-15)
    assert commands.rejected['non_finite_torque'] > 0
    assert commands.adjusted['torque_saturated'] > 0
    assert commands.rejected['non_finite_flow'] > 0 and commands.adjusted['flow_clamped'] > 0


def test_state_that_leaves_floating_point_stops_the_run_with_a_clear_error():
    """ω ≈ 1e200 rad/s passes every input check (finite) but ω × Iω overflows in one step."""
    sim = Simulator(two_tank())
    sim.set_state(omega=(1e200, 1e200, 0.0))
    with pytest.raises(SimulationError, match='left floating point after t = 0 s'):
        sim.step(0.01)
    sim = Simulator(two_tank())
    sim.set_state(omega=(1e200, 1e200, 0.0))
    with pytest.raises(SimulationError, match='nothing non-finite is written'):
        sim.advance(10.0, 1.0)
    assert sim.t == 0.0 and all(math.isfinite(c) for c in sim.omega)  # the last finite state
