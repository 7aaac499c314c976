#!/usr/bin/env python3
"""Sweep throughput (issue 12): what a run costs in a 1-run sweep, in a 256-run Monte Carlo
batched on one worker, torque-free and with the mission environment on, and the scaling
from 1 to 2 Dask workers on the in-orbit Monte Carlo. Every figure is a ratio of times
measured in this run.

Usage: python bench/bench_study.py [--samples 256] [--env-samples 256] [--no-dask]
"""
import argparse
import contextlib
import io
import sys
import tempfile
import time
from pathlib import Path

from refuel_ros.scenario import load_scenario
from refuel_ros.study.cases import torque_free
from refuel_ros.study.command import sweep_command
from refuel_ros.study.execute import Settings

CASE = 'centaur_10'
VARY = ('attitude.angular_velocity.1=normal(0.01,0.001)', 'bodies.1.mass=normal(2100,100)',
        'tanks.0.fuel=uniform(20000,20830)')


def timed(scenario, samples, workers=1, scheduler=None, settings=None):
    """Wall time (s) of one sweep (in this process, its output discarded)."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(io.StringIO()):
            status = sweep_command(scenario, Path(tmp) / 'sweep', varies=VARY if samples else (),
                                   samples=samples, seed=1, settings=settings or Settings(),
                                   workers=workers, scheduler=scheduler)
        wall = time.perf_counter() - start
    if status != 0:
        sys.exit(f'the sweep failed ({status})')
    return wall


def per_run(label, scenario, samples):
    one = timed(scenario, 0)
    many = timed(scenario, samples)
    ratio = one / (many / samples)
    print(f'{label:34s} 1 run {one:7.3f} s   {samples} runs {many:7.2f} s '
          f'({1e3 * many / samples:7.2f} ms/run)   per-run cost {ratio:6.1f}x lower')
    return ratio


def dask_scaling(scenario, samples):
    from distributed import LocalCluster
    walls = {}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                          dashboard_address=None, host='127.0.0.1') as cluster:
            timed(scenario, 2, scheduler=cluster.scheduler_address)  # workers import first
            walls[n] = timed(scenario, samples, scheduler=cluster.scheduler_address)
    print(f'{"Dask, mission environment":34s} {samples} runs: 1 worker {walls[1]:6.2f} s, '
          f'2 workers {walls[2]:6.2f} s: speed-up {walls[1] / walls[2]:.2f}x')


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--samples', type=int, default=256)
    parser.add_argument('--env-samples', type=int, default=256)
    parser.add_argument('--no-dask', action='store_true')
    args = parser.parse_args()
    mission = load_scenario(CASE)
    print(f'{CASE}: full transfer (16.8 t at 10 kg/s, 1848 s, 1 sample/s), DOP853 rtol 1e-11')
    per_run('torque-free, batched (1 worker)', torque_free(mission), args.samples)
    per_run('mission environment, batched (1 worker)', mission, args.env_samples)
    if not args.no_dask:
        dask_scaling(mission, args.env_samples)


if __name__ == '__main__':
    main()
