"""The scenario as the rest of the package sees it: frozen dataclasses, SI units, angles in
radians (the file's keys ending in _deg are converted on reading)."""
import math
from dataclasses import dataclass
from datetime import datetime


VERSION = 1
DEFAULT_SCENARIO = 'oe_astro_nextsat'
DEFAULT_EPOCH = '2000-01-01T12:00:00Z'
R_EARTH = 6378.137e3  # m; altitude is measured above this sphere
SHAPES = ('box', 'cylinder', 'point')
TANK_MODELS = ('point', 'sphere', 'uniform')
AXES = {'x': 0, 'y': 1, 'z': 2}


@dataclass(frozen=True)
class Shape:
    """Dry-structure shape: box (size, m), cylinder (radius, length m; axis 0/1/2) or point."""

    kind: str
    size: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    axis: int = 0


@dataclass(frozen=True)
class Hinge:
    """A panel's hinge on its root edge: unit axis (stack axes, along a side of the panel),
    torsional stiffness (N·m/rad) and damping (N·m·s/rad), angle (rad) and rate (rad/s) at
    t = 0; root: a point of the hinge line (m, stack), the middle of the root edge."""

    axis: tuple
    stiffness: float
    damping: float
    angle0: float
    rate0: float
    root: tuple


@dataclass(frozen=True)
class Panel:
    """A flat appendage (solar array, antenna): sides a along ``axis`` and b across it (m),
    centroid (m, stack), unit normal of its front face and unit axis (stack axes), mass (kg)
    and optical fractions of both faces; hinge: None for a rigid panel (docs/physics.md,
    hinged panels)."""

    name: str
    size: tuple
    position: tuple
    normal: tuple
    axis: tuple
    mass: float
    specular: float = 0.05
    diffuse: float = 0.2
    hinge: Hinge = None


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
