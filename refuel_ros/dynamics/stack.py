"""From a scenario to the stack's mass model, its effectors and the limits of the flow."""
import math
from dataclasses import dataclass

import numpy as np

from .slosh import SloshMass
from .mass import MassModel, box_inertia, cylinder_inertia, sphere_inertia


def shape_inertia(shape, mass, orientation=None):
    """Central inertia (3, 3) kg·m² of a Shape carrying mass kg spread uniformly; orientation
    (3×3 rows, shape axes -> stack axes) rotates it."""
    if shape.kind == 'box':
        j = box_inertia(mass, shape.size)
    elif shape.kind == 'cylinder':
        j = cylinder_inertia(mass, shape.radius, shape.length, shape.axis)
    else:
        j = np.zeros((3, 3))
    if orientation is not None:
        r = np.array(orientation)
        j = r @ j @ r.T
    return j


def inertia_matrix(six):
    """[ixx, iyy, izz, ixy, ixz, iyz] (kg·m²) as a (3, 3) tensor."""
    xx, yy, zz, xy, xz, yz = six
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=float)


def body_inertia(body):
    """A body's central inertia: the measured tensor if given, else its (rotated) shape's."""
    if body.inertia is not None:
        return inertia_matrix(body.inertia)
    return shape_inertia(body.shape, body.mass, body.orientation)


def panel_inertia(panel):
    """Thin flat plate, side a along ``axis``, side b across it (m): m/12 (b², a², a² + b²)
    about (axis, normal × axis, normal)."""
    a, b = panel.size
    n = np.array(panel.normal)
    u = np.array(panel.axis)
    v = np.cross(n, u)
    m = panel.mass / 12.0
    return m * (b * b * np.outer(u, u) + a * a * np.outer(v, v) + (a * a + b * b) * np.outer(n, n))


def hinged_panels(scenario):
    """(panels with a hinge, their central inertias at θ = 0, names '<body>.<panel>')."""
    found = [(b, p) for b in scenario.bodies for p in b.panels if p.hinge is not None]
    return ([p for _, p in found], [panel_inertia(p) for _, p in found],
            [f'{b.name}.{p.name}' for b, p in found])


def transfer_path(scenario):
    """Waypoints (k, 3) m of the line, from the donor's centroid to the receiver's."""
    tr = scenario.transfer
    start = scenario.tanks[scenario.tank_index(tr.source)].position
    end = scenario.tanks[scenario.tank_index(tr.target)].position
    points = [tuple(start)] + [tuple(p) for p in tr.line] + [tuple(end)]
    keep = [p for i, p in enumerate(points) if i == 0 or p != points[i - 1]]
    return np.array(keep if len(keep) > 1 else [start, end], dtype=float)


def line_parts(scenario):
    """The line's propellant as thin rods, mass by length: (masses, centroids, inertias)."""
    path = transfer_path(scenario)
    seg = np.diff(path, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    total = lengths.sum()
    if scenario.transfer.line_mass <= 0.0 or total <= 0.0:
        return np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3, 3))
    masses = scenario.transfer.line_mass * lengths / total
    inertias = []
    for m, d, length in zip(masses, seg, lengths):
        u = d / length if length else np.zeros(3)
        inertias.append(m * length ** 2 / 12.0 * (np.eye(3) - np.outer(u, u)))
    return masses, 0.5 * (path[:-1] + path[1:]), np.array(inertias)


def slosh_masses(scenario):
    """SloshMass per tank with a ``slosh`` block, in tank order."""
    return tuple(SloshMass(i, t.slosh.mass_fraction, 2.0 * math.pi * t.slosh.frequency_hz,
                           t.slosh.damping_ratio, t.position, t.slosh.axes,
                           tank_reach(t, scenario.bodies))
                 for i, t in enumerate(scenario.tanks) if t.slosh is not None)


def tank_reach(tank, bodies):
    """How far (m) propellant can be from a tank's centroid: a sphere's radius, else the half
    diagonal of the host body's shape (a point tank in a point body: 1 m)."""
    if tank.model == 'sphere':
        return tank.radius
    shape = next(b for b in bodies if b.name == tank.body).shape
    if shape.kind == 'box':
        return 0.5 * math.sqrt(sum(c * c for c in shape.size))
    if shape.kind == 'cylinder':
        return math.hypot(shape.radius, 0.5 * shape.length)
    return 1.0


def slosh_step_problem(scenario, dt):
    """Why fixed steps of dt (s) cannot follow the scenario's fastest slosh mode, or None:
    RK4 wants SLOSH_STEPS_MIN steps per period (it goes unstable below 2.2)."""
    fastest = max((t.slosh.frequency_hz for t in scenario.tanks if t.slosh), default=0.0)
    if fastest * dt * SLOSH_STEPS_MIN <= 1.0:
        return None
    return (f'slosh at {fastest:g} Hz gets {1.0 / (fastest * dt):.1f} steps per period with '
            f'steps of {dt:g} s: RK4 needs at least {SLOSH_STEPS_MIN} for a faithful swing '
            f'(and goes unstable below 2.2); use steps of {1.0 / (SLOSH_STEPS_MIN * fastest):g} '
            's or less')


SLOSH_STEPS_MIN = 20  # fixed steps per slosh period below which a run is warned


def hinge_modes(scenario):
    """[(name, Hz, damping ratio)] of each hinged panel on the free stack at t = 0 (the others
    held; HingedPanels.modes)."""
    from .eom import sym6
    from .hinged_panels import HingedPanels
    from .parts import Instant
    from .vec import ZERO
    panels, inertias, names = hinged_panels(scenario)
    if not panels:
        return []
    props = mass_model(scenario).properties([t.fuel for t in scenario.tanks])
    inst = Instant(x=0.0, mdot=0.0, mddot=0.0, omega=ZERO, mass=float(props.mass),
                   com=tuple(props.com.tolist()), com_rate=ZERO, com_accel=ZERO,
                   com_accel_m=ZERO, inertia=sym6(props.inertia), inertia_rate=(0.0,) * 6)
    part = HingedPanels(panels, inertias, names)
    part.adjust(inst, part.initial_state())
    return [(n,) + mode for n, mode in zip(names, part.modes(inst))]


def hinge_step_problem(scenario, dt):
    """Why fixed steps of dt (s) cannot follow the scenario's fastest hinged panel on the free
    stack, or None: SLOSH_STEPS_MIN steps per period, as slosh wants."""
    modes = hinge_modes(scenario)
    if not modes:
        return None
    name, fastest, _ = max(modes, key=lambda m: m[1])
    per_period = 1.0 / (fastest * dt)
    if per_period >= SLOSH_STEPS_MIN - 0.05:  # 19.999 steps is 20 as printed
        return None
    return (f'hinged panel {name!r} swings at {fastest:.3g} Hz on the free stack and gets '
            f'{per_period:.1f} steps per period with steps of {dt:g} s: RK4 needs at least '
            f'{SLOSH_STEPS_MIN} for a faithful swing (and goes unstable below 2.2); use steps '
            f'of {1.0 / (SLOSH_STEPS_MIN * fastest):.3g} s or less')


def slosh_labels(scenario):
    """Names of the slosh states: '<tank>.<axis>.displacement_m' ..., then the rates."""
    names = [f'{t.name}.{label}' for t in scenario.tanks if t.slosh is not None
             for label in t.slosh.labels]
    return tuple(f'{n}.displacement_m' for n in names) + tuple(f'{n}.rate_m_s' for n in names)


def tank_unit_inertia(tank, bodies):
    """Central inertia per kilogram of propellant (m²) for a tank model."""
    if tank.model == 'sphere':
        return sphere_inertia(1.0, tank.radius)
    if tank.model == 'uniform':
        host = next(b for b in bodies if b.name == tank.body)
        return shape_inertia(host.shape, 1.0, host.orientation)
    return np.zeros((3, 3))


def mass_model(scenario):
    """The MassModel (dry parts, panels and line propellant + tanks) of a Scenario."""
    bodies = scenario.bodies
    panels = [p for b in bodies for p in b.panels]
    line_mass, line_position, line_inertia = line_parts(scenario)
    return MassModel(
        dry_mass=np.concatenate([[b.mass for b in bodies], [p.mass for p in panels],
                                 line_mass]),
        dry_position=np.concatenate([np.array([b.position for b in bodies], dtype=float),
                                     np.array([p.position for p in panels],
                                              dtype=float).reshape(-1, 3), line_position]),
        dry_inertia=np.concatenate([np.array([body_inertia(b) for b in bodies]),
                                    np.array([panel_inertia(p) for p in panels]).reshape(
                                        -1, 3, 3), line_inertia]),
        tank_position=np.array([t.position for t in scenario.tanks], dtype=float),
        tank_unit_inertia=np.array([tank_unit_inertia(t, bodies) for t in scenario.tanks]))


def transfer_bounds(scenario):
    """(x_min, x_max) kg: how far the net transferred mass x may go in each direction."""
    tr = scenario.transfer
    donor = scenario.tanks[scenario.tank_index(tr.source)]
    receiver = scenario.tanks[scenario.tank_index(tr.target)]
    high = min(donor.fuel, receiver.capacity - receiver.fuel, tr.amount)
    low = 0.0
    if tr.min_rate < 0.0:
        low = -min(receiver.fuel, donor.capacity - donor.fuel, tr.amount)
    return low, high


@dataclass(frozen=True)
class FlowLimits:
    """Rate limits (kg/s) and transferred-mass bounds (kg) of the scenario's transfer."""

    min_rate: float
    max_rate: float
    low: float
    high: float
    high_reason: str
    low_reason: str

    @classmethod
    def from_scenario(cls, scenario):
        tr = scenario.transfer
        donor = scenario.tanks[scenario.tank_index(tr.source)]
        receiver = scenario.tanks[scenario.tank_index(tr.target)]
        low, high = transfer_bounds(scenario)
        reasons = ((donor.fuel, 'donor empty'),
                   (receiver.capacity - receiver.fuel, 'receiver full'),
                   (tr.amount, 'amount transferred'))
        back = ((receiver.fuel, 'receiver empty'), (donor.capacity - donor.fuel, 'donor full'),
                (tr.amount, 'amount returned'))
        return cls(tr.min_rate, tr.max_rate, low, high, _names(reasons, high),
                   _names(back, -low) if low < 0.0 else 'reverse flow not allowed')

    def clamp(self, rate):
        """Command (kg/s) clamped to [min_rate, max_rate]."""
        return min(max(rate, self.min_rate), self.max_rate)

    def applied(self, rate, x):
        """Flow that can actually run at transferred mass x: 0 against a reached bound."""
        rate = self.clamp(rate)
        if (rate > 0.0 and x >= self.high) or (rate < 0.0 and x <= self.low):
            return 0.0
        return rate

    def time_to_bound(self, rate, x, slope=0.0):
        """Seconds until x reaches the bound it flows toward (inf when it does not), for a
        flow rate (kg/s) changing at slope (kg/s²): x + rate τ + ½ slope τ² = bound."""
        if slope == 0.0:
            if rate > 0.0:
                return (self.high - x) / rate
            if rate < 0.0:
                return (self.low - x) / rate
            return math.inf
        best = math.inf
        for bound, sign in ((self.high, 1.0), (self.low, -1.0)):
            for tau in _roots(0.5 * slope, rate, x - bound):
                if tau > 0.0 and sign * (rate + slope * tau) > 0.0:
                    best = min(best, tau)
        return best

    def reason(self, rate):
        """Why a flow of this sign stopped."""
        return self.high_reason if rate > 0.0 else self.low_reason

    def bound_reached(self, rate, x):
        """Why a flow of rate cannot run at x, or None if it can."""
        rate = self.clamp(rate)
        if rate > 0.0 and x >= self.high:
            return self.high_reason
        if rate < 0.0 and x <= self.low:
            return self.low_reason
        return None


def _names(limits, bound):
    """'donor empty and amount transferred' when several limits are the bound."""
    return ' and '.join(name for value, name in limits if value == bound)


def _roots(a, b, c):
    """Real roots of a τ² + b τ + c (a ≠ 0), computed without cancellation."""
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return ()
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    return (q / a, c / q) if q != 0.0 else (0.0,)
