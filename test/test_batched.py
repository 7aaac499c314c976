"""Many adaptive runs at once (simulation/batched.py, issue 20): each run of a batch equals the
same run alone, bit for bit, in orbit with the mission environment (gravity gradient, drag,
SRP with either shadow model), for runs that differ in every kind of number a sweep varies
and whose flow stops and shadow crossings fall at different times.

Oracle: the run alone (Simulator.advance). Bit for bit, not to a tolerance: DOP853's step
control at rtol 1e-11 works at round-off, so a last-bit difference anywhere grows into a
different step sequence (about 1e-9 in the attitude after 300 s, measured); only the same
arithmetic gives the same run, on every CPU: dynamics/generic.py takes libm's exp, sin, ...
on arrays too (numpy's are SIMD code with other last bits on AVX-512 machines).
"""
import copy

import numpy as np
import pytest
from refuel_ros.scenario import load_scenario, scenario_data, scenario_from_dict
from refuel_ros.simulation import Simulator
from refuel_ros.simulation.batched import BatchFailed, advance_many, stackable
from refuel_ros.environment.orbit import R_EARTH
from refuel_ros.errors import SimulationError

ARRAYS = ('t', 'quaternion', 'omega', 'euler_321', 'mass', 'com', 'inertia', 'fuel',
          'flow_rate', 'transferred', 'angular_momentum', 'rotational_energy', 'position',
          'velocity', 'in_shadow')
DURATION = 2400.0  # s: 3 to 5 flow stops and shadow crossings per run, at different times


def _variants(shadow, count, seed):
    """Orbital Express in its orbit, the mission environment, count runs that differ in the
    flow, the masses, a body's size, the drag coefficient, the reflectivity, the epoch and
    where in the orbit they start (so they meet the shadow at different times)."""
    base = scenario_data(open(load_scenario('oe_astro_nextsat').source).read())
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        d = copy.deepcopy(base)
        d['transfer']['rate'] *= float(rng.uniform(0.8, 1.5))
        d['bodies'][0]['mass'] *= float(rng.uniform(0.9, 1.1))
        d['bodies'][1]['shape']['size'] = [float(s) for s in rng.uniform(0.8, 1.3, 3)]
        d['bodies'][1]['optical'] = {'specular': float(rng.uniform(0.0, 0.4)), 'diffuse': 0.4}
        d['environment']['drag'] = {'cd': float(rng.uniform(2.0, 2.6))}
        d['environment']['srp'] = {'shadow': shadow}
        d['orbit']['arg_latitude_deg'] = float(rng.uniform(100.0, 260.0))
        d['orbit']['epoch'] = f'2007-04-{1 + i:02d}T{3 * i:02d}:00:00Z'
        out.append(scenario_from_dict(d, f'variant {i}'))
    return out


def _alone(scenarios):
    out = []
    for scenario in scenarios:
        sim = Simulator(scenario)
        out.append((sim, sim.advance(DURATION, 1.0)))
    return out


def _together(scenarios, duration=DURATION):
    sims = [Simulator(s) for s in scenarios]
    return list(zip(sims, advance_many(sims, [duration] * len(sims), 1.0)))


def _same(a, b, label):
    (sim_a, tr_a), (sim_b, tr_b) = a, b
    for name in ARRAYS:
        assert np.array_equal(getattr(tr_a, name), getattr(tr_b, name)), (label, name)
    for source in tr_a.torques:
        assert np.array_equal(tr_a.torques[source], tr_b.torques[source]), (label, source)
    assert sim_a.events == sim_b.events, label
    assert sim_a.shadow_events == sim_b.shadow_events, label
    assert sim_a._state == sim_b._state and sim_a.t == sim_b.t, label


@pytest.fixture(scope='module', params=['conical', 'cylindrical'])
def runs(request):
    scenarios = _variants(request.param, 4, seed=7)
    return scenarios, _alone(scenarios), _together(scenarios)


def test_each_run_of_an_in_orbit_batch_is_its_run_alone_bit_for_bit(runs):
    scenarios, alone, together = runs
    for scenario, a, b in zip(scenarios, alone, together):
        _same(a, b, scenario.name)


def test_the_runs_meet_their_events_at_their_own_times(runs):
    """The batch holds what it is meant to test: every run crosses the shadow, and the
    crossings and flow stops differ from run to run (each run's own, above, exactly)."""
    _, alone, _ = runs
    crossings = [tuple(t for t, _ in sim.shadow_events) for sim, _ in alone]
    assert all(crossings) and len({c[0] for c in crossings}) == len(crossings)
    stops = [sim.events[0][0] for sim, _ in alone]
    assert len(set(stops)) == len(stops)


def test_a_runs_result_does_not_depend_on_its_companions():
    """The same run in batches of different companions and sizes, down to one (a batch
    narrows to its live runs as runs end: the last run left is a batch of one)."""
    scenarios = _variants('conical', 3, seed=11)
    first = _together(scenarios, 800.0)
    second = _together([scenarios[2], scenarios[0]], 800.0)
    _same(first[0], second[1], 'run 0')
    _same(first[2], second[0], 'run 2')
    _same(first[1], _together([scenarios[1]], 800.0)[0], 'run 1 in a batch of one')


def test_a_run_that_leaves_the_bounds_fails_the_batch_and_alone_says_why():
    """A run put 200 m above the ground, falling at 100 m/s, stops alone with its message;
    in a batch it fails the batch (the sweep then runs them one at a time,
    study/execute.py, and each says its own)."""
    scenarios = _variants('conical', 2, seed=3)

    def falling():
        sims = [Simulator(s) for s in scenarios]
        s = sims[1]._state
        r = np.array(s[8:11])
        down = r / np.linalg.norm(r)
        sims[1]._state = s[:8] + tuple(down * (R_EARTH + 200.0)) + tuple(-100.0 * down) \
            + s[14:]
        return sims
    with pytest.raises(BatchFailed):
        advance_many(falling(), [60.0, 60.0], 1.0)
    with pytest.raises(SimulationError, match='the orbit reached the ground'):
        falling()[1].advance(60.0, 1.0)


def test_runs_that_cannot_share_a_stack_are_named():
    with_orbit = Simulator(load_scenario('oe_astro_nextsat'))
    data = scenario_data(open(load_scenario('oe_astro_nextsat').source).read())
    data['environment']['drag'] = False
    without_drag = Simulator(scenario_from_dict(data, 'no drag'))
    assert stackable([with_orbit, Simulator(load_scenario('oe_astro_nextsat'))]) is None
    assert 'sources' in stackable([with_orbit, without_drag])
