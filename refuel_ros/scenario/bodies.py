"""bodies: dry structures, their shapes, inertia, orientation and panels (plates)."""
import math

import numpy as np

from ..dynamics.rotation import euler321_to_matrix, quat_to_matrix
from . import spec
from .fields import AREA_PER_MASS_MAX, LENGTH_MAX, MASS_RANGE, REQUIRED, Section, SIZE_MIN, show
from .model import AXES, Body, Hinge, Panel, Shape, SHAPES

SIZE = dict(low=SIZE_MIN, high=LENGTH_MAX, unit='m')
MASS = dict(low=MASS_RANGE[0], high=MASS_RANGE[1], unit='kg')
INERTIA_MAX = MASS_RANGE[1] * LENGTH_MAX ** 2
SHAPE = spec.Variant({
    'type': spec.string(choices=SHAPES),
    'size': spec.Key('vector', unit='m', high=LENGTH_MAX,
                     schema=spec.numbers(3, SIZE_MIN, LENGTH_MAX), doc='box edges (m)'),
    'axis': spec.string('x', choices=tuple(AXES), doc="a cylinder's axis"),
    'radius': spec.number(**SIZE),
    'length': spec.number(**SIZE),
}, by='type', cases={'box': (('size',), ('size',)),
                     'cylinder': (('radius', 'length'), ('axis', 'radius', 'length')),
                     'point': ((), ())})
OPTICAL = spec.Block({
    'specular': spec.number(0.1, low=0.0, high=1.0),
    'diffuse': spec.number(0.5, low=0.0, high=1.0),
}, optional=True, doc='fractions of the light reflected; specular + diffuse <= 1')
ORIENTATION = spec.Block({
    'euler_321_deg': spec.vector(spec.MAYBE, unit='deg', high=360.0),
    'quaternion_wxyz': spec.raw(spec.numbers(4, -1e3, 1e3), spec.MAYBE),
}, optional=True, rules=({'oneOf': [spec.present('euler_321_deg'),
                                    spec.present('quaternion_wxyz')]},),
    doc='shape axes -> stack axes: exactly one of euler_321_deg or quaternion_wxyz')
HINGE_ANGLE_MAX = math.pi / 2  # rad: a panel turned further would fold into its body
HINGE = spec.Block({
    'axis': spec.direction(doc='the hinge line (stack axes), along side a or side b; it runs '
                           "along the panel's root edge, the one nearer its body's centroid"),
    'stiffness': spec.number(low=0.0, low_open=True, high=1e9, unit='N·m/rad'),
    'damping': spec.number(0.0, low=0.0, high=1e9, unit='N·m·s/rad'),
    'angle0': spec.number(0.0, low=-HINGE_ANGLE_MAX, high=HINGE_ANGLE_MAX, unit='rad',
                          doc='rad at t = 0, right-handed about the axis'),
    'rate0': spec.number(0.0, low=-10.0, high=10.0, unit='rad/s'),
}, optional=True, doc='a rigid panel turning on a torsional spring and damper about its root '
   'edge (docs/physics.md, hinged panels)')
PANEL = spec.Block({
    'name': spec.name(),
    'size': spec.raw(spec.numbers(2, SIZE_MIN, LENGTH_MAX), doc='[a, b] (m)'),
    'normal': spec.direction(doc='front face normal (stack axes)'),
    'axis': spec.direction(None, doc='along side a (stack axes), not along the normal'),
    'mass': spec.number(**MASS),
    'optical': OPTICAL,
    'position': spec.vector(doc='centroid (m, stack)'),
    'hinge': HINGE,
})
BODY = spec.Block({
    'name': spec.name(),
    'mass': spec.number(**MASS),
    'shape': SHAPE,
    'position': spec.vector(doc='centroid (m, stack)'),
    'optical': OPTICAL,
    'inertia': spec.raw(spec.numbers(6, -INERTIA_MAX, INERTIA_MAX), None,
                        doc='[ixx, iyy, izz, ixy, ixz, iyz] kg·m² about the centroid'),
    'orientation': ORIENTATION,
    'panels': spec.Items(PANEL, optional=True),
})


# --------------------------------------------------------------------------- sections

def read_shape(sec):
    kind = sec.get('type')
    if kind == 'box':
        size = sec.get('size')
        if min(size) < SIZE_MIN:
            sec.fail(f'box edges must be >= {SIZE_MIN:g} m, got {list(size)}', 'size')
        shape = Shape('box', size=size)
    elif kind == 'cylinder':
        axis = sec.get('axis')
        shape = Shape('cylinder', radius=sec.get('radius'), length=sec.get('length'),
                      axis=AXES[axis])
    else:
        shape = Shape('point')
    sec.done()
    return shape


def read_bodies(top):
    bodies = []
    for sec in top.items('bodies'):
        name = sec.get('name')
        if name in [b.name for b in bodies]:
            sec.fail(f'duplicate body name {name!r}', 'name')
        mass = sec.get('mass')
        shape = read_shape(sec.section('shape'))
        position = sec.get('position')
        specular, diffuse = read_optical(sec.section('optical', {}))
        inertia = read_inertia(sec) if 'inertia' in sec.data else sec.get('inertia')
        orientation = read_orientation(sec.section('orientation', None))
        panels = tuple(read_panel(p, position) for p in sec.items('panels')) \
            if 'panels' in sec.data else ()
        sec.raw('panels', None)
        names = [p.name for p in panels]
        if len(set(names)) != len(names):
            sec.fail(f'duplicate panel name {next(n for n in names if names.count(n) > 1)!r}',
                     'panels')
        if largest_face(shape) > AREA_PER_MASS_MAX * mass:
            sec.fail(f'{largest_face(shape):.3g} m² of face for {mass:g} kg is '
                     f'{largest_face(shape) / mass:.3g} m²/kg; at most {AREA_PER_MASS_MAX:g} '
                     'm²/kg (lighter than any sail: drag and radiation would tear it away)',
                     'mass')
        sec.done()
        body = Body(name, mass, shape, position, specular, diffuse, inertia, orientation,
                    panels)
        bodies.append(body)
    return tuple(bodies)


def read_inertia(sec):
    """[ixx, iyy, izz, ixy, ixz, iyz] kg·m²: a physical central inertia (positive definite,
    principal moments obeying the triangle inequality)."""
    value = sec.get('inertia')
    if not isinstance(value, list) or len(value) != 6:
        sec.fail(f'must be [ixx, iyy, izz, ixy, ixz, iyz] in kg·m², got {show(value)}',
                 'inertia')
    inner = Section(dict(enumerate(value)), sec.where('inertia'), sec.source)
    six = tuple(inner.number(i, low=-INERTIA_MAX, high=INERTIA_MAX, unit='kg·m²')
                for i in range(6))
    xx, yy, zz, xy, xz, yz = six
    moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    scale = max(abs(moments).max(), 1e-300)
    if moments[0] <= 1e-12 * scale or moments[2] > moments[0] + moments[1] + 1e-9 * scale:
        sec.fail(f'principal moments {[float(f"{m:.6g}") for m in moments]} kg·m² are not a '
                 'rigid body\'s (each must be positive and at most the sum of the other two)',
                 'inertia')
    return six


def read_orientation(sec):
    """Rotation shape axes -> stack axes from euler_321_deg (roll, pitch, yaw) or
    quaternion_wxyz; None when absent."""
    if sec is None:
        return None
    if ('euler_321_deg' in sec.data) == ('quaternion_wxyz' in sec.data):
        sec.fail('give exactly one of euler_321_deg: [roll, pitch, yaw] or quaternion_wxyz: '
                 '[w, x, y, z]')
    if 'euler_321_deg' in sec.data:
        angles = sec.get('euler_321_deg')
        rows = euler321_to_matrix(*(math.radians(a) for a in angles))
    else:
        value = sec.get('quaternion_wxyz')
        if not isinstance(value, list) or len(value) != 4:
            sec.fail(f'must be [w, x, y, z], got {show(value)}', 'quaternion_wxyz')
        inner = Section(dict(enumerate(value)), sec.where('quaternion_wxyz'), sec.source)
        q = np.array([inner.number(i, low=-1e3, high=1e3) for i in range(4)])
        if np.linalg.norm(q) < 1e-9:
            sec.fail('must not be zero', 'quaternion_wxyz')
        rows = quat_to_matrix(q / np.linalg.norm(q))
    sec.done()
    return tuple(tuple(float(c) for c in row) for row in np.asarray(rows))


def unit_vector(sec, key, default=REQUIRED):
    v = spec.direction(default).read(sec, key)
    length = math.sqrt(sum(c * c for c in v))
    if length < 1e-9:
        sec.fail('must not be zero', key)
    return tuple(c / length for c in v)


def read_panel(sec, body_position=(0.0, 0.0, 0.0)):
    name = sec.get('name')
    size = sec.get('size')
    if not isinstance(size, list) or len(size) != 2:
        sec.fail(f'must be [a, b] in m, got {show(size)}', 'size')
    inner = Section(dict(enumerate(size)), sec.where('size'), sec.source)
    size = tuple(inner.number(i, low=SIZE_MIN, high=LENGTH_MAX, unit='m') for i in range(2))
    normal = unit_vector(sec, 'normal')
    axis = sec.get('axis')
    if axis is None:  # any in-plane direction: the stack axis least aligned with the normal
        axis = tuple(float(i == int(np.argmin(np.abs(normal)))) for i in range(3))
    axis = np.array(axis) - np.dot(axis, normal) * np.array(normal)
    if np.linalg.norm(axis) < 1e-6:
        sec.fail('must not be parallel to the normal', 'axis')
    mass = sec.get('mass')
    if size[0] * size[1] > AREA_PER_MASS_MAX * mass:
        sec.fail(f'{size[0] * size[1]:.3g} m² for {mass:g} kg is more than '
                 f'{AREA_PER_MASS_MAX:g} m²/kg', 'mass')
    specular, diffuse = read_optical(sec.section('optical', {'specular': 0.05, 'diffuse': 0.2}))
    axis = tuple((axis / np.linalg.norm(axis)).tolist())
    position = sec.get('position')
    hinge = read_hinge(sec.section('hinge', None), size, position, normal, axis, body_position)
    panel = Panel(name, size, position, normal, axis, mass, specular, diffuse, hinge)
    sec.done()
    return panel


def read_hinge(sec, size, position, normal, side_a, body_position):
    """panels[].hinge: the hinge line must run along a side; its root edge is the one of the
    two edges along it nearer the body's centroid."""
    if sec is None:
        return None
    axis = np.array(unit_vector(sec, 'axis'))
    side_b = np.cross(normal, side_a)
    along_a, along_b = abs(np.dot(axis, side_a)), abs(np.dot(axis, side_b))
    if max(along_a, along_b) < 1.0 - 1e-6:
        sec.fail(f'must run along side a {list(side_a)} or side b {list(side_b.tolist())} of '
                 f'the panel, got {[round(float(c), 6) for c in axis]}', 'axis')
    across = side_b if along_a > along_b else np.array(side_a)
    half = 0.5 * (size[1] if along_a > along_b else size[0])
    edges = [np.array(position) + s * half * across for s in (1.0, -1.0)]
    far = [float(np.linalg.norm(e - np.array(body_position))) for e in edges]
    if abs(far[0] - far[1]) < 1e-9 * max(1.0, max(far)):
        sec.fail("both edges along the hinge are as near the body's centroid: move the panel "
                 'off its body, so that one edge is its root', 'axis')
    root = edges[int(far[1] < far[0])]
    hinge = Hinge(tuple(axis.tolist()), sec.get('stiffness'), sec.get('damping'),
                  sec.get('angle0'), sec.get('rate0'), tuple(root.tolist()))
    sec.done()
    return hinge


def largest_face(shape):
    """Largest projected area (m²) of a body shape."""
    if shape.kind == 'box':
        a, b, _ = sorted(shape.size, reverse=True)
        return a * b
    if shape.kind == 'cylinder':
        return max(2.0 * shape.radius * shape.length, math.pi * shape.radius ** 2)
    return 0.0


def read_optical(sec):
    specular = sec.get('specular')
    diffuse = sec.get('diffuse')
    if specular + diffuse > 1.0:
        sec.fail(f'specular + diffuse must be <= 1 (the rest is absorbed), got '
                 f'{specular + diffuse:g}')
    sec.done()
    return specular, diffuse
