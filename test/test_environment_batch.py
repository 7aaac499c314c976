"""The environment over a batch of runs (issue 20): the single run's formulas take an (N,)
array for each number (dynamics/generic.py), and ``Environment.stacked`` joins runs whose
scenarios differ in their numbers (masses, sizes, drag coefficient, epoch, dipole, thrust).

Oracle: each run of the batch equals the same run evaluated alone, at states drawn so that
the batch holds runs in sunlight, in the shadow, in the penumbra and on both sides of the
atmosphere's bands. The arithmetic is the same; numpy's sin, exp and arccos may differ from
math's in the last bit, hence 1e-12 relative.
"""
import copy

import numpy as np
import pytest
from refuel_ros.environment.model import Environment
from refuel_ros.environment.orbit import R_EARTH
from refuel_ros.environment.sun import sun_position
from refuel_ros.dynamics.rotation import quat_to_matrix
from refuel_ros.scenario import load_scenario, scenario_data, scenario_from_dict
from refuel_ros.simulation import Simulator

RUNS = 48
PLUME = {'name': 'rcs', 'body': 'astro', 'position': [-1.8, 0.5, 0.0],
         'direction': [1.0, 0.3, 0.0], 'thrust': 5.0, 'exponent': 5.0, 'specular': 0.1,
         'schedule': [[0.0, 1e6]]}


def _variants(shadow, rng):
    """RUNS scenarios of Orbital Express with every source on, differing in their numbers."""
    base = scenario_data(open(load_scenario('oe_astro_nextsat').source).read())
    out = []
    for i in range(RUNS):
        d = copy.deepcopy(base)
        d['bodies'][1]['mass'] *= rng.uniform(0.8, 1.2)
        d['bodies'][1]['shape']['size'] = [float(s) for s in rng.uniform(0.8, 1.3, 3)]
        d['environment'] = {'gravity_gradient': True, 'plume': True,
                            'drag': {'cd': float(rng.uniform(2.0, 2.6)), 'cd_model': 'altitude'},
                            'srp': {'shadow': shadow},
                            'magnetic': {'dipole': [float(c) for c in rng.normal(0, 5, 3)]}}
        d['orbit']['epoch'] = f'2007-04-{1 + i % 28:02d}T{i % 24:02d}:00:00Z'
        d['thrusters'] = [dict(PLUME, thrust=float(rng.uniform(1.0, 10.0)))]
        out.append(scenario_from_dict(d, f'variant {i}'))
    return out


def _states(envs, rng, t):
    """Per run: (r, v, rows of R_NB, rows of I_C, com). Positions all around the Earth, and
    a third of them on the shadow's edge (penumbra, for the conical model)."""
    out = []
    for i, env in enumerate(envs):
        sun, _ = sun_position(env.epoch_jd + t / 86400.0)
        s = np.array(sun)
        radius = R_EARTH + rng.uniform(250e3, 1200e3)  # across several density bands
        if i % 3 == 0:
            p = np.cross(s, rng.normal(size=3))
            p /= np.linalg.norm(p)
            r = -np.sqrt(radius ** 2 - R_EARTH ** 2) * s + (R_EARTH + rng.uniform(-20e3, 20e3)) * p
        else:
            r = rng.normal(size=3)
            r *= radius / np.linalg.norm(r)
        v = np.cross(r, rng.normal(size=3))
        v *= 7.6e3 / np.linalg.norm(v)
        q = rng.normal(size=4)
        rows = quat_to_matrix(q / np.linalg.norm(q))
        a = rng.normal(size=(3, 3))
        inertia = a @ a.T * 300.0 + np.eye(3) * 500.0
        com = rng.normal(0.0, 0.3, 3)
        out.append((tuple(r), tuple(v), tuple(map(tuple, rows)), tuple(map(tuple, inertia)),
                    tuple(com)))
    return out


def _columns(values):
    """Per-run nested tuples -> the same nesting with an (N,) array at each leaf."""
    if isinstance(values[0], tuple):
        return tuple(_columns([v[k] for v in values]) for k in range(len(values[0])))
    return np.array(values, dtype=float)


@pytest.mark.parametrize('shadow', ['cylindrical', 'conical'])
def test_each_run_of_a_batch_is_the_run_alone(shadow):
    rng = np.random.default_rng(7)
    scenarios = _variants(shadow, rng)
    envs = [Simulator(s).environment for s in scenarios]
    t = 1234.5
    states = _states(envs, rng, t)
    alone = [env.evaluate(t, *state) for env, state in zip(envs, states)]
    forces, torques, shadows = Environment.stacked(envs).evaluate(
        t, *(_columns([s[k] for s in states]) for k in range(5)))
    lit = [1.0 - a[2] for a in alone]
    assert 0 < sum(x == 0.0 for x in lit) < RUNS and sum(x == 1.0 for x in lit) < RUNS
    if shadow == 'conical':
        assert any(0.0 < x < 1.0 for x in lit)  # the penumbra is in the batch
    for j, (f1, t1, s1) in enumerate(alone):
        assert shadows[j] == pytest.approx(s1, rel=1e-12, abs=1e-15)
        assert set(f1) == set(forces) == set(torques) == set(t1)
        for source in f1:
            for batch, one in ((forces, f1), (torques, t1)):
                got = np.array([np.broadcast_to(c, (RUNS,))[j] for c in batch[source]])
                want = np.array(one[source])
                scale = max(np.abs(want).max(), 1e-30)
                assert np.abs(got - want).max() <= 1e-12 * scale, (source, j, got, want)


def test_runs_that_differ_in_more_than_numbers_are_refused():
    a, b = (load_scenario(n) for n in ('oe_astro_nextsat', 'trmm_100'))
    envs = [Simulator(s).environment for s in (a, b)]
    with pytest.raises(ValueError, match='differ'):
        Environment.stacked(envs)


@pytest.mark.parametrize('name', ['oe_astro_nextsat', 'trmm_100_arrays', 'centaur_10'])
def test_the_samples_of_a_run_computed_at_once_equal_each_computed_alone(name):
    """A run without parts computes its output samples all at once (simulation/sampling.py):
    each equals the sample computed alone, on floats, to 1e-12 of its quantity's range."""
    from refuel_ros.dynamics.output import Trajectory
    from refuel_ros.simulation import sampling
    sim = Simulator(load_scenario(name))
    tr = sim.advance(3000.0, 10.0)  # across the shadow for the orbits here
    states = np.concatenate([tr.quaternion, tr.omega, tr.transferred[:, None], tr.position,
                             tr.velocity], axis=1)
    controls = np.zeros((len(tr), 3))
    at_once = sampling.trajectory(sim, tr.t, states, tr.flow_rate, controls)
    alone = Trajectory.from_samples([
        sampling.sample_of(sim, float(t), tuple(map(float, y)), float(r), (0.0, 0.0, 0.0))
        for t, y, r in zip(tr.t, states, tr.flow_rate)])
    assert 0.0 < alone.in_shadow.max() and alone.in_shadow.min() == 0.0
    for field in ('quaternion', 'omega', 'euler_321', 'mass', 'com', 'inertia', 'fuel',
                  'angular_momentum', 'rotational_energy', 'kinetic_energy', 'position',
                  'in_shadow'):
        a, b = getattr(at_once, field), getattr(alone, field)
        assert a.shape == b.shape, field
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1.0), field
    for maps in ('torques', 'forces'):
        for source, b in getattr(alone, maps).items():
            a = getattr(at_once, maps)[source]
            assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-30), (maps, source)
