"""tanks: propellant at the tank centroids, fill, fluid model and slosh."""
import numpy as np

from . import spec
from .bodies import unit_vector
from .fields import LENGTH_MAX, MASS_RANGE, Section, SIZE_MIN, show
from .model import AXES, SloshSpec, Tank, TANK_MODELS

SLOSH_FREQUENCY_MAX = 100.0  # Hz: a fixed step must resolve it (rate_hz well above it)
SLOSH = spec.Block({
    'mass_fraction': spec.number(low=0.0, low_open=True, high=0.999,
                                 doc="the share of the tank's fuel that sloshes"),
    'frequency_hz': spec.number(low=0.0, low_open=True, high=SLOSH_FREQUENCY_MAX, unit='Hz'),
    'damping_ratio': spec.number(0.0, low=0.0, high=10.0),
    'axes': spec.raw({'type': 'array', 'minItems': 1, 'maxItems': 3, 'items': {'anyOf': [
        {'enum': list(AXES)}, spec.direction().json()]}}, ['y', 'z'],
        doc='x, y, z or unit vectors, mutually perpendicular'),
}, optional=True, doc='one spring-mass-damper per tank (docs/physics.md, slosh)')
TANK = spec.Block({
    'name': spec.name(),
    'body': spec.string(doc='the body that carries it (a bodies[].name)'),
    'model': spec.string('point', choices=TANK_MODELS),
    'position': spec.vector(spec.MAYBE, doc="centroid (m, stack); a uniform tank's is its body's"),
    'radius': spec.number(spec.MAYBE, low=SIZE_MIN, high=LENGTH_MAX, unit='m',
                          doc='m, a sphere tank only'),
    'capacity': spec.number(low=MASS_RANGE[0], high=MASS_RANGE[1], unit='kg'),
    'fuel': spec.number(low=0.0, high=MASS_RANGE[1], unit='kg', doc='kg, at most capacity'),
    'slosh': SLOSH,
}, rules=({'if': spec.equals('model', 'sphere'), 'then': spec.present('radius'),
           'else': {'not': spec.present('radius')}},
          {'if': {'not': spec.equals('model', 'uniform')}, 'then': spec.present('position')}))


def read_tanks(top, bodies):
    tanks = []
    by_name = {b.name: b for b in bodies}
    for sec in top.items('tanks'):
        name = sec.get('name')
        if name in [t.name for t in tanks]:
            sec.fail(f'duplicate tank name {name!r}', 'name')
        body = sec.reference('body', list(by_name), 'body', 'bodies')
        model = sec.get('model')
        if model == 'uniform':
            position = sec.get('position', default=by_name[body].position)
            if position != by_name[body].position:
                sec.fail('a uniform tank fills its body: its position must be the body\'s '
                         f'{list(by_name[body].position)} (or omit it)', 'position')
            if by_name[body].shape.kind == 'point':
                sec.fail(f'a uniform tank needs a body with a shape; {body!r} is a point',
                         'model')
        else:
            position = sec.get('position')
        radius = sec.get('radius') if model == 'sphere' else 0.0
        capacity = sec.get('capacity')
        fuel = sec.get('fuel')
        if fuel > capacity:
            sec.fail(f'fuel {fuel:g} kg exceeds the capacity {capacity:g} kg', 'fuel')
        slosh = read_slosh(sec.section('slosh', None))
        sec.done()
        tanks.append(Tank(name, body, position, capacity, fuel, model, radius, slosh))
    return tuple(tanks)


def read_slosh(sec):
    """tanks[].slosh: {mass_fraction, frequency_hz, damping_ratio, axes}."""
    if sec is None:
        return None
    fraction = sec.get('mass_fraction')
    frequency = sec.get('frequency_hz')
    zeta = sec.get('damping_ratio')
    axes_raw = sec.get('axes')
    if not isinstance(axes_raw, list) or not 1 <= len(axes_raw) <= 3:
        sec.fail(f'must be a list of 1 to 3 axes (x, y, z or a unit vector), got '
                 f'{show(axes_raw)}', 'axes')
    axes, labels = [], []
    inner = Section(dict(enumerate(axes_raw)), sec.where('axes'), sec.source)
    for i, a in enumerate(axes_raw):
        if isinstance(a, str) and a in AXES:
            axes.append(tuple(float(j == AXES[a]) for j in range(3)))
            labels.append(a)
        else:
            axes.append(unit_vector(inner, i))
            labels.append(f'axis{i}')
    gram = np.array(axes) @ np.array(axes).T
    if np.abs(gram - np.eye(len(axes))).max() > 1e-6:
        sec.fail('the axes must be mutually perpendicular', 'axes')
    sec.done()
    return SloshSpec(fraction, frequency, zeta, tuple(axes), tuple(labels))
