"""transfer: from which tank to which, rate, limits, amount, ramp, the line."""
import math

from .fields import FLOW_MAX, ITEMS_MAX, MASS_RANGE, RAMP_MIN, Section, TIME_MAX, show
from .model import Transfer


def read_transfer(top, tanks):
    sec = top.section('transfer')
    names = [t.name for t in tanks]
    source = sec.string('from')
    target = sec.string('to')
    for key, name in (('from', source), ('to', target)):
        if name not in names:
            sec.fail(f'no tank named {show(name)} (tanks: {", ".join(names)})', key)
    if source == target:
        sec.fail('a tank cannot transfer to itself', 'to')
    max_rate = sec.number('max_rate', low=0.0, low_open=True, high=FLOW_MAX, unit='kg/s')
    min_rate = sec.number('min_rate', 0.0, low=-FLOW_MAX, high=0.0,
                          unit='kg/s (negative allows reverse flow)')
    rate = sec.number('rate', low=min_rate, high=max_rate, unit='kg/s')
    amount = sec.number('amount', math.inf, low=0.0, low_open=True, high=MASS_RANGE[1],
                        unit='kg')
    line = sec.raw('line', [])
    if not isinstance(line, list) or len(line) > ITEMS_MAX:
        sec.fail(f'must be a list of at most {ITEMS_MAX} waypoints [x, y, z] (m, stack), got '
                 f'{show(line)}', 'line')
    points = Section(dict(enumerate(line)), sec.where('line'), sec.source)
    line = tuple(points.vector(i) for i in range(len(line)))
    line_mass = sec.number('line_mass', 0.0, low=0.0, high=MASS_RANGE[1], unit='kg')
    ramp_s = sec.number('ramp_s', 0.0, low=0.0, high=TIME_MAX, unit='s')
    if 0.0 < ramp_s < RAMP_MIN:
        sec.fail(f'must be 0 (a step) or at least {RAMP_MIN:g} s, got {ramp_s:g}: a shorter '
                 'ramp is a step that the integrator would have to resolve', 'ramp_s')
    sec.done()
    return Transfer(source, target, rate, max_rate, min_rate, amount, line, line_mass, ramp_s)
