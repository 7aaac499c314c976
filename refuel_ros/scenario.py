"""Scenario files: schema (DESIGN.md §5), loading, validation with messages for people.

A scenario is YAML with ``version: 1``. Every key is checked: unknown keys, wrong types,
non-finite or out-of-range numbers, inconsistent tanks and singular inertia are reported as
``ScenarioError("<file>: <key path>: <problem>")``. Units are SI; angles are in degrees only in
keys ending in ``_deg`` and are stored here in radians.
"""
import math
import os
import re
import stat
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import yaml

from .dynamics.rotation import euler321_to_matrix, quat_to_matrix
from .dynamics.stack import mass_model, transfer_bounds
from .errors import ScenarioError, clip
from .resources import config_path

VERSION = 1
DEFAULT_SCENARIO = 'oe_astro_nextsat'
DEFAULT_EPOCH = '2000-01-01T12:00:00Z'
R_EARTH = 6378.137e3  # m; altitude is measured above this sphere
SHAPES = ('box', 'cylinder', 'point')
TANK_MODELS = ('point', 'sphere', 'uniform')
AXES = {'x': 0, 'y': 1, 'z': 2}

# Sane physical ranges: anything outside is a typo or an attack, and past them the integrator
# leaves floating point (1e308 kg ran to NaN). The largest real cases sit far inside.
MASS_RANGE = (1e-3, 1e7)  # kg, one body or tank (the Saturn V stack was 2.9e6 kg)
LENGTH_MAX = 1e3  # m, any coordinate or dimension of a docked stack
SIZE_MIN = 1e-3  # m, smallest box edge, cylinder radius or length, sphere radius
RATE_MAX = 20.0  # rad/s per axis of the initial angular velocity (about 190 rpm)
FLOW_MAX = 1e4  # kg/s (a Saturn V F-1 engine burned 2.6e3 kg/s)
THRUST_MAX = 1e7  # N
TIME_MAX = 1e9  # s, thruster schedule times (31 years)
RAMP_MIN = 1e-3  # s: transfer.ramp_s below this is a step (0), not a ramp
DIPOLE_MAX = 1e6  # A·m² (spacecraft carry 1 to 1e3; magnetorquers of large ones 1e4)
AREA_PER_MASS_MAX = 1e3  # m²/kg of a body's largest face (solar sails flown: 3 to 15 m²/kg)
# Loading: a scenario is a small hand-written file.
FILE_MAX_BYTES = 256 << 10  # the mission files are 3 kB; PyYAML parses about 100 kB/s
NODES_MAX = 100_000  # YAML nodes after alias expansion (a "billion laughs" file has 1e9)
SHOW_CHARS = 60  # of a bad value quoted in an error message
PATH_CHARS = 200  # of a file path in an error message
ITEMS_MAX = 64  # bodies, tanks or thrusters: each one costs every step
# Names of scenarios, bodies, tanks and thrusters: they go into messages, diagnostics keys and
# log metadata, so one line and no surprises.
NAME = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_.+-]{0,63}')


@dataclass(frozen=True)
class Shape:
    """Dry-structure shape: box (size, m), cylinder (radius, length m; axis 0/1/2) or point."""

    kind: str
    size: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    axis: int = 0


@dataclass(frozen=True)
class Panel:
    """A flat appendage (solar array, antenna): sides a along ``axis`` and b across it (m),
    centroid (m, stack), unit normal of its front face and unit axis (stack axes), mass (kg)
    and optical fractions of both faces."""

    name: str
    size: tuple
    position: tuple
    normal: tuple
    axis: tuple
    mass: float
    specular: float = 0.05
    diffuse: float = 0.2


@dataclass(frozen=True)
class Body:
    """A dry structure: mass (kg) without tank propellant, centroid position (m, stack), and
    the optical fractions of its surface (specular, diffuse; the rest is absorbed).

    inertia: measured central inertia (ixx, iyy, izz, ixy, ixz, iyz) kg·m², stack axes, which
    replaces the shape's; orientation: rows of the rotation shape axes -> stack axes; panels:
    appendages, each its own mass and plates."""

    name: str
    mass: float
    shape: Shape
    position: tuple
    specular: float = 0.1
    diffuse: float = 0.5
    inertia: tuple = None
    orientation: tuple = None
    panels: tuple = ()


@dataclass(frozen=True)
class SloshSpec:
    """A tank's equivalent spring-mass-damper: fraction of its fuel that sloshes, natural
    frequency (Hz), damping ratio and the unit axes (stack) it moves along, with their labels."""

    mass_fraction: float
    frequency_hz: float
    damping_ratio: float
    axes: tuple
    labels: tuple


@dataclass(frozen=True)
class Tank:
    """Propellant held in a body. model: point | sphere (constant volume, radius m) | uniform
    (propellant spread through the host body's shape, centroid at the body centroid)."""

    name: str
    body: str
    position: tuple
    capacity: float
    fuel: float
    model: str
    radius: float = 0.0
    slosh: SloshSpec = None


@dataclass(frozen=True)
class Transfer:
    """Flow from tank ``source`` to ``target``: initial rate and limits (kg/s), amount (kg);
    the line's waypoints between the tank centroids (m, stack), the propellant that always
    fills it (kg) and the time (s) over which ṁ ramps to a new command."""

    source: str
    target: str
    rate: float
    max_rate: float
    min_rate: float = 0.0
    amount: float = math.inf
    line: tuple = ()
    line_mass: float = 0.0
    ramp_s: float = 0.0


@dataclass(frozen=True)
class Orbit:
    """Initial orbit of the stack COM: semi-major axis (m), eccentricity, angles (rad), epoch
    (UTC datetime of t = 0), and whether J2 is included."""

    semi_major_axis: float
    eccentricity: float
    inclination: float
    raan: float
    arg_perigee: float
    true_anomaly: float
    epoch: datetime
    j2: bool = False


@dataclass(frozen=True)
class Thruster:
    """A thruster firing during the docked phase (plume impingement, PHYSICS.md §3.4)."""

    name: str
    body: str
    position: tuple
    direction: tuple
    thrust: float
    exponent: float
    specular: float
    schedule: tuple


@dataclass(frozen=True)
class Wheel:
    """A balanced reaction wheel: spin axis (unit, stack axes), inertia J about it (kg·m²,
    part of its body's inertia), motor torque and speed limits (N·m, rad/s), speed relative to
    the body at t = 0 (rad/s), Coulomb (N·m) and viscous (N·m·s/rad) friction."""

    name: str
    axis: tuple
    inertia: float
    max_torque: float
    max_speed: float
    initial_speed: float = 0.0
    coulomb: float = 0.0
    viscous: float = 0.0


@dataclass(frozen=True)
class RcsThruster:
    """An attitude-control thruster that burns propellant: nozzle position (m, stack), exhaust
    direction (unit, stack axes; the force on the stack is −thrust · direction), thrust (N),
    specific impulse (s), the tank it draws from, the shortest firing it can make (s), and the
    plume's cosine exponent and specular fraction (for impingement, with ``plume``)."""

    name: str
    body: str
    position: tuple
    direction: tuple
    thrust: float
    isp: float
    tank: str
    min_on_s: float = 0.0
    exponent: float = 5.0
    specular: float = 0.0


@dataclass(frozen=True)
class Imu:
    """Rate gyro and accelerometer: output rate (Hz), gyro angle random walk N (rad/s/√Hz),
    bias instability B (rad/s), rate random walk K (rad/s²/√Hz), initial bias (rad/s, stack
    axes), accelerometer velocity random walk (m/s²/√Hz) and position (m, stack)."""

    rate_hz: float
    gyro_noise_density: float = 0.0
    gyro_bias_instability: float = 0.0
    gyro_random_walk: float = 0.0
    initial_bias: tuple = (0.0, 0.0, 0.0)
    accel_noise_density: float = 0.0
    position: tuple = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class StarTracker:
    """Star tracker: output rate (Hz), 1σ noise across and about the boresight (rad),
    boresight (unit, stack axes) and the Sun exclusion half-angle (rad)."""

    rate_hz: float
    noise_cross: float = 0.0
    noise_roll: float = 0.0
    boresight: tuple = (0.0, 0.0, 1.0)
    sun_exclusion: float = 0.0


@dataclass(frozen=True)
class Sensors:
    """The sensor block: the noise seed and the devices present (None when absent)."""

    seed: int = 0
    imu: Imu = None
    star_tracker: StarTracker = None


@dataclass(frozen=True)
class Attitude:
    """Initial attitude: 3-2-1 angles (rad) of stack w.r.t. ``frame``; ω (rad/s) of stack
    w.r.t. eci in stack axes."""

    frame: str
    euler_321: tuple
    angular_velocity: tuple
    rate_frame: str = 'eci'


@dataclass(frozen=True)
class Environment:
    """Which disturbance torques are on (models: refuel_ros.environment)."""

    gravity_gradient: bool = False
    drag: bool = False
    drag_cd: float = 2.2
    drag_cd_model: str = 'constant'
    srp: bool = False
    plume: bool = False
    shadow: str = 'cylindrical'
    magnetic_dipole: tuple = None  # A·m², stack axes

    def enabled(self):
        """Names of the disturbance sources switched on."""
        flags = {'gravity_gradient': self.gravity_gradient, 'drag': self.drag,
                 'srp': self.srp, 'plume': self.plume,
                 'magnetic': self.magnetic_dipole is not None}
        return tuple(name for name, on in flags.items() if on)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``text`` is the YAML it came from (stored in logs)."""

    name: str
    description: str
    bodies: tuple
    tanks: tuple
    transfer: Transfer
    orbit: object
    attitude: Attitude
    environment: Environment
    thrusters: tuple
    source: str
    text: str
    wheels: tuple = ()
    sensors: Sensors = Sensors()
    rcs: tuple = ()

    def tank_index(self, name):
        """Index of the tank called name in ``tanks``."""
        return [t.name for t in self.tanks].index(name)


# --------------------------------------------------------------------------- validation helpers

_REQUIRED = object()
_DEG_HINT = 'angles are given in degrees in keys ending in _deg'


class _Section:
    """A mapping being read: remembers its key path and reports unused keys."""

    def __init__(self, data, path, source):
        self.source = source
        self.path = path
        if not isinstance(data, dict):
            self.fail(f'must be a mapping of keys, got {type(data).__name__}')
        self.data = data
        self.used = set()

    def where(self, key=None):
        if key is None:
            return self.path or '<top level>'
        return f'{self.path}.{key}' if self.path else str(key)

    def fail(self, problem, key=None):
        raise ScenarioError(f'{self.source}: {self.where(key)}: {problem}')

    def raw(self, key, default=_REQUIRED):
        self.used.add(key)
        if key in self.data:
            return self.data[key]
        if default is _REQUIRED:
            self.fail('missing required key', key)
        return default

    def number(self, key, default=_REQUIRED, low=-math.inf, high=math.inf, unit='',
               low_open=False):
        value = self.raw(key, default)
        if value is default and default is not _REQUIRED:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f'must be a number{unit and " in " + unit}, got {_show(value)}', key)
        try:
            value = float(value)
        except OverflowError:
            self.fail(f'is too large for a number ({len(str(abs(value)))} digits)', key)
        if not math.isfinite(value):
            self.fail(f'must be finite, got {value}', key)
        if value < low or (low_open and value <= low) or value > high:
            bound = f'> {low:g}' if low_open else f'>= {low:g}'
            rng = bound if high == math.inf else f'in {"(" if low_open else "["}{low:g}, ' \
                f'{high:g}]'
            self.fail(f'must be {rng}{unit and " " + unit}, got {value:g}', key)
        return value

    def vector(self, key, default=_REQUIRED, unit='m', high=LENGTH_MAX):
        value = self.raw(key, default)
        if value is default and default is not _REQUIRED:
            return value
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            self.fail(f'must be a list of 3 numbers ({unit}), got {_show(value)}', key)
        inner = _Section({i: v for i, v in enumerate(value)}, self.where(key), self.source)
        return tuple(inner.number(i, unit=unit, low=-high, high=high) for i in range(3))

    def string(self, key, default=_REQUIRED, choices=None):
        value = self.raw(key, default)
        if value is default and default is not _REQUIRED:
            return value
        if not isinstance(value, str) or not value:
            self.fail(f'must be a non-empty string, got {_show(value)}', key)
        if choices and value not in choices:
            self.fail(f'must be one of {", ".join(choices)}; got {_show(value)}', key)
        return value

    def name(self, key):
        """A name: letters, digits and _ . + - (starting with a letter, digit or _), at most
        64 characters."""
        value = self.string(key)
        if not NAME.fullmatch(value):
            self.fail(f'must be a name of letters, digits and _ . + - (at most 64), got '
                      f'{_show(value)}', key)
        return value

    def flag(self, key, default=False):
        value = self.raw(key, default)
        if not isinstance(value, bool):
            self.fail(f'must be true or false, got {_show(value)}', key)
        return value

    def section(self, key, default=_REQUIRED):
        value = self.raw(key, default)
        if value is None and default is not _REQUIRED:
            return None
        return _Section(value, self.where(key), self.source)

    def items(self, key):
        value = self.raw(key)
        if not isinstance(value, list) or not value:
            self.fail('must be a non-empty list', key)
        if len(value) > ITEMS_MAX:
            self.fail(f'at most {ITEMS_MAX} entries, got {len(value)}', key)
        return [_Section(v, f'{self.where(key)}[{i}]', self.source) for i, v in enumerate(value)]

    def done(self):
        unknown = [k for k in self.data if k not in self.used]
        if not unknown:
            return
        key = unknown[0] if NAME.fullmatch(str(unknown[0])) else _show(unknown[0])
        hint = f'allowed keys: {", ".join(sorted(map(str, self.used)))}'
        if f'{key}_deg' in self.used:
            hint = f'{_DEG_HINT}: use {key}_deg'
        self.fail(f'unknown key ({hint})', key)


def _show(value):
    """repr of a bad value for an error message, cut short (it may be anything)."""
    return clip(repr(value), SHOW_CHARS)


# --------------------------------------------------------------------------- sections

def _shape(sec):
    kind = sec.string('type', choices=SHAPES)
    if kind == 'box':
        size = sec.vector('size')
        if min(size) < SIZE_MIN:
            sec.fail(f'box edges must be >= {SIZE_MIN:g} m, got {list(size)}', 'size')
        shape = Shape('box', size=size)
    elif kind == 'cylinder':
        axis = sec.string('axis', 'x', choices=tuple(AXES))
        shape = Shape('cylinder', radius=sec.number('radius', low=SIZE_MIN, high=LENGTH_MAX,
                                                    unit='m'),
                      length=sec.number('length', low=SIZE_MIN, high=LENGTH_MAX, unit='m'),
                      axis=AXES[axis])
    else:
        shape = Shape('point')
    sec.done()
    return shape


def _bodies(top):
    bodies = []
    for sec in top.items('bodies'):
        name = sec.name('name')
        if name in [b.name for b in bodies]:
            sec.fail(f'duplicate body name {name!r}', 'name')
        mass = sec.number('mass', low=MASS_RANGE[0], high=MASS_RANGE[1], unit='kg')
        shape = _shape(sec.section('shape'))
        position = sec.vector('position')
        specular, diffuse = _optical(sec.section('optical', {}))
        inertia = _inertia(sec) if 'inertia' in sec.data else sec.raw('inertia', None)
        orientation = _orientation(sec.section('orientation', None))
        panels = tuple(_panel(p) for p in sec.items('panels')) if 'panels' in sec.data else ()
        sec.raw('panels', None)
        names = [p.name for p in panels]
        if len(set(names)) != len(names):
            sec.fail(f'duplicate panel name {next(n for n in names if names.count(n) > 1)!r}',
                     'panels')
        if _largest_face(shape) > AREA_PER_MASS_MAX * mass:
            sec.fail(f'{_largest_face(shape):.3g} m² of face for {mass:g} kg is '
                     f'{_largest_face(shape) / mass:.3g} m²/kg; at most {AREA_PER_MASS_MAX:g} '
                     'm²/kg (lighter than any sail: drag and radiation would tear it away)',
                     'mass')
        sec.done()
        body = Body(name, mass, shape, position, specular, diffuse, inertia, orientation,
                    panels)
        bodies.append(body)
    return tuple(bodies)


def _inertia(sec):
    """[ixx, iyy, izz, ixy, ixz, iyz] kg·m²: a physical central inertia (positive definite,
    principal moments obeying the triangle inequality)."""
    value = sec.raw('inertia')
    if not isinstance(value, list) or len(value) != 6:
        sec.fail(f'must be [ixx, iyy, izz, ixy, ixz, iyz] in kg·m², got {_show(value)}',
                 'inertia')
    inner = _Section(dict(enumerate(value)), sec.where('inertia'), sec.source)
    six = tuple(inner.number(i, low=-MASS_RANGE[1] * LENGTH_MAX ** 2,
                             high=MASS_RANGE[1] * LENGTH_MAX ** 2, unit='kg·m²')
                for i in range(6))
    xx, yy, zz, xy, xz, yz = six
    moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    scale = max(abs(moments).max(), 1e-300)
    if moments[0] <= 1e-12 * scale or moments[2] > moments[0] + moments[1] + 1e-9 * scale:
        sec.fail(f'principal moments {[float(f"{m:.6g}") for m in moments]} kg·m² are not a '
                 'rigid body\'s (each must be positive and at most the sum of the other two)',
                 'inertia')
    return six


def _orientation(sec):
    """Rotation shape axes -> stack axes from euler_321_deg (roll, pitch, yaw) or
    quaternion_wxyz; None when absent."""
    if sec is None:
        return None
    if ('euler_321_deg' in sec.data) == ('quaternion_wxyz' in sec.data):
        sec.fail('give exactly one of euler_321_deg: [roll, pitch, yaw] or quaternion_wxyz: '
                 '[w, x, y, z]')
    if 'euler_321_deg' in sec.data:
        angles = sec.vector('euler_321_deg', unit='deg', high=360.0)
        rows = euler321_to_matrix(*(math.radians(a) for a in angles))
    else:
        value = sec.raw('quaternion_wxyz')
        if not isinstance(value, list) or len(value) != 4:
            sec.fail(f'must be [w, x, y, z], got {_show(value)}', 'quaternion_wxyz')
        inner = _Section(dict(enumerate(value)), sec.where('quaternion_wxyz'), sec.source)
        q = np.array([inner.number(i, low=-1e3, high=1e3) for i in range(4)])
        if np.linalg.norm(q) < 1e-9:
            sec.fail('must not be zero', 'quaternion_wxyz')
        rows = quat_to_matrix(q / np.linalg.norm(q))
    sec.done()
    return tuple(tuple(float(c) for c in row) for row in np.asarray(rows))


def _unit_vector(sec, key, default=_REQUIRED):
    v = sec.vector(key, default, unit='direction', high=1e3)
    length = math.sqrt(sum(c * c for c in v))
    if length < 1e-9:
        sec.fail('must not be zero', key)
    return tuple(c / length for c in v)


def _panel(sec):
    name = sec.name('name')
    size = sec.raw('size')
    if not isinstance(size, list) or len(size) != 2:
        sec.fail(f'must be [a, b] in m, got {_show(size)}', 'size')
    inner = _Section(dict(enumerate(size)), sec.where('size'), sec.source)
    size = tuple(inner.number(i, low=SIZE_MIN, high=LENGTH_MAX, unit='m') for i in range(2))
    normal = _unit_vector(sec, 'normal')
    axis = sec.vector('axis', None, unit='direction', high=1e3)
    if axis is None:  # any in-plane direction: the stack axis least aligned with the normal
        axis = tuple(float(i == int(np.argmin(np.abs(normal)))) for i in range(3))
    axis = np.array(axis) - np.dot(axis, normal) * np.array(normal)
    if np.linalg.norm(axis) < 1e-6:
        sec.fail('must not be parallel to the normal', 'axis')
    mass = sec.number('mass', low=MASS_RANGE[0], high=MASS_RANGE[1], unit='kg')
    if size[0] * size[1] > AREA_PER_MASS_MAX * mass:
        sec.fail(f'{size[0] * size[1]:.3g} m² for {mass:g} kg is more than '
                 f'{AREA_PER_MASS_MAX:g} m²/kg', 'mass')
    specular, diffuse = _optical(sec.section('optical', {'specular': 0.05, 'diffuse': 0.2}))
    panel = Panel(name, size, sec.vector('position'), normal,
                  tuple((axis / np.linalg.norm(axis)).tolist()), mass, specular, diffuse)
    sec.done()
    return panel


def _largest_face(shape):
    """Largest projected area (m²) of a body shape."""
    if shape.kind == 'box':
        a, b, _ = sorted(shape.size, reverse=True)
        return a * b
    if shape.kind == 'cylinder':
        return max(2.0 * shape.radius * shape.length, math.pi * shape.radius ** 2)
    return 0.0


def _optical(sec):
    specular = sec.number('specular', 0.1, low=0.0, high=1.0)
    diffuse = sec.number('diffuse', 0.5, low=0.0, high=1.0)
    if specular + diffuse > 1.0:
        sec.fail(f'specular + diffuse must be <= 1 (the rest is absorbed), got '
                 f'{specular + diffuse:g}')
    sec.done()
    return specular, diffuse


def _tanks(top, bodies):
    tanks = []
    by_name = {b.name: b for b in bodies}
    for sec in top.items('tanks'):
        name = sec.name('name')
        if name in [t.name for t in tanks]:
            sec.fail(f'duplicate tank name {name!r}', 'name')
        body = sec.string('body')
        if body not in by_name:
            sec.fail(f'no body named {_show(body)} (bodies: {", ".join(by_name)})', 'body')
        model = sec.string('model', 'point', choices=TANK_MODELS)
        if model == 'uniform':
            position = sec.vector('position', by_name[body].position)
            if position != by_name[body].position:
                sec.fail('a uniform tank fills its body: its position must be the body\'s '
                         f'{list(by_name[body].position)} (or omit it)', 'position')
            if by_name[body].shape.kind == 'point':
                sec.fail(f'a uniform tank needs a body with a shape; {body!r} is a point',
                         'model')
        else:
            position = sec.vector('position')
        radius = sec.number('radius', low=SIZE_MIN, high=LENGTH_MAX, unit='m') \
            if model == 'sphere' else 0.0
        capacity = sec.number('capacity', low=MASS_RANGE[0], high=MASS_RANGE[1], unit='kg')
        fuel = sec.number('fuel', low=0.0, high=MASS_RANGE[1], unit='kg')
        if fuel > capacity:
            sec.fail(f'fuel {fuel:g} kg exceeds the capacity {capacity:g} kg', 'fuel')
        slosh = _slosh(sec.section('slosh', None))
        sec.done()
        tanks.append(Tank(name, body, position, capacity, fuel, model, radius, slosh))
    return tuple(tanks)


SLOSH_FREQUENCY_MAX = 100.0  # Hz: a fixed step must resolve it (rate_hz well above it)


def _slosh(sec):
    """tanks[].slosh: {mass_fraction, frequency_hz, damping_ratio, axes}."""
    if sec is None:
        return None
    fraction = sec.number('mass_fraction', low=0.0, low_open=True, high=0.999)
    frequency = sec.number('frequency_hz', low=0.0, low_open=True, high=SLOSH_FREQUENCY_MAX,
                           unit='Hz')
    zeta = sec.number('damping_ratio', 0.0, low=0.0, high=10.0)
    axes_raw = sec.raw('axes', ['y', 'z'])
    if not isinstance(axes_raw, list) or not 1 <= len(axes_raw) <= 3:
        sec.fail(f'must be a list of 1 to 3 axes (x, y, z or a unit vector), got '
                 f'{_show(axes_raw)}', 'axes')
    axes, labels = [], []
    inner = _Section(dict(enumerate(axes_raw)), sec.where('axes'), sec.source)
    for i, a in enumerate(axes_raw):
        if isinstance(a, str) and a in AXES:
            axes.append(tuple(float(j == AXES[a]) for j in range(3)))
            labels.append(a)
        else:
            axes.append(_unit_vector(inner, i))
            labels.append(f'axis{i}')
    gram = np.array(axes) @ np.array(axes).T
    if np.abs(gram - np.eye(len(axes))).max() > 1e-6:
        sec.fail('the axes must be mutually perpendicular', 'axes')
    sec.done()
    return SloshSpec(fraction, frequency, zeta, tuple(axes), tuple(labels))


def _transfer(top, tanks):
    sec = top.section('transfer')
    names = [t.name for t in tanks]
    source = sec.string('from')
    target = sec.string('to')
    for key, name in (('from', source), ('to', target)):
        if name not in names:
            sec.fail(f'no tank named {_show(name)} (tanks: {", ".join(names)})', key)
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
                 f'{_show(line)}', 'line')
    points = _Section(dict(enumerate(line)), sec.where('line'), sec.source)
    line = tuple(points.vector(i) for i in range(len(line)))
    line_mass = sec.number('line_mass', 0.0, low=0.0, high=MASS_RANGE[1], unit='kg')
    ramp_s = sec.number('ramp_s', 0.0, low=0.0, high=TIME_MAX, unit='s')
    if 0.0 < ramp_s < RAMP_MIN:
        sec.fail(f'must be 0 (a step) or at least {RAMP_MIN:g} s, got {ramp_s:g}: a shorter '
                 'ramp is a step that the integrator would have to resolve', 'ramp_s')
    sec.done()
    return Transfer(source, target, rate, max_rate, min_rate, amount, line, line_mass, ramp_s)


def _orbit(top):
    sec = top.section('orbit', None)
    if sec is None:
        return None
    if ('altitude' in sec.data) == ('semi_major_axis' in sec.data):
        sec.fail('give exactly one of altitude (m, circular reference) or semi_major_axis (m)')
    if 'altitude' in sec.data:
        a = R_EARTH + sec.number('altitude', low=100e3, high=100000e3, unit='m')
    else:
        a = sec.number('semi_major_axis', low=R_EARTH + 100e3, high=R_EARTH + 100000e3,
                       unit='m')
    e = sec.number('eccentricity', 0.0, low=0.0, high=0.9)
    if a * (1.0 - e) < R_EARTH + 100e3:
        sec.fail(f'perigee altitude {(a * (1 - e) - R_EARTH) / 1e3:.1f} km is below 100 km',
                 'eccentricity')
    arg_perigee = math.radians(sec.number('arg_perigee_deg', 0.0, low=-360.0, high=360.0))
    arg_latitude = math.radians(sec.number('arg_latitude_deg', 0.0, low=-360.0, high=360.0))
    orbit = Orbit(a, e, math.radians(sec.number('inclination_deg', low=0.0, high=180.0)),
                  math.radians(sec.number('raan_deg', 0.0, low=-360.0, high=360.0)),
                  arg_perigee, arg_latitude - arg_perigee, _epoch(sec), sec.flag('j2'))
    sec.done()
    return orbit


def _epoch(sec):
    value = sec.raw('epoch', DEFAULT_EPOCH)
    if isinstance(value, datetime):  # YAML parsed an unquoted timestamp
        when = value
    else:
        try:
            when = datetime.fromisoformat(str(value).replace('Z', '+00:00'))
        except ValueError:
            sec.fail(f'must be an ISO 8601 UTC time like 2007-04-01T00:00:00Z, got {_show(value)}',
                     'epoch')
    return when if when.tzinfo else when.replace(tzinfo=timezone.utc)


def _attitude(top, orbit):
    sec = top.section('attitude')
    frame = sec.string('frame', 'eci', choices=('eci', 'lvlh'))
    if frame == 'lvlh' and orbit is None:
        sec.fail('frame lvlh needs an orbit block; without one use frame: eci', 'frame')
    angles = sec.vector('euler_321_deg', (0.0, 0.0, 0.0), unit='deg', high=360.0)
    if abs(angles[1]) >= 90.0:
        sec.fail('pitch must be within (-90, 90) deg (3-2-1 singularity)', 'euler_321_deg')
    omega = sec.vector('angular_velocity', (0.0, 0.0, 0.0), unit='rad/s', high=RATE_MAX)
    rate_frame = sec.string('rate_frame', 'eci', choices=('eci', 'lvlh'))
    if rate_frame == 'lvlh' and orbit is None:
        sec.fail('rate_frame lvlh needs an orbit block', 'rate_frame')
    sec.done()
    return Attitude(frame, tuple(math.radians(a) for a in angles), omega, rate_frame)


def _environment(top, orbit):
    sec = top.section('environment', None)
    if sec is None:
        return Environment()
    drag = sec.raw('drag', False)
    cd, cd_model = 2.2, 'constant'
    if isinstance(drag, dict):
        inner = _Section(drag, sec.where('drag'), sec.source)
        cd = inner.number('cd', 2.2, low=0.0, low_open=True, high=10.0)
        cd_model = inner.string('cd_model', 'constant', choices=('constant', 'altitude'))
        inner.done()
        drag = True
    elif not isinstance(drag, bool):
        sec.fail(f'must be true, false or {{cd: <number>}}, got {_show(drag)}', 'drag')
    srp, shadow = sec.raw('srp', False), 'cylindrical'
    if isinstance(srp, dict):
        inner = _Section(srp, sec.where('srp'), sec.source)
        shadow = inner.string('shadow', 'cylindrical', choices=('cylindrical', 'conical'))
        inner.done()
        srp = True
    elif not isinstance(srp, bool):
        sec.fail(f'must be true, false or {{shadow: cylindrical|conical}}, got {_show(srp)}',
                 'srp')
    magnetic = sec.section('magnetic', None)
    dipole = None
    if magnetic is not None:
        dipole = magnetic.vector('dipole', unit='A·m², stack axes', high=DIPOLE_MAX)
        magnetic.done()
    env = Environment(sec.flag('gravity_gradient'), drag, cd, cd_model, srp,
                      sec.flag('plume'), shadow, dipole)
    sec.done()
    if env.enabled() and orbit is None:
        top.fail(f'environment torques ({", ".join(env.enabled())}) need an orbit block; '
                 'add one or switch them off', 'environment')
    return env


def _thrusters(top, bodies, environment):
    if 'thrusters' not in top.data:
        actuators = top.data.get('actuators')
        rcs = isinstance(actuators, dict) and 'thrusters' in actuators
        if environment.plume and not rcs:
            top.fail('plume: true needs a thrusters list (scheduled, or actuators.thrusters)',
                     'environment')
        return ()
    names = [b.name for b in bodies]
    out = []
    for sec in top.items('thrusters'):
        body = sec.string('body')
        if body not in names:
            sec.fail(f'no body named {_show(body)} (bodies: {", ".join(names)})', 'body')
        direction = sec.vector('direction', unit='unit vector, exhaust direction', high=1e3)
        length = math.sqrt(sum(c * c for c in direction))
        if length < 1e-9:
            sec.fail('must not be zero', 'direction')
        schedule = sec.raw('schedule')
        if not isinstance(schedule, list) or not all(_window(w) for w in schedule):
            sec.fail(f'must be a list of [start_s, end_s] firing windows with 0 <= start < end '
                     f'<= {TIME_MAX:g} s', 'schedule')
        out.append(Thruster(sec.name('name'), body, sec.vector('position'),
                            tuple(c / length for c in direction),
                            sec.number('thrust', low=0.0, low_open=True, high=THRUST_MAX,
                                       unit='N'),
                            sec.number('exponent', 5.0, low=0.0, high=50.0),
                            sec.number('specular', 0.0, low=0.0, high=1.0),
                            tuple((float(a), float(b)) for a, b in schedule)))
        sec.done()
    return tuple(out)


def _window(w):
    """A thruster firing window [start_s, end_s] within [0, TIME_MAX]."""
    return (isinstance(w, list) and len(w) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in w)
            and 0.0 <= w[0] < w[1] <= TIME_MAX)


WHEEL_SPEED_MAX = 1e4  # rad/s (flywheels reach 6e3; momentum wheels 600)
SEED_MAX = 2 ** 63 - 1
SENSOR_RATE_MIN = 1e-3  # Hz: a reading every 1000 s at least
ARCSEC = math.pi / (180.0 * 3600.0)


def _actuators(top, bodies, tanks, transfer):
    """actuators: {reaction_wheels, thrusters}."""
    sec = top.section('actuators', None)
    if sec is None:
        return (), ()
    wheels = []
    for w in sec.items('reaction_wheels') if 'reaction_wheels' in sec.data else ():
        friction = w.section('friction', None)
        max_torque = w.number('max_torque', low=0.0, low_open=True, high=1e4, unit='N·m')
        max_speed = w.number('max_speed', low=0.0, low_open=True, high=WHEEL_SPEED_MAX,
                             unit='rad/s')
        wheel = Wheel(w.name('name'), _unit_vector(w, 'axis'),
                      w.number('inertia', low=0.0, low_open=True, high=1e3, unit='kg·m²'),
                      max_torque, max_speed,
                      w.number('initial_speed', 0.0, low=-max_speed, high=max_speed,
                               unit='rad/s'),
                      friction.number('coulomb', 0.0, low=0.0, high=max_torque, unit='N·m')
                      if friction else 0.0,
                      friction.number('viscous', 0.0, low=0.0, high=1e3, unit='N·m·s/rad')
                      if friction else 0.0)
        if friction:
            friction.done()
        w.done()
        from .actuators.wheels import FRICTION_TIME_MIN, friction_time
        if friction_time(wheel) < FRICTION_TIME_MIN:
            w.fail(f'friction stops this rotor within {friction_time(wheel):.3g} s (inertia / '
                   f'(coulomb / 0.01 rad/s + viscous)), faster than {FRICTION_TIME_MIN:g} s: '
                   'lower the friction or raise the inertia', 'friction')
        if wheel.name in [o.name for o in wheels]:
            w.fail(f'duplicate wheel name {wheel.name!r}', 'name')
        wheels.append(wheel)
    rcs = _rcs(sec, bodies, tanks, transfer) if 'thrusters' in sec.data else ()
    sec.used.update(('reaction_wheels', 'thrusters'))  # the allowed keys, for the message
    sec.done()
    return tuple(wheels), rcs


ISP_MAX = 1e4  # s (ion engines reach 5e3)
ON_TIME_MAX = 10.0  # s, minimum impulse bit's on-time


def _rcs(sec, bodies, tanks, transfer):
    """actuators.thrusters: RCS thrusters that burn propellant from a tank of their own."""
    body_names = [b.name for b in bodies]
    tank_names = [t.name for t in tanks]
    out = []
    for th in sec.items('thrusters'):
        body = th.string('body')
        if body not in body_names:
            th.fail(f'no body named {_show(body)} (bodies: {", ".join(body_names)})', 'body')
        tank = th.string('tank')
        if tank not in tank_names:
            th.fail(f'no tank named {_show(tank)} (tanks: {", ".join(tank_names)})', 'tank')
        if tank in (transfer.source, transfer.target):
            th.fail(f'tank {tank!r} feeds the transfer; thrusters draw from a tank of their own '
                    '(add one, e.g. an RCS tank on the same body)', 'tank')
        if any(t.slosh is not None for t in tanks):
            th.fail('thrusters with slosh masses in the scenario are not supported yet',
                    'tank')
        thruster = RcsThruster(
            th.name('name'), body, th.vector('position'), _unit_vector(th, 'direction'),
            th.number('thrust', low=0.0, low_open=True, high=THRUST_MAX, unit='N'),
            th.number('isp', low=0.0, low_open=True, high=ISP_MAX, unit='s'), tank,
            th.number('min_on_s', 0.0, low=0.0, high=ON_TIME_MAX, unit='s'),
            th.number('exponent', 5.0, low=0.0, high=50.0),
            th.number('specular', 0.0, low=0.0, high=1.0))
        th.done()
        if thruster.name in [o.name for o in out]:
            th.fail(f'duplicate thruster name {thruster.name!r}', 'name')
        out.append(thruster)
    return tuple(out)


def _sensors(top):
    """sensors: {seed, imu, star_tracker}."""
    sec = top.section('sensors', None)
    if sec is None:
        return Sensors()
    seed = sec.raw('seed', 0)
    if type(seed) is not int or not 0 <= seed <= SEED_MAX:
        sec.fail(f'must be an integer in [0, 2^63 - 1], got {_show(seed)}', 'seed')
    imu = sec.section('imu', None)
    if imu is not None:
        density = dict(low=0.0, high=1.0)
        imu_spec = Imu(
            imu.number('rate_hz', low=SENSOR_RATE_MIN, high=1e4, unit='Hz'),
            imu.number('gyro_noise_density', 0.0, unit='rad/s/√Hz', **density),
            imu.number('gyro_bias_instability', 0.0, unit='rad/s', **density),
            imu.number('gyro_random_walk', 0.0, unit='rad/s²/√Hz', **density),
            imu.vector('initial_bias', (0.0, 0.0, 0.0), unit='rad/s', high=1.0),
            imu.number('accel_noise_density', 0.0, low=0.0, high=10.0, unit='m/s²/√Hz'),
            imu.vector('position', (0.0, 0.0, 0.0)))
        imu.done()
        imu = imu_spec
    tracker = sec.section('star_tracker', None)
    if tracker is not None:
        spec = StarTracker(
            tracker.number('rate_hz', low=SENSOR_RATE_MIN, high=1e3, unit='Hz'),
            tracker.number('noise_cross_arcsec', 0.0, low=0.0, high=3600.0,
                           unit='arcsec') * ARCSEC,
            tracker.number('noise_roll_arcsec', 0.0, low=0.0, high=3600.0,
                           unit='arcsec') * ARCSEC,
            _unit_vector(tracker, 'boresight', (0.0, 0.0, 1.0)),
            math.radians(tracker.number('sun_exclusion_deg', 0.0, low=0.0, high=90.0,
                                        unit='deg')))
        tracker.done()
        tracker = spec
    sec.done()
    return Sensors(seed, imu, tracker)


def _check_inertia(scenario, source):
    """Reject mass distributions whose inertia about the COM is singular at any fill."""
    model = mass_model(scenario)
    low, high = transfer_bounds(scenario)
    fuel0 = np.array([t.fuel for t in scenario.tanks])
    i, j = scenario.tank_index(scenario.transfer.source), scenario.tank_index(
        scenario.transfer.target)
    for x in (low, 0.0, high):
        fuel = fuel0.copy()
        fuel[i] -= x
        fuel[j] += x
        inertia = model.properties(fuel).inertia
        moments = np.linalg.eigvalsh(inertia)
        _check_wheels(scenario, inertia, x, source)
        if moments[0] <= 1e-9 * moments[-1]:
            raise ScenarioError(
                f'{source}: bodies: the inertia about the centre of mass is singular '
                f'(principal moments {np.round(moments, 6).tolist()} kg·m² with {x:g} kg moved): '
                'all mass lies on one line; give the bodies a box or cylinder shape')


def _check_wheels(scenario, inertia, x, source):
    """The wheels' spin inertia is part of the bodies' inertia: I_C − Σ J e eᵀ (the stack
    with its wheels' rotors free) must stay positive definite."""
    if not scenario.wheels:
        return
    reduced = inertia - sum(w.inertia * np.outer(w.axis, w.axis) for w in scenario.wheels)
    moments = np.linalg.eigvalsh(reduced)
    if moments[0] <= 1e-9 * np.linalg.eigvalsh(inertia)[-1]:
        raise ScenarioError(
            f'{source}: actuators.reaction_wheels: the wheels\' spin inertia is part of the '
            'bodies\' inertia, and it exceeds it (the stack without its rotors would have '
            f'principal moments {np.round(moments, 6).tolist()} kg·m² with {x:g} kg moved); '
            'lower the wheel inertia')


# --------------------------------------------------------------------------- loading

class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys instead of keeping the last one silently, and
    documents whose alias expansion would exceed NODES_MAX nodes."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f'duplicate key {_show(key)}', key_node.start_mark)
        return super().construct_mapping(node, deep)

    def get_single_node(self):
        node = super().get_single_node()
        _check_expansion(node)
        return node


def _check_expansion(root):
    """Count nodes as the constructor would visit them, with aliases expanded; stop past
    NODES_MAX (the walk costs at most that many steps, whatever the aliasing)."""
    stack, count = [root], 0
    while stack:
        node = stack.pop()
        count += 1
        if count > NODES_MAX:
            raise yaml.constructor.ConstructorError(
                None, None, f'more than {NODES_MAX} values once aliases are expanded',
                node.start_mark)
        if isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                stack.extend((key, value))


# YAML 1.1 (PyYAML) reads 490.0e3 as a string; accept YAML 1.2 floats as people write them.
_UniqueKeyLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$'
               r'|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$'),
    list('-+0123456789.'))


def scenario_data(text):
    """The dictionary of a scenario's YAML text as parse_scenario reads it (YAML 1.2 floats
    such as 490.0e3 are numbers); for text that parse_scenario accepted already."""
    return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)


def scenario_from_dict(data, source='<scenario>', text=None):
    """Validate a scenario given as a dictionary (as parsed from YAML)."""
    top = _Section(data, '', source)
    version = top.raw('version')
    if type(version) is not int or version != VERSION:  # True == 1 in Python
        top.fail(f'unsupported version {_show(version)}; this refuel_ros reads version '
                 f'{VERSION}',
                 'version')
    name = top.name('name')
    description = top.raw('description', '')
    if not isinstance(description, str):
        top.fail('must be a string', 'description')
    bodies = _bodies(top)
    tanks = _tanks(top, bodies)
    transfer = _transfer(top, tanks)
    orbit = _orbit(top)
    attitude = _attitude(top, orbit)
    environment = _environment(top, orbit)
    thrusters = _thrusters(top, bodies, environment)
    wheels, rcs = _actuators(top, bodies, tanks, transfer)
    sensors = _sensors(top)
    top.done()
    if text is None:
        text = yaml.safe_dump(data, sort_keys=False)
    scenario = Scenario(name, description.strip(), bodies, tanks, transfer, orbit, attitude,
                        environment, thrusters, source, text, wheels, sensors, rcs)
    _check_inertia(scenario, source)
    return scenario


def parse_scenario(text, source='<scenario>'):
    """Validate a scenario given as YAML text."""
    if len(text) > FILE_MAX_BYTES:
        raise ScenarioError(f'{source}: {len(text)} characters; a scenario is at most '
                            f'{FILE_MAX_BYTES} bytes')
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{source}{_yaml_problem(exc)}') from None
    except RecursionError:
        raise ScenarioError(f'{source}: not valid YAML: nested too deeply') from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of more than 4300 digits
        raise ScenarioError(f'{source}: not valid YAML: {str(exc)[:SHOW_CHARS]}') from None
    return scenario_from_dict(data, source, text)


def _yaml_problem(exc):
    """':LINE:COL: not valid YAML: problem', without the snippet of the file PyYAML adds
    (which would echo any file a user points us at)."""
    mark = getattr(exc, 'problem_mark', None) or getattr(exc, 'context_mark', None)
    where = f':{mark.line + 1}:{mark.column + 1}' if mark is not None else ''
    problem = getattr(exc, 'problem', None) or getattr(exc, 'context', None) or 'syntax error'
    if len(problem) > 3 * SHOW_CHARS:  # a problem may quote a tag or a key of any length
        problem = problem[:3 * SHOW_CHARS - 3] + '...'
    return f'{where}: not valid YAML: {problem}'


def scenario_dir():
    """Directory of the built-in scenario files."""
    return config_path('scenarios')


def builtin_names():
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob('*.yaml'))


def load_scenario(name_or_path=DEFAULT_SCENARIO):
    """Load a built-in scenario by name, or a scenario file by path."""
    path = Path(name_or_path)
    if path.suffix not in ('.yaml', '.yml') and not _is_file(path):
        path = scenario_dir() / f'{name_or_path}.yaml'
        if not _is_file(path):
            raise ScenarioError(f'no built-in scenario {_show(str(name_or_path))}; choose one of '
                                f'{", ".join(builtin_names())} or give a path to a .yaml file')
    return parse_scenario(read_text_file(path), _short(str(path)))


def _is_file(path):
    try:
        return path.is_file()
    except OSError:  # e.g. a name longer than the file system allows
        return False


def _short(path):
    """A path for a message: whole if short, else its start and end."""
    if len(path) <= PATH_CHARS:
        return path
    return f'{path[:PATH_CHARS // 2 - 2]}...{path[-(PATH_CHARS // 2 - 1):]}'


def _read_at_most(fd, limit):
    chunks, size = [], 0
    while size < limit:
        chunk = os.read(fd, limit - size)
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
    return b''.join(chunks)


def read_text_file(path, max_bytes=FILE_MAX_BYTES):
    """The UTF-8 text of a regular file of at most max_bytes; ScenarioError otherwise.

    Checked before reading: a FIFO would block for ever, /dev/zero never ends.
    """
    where = _short(str(path))
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise ScenarioError(f'{where}: cannot read: {exc.strerror}') from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ScenarioError(f'{where}: not a regular file')
        if info.st_size > max_bytes:
            raise ScenarioError(f'{where}: {info.st_size} bytes; a scenario is at most '
                                f'{max_bytes} bytes')
        data = _read_at_most(fd, max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f'{where}: cannot read: {exc.strerror}') from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:  # grew while we looked (or a /proc file that lies about size)
        raise ScenarioError(f'{where}: more than {max_bytes} bytes')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ScenarioError(f'{where}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset '
                            f'{exc.start})') from None
