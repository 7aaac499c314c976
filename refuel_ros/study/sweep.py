"""Running a sweep's Plan: cut into units of work (a batch of runs, or one run where runs
cannot be batched), executed in this process, in local worker processes or on a Dask cluster,
with the table rewritten as units finish.

Which runs share a batch depends on the plan and the batch size only, never on the workers:
any --workers and any --scheduler give the same rows, bit for bit.
"""
import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from contextlib import closing
from dataclasses import dataclass

from ..errors import RefuelError, fold
from . import table
from .execute import Base, Result, Unit, run_unit

BATCH_RUNS = 64  # runs that share one integration (their baselines ride along)
WRITE_EVERY_S = 2.0  # the table is rewritten at most this often while runs finish


@dataclass
class Outcome:
    results: list
    interrupted: bool = False
    problem: str = None  # why the sweep ended early, other than Ctrl-C


def default_workers():
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def units(plan, settings, batch_runs=BATCH_RUNS):
    """The plan's runs in units of batch_runs (1 when settings.batch is off)."""
    base = Base(plan.base.name, plan.base.text)
    indexed = list(enumerate(plan.runs))
    size = batch_runs if settings.batch else 1
    return [Unit(base, tuple(indexed[i:i + size]), settings)
            for i in range(0, len(indexed), size)]


def run(plan, settings, out, workers=1, scheduler=None, progress=None, header=(),
        batch_runs=BATCH_RUNS):
    """Run every unit, write out/summary.csv and summary.md; returns an Outcome. A Ctrl-C stops
    the workers and keeps the rows that finished."""
    work = units(plan, settings, batch_runs)
    total = len(plan.runs)
    outcome = Outcome([])
    last_write = None

    def save():
        table.write(out, plan.keys, outcome.results, plan.runs, header)

    main = threading.current_thread() is threading.main_thread()  # signals only go there
    previous = signal.signal(signal.SIGINT, _interrupt_once) if main else None
    try:
        with closing(_execute(work, workers, scheduler)) as finished:
            for results in finished:
                outcome.results += results
                if progress is not None:
                    progress(len(outcome.results), total)
                now = time.monotonic()
                if last_write is None or now - last_write >= WRITE_EVERY_S:
                    save()
                    last_write = now
    except KeyboardInterrupt:
        outcome.interrupted = True
    except BrokenProcessPool:
        outcome.problem = 'a worker process died (killed, or out of memory?)'
    finally:
        save()
        if main:
            signal.signal(signal.SIGINT, previous)
    return outcome


def _interrupt_once(signum, frame):
    """The first Ctrl-C stops the sweep; more while it stops the workers and writes the
    table are ignored (they would leave workers running or the table half done)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def _execute(work, workers, scheduler):
    """Yield each unit's [Result] as it finishes."""
    if scheduler:
        yield from _dask(work, scheduler)
    elif workers <= 1 or len(work) <= 1:
        for unit in work:
            yield run_unit(unit)
    else:
        yield from _local(work, workers)


def _quiet():
    """Worker processes leave Ctrl-C to the sweep, which stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _context():
    """forkserver where there is one: workers forked from a clean server, not from a caller
    that may hold threads (rclpy's, a test runner's) whose locks a fork would copy held."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context('forkserver' if 'forkserver' in methods else 'spawn')


def _local(work, workers):
    pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_quiet,
                                  mp_context=_context())
    try:
        futures = [pool.submit(run_unit, unit) for unit in work]
        for future in cf.as_completed(futures):
            yield future.result()
    finally:
        processes = list((pool._processes or {}).values())  # no public way to stop them now
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join()


def _dask(work, address):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise RefuelError('--scheduler needs dask.distributed: pip install "dask[distributed]"'
                          ) from None
    try:
        client = Client(address, timeout='10s')
    except (OSError, TimeoutError, ValueError) as exc:
        raise RefuelError(f'--scheduler {fold(address, 80)}: cannot connect '
                          f'({fold(str(exc), 160)})') from None
    futures = client.map(run_unit, work, pure=False)
    try:
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # a worker died or lost the unit
                unit = work[futures.index(future)]
                yield [Result(i, {}, f'error: the worker failed ({fold(repr(exc), 200)})',
                              False) for i, _ in unit.runs]
    finally:
        client.cancel(futures)
        client.close()
