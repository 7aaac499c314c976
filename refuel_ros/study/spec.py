"""What a sweep runs: the cartesian product of ``--set`` values, times ``--samples`` Monte
Carlo draws of the ``--vary`` keys, each run a set of assignments to the scenario's YAML.

Keys are the scenario file's dotted paths, list indices included (``tanks.1.fuel``,
``attitude.angular_velocity.1``). Draws come from one numpy Generator (PCG64) seeded with
``--seed``, key by key in the order given, the same draws for every ``--set`` combination
(common random numbers: the combinations differ only by what was set).
"""
import copy
import functools
import itertools
import math
import re
from dataclasses import dataclass

import numpy as np
import yaml

from ..errors import RefuelError, clip
from ..scenario import scenario_data, scenario_from_dict

# C emitter when PyYAML has libyaml (ten times faster: a Monte Carlo writes one file per run)
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)

RUNS_MAX = 1_000_000
_DISTRIBUTION = re.compile(r'^\s*(normal|uniform)\s*\(([^,()]*),([^,()]*)\)\s*$')


@dataclass(frozen=True)
class Vary:
    """A Monte Carlo key: normal(a=mean, b=std) or uniform(a=low, b=high)."""

    key: str
    law: str
    a: float
    b: float

    def text(self):
        return f'{self.law}({self.a:g}, {self.b:g})'

    def draw(self, rng, n):
        if self.law == 'normal':
            return rng.normal(self.a, self.b, n)
        return rng.uniform(self.a, self.b, n)


@dataclass(frozen=True)
class Plan:
    """The runs of a sweep: runs[i] = ((key, value), ...) applied to base (a Scenario)."""

    base: object
    keys: tuple
    runs: tuple
    sets: tuple = ()
    varies: tuple = ()
    samples: int = 0
    seed: int = 0

    def scenario(self, index, baseline=False):
        """The Scenario of run index (with its flow set to 0 for the baseline)."""
        return build(self.base, self.runs[index], baseline, f'run {index}')


def cut(text):
    """A user's text, escaped (no newline survives repr) and clipped for a message."""
    return clip(repr(text)[1:-1], 60)


def plan(base, sets=(), varies=(), samples=0, seed=0):
    """The Plan of a sweep of Scenario base; RefuelError for an unknown key, a value that
    gives no valid scenario, a distribution that is no distribution."""
    data = scenario_data(base.text)
    parsed_sets = [_parse_set(data, text) for text in sets]
    parsed_varies = [_parse_vary(data, text) for text in varies]
    if parsed_varies and samples < 1:
        raise RefuelError('--vary needs --samples N (N >= 1 Monte Carlo runs)')
    if samples and not parsed_varies:
        raise RefuelError('--samples needs at least one --vary KEY=normal(MEAN,STD) or '
                          'uniform(LOW,HIGH)')
    keys = [k for k, _ in parsed_sets] + [v.key for v in parsed_varies]
    if len(set(keys)) != len(keys):
        raise RefuelError(f'--set/--vary: a key is given twice ({", ".join(map(cut, keys))})')
    combos = list(itertools.product(*[values for _, values in parsed_sets]))
    total = len(combos) * max(1, samples)
    if total > RUNS_MAX:
        raise RefuelError(f'{total} runs: a sweep is at most {RUNS_MAX} runs')
    for combo in combos if parsed_sets else ():  # each value once, before any run
        build(base, tuple(zip([k for k, _ in parsed_sets], combo)), False, 'with --set')
    rng = np.random.default_rng(seed)
    draws = np.array([v.draw(rng, samples) for v in parsed_varies]).T if samples else [()]
    runs = tuple(
        tuple(zip(keys, tuple(combo) + tuple(float(x) for x in drawn)))
        for combo in combos for drawn in draws)
    return Plan(base, tuple(keys), runs, tuple(parsed_sets), tuple(parsed_varies),
                samples, seed)


def build(base, assignments, baseline=False, label='run'):
    """Scenario base with assignments ((key, value), ...); baseline: no flow."""
    data = copy.deepcopy(_data(base.text))
    for key, value in assignments:
        assign(data, key, value)
    if baseline:
        data['transfer']['rate'] = 0.0
    what = ', '.join(f'{cut(k)}={_show(v)}' for k, v in assignments)
    source = f'{base.name} {label}' + (f' ({what})' if what else '') \
        + (' baseline' if baseline else '')
    return scenario_from_dict(data, source, yaml.dump(data, Dumper=_DUMPER, sort_keys=False))


@functools.lru_cache(maxsize=4)
def _data(text):
    """The swept scenario's dictionary, parsed once per process (runs copy it)."""
    return scenario_data(text)


def assign(data, key, value):
    """data[p0][p1]... = value for the existing dotted path key; RefuelError if there is none."""
    parts = key.split('.')
    node = data
    try:
        for i, part in enumerate(parts):
            if isinstance(node, list):
                index = int(part)
                if not 0 <= index < len(node):
                    raise IndexError(part)
                part = index
            elif not isinstance(node, dict) or part not in node and i < len(parts) - 1:
                raise KeyError(part)
            if i == len(parts) - 1:
                node[part] = value
            else:
                node = node[part]
    except (LookupError, ValueError, TypeError, AttributeError):
        raise RefuelError(f'{cut(key)}: no such key in the scenario') from None


def _lookup(data, key):
    node = data
    for part in key.split('.'):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def _parse_set(data, text):
    if '=' not in text:
        raise RefuelError(f'--set {cut(text)}: expected KEY=V1,V2,... (e.g. transfer.rate='
                          '0.01,0.05)')
    key, values = text.split('=', 1)
    assign(copy.deepcopy(data), key, None)
    try:
        parsed = [yaml.safe_load(v) for v in values.split(',')]
    except yaml.YAMLError:
        raise RefuelError(f'--set {cut(key)}: {cut(values)} is not a list of YAML '
                          'values') from None
    return key, parsed


def _parse_vary(data, text):
    if '=' not in text:
        raise RefuelError(f'--vary {cut(text)}: expected KEY=normal(MEAN,STD) or '
                          'KEY=uniform(LOW,HIGH)')
    key, law = text.split('=', 1)
    assign(copy.deepcopy(data), key, None)
    current = _lookup(data, key)
    if isinstance(current, bool) or not isinstance(current, (int, float)):
        raise RefuelError(f'--vary {cut(key)}: not a number in the scenario '
                          f'({cut(str(current))}); only numeric keys vary')
    match = _DISTRIBUTION.match(law)
    numbers = None
    if match:
        try:
            numbers = float(match.group(2)), float(match.group(3))
        except ValueError:
            pass
    if numbers is None or not all(math.isfinite(x) for x in numbers):
        raise RefuelError(f'--vary {cut(key)}={cut(law)}: expected normal(MEAN,STD) or '
                          'uniform(LOW,HIGH) with finite numbers')
    a, b = numbers
    if match.group(1) == 'normal' and b < 0.0:
        raise RefuelError(f'--vary {cut(key)}: the standard deviation {b:g} is negative')
    if match.group(1) == 'uniform' and b < a:
        raise RefuelError(f'--vary {cut(key)}: uniform({a:g}, {b:g}) needs LOW <= HIGH')
    return Vary(key, match.group(1), a, b)


def _show(value):
    return f'{value:.6g}' if isinstance(value, float) else cut(str(value))
