"""Running a sweep's Plan: cut into units of work (a batch of runs, or one run where runs
cannot be batched), executed in this process, in local worker processes or on a Dask cluster,
a few units in flight at a time, with the table rewritten as units finish.

A run's row does not depend on which runs share its batch (simulation/batched.py: each run
equals its run alone, bit for bit), so units are sized for the workers: at most BATCH_RUNS
runs, and few enough that every worker gets some. Any --workers and any --scheduler give the
same rows, bit for bit.
"""
import concurrent.futures as cf
import logging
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
from .execute import Base, Unit, run_unit

BATCH_RUNS = 64  # runs that share one integration (their baselines ride along)
WRITE_EVERY_S = 2.0  # the table is rewritten at most this often while runs finish ...
WRITE_SHARE = 0.1  # ... and so that writing it takes at most this share of the time
IN_FLIGHT = 2  # units per worker submitted ahead (a Ctrl-C has little to cancel)
WORKERS_WAIT_S = 60.0  # a Dask cluster must have a worker within this
CONNECT_TIMEOUT_S = 10  # s: distributed retries a refused connection until then
PARENT_CHECK_S = 0.5  # how often a local worker looks whether the sweep is still there


@dataclass
class Outcome:
    results: list
    interrupted: str = None  # 'SIGINT' or 'SIGTERM' when a signal stopped the sweep
    problem: str = None  # why the sweep ended early otherwise


class Stop(Exception):
    """A signal asked the sweep to stop."""


def default_workers():
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def units(plan, settings, batch_runs=BATCH_RUNS, workers=1):
    """The plan's runs in units of batch_runs, or fewer so that each of the workers has one
    (1 when settings.batch is off), made as they are asked for (a plan may hold a million
    runs)."""
    base = Base(plan.base.name, plan.base.text)
    size = max(1, min(batch_runs, -(-len(plan.runs) // max(1, workers)))) \
        if settings.batch else 1
    for start in range(0, len(plan.runs), size):
        stop = min(start + size, len(plan.runs))
        yield Unit(base, tuple((i, plan.runs[i]) for i in range(start, stop)), settings)


def run(plan, settings, out, workers=1, scheduler=None, progress=None, header=(),
        batch_runs=BATCH_RUNS):
    """Run every unit, write out/summary.csv and summary.md; returns an Outcome. SIGINT or
    SIGTERM stops the workers and keeps the rows that finished."""
    total = len(plan.runs)
    outcome = Outcome([])
    writer = _Writer(out, plan, header)
    writer.save(outcome.results)  # a valid (empty) table from the start; fails early
    main = threading.current_thread() is threading.main_thread()  # signals only go there
    previous = {s: signal.signal(s, _stop_once) for s in (signal.SIGINT, signal.SIGTERM)} \
        if main else {}
    try:
        work = units(plan, settings, batch_runs, workers)
        with closing(_execute(work, workers, scheduler)) as finished:
            for results in finished:
                outcome.results += results
                if progress is not None:
                    progress(len(outcome.results), total)
                writer.maybe_save(outcome.results)
    except (Stop, KeyboardInterrupt) as exc:
        outcome.interrupted = str(exc) or 'SIGINT'
    except BrokenProcessPool:
        outcome.problem = 'a worker process died (killed, or out of memory?)'
    except _ClusterFailed as exc:
        outcome.problem = str(exc)
    finally:
        if main:
            _note_signals(outcome)
        try:
            writer.save(outcome.results)
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
    return outcome


def _note_signals(outcome):
    """While the table is written for the last time a signal is noted, not raised (raised,
    it ended the sweep in a traceback with exit 1); the sweep then ends as interrupted."""
    def note(signum, frame):
        outcome.interrupted = outcome.interrupted or signal.Signals(signum).name
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, note)


class _Writer:
    """The table, rewritten as rows arrive: at most every WRITE_EVERY_S, and less often as
    it grows, so that rewriting it costs at most WRITE_SHARE of the sweep."""

    def __init__(self, out, plan, header):
        self.out, self.plan, self.header = out, plan, header
        self.last, self.cost = time.monotonic(), 0.0

    def save(self, results):
        start = time.monotonic()
        try:
            table.write(self.out, self.plan.keys, results, self.plan.runs, self.header)
        except OSError as exc:
            raise RefuelError(f'{self.out}: cannot write the table: '
                              f'{exc.strerror or exc}') from None
        self.last = time.monotonic()
        self.cost = self.last - start

    def maybe_save(self, results):
        if time.monotonic() - self.last >= max(WRITE_EVERY_S, self.cost / WRITE_SHARE):
            self.save(results)


def _stop_once(signum, frame):
    """The first SIGINT or SIGTERM stops the sweep; more while it stops the workers and
    writes the table are ignored (they would leave workers running or the table half
    done)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    raise Stop(signal.Signals(signum).name)


def _execute(work, workers, scheduler):
    """Yield each unit's [Result] as it finishes."""
    if scheduler:
        yield from _dask(work, scheduler)
    elif workers <= 1:
        for unit in work:
            yield run_unit(unit)
    else:
        yield from _local(work, workers)


def worker_setup(sweep_pid):
    """Worker processes leave SIGINT to the sweep, which stops them, and leave when the sweep
    is gone however it ended (kill -9 too): a forkserver's workers hold each other's pipes
    open, so nothing else would tell them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while _alive(sweep_pid):
            time.sleep(PARENT_CHECK_S)
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name='sweep-watch').start()


def _alive(pid):
    """Whether process pid runs (a zombie, killed but not yet reaped, does not)."""
    try:
        with open(f'/proc/{pid}/stat', 'rb') as f:
            return f.read().rsplit(b')', 1)[1].split()[0] != b'Z'
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
            return True
        except ProcessLookupError:
            return False
        except PermissionError:  # the pid is someone else's now
            return False


def context():
    """forkserver where there is one: workers forked from a clean server, not from a caller
    that may hold threads (rclpy's, a test runner's) whose locks a fork would copy held."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context('forkserver' if 'forkserver' in methods else 'spawn')


def _windowed(submit, done, work, window):
    """Yield results of work with at most window units submitted: submit(unit) -> future,
    done(futures) -> an iterator of finished futures, in the order they finish."""
    pending = {}
    work = iter(work)
    for unit in work:
        pending[submit(unit)] = unit
        if len(pending) >= window:
            break
    while pending:
        future = next(done(list(pending)))
        del pending[future]
        for unit in work:
            pending[submit(unit)] = unit
            break
        yield future


def _local(work, workers):
    pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=worker_setup,
                                  initargs=(os.getpid(),), mp_context=context())
    try:
        for future in _windowed(lambda u: pool.submit(run_unit, u), cf.as_completed, work,
                                IN_FLIGHT * workers):
            yield future.result()
    finally:
        processes = list((pool._processes or {}).values())  # no public way to stop them now
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join()


class _ClusterFailed(Exception):
    """The Dask cluster lost work (a scheduler gone, workers that keep dying)."""


def _dask(work, address):
    # the client logs a lost scheduler as a traceback; the sweep reports it in one line
    logging.getLogger('distributed.client').setLevel(logging.CRITICAL)
    client = connect(address)
    try:
        window = IN_FLIGHT * max(1, len(client.scheduler_info().get('workers', {})))
        futures = []

        def submit(unit):
            future = client.submit(run_unit, unit, pure=False)
            futures.append(future)
            return future

        for future in _windowed(submit, _dask_done, work, window):
            try:
                yield future.result()
            except Exception as exc:  # the cluster's failure, not a run's (those are rows)
                raise _ClusterFailed(f'the Dask cluster failed: {fold(repr(exc), 200)}'
                                     ) from None
    finally:
        client.cancel([f for f in futures if not f.done()])
        client.close()


def _dask_done(futures):
    from distributed import as_completed
    return iter(as_completed(futures))


def connect(address):
    """A dask.distributed Client of the scheduler at address, with at least one worker."""
    try:
        from distributed import Client
    except ImportError:
        raise RefuelError('--scheduler needs dask.distributed: pip install "dask[distributed]"'
                          ) from None
    try:
        client = Client(address, timeout=f'{CONNECT_TIMEOUT_S}s')
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise RefuelError(f'--scheduler {fold(address, 80)}: cannot connect '
                          f'({fold(str(exc), 160)})') from None
    try:
        client.wait_for_workers(1, timeout=WORKERS_WAIT_S)
    except (TimeoutError, OSError) as exc:
        client.close()
        raise RefuelError(f'--scheduler {fold(address, 80)}: no worker joined within '
                          f'{WORKERS_WAIT_S:g} s ({fold(str(exc), 80)})') from None
    return client
