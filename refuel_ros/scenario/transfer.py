"""transfer: from which tank to which, rate, limits, amount, ramp, the line."""
import math

from . import spec
from .fields import FLOW_MAX, ITEMS_MAX, MASS_RANGE, RAMP_MIN, Section, TIME_MAX, show
from .model import Transfer

TRANSFER = spec.Block({
    'from': spec.string(doc='the donor tank (a tanks[].name)'),
    'to': spec.string(doc='the receiving tank (a tanks[].name)'),
    'max_rate': spec.number(low=0.0, low_open=True, high=FLOW_MAX, unit='kg/s'),
    'min_rate': spec.number(0.0, low=-FLOW_MAX, high=0.0,
                            unit='kg/s (negative allows reverse flow)'),
    'rate': spec.number(low=-FLOW_MAX, high=FLOW_MAX, unit='kg/s',
                        doc='kg/s at t = 0, within [min_rate, max_rate]'),
    'amount': spec.number(math.inf, low=0.0, low_open=True, high=MASS_RANGE[1], unit='kg'),
    'line': spec.raw({'type': 'array', 'maxItems': ITEMS_MAX, 'items': spec.vector().json()},
                     [], doc='waypoints [x, y, z] (m, stack) between the tanks'),
    'line_mass': spec.number(0.0, low=0.0, high=MASS_RANGE[1], unit='kg'),
    'ramp_s': spec.number(0.0, low=0.0, high=TIME_MAX, unit='s',
                          doc=f's: 0 (a step) or at least {RAMP_MIN:g} s'),
}, rules=({'properties': {'ramp_s': {'not': {'exclusiveMinimum': 0.0,
                                             'exclusiveMaximum': RAMP_MIN}}}},))


def read_transfer(top, tanks):
    sec = top.section('transfer')
    names = [t.name for t in tanks]
    source = sec.get('from')
    target = sec.get('to')
    for key, name in (('from', source), ('to', target)):
        if name not in names:
            sec.fail(f'no tank named {show(name)} (tanks: {", ".join(names)})', key)
    if source == target:
        sec.fail('a tank cannot transfer to itself', 'to')
    max_rate = sec.get('max_rate')
    min_rate = sec.get('min_rate')
    rate = sec.get('rate', low=min_rate, high=max_rate)
    amount = sec.get('amount')
    line = sec.get('line')
    if not isinstance(line, list) or len(line) > ITEMS_MAX:
        sec.fail(f'must be a list of at most {ITEMS_MAX} waypoints [x, y, z] (m, stack), got '
                 f'{show(line)}', 'line')
    points = Section(dict(enumerate(line)), sec.where('line'), sec.source)
    line = tuple(points.vector(i) for i in range(len(line)))
    line_mass = sec.get('line_mass')
    ramp_s = sec.get('ramp_s')
    if 0.0 < ramp_s < RAMP_MIN:
        sec.fail(f'must be 0 (a step) or at least {RAMP_MIN:g} s, got {ramp_s:g}: a shorter '
                 'ramp is a step that the integrator would have to resolve', 'ramp_s')
    sec.done()
    return Transfer(source, target, rate, max_rate, min_rate, amount, line, line_mass, ramp_s)
