"""The simulator's output record: plain numpy arrays, one row per sample time.

Nodes turn a row into messages (refuel_ros/ros), the log writer turns all rows into a rosbag2
log (refuel_ros/log); both read only this record, so live and offline runs publish the same.
"""
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """Samples of the stack's state and every derived output. N = number of samples.

    t                 (N,)       s since scenario start (sim time)
    quaternion        (N, 4)     q_{eci<-stack}, Hamilton, scalar first (w, x, y, z)
    omega             (N, 3)     rad/s, stack w.r.t. eci, stack axes
    euler_321         (N, 3)     rad, (roll, pitch, yaw) of stack w.r.t. ``euler_frame``
    mass              (N,)       kg, total (constant: the stack is closed)
    com               (N, 3)     m, centre of mass in stack coordinates
    inertia           (N, 3, 3)  kg·m², about the COM, stack axes
    fuel              (N, nt)    kg per tank, in the order of ``tank_names``
    flow_rate         (N,)       kg/s applied from donor to receiver after t
    transferred       (N,)       kg moved from donor to receiver since t = 0
    torques           {source: (N, 3)} N·m about the COM, stack axes; ``mass_flow`` = −İω,
                                 ``control`` as applied, ``total`` their sum with the rest
    angular_momentum  (N, 3)     N·m·s, H_C = R_NB I_C ω in eci
    rotational_energy (N,)       J, ½ ωᵀ I_C ω
    position          (N, 3)     m, COM in eci (zeros without an orbit)
    velocity          (N, 3)     m/s, COM in eci (zeros without an orbit)
    """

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
    angular_momentum: np.ndarray
    rotational_energy: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    tank_names: tuple
    euler_frame: str

    def __len__(self):
        return len(self.t)

    def row(self, i):
        """Sample i as a Trajectory of length 1 (what a node publishes for one step)."""
        i = i if i >= 0 else len(self) + i
        return self.rows(i, i + 1)

    def rows(self, start, stop=None):
        """Samples start..stop-1 as a Trajectory."""
        sl = slice(start, stop)
        return self._map(lambda a: a[sl])

    @classmethod
    def concatenate(cls, parts):
        """Join trajectories sample-wise, in order."""
        first = parts[0]
        values = {}
        for f in fields(cls):
            name = f.name
            if name == 'torques':
                values[name] = {k: np.concatenate([p.torques[k] for p in parts])
                                for k in first.torques}
            elif name in ('tank_names', 'euler_frame'):
                values[name] = getattr(first, name)
            else:
                values[name] = np.concatenate([getattr(p, name) for p in parts])
        return cls(**values)

    def _map(self, fn):
        values = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == 'torques':
                value = {k: fn(v) for k, v in value.items()}
            elif isinstance(value, np.ndarray):
                value = fn(value)
            values[f.name] = value
        return type(self)(**values)
