"""Many closed loops at once (study/closed_loop.py on simulation/batched_fixed.py, issue 20):
the example controller, ideal torque on the true state, RK4 at fixed steps. Each run of a
batch equals the same run alone (runs.simulate, the loop of ``refuel simulate --controller
pd``) bit for bit: every output sample, every torque, the control effort, the flow stops
and the final state, in orbit with the mission environment and torque-free, for runs whose
flows stop at different times inside a step and whose torques saturate or not.

Oracle: the run alone. Bit for bit, because the batch is meant to be the same arithmetic
(the same functions on (N,) arrays), and anything else would be a second formula.
"""
import copy
import csv

import numpy as np
import pytest
from refuel_ros.commands import saturate
from refuel_ros.control.gnc import PD_DEFAULTS
from refuel_ros.control.pd import PdLaw
from refuel_ros.dynamics.generic import pow_half
from refuel_ros.runs import simulate
from refuel_ros.scenario import load_scenario, scenario_data, scenario_from_dict
from refuel_ros.simulation import Simulator
from refuel_ros.study.cases import torque_free
from refuel_ros.study.closed_loop import run_loops

ARRAYS = ('t', 'quaternion', 'omega', 'euler_321', 'mass', 'com', 'inertia', 'fuel',
          'flow_rate', 'transferred', 'angular_momentum', 'rotational_energy', 'position',
          'velocity', 'in_shadow')
STEP = 0.1


def _loop(kp=PD_DEFAULTS['kp'], limit=0.02):
    return {'controller': 'pd', 'actuator': 'torque', 'feedback': 'truth', 'kp': kp,
            'kd': PD_DEFAULTS['kd'], 'k_null': PD_DEFAULTS['k_null'], 'control_hz': 10.0,
            'max_control_torque': limit}


def _variants(count, seed, free=False, amount=5.0):
    """Orbital Express, count runs that differ in the flow (5 kg moved: it stops at 100 to
    250 s, inside a step), the masses, the drag coefficient and the initial rates."""
    base = scenario_data(open(load_scenario('oe_astro_nextsat').source).read())
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        d = copy.deepcopy(base)
        d['transfer']['amount'] = amount
        d['transfer']['rate'] = float(rng.uniform(0.02, 0.05))
        d['bodies'][0]['mass'] *= float(rng.uniform(0.9, 1.1))
        d['environment']['drag'] = {'cd': float(rng.uniform(2.0, 2.6))}
        d['attitude']['angular_velocity'] = [float(w) for w in rng.normal(0.0, 0.01, 3)]
        scenario = scenario_from_dict(d, f'variant {i}')
        out.append(torque_free(scenario) if free else scenario)
    return out


def _alone(scenario, duration, loop, step=STEP):
    sim = Simulator(scenario)
    return sim, simulate(sim, duration, 1.0, step, 1e-11, lambda d, t: None, loop)


def _same(a, b, label):
    (sim_a, run_a), (sim_b, run_b) = a, b
    tr_a, tr_b = run_a.trajectory, run_b.trajectory
    for name in ARRAYS:
        assert np.array_equal(getattr(tr_a, name), getattr(tr_b, name)), (label, name)
    for source in tr_a.torques:
        assert np.array_equal(tr_a.torques[source], tr_b.torques[source]), (label, source)
    assert run_a.effort.values() == run_b.effort.values(), label
    assert sim_a.events == sim_b.events, label
    assert sim_a._state == sim_b._state and sim_a.t == sim_b.t, label


@pytest.fixture(scope='module', params=['in orbit', 'torque-free', 'in orbit, adaptive'])
def runs(request):
    """Five runs of each kind; adaptively (each period its own DOP853 solve, as alone) a
    shorter transfer: 1 kg, stopping at 20 to 50 s."""
    free, adaptive = 'torque-free' in request.param, 'adaptive' in request.param
    step = None if adaptive else STEP
    scenarios = _variants(5, seed=5, free=free, amount=1.0 if adaptive else 5.0)
    start = 60.0 if adaptive else 300.0
    durations = [start + 7.3 * i for i in range(len(scenarios))]  # each ends on its own
    loop = _loop(kp=0.0 if free else PD_DEFAULTS['kp'])
    sims = [Simulator(s) for s in scenarios]
    together = list(zip(sims, run_loops(sims, durations, 1.0, step, loop, live_min=1)))
    alone = [_alone(s, d, loop, step) for s, d in zip(scenarios, durations)]
    return scenarios, alone, together


def test_each_closed_loop_of_a_batch_is_its_run_alone_bit_for_bit(runs):
    scenarios, alone, together = runs
    for scenario, a, b in zip(scenarios, alone, together):
        _same(a, b, scenario.name)


def test_the_batch_holds_what_it_tests(runs):
    """Every run's flow stops, each at its own time and not on the step grid, and the
    torques are saturated in some periods and not in others."""
    _, alone, _ = runs
    stops = [sim.events[0][0] for sim, _ in alone]
    assert len(set(stops)) == len(stops)
    assert all(abs(t / STEP - round(t / STEP)) > 1e-6 for t in stops)  # off the grid
    norms = np.concatenate([np.linalg.norm(run.trajectory.torques['control'], axis=1)
                            for _, run in alone])
    saturated = norms > 0.02 * (1 - 1e-12)
    assert saturated.any() and (~saturated).any()
    assert norms.max() == pytest.approx(0.02, rel=1e-12)


def test_a_closed_loop_does_not_depend_on_its_companions():
    scenarios = _variants(3, seed=9)
    loop = _loop()

    def together(chosen, durations):
        sims = [Simulator(s) for s in chosen]
        return list(zip(sims, run_loops(sims, durations, 1.0, STEP, loop, live_min=1)))
    first = together(scenarios, [60.0, 45.0, 30.0])
    second = together([scenarios[2], scenarios[0]], [30.0, 60.0])
    _same(first[0], second[1], 'run 0')
    _same(first[2], second[0], 'run 2')
    _same(first[1], together([scenarios[1]], [45.0])[0], 'run 1 in a batch of one')


@pytest.mark.parametrize('step', [STEP, None])
def test_runs_left_few_in_a_batch_go_on_alone_as_they_were(step):
    """Once fewer than LIVE_MIN (8) runs are live, each goes on alone from where it is (its
    law's target, its effort so far): nine runs, two ending at 20 s, the rest later, each
    the run alone bit for bit; a long run no longer steps on as a batch of one."""
    scenarios = _variants(9, seed=13)
    durations = [20.0, 20.0] + [30.0 + 1.3 * i for i in range(7)]
    loop = _loop()
    sims = [Simulator(s) for s in scenarios]
    together = list(zip(sims, run_loops(sims, durations, 1.0, step, loop)))
    for i, (scenario, duration) in enumerate(zip(scenarios, durations)):
        _same(_alone(scenario, duration, loop, step), together[i], f'run {i}')
    few = [Simulator(s) for s in scenarios[:2]]  # too few from the start: alone at once
    for i, run in enumerate(run_loops(few, durations[:2], 1.0, step, loop)):
        _same(_alone(scenarios[i], durations[i], loop, step), (few[i], run), f'few {i}')


def test_the_law_and_the_saturation_on_arrays_are_each_runs_own():
    """The functions the batch shares with the single run, on arrays, against each element
    taken alone on floats: the PD law (its target the first attitude, per run), the norm
    saturation (zero, under and over the limit) and pow_half (x ** 0.5 on a float)."""
    rng = np.random.default_rng(2)
    q = rng.normal(size=(4, 50))
    w = rng.normal(0.0, 0.01, size=(3, 50))
    arrays, floats = PdLaw(2.0, 200.0), [PdLaw(2.0, 200.0) for _ in range(50)]
    for _ in range(2):  # the first call sets the targets; the second acts on them
        got = arrays.torque(tuple(q), tuple(w))
        for j, law in enumerate(floats):
            assert tuple(c[j] for c in got) == law.torque(tuple(q[:, j]), tuple(w[:, j]))
        q = q + rng.normal(0.0, 0.1, size=q.shape)
    torque = rng.normal(0.0, 1.0, size=(3, 50))
    torque[:, 0] = 0.0
    limited = saturate(tuple(torque), 1.0)
    for j in range(50):
        assert tuple(c[j] for c in limited) == saturate(tuple(torque[:, j]), 1.0)
    assert any(np.linalg.norm(torque, axis=0) < 1.0) and any(np.linalg.norm(torque, axis=0) > 1)
    x = rng.uniform(0.0, 4.0, 20000)
    assert np.array_equal(pow_half(x), np.array([v ** 0.5 for v in x.tolist()]))


def _sweep(out, step, *extra):
    from refuel_ros.cli import main
    return main(['sweep', 'oe_astro_nextsat', '--out', str(out), '--samples', '10',
                 '--seed', '4', '--duration', '20' if step else '8', '--baseline',
                 '--workers', '1',
                 '--vary', 'attitude.angular_velocity.1=normal(0.01,0.002)',
                 '--vary', 'transfer.rate=uniform(0.005,0.02)',
                 '--controller', 'pd', '--max-control-torque', '0.05',
                 *(['--step', step] if step else []), *extra])


@pytest.mark.parametrize('step', ['0.1', None])
def test_a_closed_loop_sweep_is_batched_and_its_rows_are_those_of_runs_alone(tmp_path,
                                                                             capsys, step):
    """``refuel sweep --controller pd``, at fixed steps and adaptively: 10 runs and their
    baselines in one batch, the summary byte for byte that of the runs one at a time
    (--batch 1)."""
    assert _sweep(tmp_path / 'batched', step) == 0
    assert '(10 batched, 0 one at a time, 0 failed)' in capsys.readouterr().out
    assert _sweep(tmp_path / 'alone', step, '--batch', '1') == 0
    assert '(0 batched, 10 one at a time, 0 failed)' in capsys.readouterr().out
    a, b = ((tmp_path / d / 'summary.csv').read_bytes() for d in ('batched', 'alone'))
    assert a == b and b'effort_torque_integral_nms' in a


def test_a_draw_too_short_for_a_control_period_fails_alone_in_a_batched_sweep(
        tmp_path, capsys):
    """Each run's own duration (its transfer + 10 %) is checked against the control period
    before the batch: a draw shorter than one period is that run's error row, and the
    others run batched (before, the error left the batch and ended the whole sweep)."""
    from refuel_ros.cli import main
    status = main(['sweep', 'oe_astro_nextsat', '--out', str(tmp_path), '--samples', '40',
                   '--seed', '3', '--vary', 'transfer.amount=uniform(0.0001,0.003)',
                   '--controller', 'pd', '--step', '0.1', '--workers', '1'])
    rows = list(csv.DictReader(open(tmp_path / 'summary.csv', newline='')))
    short = [r for r in rows if r['status'] != 'ok']
    assert status == 0 and 0 < len(short) < len(rows) - 16
    assert all('shorter than one control period' in r['status'] for r in short)
    assert f'({len(rows) - len(short)} batched' in capsys.readouterr().out
