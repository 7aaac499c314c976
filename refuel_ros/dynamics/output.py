"""The simulator's output record: one ``Sample`` per output time, ``Trajectory`` for many.

Nodes turn a Sample into messages (refuel_ros/messages.py); the log writer does the same for
every Sample of a Trajectory, so live and offline runs publish the same content.

Units and frames (shared by both):

t                 s since scenario start (sim time)
quaternion        q_{eci<-stack}, Hamilton, scalar first (w, x, y, z)
omega             rad/s, stack w.r.t. eci, stack axes
euler_321         rad, (roll, pitch, yaw) of stack w.r.t. ``euler_frame`` (lvlh or eci)
mass              kg, total (constant: the stack is closed)
com               m, centre of mass in stack coordinates
inertia           kg·m², about the COM, stack axes (3×3)
fuel              kg per tank, in the order of ``tank_names``
flow_rate         kg/s applied from donor to receiver after t
transferred       kg moved from donor to receiver since t = 0
torques           {source: N·m} about the COM, stack axes; ``mass_flow`` = −İω, ``control``
                  as applied, the enabled environment sources (gravity_gradient, drag, srp,
                  plume), and ``total`` the sum of all of them
forces            {source: N} in stack axes, same sources (zero for mass_flow and control)
angular_momentum  N·m·s, the whole system's H about its COM in eci: R_NB (I_C ω + Σ h_e), the
                  rigid part plus the line propellant and the slosh masses (parts.py)
rotational_energy J, ½ ωᵀ I_C ω
kinetic_energy    J, kinetic energy about the COM of the rigid stack and the slosh masses
                  (exact at ṁ = 0; the flowing propellant's own motion is not counted)
potential_energy  J, ½ Σ k σ² of the slosh springs
line_momentum     N·m·s, h_rel of the propellant flowing through the line, stack axes
slosh             slosh displacements (m) then rates (m/s), named by ``slosh_labels``
position          m, COM in eci (zeros without an orbit)
velocity          m/s, COM in eci (zeros without an orbit)
in_shadow         fraction of the Sun hidden by the Earth: 0 or 1 with the cylindrical shadow,
                  between in the conical model's penumbra (always 0 without SRP)
wheel_speed       rad/s, each reaction wheel's speed relative to the body (``wheel_names``)
wheel_angle       rad, each rotor's angle relative to the body, wrapped to [−π, π]
wheel_torque      N·m, the motor torque each wheel's drive applies (after its limits)
panel_angle       rad, each hinged panel's angle about its hinge axis (``panel_names``)
panel_rate        rad/s, its rate relative to the body
panel_torque      N·m, the hinge spring and damper's torque on the panel, about the axis
"""
from dataclasses import dataclass

import numpy as np

_ARRAYS = ('t', 'quaternion', 'omega', 'euler_321', 'mass', 'com', 'inertia', 'fuel',
           'flow_rate', 'transferred', 'angular_momentum', 'rotational_energy',
           'kinetic_energy', 'potential_energy', 'line_momentum', 'slosh', 'position',
           'velocity', 'in_shadow', 'wheel_speed', 'wheel_angle', 'wheel_torque',
           'panel_angle', 'panel_rate', 'panel_torque')
_PER_ITEM = ('slosh', 'wheel_speed', 'wheel_angle', 'wheel_torque', 'panel_angle',
             'panel_rate', 'panel_torque')  # (N, k), k per scenario
_LABELS = ('tank_names', 'euler_frame', 'slosh_labels', 'wheel_names', 'panel_names')
_MAPS = ('torques', 'forces')


@dataclass(frozen=True)
class Sample:
    """One output time; vectors are float tuples, inertia a 3×3 tuple of rows."""

    t: float
    quaternion: tuple
    omega: tuple
    euler_321: tuple
    mass: float
    com: tuple
    inertia: tuple
    fuel: tuple
    flow_rate: float
    transferred: float
    torques: dict
    forces: dict
    angular_momentum: tuple
    rotational_energy: float
    kinetic_energy: float
    potential_energy: float
    line_momentum: tuple
    slosh: tuple
    position: tuple
    velocity: tuple
    in_shadow: float
    tank_names: tuple
    euler_frame: str
    slosh_labels: tuple = ()
    wheel_speed: tuple = ()
    wheel_angle: tuple = ()
    wheel_torque: tuple = ()
    wheel_names: tuple = ()
    panel_angle: tuple = ()
    panel_rate: tuple = ()
    panel_torque: tuple = ()
    panel_names: tuple = ()


@dataclass(frozen=True)
class Trajectory:
    """The same quantities as Sample, stacked: numpy arrays with a leading axis of N samples
    (t (N,), quaternion (N, 4), inertia (N, 3, 3), torques {source: (N, 3)}, ...)."""

    t: np.ndarray
    quaternion: np.ndarray
    omega: np.ndarray
    euler_321: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    fuel: np.ndarray
    flow_rate: np.ndarray
    transferred: np.ndarray
    torques: dict
    forces: dict
    angular_momentum: np.ndarray
    rotational_energy: np.ndarray
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    line_momentum: np.ndarray
    slosh: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    in_shadow: np.ndarray
    tank_names: tuple
    euler_frame: str
    slosh_labels: tuple = ()
    wheel_speed: np.ndarray = None
    wheel_angle: np.ndarray = None
    wheel_torque: np.ndarray = None
    wheel_names: tuple = ()
    panel_angle: np.ndarray = None
    panel_rate: np.ndarray = None
    panel_torque: np.ndarray = None
    panel_names: tuple = ()

    def __len__(self):
        return len(self.t)

    @classmethod
    def from_samples(cls, samples):
        """Stack a non-empty sequence of Samples."""
        first = samples[0]
        values = {name: np.array([getattr(s, name) for s in samples], dtype=float)
                  for name in _ARRAYS}
        for name in _MAPS:
            values[name] = {k: np.array([getattr(s, name)[k] for s in samples], dtype=float)
                            for k in getattr(first, name)}
        for name in _PER_ITEM:
            values[name] = values[name].reshape(len(samples), -1)
        return cls(**_labels(first), **values)

    @classmethod
    def from_columns(cls, columns, n):
        """A Trajectory from one Sample whose numbers are arrays of n samples each (or
        constants, repeated): what ``Simulator._sample`` returns for arrays of states."""
        values = {name: _column(getattr(columns, name), n) for name in _ARRAYS}
        for name in _MAPS:
            values[name] = {k: _column(v, n) for k, v in getattr(columns, name).items()}
        for name in _PER_ITEM:
            values[name] = values[name].reshape(n, -1)
        return cls(**_labels(columns), **values)

    def sample(self, i):
        """Sample i (what a node publishes for one step)."""
        values = {name: _plain(getattr(self, name)[i]) for name in _ARRAYS}
        for name in _MAPS:
            values[name] = {k: tuple(v[i].tolist()) for k, v in getattr(self, name).items()}
        return Sample(**_labels(self), **values)

    def rows(self, start, stop=None):
        """Samples start..stop-1 as a Trajectory."""
        return self.take(slice(start, stop))

    def take(self, indices):
        """The samples at indices (an integer array or a slice) as a Trajectory."""
        values = {name: getattr(self, name)[indices] for name in _ARRAYS}
        for name in _MAPS:
            values[name] = {k: v[indices] for k, v in getattr(self, name).items()}
        return Trajectory(**_labels(self), **values)

    @classmethod
    def concatenate(cls, parts):
        """Join trajectories sample-wise, in order."""
        first = parts[0]
        values = {name: np.concatenate([getattr(p, name) for p in parts]) for name in _ARRAYS}
        for name in _MAPS:
            values[name] = {k: np.concatenate([getattr(p, name)[k] for p in parts])
                            for k in getattr(first, name)}
        return cls(**_labels(first), **values)


def _labels(record):
    return {name: getattr(record, name) for name in _LABELS}


def _column(value, n):
    """(n, ...) float array of a value whose leaves are scalars or (n,) arrays; nested
    tuples become the trailing axes, in order (a tuple of rows: (n, 3, 3))."""
    if isinstance(value, (tuple, list)):
        if not value:
            return np.zeros((n, 0))
        return np.stack([_column(v, n) for v in value], axis=1)
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()


def _plain(value):
    """numpy scalar -> float, array -> nested tuples of floats."""
    if np.ndim(value) == 0:
        return float(value)
    if np.ndim(value) == 1:
        return tuple(value.tolist())
    return tuple(tuple(row) for row in value.tolist())
