"""refuel sweep as a study tool (issue 12): the torque-free ratio of every mission case, batched
runs against single ones, seeded Monte Carlo, Dask against local workers, Ctrl-C."""
import csv
import filecmp
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import two_tank
from refuel_ros.cli import main
from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.output import _ARRAYS
from refuel_ros.dynamics.stack import mass_model
from refuel_ros.progress import Progress
from refuel_ros.runs import default_duration, run_simulation
from refuel_ros.scenario import load_scenario
from refuel_ros.study import batch, spec
from refuel_ros.study.cases import MISSION_CASES, torque_free
from refuel_ros.study.execute import Base, Settings, Unit, run_unit

BOUND_S = 120


def _table(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _final_inertia(scenario):
    """I_C after the scenario's full transfer, from its mass model alone."""
    model = mass_model(scenario)
    fuel = np.array([t.fuel for t in scenario.tanks])
    tr = scenario.transfer
    moved = min(tr.amount if tr.amount is not None else np.inf,
                fuel[scenario.tank_index(tr.source)])
    start = model.properties(fuel).inertia
    fuel[scenario.tank_index(tr.source)] -= moved
    fuel[scenario.tank_index(tr.target)] += moved
    return start, model.properties(fuel).inertia


@pytest.fixture(scope='module')
def mission_runs():
    """Every mission case torque-free, batched together and one by one."""
    scenarios = [torque_free(load_scenario(name)) for name in MISSION_CASES]
    durations = [default_duration(s) for s in scenarios]
    batched = batch.advance_many([Simulator(s) for s in scenarios], durations, 1.0)
    single = []
    for s, d in zip(scenarios, durations):
        sim = Simulator(s)
        single.append((run_simulation(sim, d, 1.0, None, 1e-11, lambda a, b: None), sim))
    return scenarios, batched, single


def test_torque_free_rates_end_at_the_inertia_ratio_in_every_mission_case(mission_runs):
    """PHYSICS.md §1.9: the stacks are axisymmetric about x and spin about y and z, so
    d(I_ii ω_i)/dt = 0 and ω_i(T)/ω_i(0) = I_ii(0)/I_ii(T), with I(0) and I(T) from the
    mass model at the first and last fill (not from the run)."""
    scenarios, batched, single = mission_runs
    for scenario, tb, (ts, _) in zip(scenarios, batched, single):
        start, end = _final_inertia(scenario)
        for tr in (tb, ts):
            for k in (1, 2):
                ratio = tr.omega[-1, k] / tr.omega[0, k]
                assert ratio == pytest.approx(start[k, k] / end[k, k], rel=1e-8, abs=0), \
                    (scenario.name, k)
            assert tr.omega[-1, 0] == 0.0


def test_batched_runs_equal_single_runs_case_by_case(mission_runs):
    """Every output array of the batch against the single run's, at every sample: bit for
    bit (each run of the batch takes its own steps with the single run's arithmetic,
    simulation/batched.py), the samples at the instants the flow stops included."""
    scenarios, batched, single = mission_runs
    for scenario, tb, (ts, sim) in zip(scenarios, batched, single):
        assert len(tb) == len(ts) and np.array_equal(tb.t, ts.t)
        for name in _ARRAYS:
            assert np.array_equal(getattr(ts, name), getattr(tb, name)), (scenario.name, name)
        for source in ts.torques:
            assert np.array_equal(ts.torques[source], tb.torques[source]), source


def test_batched_stop_events_match_single_runs(mission_runs):
    scenarios, batched, single = mission_runs
    sims = [Simulator(s) for s in scenarios]
    batch.advance_many(sims, [default_duration(s) for s in scenarios], 1.0)
    for sim, (_, alone) in zip(sims, single):
        assert sim.events == alone.events and sim.events


def test_a_batch_no_run_is_integrated_more_loosely_than_alone():
    """A slow run batched with a fast one keeps its accuracy (both end at the torque-free
    closed form): each run takes its own steps."""
    slow, fast = two_tank(rate=0.01, amount=5.0), two_tank(rate=50.0, amount=500.0,
                                                           omega=(0.0, 0.5, 0.0))
    sims = [Simulator(slow), Simulator(fast)]
    out = batch.advance_many(sims, [600.0, 12.0], 1.0)
    for scenario, tr in zip((slow, fast), out):
        start, end = _final_inertia(scenario)
        expected = start[1, 1] / end[1, 1]
        assert tr.omega[-1, 1] / tr.omega[0, 1] == pytest.approx(expected, rel=1e-9)


def test_the_sweep_falls_back_to_single_runs_and_says_so(tmp_path, capsys):
    assert main(['sweep', 'centaur_10_slosh', '--set', 'transfer.rate=0.05,0.1',
                 '--duration', '30', '--out', str(tmp_path), '--workers', '1']) == 0
    assert 'one at a time: parts moving inside, slosh' in capsys.readouterr().err
    assert [r['status'] for r in _table(tmp_path / 'summary.csv')] == ['ok', 'ok']


def _mc(out, seed, *extra):
    return main(['sweep', 'centaur_10', '--out', str(out), '--set', 'orbit=null',
                 '--set', 'environment=null', '--set', 'attitude.frame=eci',
                 '--samples', '6', '--seed', str(seed), '--duration', '200', '--rate', '0.1',
                 '--vary', 'attitude.angular_velocity.1=normal(0.01,0.002)',
                 '--vary', 'bodies.1.mass=uniform(2000,2200)', *extra])


@pytest.mark.process
def test_a_seeded_monte_carlo_repeats_and_another_seed_differs(tmp_path):
    assert _mc(tmp_path / 'a', 7, '--workers', '1') == 0
    assert _mc(tmp_path / 'b', 7, '--workers', '2', '--batch', '4') != 2
    assert _mc(tmp_path / 'c', 8, '--workers', '1') == 0
    a, c = _table(tmp_path / 'a' / 'summary.csv'), _table(tmp_path / 'c' / 'summary.csv')
    assert filecmp.cmp(tmp_path / 'a' / 'summary.csv', tmp_path / 'c' / 'summary.csv',
                       shallow=False) is False
    assert len(a) == len(c) == 6 and all(r['status'] == 'ok' for r in a + c)
    assert _mc(tmp_path / 'a2', 7, '--workers', '2') == 0  # the same units on 2 workers
    assert filecmp.cmp(tmp_path / 'a' / 'summary.csv', tmp_path / 'a2' / 'summary.csv',
                       shallow=False)
    assert filecmp.cmp(tmp_path / 'a' / 'summary.md', tmp_path / 'a2' / 'summary.md',
                       shallow=False)
    drawn = [float(r['bodies.1.mass']) for r in a]
    assert all(2000.0 <= m <= 2200.0 for m in drawn) and len(set(drawn)) == 6


def test_monte_carlo_draws_follow_their_laws_and_repeat_for_every_set_value():
    base = load_scenario('oe_astro_nextsat')
    plan = spec.plan(base, ['transfer.rate=0.01,0.02'],
                     ['attitude.angular_velocity.1=normal(0.01,0.001)',
                      'orbit.altitude=uniform(480e3,500e3)'], samples=4000, seed=3)
    assert len(plan.runs) == 8000
    w = np.array([dict(r)['attitude.angular_velocity.1'] for r in plan.runs[:4000]])
    h = np.array([dict(r)['orbit.altitude'] for r in plan.runs[:4000]])
    assert abs(w.mean() - 0.01) < 4 * 0.001 / np.sqrt(4000)
    assert np.std(w) == pytest.approx(0.001, rel=0.05)
    assert h.min() >= 480e3 and h.max() <= 500e3 and np.mean(h) == pytest.approx(490e3,
                                                                                 rel=1e-3)
    second = np.array([dict(r)['attitude.angular_velocity.1'] for r in plan.runs[4000:]])
    assert np.array_equal(w, second)  # common random numbers across --set values
    assert plan.scenario(5).orbit.semi_major_axis > 6.8e6  # 480e3 parsed as a number


@pytest.mark.process
def test_dask_local_cluster_gives_the_local_table(tmp_path):
    """A real dask.distributed LocalCluster (two worker processes) against local processes:
    byte-identical summary.csv and summary.md, batched units and single-run units alike."""
    distributed = pytest.importorskip('distributed')
    args = ['--batch', '3', '--baseline']
    assert _mc(tmp_path / 'local', 11, '--workers', '2', *args) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host='127.0.0.1') as cluster:
        assert _mc(tmp_path / 'dask', 11, '--scheduler', cluster.scheduler_address,
                   *args) == 0
        env = ['sweep', 'oe_astro_nextsat', '--set', 'transfer.rate=0.01,0.03',
               '--duration', '60', '--rate', '0.1']
        assert main(env + ['--out', str(tmp_path / 'env_dask'), '--scheduler',
                           cluster.scheduler_address]) == 0
    assert main(env + ['--out', str(tmp_path / 'env_local'), '--workers', '2']) == 0
    for a, b in (('local', 'dask'), ('env_local', 'env_dask')):
        for name in ('summary.csv', 'summary.md'):
            assert filecmp.cmp(tmp_path / a / name, tmp_path / b / name, shallow=False), name
    rows = _table(tmp_path / 'dask' / 'summary.csv')
    assert len(rows) == 6 and float(rows[0]['attitude_dev_max_rad']) > 0.0


def test_an_unreachable_scheduler_is_one_clear_line(tmp_path, capsys, monkeypatch):
    pytest.importorskip('distributed')
    from refuel_ros.study import sweep
    monkeypatch.setattr(sweep, 'CONNECT_TIMEOUT_S', 1)  # the refusal waits out the retries
    assert main(['sweep', 'centaur_10', '--duration', '5', '--out', str(tmp_path / 'x'),
                 '--scheduler', 'tcp://127.0.0.1:9']) == 2
    err = capsys.readouterr().err
    assert 'cannot connect' in err and err.count('\n') <= 2


def test_draws_that_make_no_spacecraft_are_rows_with_a_reason(tmp_path):
    assert main(['sweep', 'centaur_10', '--out', str(tmp_path), '--set', 'orbit=null',
                 '--set', 'environment=null', '--set', 'attitude.frame=eci',
                 '--duration', '20', '--samples', '40', '--seed', '1', '--workers', '1',
                 '--vary', 'bodies.1.mass=normal(0,1000)']) == 0
    rows = _table(tmp_path / 'summary.csv')
    bad = [r for r in rows if r['status'] != 'ok']
    assert 0 < len(bad) < 40 and all('mass' in r['status'] for r in bad)
    assert all(r['omega_ratio_y'] == '' for r in bad)
    assert all(float(r['omega_ratio_y']) > 0 for r in rows if r['status'] == 'ok')


@pytest.mark.parametrize('argv, expected', [
    (['--vary', 'transfer.rate=normal(1,1)'], '--vary needs --samples'),
    (['--samples', '3'], '--samples needs at least one --vary'),
    (['--samples', '2', '--vary', 'transfer.rate=normal(1,-1)'], 'negative'),
    (['--samples', '2', '--vary', 'transfer.rate=uniform(2,1)'], 'LOW <= HIGH'),
    (['--samples', '2', '--vary', 'transfer.rate=normal(1,inf)'], 'finite'),
    (['--samples', '2', '--vary', 'transfer.rate=lognormal(1,1)'], 'expected normal'),
    (['--samples', '2', '--vary', 'name=normal(1,1)'], 'only numeric keys'),
    (['--samples', '2', '--vary', 'attitude.angular_velocity.3=normal(1,1)'], 'no such key'),
    (['--samples', '2000000', '--vary', 'transfer.rate=normal(1,1)'], 'at most'),
    (['--set', 'transfer.rate=1', '--vary', 'transfer.rate=normal(1,1)', '--samples', '2'],
     'given twice'),
    (['--workers', '0'], '--workers'),
    (['--batch', '0'], '--batch'),
    (['--samples', '2', '--vary', 'transfer.nonexistent=normal(1,0.1)'], 'no such key'),
    (['--samples', '2', '--vary', '=normal(1,0.1)'], 'no such key'),
    (['--seed', '-1', '--samples', '2', '--vary', 'transfer.rate=normal(1,0.1)'], '--seed'),
    (['--samples', '2', '--vary', 'transfer.rate=uniform(-1e308,1e308)'], 'finite width'),
    (['--samples', '50', '--vary', 'transfer.rate=normal(1e308,1e308)'], 'overflow'),
    (['--set', 'tanks.00.fuel=100,150', '--samples', '2', '--vary',
      'tanks.+0.fuel=uniform(200,250)'], 'given twice'),
    ([f'--set=bodies.{i // 4}.{"mass" if i % 2 else "position.0"}=' + ','.join(
        str(1000 + k) for k in range(10)) for i in range(2)] + [
        f'--set=tanks.{i}.fuel=' + ','.join(str(10 + k) for k in range(10)) for i in range(2)]
     + [f'--set=attitude.angular_velocity.{i}=' + ','.join(str(k * 1e-3) for k in range(10))
        for i in range(3)], 'at most'),
    (['--scheduler', ''], '--scheduler'),
    (['--scheduler', 'tcp://127.0.0.1:9', '--workers', '2'], '--workers is for local'),
    (['--step', 'inf'], '--step'),
])
def test_bad_sweep_options_are_one_line(tmp_path, capsys, argv, expected):
    assert main(['sweep', 'centaur_10', '--out', str(tmp_path / 'x'), *argv]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count('\n') == 1, err


def test_a_finished_sweep_directory_is_not_overwritten(tmp_path, capsys):
    argv = ['sweep', 'trmm_100', '--duration', '2', '--out', str(tmp_path), '--workers', '1']
    assert main(argv) == 0
    assert main(argv) == 2 and 'already holds a sweep' in capsys.readouterr().err


def test_controller_runs_report_effort_with_and_without_transfer(tmp_path):
    """--controller pd --baseline: the effort columns equal `refuel simulate --controller
    pd`'s own account for the same run (runs.simulate, the same loop)."""
    from refuel_ros.cli import CONTROLLER_DEFAULTS
    from refuel_ros.runs import simulate
    assert main(['sweep', 'oe_astro_nextsat', '--out', str(tmp_path), '--duration', '20',
                 '--controller', 'pd', '--baseline', '--workers', '1']) == 0
    row = _table(tmp_path / 'summary.csv')[0]
    scenario = load_scenario('oe_astro_nextsat')
    loop = dict(CONTROLLER_DEFAULTS, controller='pd')
    run = simulate(Simulator(scenario), 20.0, 1.0, None, 1e-11, lambda d, t: None, loop)
    assert float(row['effort_torque_integral_nms']) == run.effort.torque_integral
    assert float(row['baseline_effort_torque_integral_nms']) > 0.0
    assert float(row['torque_control_peak_nm']) > 0.0


def test_a_unit_of_mixed_runs_batches_what_it_can_and_keeps_the_order(monkeypatch):
    from refuel_ros.study import execute
    monkeypatch.setattr(execute, 'MIN_BATCH', 2)  # two good runs make a batch here
    scenario = load_scenario('centaur_10')
    unit = Unit(Base(scenario.name, torque_free(scenario).text),
                ((0, (('transfer.rate', 10.0),)), (1, (('bodies.0.mass', -5.0),)),
                 (2, (('transfer.rate', 5.0),))), Settings(duration=30.0))
    results = run_unit(unit)
    assert [r.index for r in results] == [0, 1, 2]
    assert [r.status == 'ok' for r in results] == [True, False, True]
    assert results[0].batched and results[2].batched


def test_the_progress_line_shows_count_rate_and_eta():
    now = [0.0]
    progress = Progress('sweep', stream=sys.stderr, counting='runs', clock=lambda: now[0])
    now[0] = 10.0
    line = progress.line(25, 100)
    assert '25/100 runs' in line and '2.5/s' in line and 'ETA 30 s' in line


def _group_members(pgid):
    """Live (not zombie) processes of process group pgid, from /proc."""
    members = []
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:  # gone meanwhile
            continue
        if int(fields[2]) == pgid and fields[0] != 'Z':
            members.append(stat.parent.name)
    return members


def _pgroup_gone(pgid):
    """True once no live process of the group is left (the forkserver leaves when it sees
    its parent's pipe close: waited for, within BOUND_S)."""
    deadline = time.monotonic() + BOUND_S
    while _group_members(pgid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _sweep_with_a_row(tmp_path):
    """A 40-run sweep on 2 workers in a session of its own, once its table holds a row. The
    runs go one at a time (--step), each about half a second: the sweep is still running
    when its first rows are written (a batched sweep of these runs is done in one go)."""
    out = tmp_path / 'sweep'
    rates = ','.join(str(0.001 * (k + 1)) for k in range(40))
    proc = subprocess.Popen(
        [sys.executable, '-m', 'refuel_ros', 'sweep', 'oe_astro_nextsat', '--out', str(out),
         '--set', f'transfer.rate={rates}', '--duration', '2000', '--step', '1',
         '--workers', '2'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + BOUND_S
    table = out / 'summary.csv'
    while not (table.exists() and len(_table(table)) >= 1):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
        time.sleep(0.05)  # polling the sweep's own output, not timing it
    return proc, table


@pytest.mark.process
@pytest.mark.parametrize('signals', [1, 2])
def test_ctrl_c_keeps_the_finished_rows_in_a_valid_table(tmp_path, signals):
    """A terminal's Ctrl-C (SIGINT to the process group: the sweep and its workers) once the
    table holds a finished row: exit 130, every worker gone, summary.csv and summary.md
    complete for the runs that finished. Twice in a row ends the same way."""
    proc, table = _sweep_with_a_row(tmp_path)
    for _ in range(signals):
        os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == 130, stderr
    assert 'interrupted' in stderr and 'Traceback' not in stderr + stdout
    assert _pgroup_gone(proc.pid)
    rows = _table(table)
    assert 1 <= len(rows) < 40 and all(r['status'] == 'ok' for r in rows)
    assert all(float(r['transferred_kg']) > 0.0 for r in rows)
    md = (table.parent / 'summary.md').read_text().splitlines()
    assert sum(line.startswith('| ') for line in md) == len(rows) + 1


def test_a_signal_as_the_table_is_written_last_is_noted_and_the_table_complete(
        tmp_path, monkeypatch, capsys):
    """Found by trying (a Ctrl-C at the end of a sweep): the signal came while the table was
    written for the last time and ended the sweep in a traceback, exit 1. It is noted: the
    table holds every row and the sweep says it was interrupted (exit 130)."""
    from refuel_ros.study import sweep
    real = sweep._Writer.save

    def save(self, results):
        if len(results) == 2:
            os.kill(os.getpid(), signal.SIGINT)  # handled before the next line runs
        real(self, results)
    monkeypatch.setattr(sweep._Writer, 'save', save)
    assert main(['sweep', 'trmm_85', '--set', 'transfer.rate=0.05,0.1', '--duration', '20',
                 '--out', str(tmp_path), '--workers', '1']) == 130
    err = capsys.readouterr().err
    assert 'interrupted (SIGINT)' in err and 'Traceback' not in err
    assert [r['status'] for r in _table(tmp_path / 'summary.csv')] == ['ok', 'ok']


def test_each_runs_error_norm_is_scipys_dop853_norm_of_that_run_alone():
    """Against scipy's own DOP853 norm of each run alone (to round-off: scipy's norm is a
    BLAS dot), and each run's norm in a batch is its norm in a batch of one, bit for bit: a
    quiet run's error is not raised by a loud neighbour."""
    from scipy.integrate._ivp.rk import DOP853
    from refuel_ros.simulation import dop853
    rng = np.random.default_rng(5)
    runs, n, stages = 3, 8, DOP853.n_stages + 1
    k = rng.normal(size=(stages, runs, n))
    k[:, 2] *= 1e-6  # a quiet run
    scale = rng.uniform(0.5, 2.0, size=(runs, n))

    def norms(j):
        c = dop853.Columns(None, n, len(j), 1e-11, 1e-14)
        c.K[:stages] = k[:, j].reshape(stages, -1)
        return c._error_norm(np.full(len(j), 0.1), scale[j].ravel())
    together = norms([0, 1, 2])
    for j in range(runs):
        alone = DOP853._estimate_error_norm(DOP853.__new__(DOP853), k[:, j], 0.1, scale[j])
        assert together[j] == pytest.approx(alone, rel=1e-14)
        assert together[j] == norms([j])[0]


def test_each_run_is_checked_for_its_own_size_and_only_that_run_fails(tmp_path):
    """Found by review: a batched run whose own duration (its transfer at 1e-7 kg/s, 1.6e8 s)
    is too long to sample went unchecked and the batch ran out of memory."""
    assert main(['sweep', 'oe_astro_nextsat', '--set', 'orbit=null', '--set',
                 'environment=null', '--set', 'attitude.frame=eci', '--set',
                 'transfer.rate=0.01,1e-7', '--out', str(tmp_path), '--workers', '1']) == 0
    rows = _table(tmp_path / 'summary.csv')
    assert rows[0]['status'] == 'ok' and 'at most 1000000 samples' in rows[1]['status']
    assert rows[1]['transfer.rate'] == '1e-07'  # a YAML 1.2 float, as the scenario reads it


def test_an_invalid_first_draw_fails_that_run_only(tmp_path):
    seed = next(k for k in range(100) if np.random.default_rng(k).normal(0.0, 1000.0) < 0)
    assert main(['sweep', 'centaur_10', '--out', str(tmp_path), '--set', 'orbit=null',
                 '--set', 'environment=null', '--set', 'attitude.frame=eci',
                 '--duration', '20', '--samples', '6', '--seed', str(seed), '--workers', '1',
                 '--vary', 'bodies.1.mass=normal(0,1000)']) == 0
    rows = _table(tmp_path / 'summary.csv')
    assert rows[0]['status'].startswith('error') and len(rows) == 6


def test_integer_keys_vary_by_whole_numbers(tmp_path):
    assert main(['sweep', 'oe_astro_nextsat_gnc', '--out', str(tmp_path), '--samples', '3',
                 '--vary', 'sensors.seed=uniform(1,100)', '--duration', '2',
                 '--workers', '1']) == 0
    rows = _table(tmp_path / 'summary.csv')
    assert all(r['status'] == 'ok' and r['sensors.seed'].isdigit() for r in rows)


def test_yaml_anchors_do_not_tie_two_keys_together(tmp_path):
    text = open(load_scenario('centaur_10').source).read()
    text = text.replace('shape: {type: cylinder, radius: 1.525, length: 12.68, axis: x}',
                        'shape: &tube {type: cylinder, radius: 1.525, length: 12.68, axis: x}')
    text = text.replace('shape: {type: cylinder, radius: 1.525, length: 10.0,  axis: x}',
                        'shape: *tube')
    path = tmp_path / 'anchored.yaml'
    path.write_text(text)
    base = load_scenario(str(path))
    assert base.bodies[1].shape.length == 12.68
    changed = spec.build(base, (('bodies.0.shape.radius', 3.0),))
    assert changed.bodies[0].shape.radius == 3.0 and changed.bodies[1].shape.radius == 1.525


def test_every_run_failing_is_an_error_and_a_table_without_rows_can_be_reused(
        tmp_path, capsys):
    argv = ['sweep', 'oe_astro_nextsat', '--controller', 'pd', '--rate', '3', '--duration',
            '10', '--out', str(tmp_path), '--workers', '1']
    assert main(argv) == 1
    assert 'every run failed' in capsys.readouterr().err
    (tmp_path / 'summary.csv').write_text('run,status\n')  # a sweep that failed at once
    assert main(argv[:4] + ['--duration', '2', '--out', str(tmp_path), '--workers', '1']) == 0


def test_logs_are_refused_where_logs_already_are(tmp_path, capsys):
    (tmp_path / 'logs' / 'run_000000').mkdir(parents=True)
    assert main(['sweep', 'trmm_100', '--duration', '2', '--out', str(tmp_path), '--logs',
                 '--workers', '1']) == 2
    assert 'already holds logs' in capsys.readouterr().err


@pytest.mark.process
@pytest.mark.parametrize('how', ['SIGTERM', 'SIGKILL'])
def test_a_terminated_sweep_leaves_no_worker_behind(tmp_path, how):
    """SIGTERM (what timeout, systemd and SLURM send) stops the sweep as Ctrl-C does (exit
    143, a valid table); SIGKILL of the sweep alone takes its workers with it (they die with
    the forkserver, which leaves with the sweep)."""
    proc, table = _sweep_with_a_row(tmp_path)
    os.kill(proc.pid, getattr(signal, how))  # the sweep only, not its group
    stdout, stderr = proc.communicate(timeout=BOUND_S)
    assert _pgroup_gone(proc.pid)
    rows = _table(table)
    assert 1 <= len(rows) < 40 and all(r['status'] == 'ok' for r in rows)
    if how == 'SIGTERM':
        assert proc.returncode == 143 and 'interrupted (SIGTERM)' in stderr, stderr
        assert 'Traceback' not in stdout + stderr
