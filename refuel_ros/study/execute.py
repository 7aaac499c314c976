"""One unit of a sweep's work, as a worker process (local or Dask) runs it: a few runs of one
scenario, batched (simulation/batched.py: each run bit for bit its run alone) when they can
be, else one at a time. A unit carries text
only (the scenario's YAML and the assignments) and returns rows only, so that it pickles
cheaply and a remote worker needs nothing from the caller's machine (but --logs' directory).
"""
from dataclasses import dataclass, field
from pathlib import Path

from ..simulation import Simulator
from ..errors import RefuelError, fold
from ..runs import check_run, duration_for, loop_grid, simulate
from . import batch, metrics
from .spec import build

STATUS_CHARS = 300


@dataclass(frozen=True)
class Base:
    """What spec.build needs of the swept scenario."""

    name: str
    text: str


@dataclass(frozen=True)
class Settings:
    """How every run of a sweep runs (the options of ``refuel sweep``)."""

    duration: float = None  # s; None: each run's transfer plus 10 %
    rate_hz: float = 1.0
    step: float = None
    rtol: float = 1e-11
    loop: dict = field(default_factory=dict)  # runs.simulate's controller settings
    baseline: bool = False
    logs: str = None  # directory for one log per run
    batch: bool = True


@dataclass(frozen=True)
class Unit:
    base: Base
    runs: tuple  # ((index, ((key, value), ...)), ...)
    settings: Settings


@dataclass(frozen=True)
class Result:
    index: int
    row: dict
    status: str  # 'ok' or why the run has no numbers
    batched: bool


MIN_BATCH = 16  # fewer runs go one at a time: numpy's per-call cost makes a batch of 2 to 8
# in-orbit runs slower than the same runs alone (measured: 8 runs 0.9x, 256 runs 9x); a run's
# row is the same either way, bit for bit
BATCH_BYTES = 256 * 2 ** 20  # states and outputs of one integration (about 700 B per sample)
SAMPLE_BYTES = 700


def run_unit(unit):
    """[Result] of every run of unit, in its order."""
    s = unit.settings
    cases, results = [], []
    for index, assignments in unit.runs:
        try:
            scenario = build(unit.base, assignments, label=f'run {index}')
            pair = [scenario, build(unit.base, assignments, True, f'run {index}')] \
                if s.baseline else [scenario]
            duration = duration_for(scenario, s.duration)
            check_run(duration, s.rate_hz, s.step, s.rtol)  # each run its own size
            if s.loop:  # and its own control periods, batched or not
                loop_grid(duration, s.rate_hz, s.step, s.loop['control_hz'])
            cases.append((index, pair, duration))
        except RefuelError as exc:
            results.append(Result(index, {}, _status(exc), False))
    for group in _groups(cases, s):
        results += _batch_or_single(group, s)
    return sorted(results, key=lambda r: r.index)


def _groups(cases, s):
    """cases cut so that one integration's arrays stay within BATCH_BYTES."""
    group, size = [], 0
    for case in cases:
        need = len(case[1]) * (case[2] * s.rate_hz + 2) * SAMPLE_BYTES
        if group and size + need > BATCH_BYTES:
            yield group
            group, size = [], 0
        group.append(case)
        size += need
    if group:
        yield group


def _batch_or_single(cases, s):
    sims = [Simulator(sc) for _, pair, _ in cases for sc in pair] if s.batch else []
    if len(sims) >= MIN_BATCH and all(batch.unbatchable(sim, s.loop, s.step) is None
                                      for sim in sims) \
            and batch.stackable(sims) is None:
        try:
            return _batched(cases, sims, s)
        except batch.BatchFailed:
            pass  # one at a time: each run then stops with its own message
    return [_single(index, pair, duration, s) for index, pair, duration in cases]


def _batched(cases, sims, s):
    durations = [d for _, pair, d in cases for _ in pair]
    if s.loop:
        done = batch.run_loops(sims, durations, s.rate_hz, s.step, s.loop, s.rtol)
        runs = [(sim, run.trajectory, run) for sim, run in zip(sims, done)]
    else:
        trajectories = batch.advance_many(sims, durations, 1.0 / s.rate_hz, s.rtol)
        runs = [(sim, tr, None) for sim, tr in zip(sims, trajectories)]
    width = 2 if s.baseline else 1
    return [_result(index, pair, runs[k * width:(k + 1) * width], s, True)
            for k, (index, pair, duration) in enumerate(cases)]


def _single(index, pair, duration, s):
    try:
        runs = []
        for scenario in pair:
            sim = Simulator(scenario)
            run = simulate(sim, duration, s.rate_hz, s.step, s.rtol, lambda d, t: None, s.loop)
            runs.append((sim, run.trajectory, run))
        return _result(index, pair, runs, s, False)
    except RefuelError as exc:
        return Result(index, {}, _status(exc), False)


def _result(index, pair, runs, s, batched):
    """The row of one run (runs: [(sim, trajectory, runs.Run or None)], the baseline second)."""
    efforts = [_effort(sim, run) if s.loop else None for sim, _, run in runs]
    baseline = runs[1][1] if len(runs) > 1 else None
    row = metrics.row(runs[0][1], baseline, efforts[0], efforts[1] if baseline else None)
    status = 'ok'
    if s.logs:
        try:
            for (sim, tr, run), scenario, tag in zip(runs, pair, ('', '_baseline')):
                _write_log(Path(s.logs) / f'run_{index:06d}{tag}', sim, tr, run, scenario, s)
        except (RefuelError, OSError) as exc:
            status = 'ok; no log: ' + fold(str(exc), STATUS_CHARS)
    return Result(index, row, status, batched)


def _effort(sim, run):
    return run.effort.values(wheels=sim.wheels is not None, thrusters=sim.rcs is not None)


def _write_log(path, sim, tr, run, scenario, s):
    """The run's log, written in LOGS/.partial/ and moved beside the others when complete
    (the same name: rosbag2 names the MCAP file after its directory), so that a sweep stopped
    meanwhile leaves no log that looks finished."""
    import os
    import shutil

    from ..log import write_trajectory
    if os.path.lexists(path):
        raise RefuelError(f'{path}: already exists')
    partial = path.parent / '.partial' / path.name
    shutil.rmtree(partial, ignore_errors=True)
    partial.parent.mkdir(parents=True, exist_ok=True)
    integrator = f'RK4 dt={s.step}' if s.step else f'DOP853 rtol={s.rtol}'
    write_trajectory(partial, tr, scenario, events=sim.events,
                     readings=run.readings if run is not None else (),
                     generator='refuel sweep', integrator=integrator, duration=float(tr.t[-1]),
                     rate=s.rate_hz, step=s.step, rtol=s.rtol, **s.loop)
    os.rename(partial, path)


def _status(exc):
    return 'error: ' + fold(exc.one_line(), STATUS_CHARS)
