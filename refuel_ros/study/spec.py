"""What a sweep runs: the cartesian product of ``--set`` values, times ``--samples`` Monte
Carlo draws of the ``--vary`` keys, each run a set of assignments to the scenario's YAML.

Keys are the scenario file's dotted paths, list indices included (``tanks.1.fuel``,
``attitude.angular_velocity.1``). Draws come from one numpy Generator (PCG64) seeded with
``--seed``, key by key in the order given, the same draws for every ``--set`` combination
(common random numbers: the combinations differ only by what was set).
"""
import functools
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
SEED_MAX = 2 ** 63 - 1
_DISTRIBUTION = re.compile(r'^\s*(normal|uniform)\s*\(([^,()]*),([^,()]*)\)\s*$')


@dataclass(frozen=True)
class Vary:
    """A Monte Carlo key: normal(a=mean, b=std) or uniform(a=low, b=high); whole: the key
    holds an integer in the scenario, so draws are rounded to whole numbers."""

    key: str
    law: str
    a: float
    b: float
    whole: bool = False

    def text(self):
        return f'{self.law}({self.a:g}, {self.b:g})' + (', rounded' if self.whole else '')

    def draw(self, rng, n):
        x = rng.normal(self.a, self.b, n) if self.law == 'normal' else \
            rng.uniform(self.a, self.b, n)
        if not np.isfinite(x).all():
            raise RefuelError(f'--vary {cut(self.key)}={self.text()}: draws overflow; give a '
                              'narrower distribution')
        return np.round(x) if self.whole else x


class Runs:
    """The runs of a plan as a sequence, made when asked for: run i is combination
    i // samples of the --set values with Monte Carlo draw i % samples."""

    def __init__(self, keys, sets, draws, whole=()):
        self.keys, self.sets, self.draws, self.whole = keys, sets, draws, whole
        self.per = max(1, len(draws))
        self.size = math.prod(len(v) for _, v in sets) * self.per

    def __len__(self):
        return self.size

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self.size))]
        if not -self.size <= i < self.size:
            raise IndexError(i)
        combo, sample = divmod(i % self.size, self.per)
        values = []
        for _, options in reversed(self.sets):  # the last key varies fastest, as product()
            combo, k = divmod(combo, len(options))
            values.append(options[k])
        drawn = tuple(int(x) if w else float(x) for x, w in zip(self.draws[sample], self.whole)
                      ) if len(self.draws) else ()
        return tuple(zip(self.keys, tuple(reversed(values)) + drawn))


@dataclass(frozen=True)
class Plan:
    """The runs of a sweep: runs[i] = ((key, value), ...) applied to base (a Scenario)."""

    base: object
    keys: tuple
    runs: Runs
    sets: tuple = ()
    varies: tuple = ()
    samples: int = 0
    seed: int = 0

    def scenario(self, index, baseline=False):
        """The Scenario of run index (with its flow set to 0 for the baseline)."""
        return build(self.base, self.runs[index], baseline, f'run {index}')

    def nominal(self):
        """Run 0's --set values on the base scenario, without the draws (valid: every --set
        value was tried)."""
        return build(self.base, tuple((k, v[0]) for k, v in self.sets), False, 'nominal')


def cut(text):
    """A user's text, escaped (no newline survives repr) and clipped for a message."""
    return clip(repr(text)[1:-1], 60)


def plan(base, sets=(), varies=(), samples=0, seed=0):
    """The Plan of a sweep of Scenario base; RefuelError for an unknown key, a value that
    gives no valid scenario, a distribution that is no distribution, too many runs."""
    data = scenario_data(base.text)
    parsed_sets = [_parse_set(data, text) for text in sets]
    parsed_varies = [_parse_vary(base, data, text) for text in varies]
    if parsed_varies and samples < 1:
        raise RefuelError('--vary needs --samples N (N >= 1 Monte Carlo runs)')
    if samples and not parsed_varies:
        raise RefuelError('--samples needs at least one --vary KEY=normal(MEAN,STD) or '
                          'uniform(LOW,HIGH)')
    if not 0 <= seed <= SEED_MAX:
        raise RefuelError(f'--seed must be in [0, 2**63 - 1], got {seed}')
    keys = [k for k, _ in parsed_sets] + [v.key for v in parsed_varies]
    if len(set(keys)) != len(keys):
        raise RefuelError(f'--set/--vary: a key is given twice ({", ".join(map(cut, keys))})')
    total = math.prod(len(values) for _, values in parsed_sets) * max(1, samples)
    if total > RUNS_MAX:
        raise RefuelError(f'{total} runs: a sweep is at most {RUNS_MAX} runs')
    first = [(k, values[0]) for k, values in parsed_sets]
    for i, (key, values) in enumerate(parsed_sets):  # each value once, the others at their
        for value in values:                          # first (not every combination: a
            combo = first[:i] + [(key, value)] + first[i + 1:]  # product may be huge)
            build(base, tuple(combo), False, 'with --set')
    rng = np.random.default_rng(seed)
    draws = np.array([v.draw(rng, samples) for v in parsed_varies]).T if samples else ()
    runs = Runs(tuple(keys), tuple(parsed_sets), draws, tuple(v.whole for v in parsed_varies))
    return Plan(base, tuple(keys), runs,
                tuple(parsed_sets), tuple(parsed_varies), samples, seed)


def build(base, assignments, baseline=False, label='run'):
    """Scenario base with assignments ((key, value), ...); baseline: no flow."""
    data = _copy(_data(base.text))
    for key, value in assignments:
        assign(data, key, value)
    if baseline:
        data['transfer']['rate'] = 0.0
    what = ', '.join(f'{cut(k)}={_show(v)}' for k, v in assignments)
    source = f'{base.name} {label}' + (f' ({what})' if what else '') \
        + (' baseline' if baseline else '')
    return scenario_from_dict(data, source, yaml.dump(data, Dumper=_DUMPER, sort_keys=False))


def _copy(node):
    """A deep copy in which no two places share an object (YAML anchors and aliases made
    them one: an edit of one would change both)."""
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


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
    """The canonical spelling of an existing key (list indices as written by str(int)) and
    its value; RefuelError if there is none."""
    node, parts = data, []
    try:
        for part in key.split('.'):
            if isinstance(node, list):
                index = int(part)
                if not 0 <= index < len(node):
                    raise IndexError(part)
                part, node = str(index), node[index]
            else:
                node = node[part]
            parts.append(part)
    except (LookupError, ValueError, TypeError):
        raise RefuelError(f'{cut(key)}: no such key in the scenario') from None
    return '.'.join(parts), node


def _canonical(data, key):
    """key with its list indices spelled canonically (tanks.00.fuel -> tanks.0.fuel), so that
    one key cannot be given twice under two spellings; a new last key stays as given."""
    assign(_copy(data), key, None)
    head, _, last = key.rpartition('.')
    if head:
        head, parent = _lookup(data, head)
        if isinstance(parent, list):
            last = str(int(last))
    return f'{head}.{last}' if head else last


def _parse_set(data, text):
    if '=' not in text:
        raise RefuelError(f'--set {cut(text)}: expected KEY=V1,V2,... (e.g. transfer.rate='
                          '0.01,0.05)')
    key, values = text.split('=', 1)
    key = _canonical(data, key)
    try:  # as the scenario reads YAML: 1e-7 is a number
        parsed = [scenario_data(v) if v.strip() else None for v in values.split(',')]
    except ValueError as exc:
        if 'integer string conversion' not in str(exc):
            raise RefuelError(f'--set {cut(key)}: {cut(values)}: {cut(str(exc))}') from None
        raise RefuelError(f'--set {cut(key)}: {cut(values)} is too large for a number '
                          '(more than 4 300 digits)') from None
    except (yaml.YAMLError, RecursionError, TypeError, AttributeError):
        hint = ' (a value cannot hold a comma)' if ',' in values else ''
        raise RefuelError(f'--set {cut(key)}: {cut(values)} is not a comma-separated list of '
                          f'YAML scalars{hint}') from None
    for text, value in zip(values.split(','), parsed):  # beyond a float (2**1024): no value
        if isinstance(value, int) and value.bit_length() > 1024:  # and no str() (4300 cap)
            raise RefuelError(f'--set {cut(key)}: {cut(text)} is too large for a number')
    return key, parsed


def _parse_vary(base, data, text):
    if '=' not in text:
        raise RefuelError(f'--vary {cut(text)}: expected KEY=normal(MEAN,STD) or '
                          'KEY=uniform(LOW,HIGH)')
    key, law = text.split('=', 1)
    key, current = _lookup(data, key)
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
    if match.group(1) == 'uniform' and (b < a or not math.isfinite(b - a)):
        raise RefuelError(f'--vary {cut(key)}: uniform({a:g}, {b:g}) needs LOW <= HIGH and '
                          'a finite width')
    return Vary(key, match.group(1), a, b, whole=_whole(base, key, current))


def _whole(base, key, current):
    """True if the scenario takes only whole numbers at key (a seed; not a rate that happens
    to be written 10): asked of the scenario's own validation with a fraction."""
    if not isinstance(current, int):
        return False
    try:
        build(base, ((key, current + 0.5),))
    except RefuelError as exc:
        return 'integer' in str(exc)
    return False


def _show(value):
    return f'{value:.6g}' if isinstance(value, float) else cut(str(value))
