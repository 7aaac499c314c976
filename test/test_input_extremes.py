"""Inputs at the edges of floating point: saturation without overflow, a fuzz over the input
rules, and the simulator's refusal to integrate into NaN (no ROS needed here)."""
import math
import random
from decimal import Decimal, getcontext

import pytest

from refuel_ros.commands import Commands, saturate
from refuel_ros.simulation import Simulator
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
    with pytest.raises(SimulationError, match='after t = 0 s: q_w, q_x, q_y not finite'):
        sim.step(0.01)
    assert sim.t == 0.0 and sim.omega[0] == 1e200  # the last finite state is kept
    sim = Simulator(two_tank())
    sim.set_state(omega=(1e200, 1e200, 0.0))
    with pytest.raises(SimulationError, match='nothing past this point is written'):
        sim.advance(10.0, 1.0)
    assert sim.t == 0.0 and all(math.isfinite(c) for c in sim.omega)


def _feather(data):
    """1 g bodies 1 km on a side, in drag at 100 km (found by the adversarial review)."""
    for body in data['bodies']:
        body.update(mass=1e-3, shape={'type': 'box', 'size': [1000.0] * 3})
    data['bodies'][0]['position'], data['bodies'][1]['position'] = [-500, 0, 0], [500, 0, 0]
    data['tanks'][0].update(capacity=1e-3, fuel=1e-3)
    data['tanks'][1].update(capacity=1e-3, fuel=0.0)
    data['transfer'].update(rate=0.0, max_rate=1e4, amount=1e-3)
    data['orbit'] = {'altitude': 100e3, 'inclination_deg': 35.0}
    data['environment'] = {'gravity_gradient': True, 'drag': {'cd': 10.0}, 'srp': True}
    return data


def _blowtorch(data):
    """Inside every validated range, yet no spacecraft: 1 kg bodies 1 km apart, and a 10 MN
    thruster on a 1 km lever arm firing for ever (its own reaction spins the stack up)."""
    for body in data['bodies']:
        body.update(mass=1.0, shape={'type': 'box', 'size': [1.0] * 3})
    data['bodies'][0]['position'], data['bodies'][1]['position'] = [-500, 0, 0], [500, 0, 0]
    for tank in data['tanks']:
        tank.update(model='point', position=[0.0, 0.0, 0.0])
    data['tanks'][0].update(capacity=1.0, fuel=1.0)
    data['tanks'][1].update(capacity=1.0, fuel=0.0)
    data['transfer'].update(rate=0.0, max_rate=1e4, amount=1.0)
    data['environment']['plume'] = True
    data['thrusters'] = [{'name': 't', 'body': data['bodies'][0]['name'],
                          'position': [-1000, 1000, 0], 'direction': [0, -1, 0],
                          'thrust': 1e7, 'exponent': 0.0, 'schedule': [[0, 1e9]]}]
    return data


def _trmm():
    import yaml

    from refuel_ros.scenario import load_scenario
    return yaml.safe_load(open(load_scenario('trmm_100').source))


def test_a_body_lighter_than_any_sail_is_refused():
    import yaml

    from refuel_ros.errors import ScenarioError
    from refuel_ros.scenario import parse_scenario
    with pytest.raises(ScenarioError, match=r'bodies\[0\].mass: .* at most 1000 m²/kg'):
        parse_scenario(yaml.safe_dump(_feather(_trmm())), '<feather>')


def test_a_state_no_spacecraft_reaches_stops_the_run_in_bounded_time():
    import time

    import yaml

    from refuel_ros.simulation import OMEGA_LIMIT
    from refuel_ros.scenario import parse_scenario
    scenario = parse_scenario(yaml.safe_dump(_blowtorch(_trmm())), '<blowtorch>')
    start = time.monotonic()
    sim = Simulator(scenario)
    with pytest.raises(SimulationError, match=f'beyond {OMEGA_LIMIT:g} rad/s'):
        for _ in range(10000):
            sim.step(0.01)
    assert max(abs(w) for w in sim.omega) <= OMEGA_LIMIT  # the last good state is kept
    with pytest.raises(SimulationError, match=f'beyond {OMEGA_LIMIT:g} rad/s'):
        Simulator(scenario).advance(100.0, 1.0)
    assert time.monotonic() - start < 60.0  # adaptive steps used to shrink for ever


def test_an_orbit_that_decays_into_the_ground_stops_the_run():
    from refuel_ros.environment.orbit import R_EARTH
    sim = Simulator(_orbiting_two_tank())
    r, v = sim._state[8:11], sim._state[11:14]
    sim._state = sim._state[:8] + tuple(c * (R_EARTH + 10.0) / math.sqrt(
        sum(x * x for x in r)) for c in r) + tuple(-c for c in v)  # 10 m up, flying down
    with pytest.raises(SimulationError, match='the orbit reached the ground'):
        for _ in range(1000):
            sim.step(0.01)


def _orbiting_two_tank():
    import yaml

    from refuel_ros.scenario import parse_scenario
    data = _trmm()
    data['environment'] = {}
    return parse_scenario(yaml.safe_dump(data), '<orbit only>')
