"""The study's document as `make study` builds it: its size, its sweeps (``refuel sweep`` in
process, into a work directory) and its lines and figures, written into a staging directory
and put in place only when the whole study is done (a Ctrl-C leaves docs/ as it was)."""
import concurrent.futures as cf
import contextlib
import csv
import io
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from ..analysis.plots import render
from . import sweep
from .cases import MISSION_CASES
from .command import sweep_command
from .execute import Settings

FLOW_RATES = (0.5, 1.0, 2.5, 5.0, 10.0)
EFFORT_CASES = ('oe_astro_nextsat', 'trmm_85', 'centaur_10')
STAGING = '.study.partial'  # beside study.md, renamed to study/ at the end
SEED = 2026


@dataclass(frozen=True)
class Size:
    """How much of the study runs (the full one, or --quick's)."""

    cases: tuple = MISSION_CASES
    duration: float = None  # None: each run's transfer + 10 %
    rates: tuple = FLOW_RATES
    mc_samples: int = 64
    mc_free_samples: int = 1024
    effort_cases: tuple = EFFORT_CASES
    effort_duration: float = None
    quick: bool = False


QUICK = Size(cases=('oe_astro_nextsat', 'centaur_10'), duration=60.0, rates=(2.5, 10.0),
             mc_samples=4, mc_free_samples=16, effort_cases=('oe_astro_nextsat',),
             effort_duration=30.0, quick=True)


class SweepFailed(Exception):
    """A sweep of the study ended with a status other than 0 (130: interrupted)."""

    def __init__(self, tag, status):
        super().__init__(f'the sweep {tag} ended with status {status}')
        self.status = status


def run_sweep(work, workers, tag, scenario, sets=(), varies=(), samples=0, **settings):
    """Rows of one `refuel sweep` (dicts of its summary.csv) and its directory."""
    out = Path(work) / tag
    shutil.rmtree(out, ignore_errors=True)
    if settings.get('logs'):
        settings['logs'] = str(out / 'logs')
    with contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        status = sweep_command(scenario, out, sets, varies, samples, seed=SEED,
                               settings=Settings(**settings), workers=workers)
    if status != 0:
        raise SweepFailed(tag, status)
    with open(out / 'summary.csv', newline='') as f:
        return list(csv.DictReader(f)), out


class Study:
    """The runs of the study and the document's lines; finish() puts them in out."""

    def __init__(self, out, work, size, workers):
        self.out, self.work, self.size, self.workers = Path(out), Path(work), size, workers
        self.staging = self.out / STAGING
        shutil.rmtree(self.staging, ignore_errors=True)
        self.lines = []

    def sweep(self, tag, scenario, sets=(), varies=(), samples=0, **settings):
        settings.setdefault('duration', self.size.duration)
        return run_sweep(self.work, self.workers, tag, scenario, sets, varies, samples,
                         **settings)

    def side_by_side(self, jobs):
        """Rows of independent sweeps [(tag, scenario, settings)], each on one worker and as
        many at once as there are workers: a sweep of one run and its baseline is one unit
        of work, so one such sweep at a time kept one core busy (issue 20)."""
        workers = self.workers or sweep.default_workers()
        calls = [((self.work, 1, tag, scenario), {'duration': self.size.duration, **settings})
                 for tag, scenario, settings in jobs]
        if workers <= 1 or len(jobs) <= 1:
            return [run_sweep(*args, **kw)[0] for args, kw in calls]
        pool = cf.ProcessPoolExecutor(min(workers, len(jobs)), mp_context=sweep.context(),
                                      initializer=sweep.worker_setup, initargs=(os.getpid(),))
        try:
            futures = [pool.submit(run_sweep, *args, **kw) for args, kw in calls]
            return [f.result()[0] for f in futures]
        finally:  # a Ctrl-C: the sweeps not begun are not begun (each running one stops)
            pool.shutdown(wait=True, cancel_futures=True)

    def add(self, *lines):
        self.lines.extend(lines)

    def figure(self, figure):
        """Render figure (into the staging directory, docs/study/ once finished) and link it."""
        path = render([figure], self.staging)[0]
        self.add(f'![{figure.title}](study/{path.name})', '')

    def finish(self):
        """study/ and study.md in out, the old ones replaced; returns the figures' count."""
        self.staging.mkdir(parents=True, exist_ok=True)
        shutil.rmtree(self.out / 'study', ignore_errors=True)
        os.rename(self.staging, self.out / 'study')
        (self.out / 'study.md').write_text('\n'.join(self.lines).rstrip('\n') + '\n')
        return len(list((self.out / 'study').glob('*.png')))

    def abandon(self):
        shutil.rmtree(self.staging, ignore_errors=True)


def number(row, key):
    value = row.get(key, '')
    return float(value) if value not in ('', None) else math.nan


def g8(value, digits=8):
    return '—' if value != value else f'{value:.{digits}g}'
