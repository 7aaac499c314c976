"""refuel/markers: a picture of the docked stack as a visualization_msgs/MarkerArray, so RViz
and Foxglove's 3D panel show it with no TF (no ROS import: message classes come from a types
mapping, as in messages.py).

Frame: ``eci`` axes with the origin moved to the stack's centre of mass. The orientation is
the true attitude in eci; the Earth-scale translation (7e6 m) is left out because both
viewers render in float32, where shapes 7e6 m from the origin jitter by metres.

Namespaces (one marker id each unless said): ``bodies`` (each dry structure as its shape,
semi-transparent, turned by its ``orientation``), ``panels`` (each panel as a flat plate),
``tanks`` (a sphere per tank, red empty -> green full, scaled by fill),
``com``, ``transfer_line`` (its waypoints, donor to receiver, cyan while flowing), ``omega``,
``angular_momentum``, ``torque_total`` (arrows of fixed length from the COM: directions; the
magnitudes are in ``legend``, a text marker above the stack).
"""
import math

import numpy as np

from .dynamics.rotation import matrix_to_quat, quat_rows
from .dynamics.stack import transfer_path
from .messages import stamps_ns, xyz_fields

MARKERS = 'refuel/markers'
MARKERS_TYPE = 'visualization_msgs/msg/MarkerArray'
FRAME = 'eci'
# visualization_msgs/Marker constants
ARROW, CUBE, SPHERE, CYLINDER, LINE_STRIP, TEXT = 0, 1, 2, 3, 4, 9
ARROWS = (('omega', (1.0, 0.2, 0.2), 'w'), ('angular_momentum', (0.2, 1.0, 0.2), 'H'),
          ('torque_total', (0.3, 0.5, 1.0), 'tau'))
_BODY_COLOURS = ((0.75, 0.75, 0.8), (0.85, 0.7, 0.45), (0.6, 0.75, 0.9), (0.8, 0.6, 0.8))
# the cylinder marker's axis is its z; a shape's axis 0/1 is x/y: turn z onto it
_TO_AXIS = {0: (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0),
            1: (math.sqrt(0.5), -math.sqrt(0.5), 0.0, 0.0), 2: (1.0, 0.0, 0.0, 0.0)}


LEGEND_WIDTH = 46  # characters per legend line: a fixed-size message (log/batch.py)


class MarkerBuilder:
    """The markers of output samples. ``columns(trajectory)`` computes every changing field
    for many samples at once (the offline writer encodes them with log/batch.py);
    ``markers(sample)`` fills one MarkerArray, built once and refilled, from the same
    columns of that one sample, so live and offline markers are equal."""

    def __init__(self, types, scenario):
        self.t = types
        self.scenario = scenario
        tr = scenario.transfer
        self.donor = scenario.tank_index(tr.source)
        self.receiver = scenario.tank_index(tr.target)
        self.extent = _extent(scenario)
        self.path = transfer_path(scenario)  # the line's waypoints, donor to receiver
        e = self.extent
        self.panels = [(p, _panel_quat(p)) for b in scenario.bodies for p in b.panels]
        self.array = types[MARKERS_TYPE](markers=(
            [self._body(i, b) for i, b in enumerate(scenario.bodies)]
            + [self._marker('panels', i, CUBE, scale=p.size + (0.01 * e,),
                            rgba=(0.15, 0.2, 0.6, 0.9)) for i, (p, _) in enumerate(self.panels)]
            + [self._marker('tanks', i, SPHERE, rgba=(0.5, 0.5, 0.1, 0.9))
               for i in range(len(scenario.tanks))]
            + [self._marker('com', 0, SPHERE, scale=(0.05 * e,) * 3, rgba=(1.0, 0.9, 0.1, 1.0)),
               self._marker('transfer_line', 0, LINE_STRIP, scale=(0.02 * e, 0.0, 0.0),
                            points=len(self.path))]
            + [self._marker(name, 0, ARROW, scale=(0.03 * e, 0.06 * e, 0.075 * e),
                            rgba=colour + (1.0,), points=2) for name, colour, _ in ARROWS]
            + [self._marker('legend', 0, TEXT, scale=(0.0, 0.0, 0.08 * e),
                            rgba=(1.0, 1.0, 1.0, 1.0))]))
        legend = self.array.markers[-1]
        legend.pose.position.z = 0.9 * e
        legend.text = '\n'.join([' ' * LEGEND_WIDTH] * 6)
        self._targets = None  # path -> (object, attribute), resolved on first use

    def markers(self, sample):
        from .dynamics.output import Trajectory
        columns = self.columns(Trajectory.from_samples([sample]))
        if self._targets is None:
            self._targets = {path: _target(self.array, path) for path in columns}
        for path, values in columns.items():
            obj, attr = self._targets[path]
            value = values[0]
            setattr(obj, attr, value.decode() if isinstance(value, bytes) else
                    int(value) if attr in ('sec', 'nanosec') else float(value))
        return self.array

    def columns(self, tr):
        """{field path in the MarkerArray: (N,) values} for every sample of a Trajectory."""
        rows = quat_rows(tuple(np.asarray(tr.quaternion, dtype=float).T))
        com = tr.com

        def eci(v):  # (N, 3) stack components -> eci components
            return np.stack([rows[i][0] * v[:, 0] + rows[i][1] * v[:, 1] + rows[i][2] * v[:, 2]
                             for i in range(3)], axis=1)

        def place(point):  # stack coordinates -> eci axes about the COM
            return eci(np.asarray(point, dtype=float)[None, :] - com)
        out = {}
        sec, nanosec = np.divmod(stamps_ns(tr.t), 1_000_000_000)
        for k in range(len(self.array.markers)):
            out[f'markers[{k}].header.stamp.sec'] = sec
            out[f'markers[{k}].header.stamp.nanosec'] = nanosec
        k = 0
        for body in self.scenario.bodies:
            q = tr.quaternion.T
            if body.orientation is not None:  # shape axes -> stack axes
                q = _multiply(q, matrix_to_quat(np.array(body.orientation)))
            if body.shape.kind == 'cylinder':
                q = _multiply(q, _TO_AXIS[body.shape.axis])
            out.update(xyz_fields(f'markers[{k}].pose.position', place(body.position)))
            out.update(_orientation(k, q))
            k += 1
        for panel, q_panel in self.panels:
            out.update(xyz_fields(f'markers[{k}].pose.position', place(panel.position)))
            out.update(_orientation(k, _multiply(tr.quaternion.T, q_panel)))
            k += 1
        tanks = [place(tank.position) for tank in self.scenario.tanks]
        for i, tank in enumerate(self.scenario.tanks):
            fill = np.clip(tr.fuel[:, i] / tank.capacity, 0.0, 1.0)
            full = 2 * tank.radius if tank.model == 'sphere' else 0.25 * self.extent
            size = full * (0.3 + 0.7 * np.cbrt(fill))  # volume ~ fill, never invisible
            out.update(xyz_fields(f'markers[{k}].pose.position', tanks[i]))
            out.update({f'markers[{k}].scale.{a}': size for a in 'xyz'})
            out[f'markers[{k}].color.r'], out[f'markers[{k}].color.g'] = 1.0 - fill, fill
            k += 1
        k += 1  # the COM stays at the origin
        flowing = tr.flow_rate != 0.0
        for a, on, off in (('r', 0.1, 0.5), ('g', 0.9, 0.5), ('b', 0.9, 0.5), ('a', 1.0, 0.6)):
            out[f'markers[{k}].color.{a}'] = np.where(flowing, on, off)
        for i, point in enumerate(self.path):
            out.update(xyz_fields(f'markers[{k}].points[{i}]', place(point)))
        k += 1
        vectors = {'omega': eci(tr.omega), 'angular_momentum': tr.angular_momentum,
                   'torque_total': eci(tr.torques['total'])}
        for name, _, _ in ARROWS:
            out.update(xyz_fields(f'markers[{k}].points[1]',
                                  _scaled(vectors[name], 0.75 * self.extent)))
            k += 1
        out[f'markers[{k}].text'] = self._legend(tr, vectors)
        return out

    # ----------------------------------------------------------------------------- markers

    def _legend(self, tr, vectors):
        """Fixed-width lines (LEGEND_WIDTH each) as bytes, one text per sample; formatted a
        column at a time from plain lists (numpy scalars format slowly)."""
        units = {'omega': 'rad/s', 'angular_momentum': 'N m s', 'torque_total': 'N m'}
        columns = [[f't = {v:.1f} s' for v in tr.t.tolist()]]
        for (name, _, label), colour in zip(ARROWS, ('red', 'green', 'blue')):
            norm = np.sqrt(np.sum(vectors[name] * vectors[name], axis=1)).tolist()
            columns.append([f'{label} {name} ({colour}): {v:.4g} {units[name]}' for v in norm])
        fills = [(100.0 * tr.fuel[:, j] / tank.capacity).tolist()
                 for j, tank in enumerate(self.scenario.tanks) if tank.capacity > 0]
        columns.append(['fill %: ' + ' '.join(f'{v:.1f}' for v in row) for row in zip(*fills)])
        columns.append([f'flow {f:.4g} kg/s, moved {m:.3f} kg'
                        for f, m in zip(tr.flow_rate.tolist(), tr.transferred.tolist())])
        width = LEGEND_WIDTH
        texts = ['\n'.join(line[:width].ljust(width) for line in lines)
                 for lines in zip(*columns)]
        return np.array([text.encode() for text in texts], dtype=f'S{(width + 1) * 6 - 1}')

    def _body(self, i, body):
        shape = body.shape
        rgba = _BODY_COLOURS[i % len(_BODY_COLOURS)] + (0.45,)
        if shape.kind == 'box':
            return self._marker('bodies', i, CUBE, scale=shape.size, rgba=rgba)
        if shape.kind == 'cylinder':
            return self._marker('bodies', i, CYLINDER, rgba=rgba, scale=(
                2 * shape.radius, 2 * shape.radius, shape.length))
        return self._marker('bodies', i, SPHERE, scale=(0.05 * self.extent,) * 3, rgba=rgba)

    def _marker(self, namespace, marker_id, kind, scale=(1.0, 1.0, 1.0),
                rgba=(1.0, 1.0, 1.0, 0.9), points=0):
        t = self.t
        point = t['geometry_msgs/msg/Point']
        return t['visualization_msgs/msg/Marker'](
            header=t['std_msgs/msg/Header'](
                stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=FRAME),
            ns=namespace, id=marker_id, type=kind, action=0,
            pose=t['geometry_msgs/msg/Pose'](
                position=point(x=0.0, y=0.0, z=0.0),
                orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=t['geometry_msgs/msg/Vector3'](x=float(scale[0]), y=float(scale[1]),
                                                 z=float(scale[2])),
            color=t['std_msgs/msg/ColorRGBA'](r=float(rgba[0]), g=float(rgba[1]),
                                              b=float(rgba[2]), a=float(rgba[3])),
            lifetime=t['builtin_interfaces/msg/Duration'](sec=0, nanosec=0),
            frame_locked=False,
            points=[point(x=0.0, y=0.0, z=0.0) for _ in range(points)],
            colors=[], texture_resource='', texture=t['sensor_msgs/msg/CompressedImage'](
                header=t['std_msgs/msg/Header'](
                    stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
                format='', data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[], text='', mesh_resource='',
            mesh_file=t['visualization_msgs/msg/MeshFile'](
                filename='', data=np.zeros(0, dtype=np.uint8)),
            mesh_use_embedded_materials=False)


def _orientation(k, q):
    """Marker k's pose.orientation fields from scalar-first (4, N) quaternions."""
    return {f'markers[{k}].pose.orientation.{a}': q[i]
            for a, i in (('x', 1), ('y', 2), ('z', 3), ('w', 0))}


def _panel_quat(panel):
    """Scalar-first quaternion of a panel's frame (side a, side b, normal) in stack axes."""
    u, n = np.array(panel.axis), np.array(panel.normal)
    return matrix_to_quat(np.column_stack([u, np.cross(n, u), n]))


def _target(root, path):
    """(object, attribute) that a field path such as 'markers[3].pose.position.x' names."""
    obj = root
    parts = path.split('.')
    for part in parts[:-1]:
        name, _, index = part.partition('[')
        obj = getattr(obj, name)
        if index:
            obj = obj[int(index[:-1])]
    return obj, parts[-1]


def _extent(scenario):
    """Largest distance of a body's surface from the stack origin, m (a size for markers)."""
    far = 0.5
    for body in scenario.bodies:
        s = body.shape
        half = (max(s.size) / 2 if s.kind == 'box' else
                max(s.radius, s.length / 2) if s.kind == 'cylinder' else 0.0)
        far = max(far, math.sqrt(sum(c * c for c in body.position)) + half)
    return far


def _scaled(v, length):
    """(N, 3) vectors at the given length (zero where zero or not finite)."""
    n = np.sqrt(np.sum(v * v, axis=1))
    ok = (n > 0.0) & np.isfinite(n)
    return np.where(ok[:, None], v * (length / np.where(ok, n, 1.0))[:, None], 0.0)


def _multiply(a, b):
    """Hamilton product a ⊗ b of scalar-first quaternions (a's components may be arrays)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])
