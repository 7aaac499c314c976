"""``refuel sweep``: plan, run and report a sweep (cli.py parses the arguments into this)."""
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

from ..simulation import Simulator
from ..errors import RefuelError, fold
from ..progress import Progress
from ..runs import check_run, duration_for
from . import batch, sweep, table
from .execute import Settings
from .spec import plan as make_plan

SHOWN_ROWS = 20  # a sweep this small also prints its table
SHOWN = ('transferred_kg', 'omega_ratio_x', 'omega_ratio_y', 'omega_ratio_z',
         'inertia_ratio_xx', 'inertia_ratio_yy', 'inertia_ratio_zz', 'attitude_dev_max_rad',
         'effort_torque_integral_nms', 'baseline_effort_torque_integral_nms')


def sweep_command(scenario, out, sets=(), varies=(), samples=0, seed=0, settings=None,
                  workers=None, scheduler=None, batch_runs=sweep.BATCH_RUNS):
    """Run the sweep into directory out; returns the exit status (130 after a Ctrl-C)."""
    settings = settings or Settings()
    plan = make_plan(scenario, sets, varies, samples, seed)
    nominal = plan.nominal()  # the --set values of run 0, no draw: always a valid scenario
    duration = duration_for(nominal, settings.duration)
    check_run(duration, settings.rate_hz, settings.step, settings.rtol)
    reason = batch.unbatchable(Simulator(nominal), settings.loop, settings.step)
    if reason:
        print(f'refuel: note: no batched integration, the runs go one at a time: {reason}',
              file=sys.stderr)
        settings = replace(settings, batch=False)
    out = Path(out)
    _check_out(out, settings)
    if scheduler:
        sweep.connect(scheduler).close()  # a bad address fails here, before OUT exists
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RefuelError(f'{out}: cannot create the sweep directory: '
                          f'{exc.strerror or exc}') from None
    workers = workers or sweep.default_workers()
    header = _header(plan, settings, batch_runs)
    progress = Progress('sweep', counting='runs')
    start = time.monotonic()
    outcome = sweep.run(plan, settings, out, workers, scheduler, progress, header, batch_runs)
    progress.close()
    if settings.logs:  # the staging directory goes once every log in it was finished
        try:
            os.rmdir(Path(settings.logs) / '.partial')
        except OSError:
            pass  # absent, or it holds logs a stop cut short
    wall = time.monotonic() - start
    return _report(plan, outcome, out, wall)


def _check_out(out, settings):
    """OUT may be new, or hold a table without rows (a sweep that failed at once); never
    another sweep's rows or logs."""
    table_path = out / 'summary.csv'
    if table_path.exists():
        try:
            rows = sum(1 for _ in open(table_path, encoding='utf-8')) - 1
        except (OSError, UnicodeDecodeError):
            rows = 1
        if rows > 0:
            raise RefuelError(f'{out}: already holds a sweep (summary.csv); choose a new '
                              'directory')
    logs = out / 'logs'
    if settings.logs and logs.is_dir() and any(p.name != '.partial' for p in logs.iterdir()):
        raise RefuelError(f'{logs}: already holds logs; choose a new directory')


def _header(plan, settings, batch_runs):
    lines = [f'# Sweep of {plan.base.name}', '',
             f'- scenario: {fold(plan.base.description, 200)}',
             f'- runs: {len(plan.runs)}']
    for key, values in plan.sets:
        lines.append(f'- set `{key}` = {", ".join(table.cell(v) for v in values)}')
    for vary in plan.varies:
        lines.append(f'- vary `{vary.key}` ~ {vary.text()}')
    if plan.varies:
        lines.append(f'- Monte Carlo: {plan.samples} samples, seed {plan.seed} '
                     '(numpy PCG64, key by key in this order)')
    duration = (f'{settings.duration:g} s' if settings.duration is not None
                else 'each run\'s transfer + 10 %')
    integrator = f'RK4 dt = {settings.step:g} s' if settings.step else \
        f'DOP853 rtol = {settings.rtol:g}'
    lines += [f'- duration: {duration}; output {settings.rate_hz:g} samples/s; {integrator}',
              '- batched: ' + (f'up to {batch_runs} runs per integration' if settings.batch
                               else 'no'),
              f'- baseline (the same run with no flow): {"yes" if settings.baseline else "no"}',
              f'- controller: {settings.loop.get("controller", "none")}'
              + (f' ({settings.loop["actuator"]} actuator, {settings.loop["feedback"]} '
                 f'feedback, kp {settings.loop["kp"]:g}, kd {settings.loop["kd"]:g})'
                 if settings.loop else ''),
              '- frames: ω and torques in stack axes, I about the COM in stack axes; SI units']
    return lines


def _report(plan, outcome, out, wall):
    results = sorted(outcome.results, key=lambda r: r.index)
    failed = [r for r in results if not r.status.startswith('ok')]
    batched = sum(r.batched for r in results)
    print(f'{len(results)} of {len(plan.runs)} runs in {wall:.1f} s ({batched} batched, '
          f'{len(results) - batched - len(failed)} one at a time, {len(failed)} failed)')
    if len(results) <= SHOWN_ROWS:
        _print_rows(plan, results)
    for r in failed[:5]:
        print(f'run {r.index}: {r.status}')
    print(f'table         {out / "summary.csv"}, {out / "summary.md"}')
    if outcome.interrupted:
        print(f'refuel: interrupted ({outcome.interrupted}): the {len(results)} finished runs '
              'are in the table', file=sys.stderr)
        return 143 if outcome.interrupted == 'SIGTERM' else 130
    if outcome.problem:
        print(f'refuel: error: {outcome.problem}; the {len(results)} finished runs are in '
              'the table', file=sys.stderr)
        return 1
    if results and len(failed) == len(results):
        print(f'refuel: error: every run failed (run {failed[0].index}: '
              f'{fold(failed[0].status, 200)})', file=sys.stderr)
        return 1
    return 0


def _print_rows(plan, results):
    shown = [c for c in SHOWN if any(c in r.row for r in results)]
    names = ['run', *plan.keys, *shown]
    print('  '.join(f'{n:>14s}' for n in names))
    for r in results:
        cells = [str(r.index), *(_fmt(table.cell(v)) for _, v in plan.runs[r.index]),
                 *(_fmt(r.row.get(c, float('nan'))) for c in shown)]
        print('  '.join(f'{c:>14s}' for c in cells))


def _fmt(value):
    if isinstance(value, float):
        return '-' if value != value else f'{value:.8g}'
    return fold(str(value), 14)
