"""refuel/markers: a picture of the docked stack as a visualization_msgs/MarkerArray, so RViz
and Foxglove's 3D panel show it with no TF (no ROS import: message classes come from a types
mapping, as in messages.py).

Frame: ``eci`` axes with the origin moved to the stack's centre of mass. The orientation is
the true attitude in eci; the Earth-scale translation (7e6 m) is left out because both
viewers render in float32, where shapes 7e6 m from the origin jitter by metres.

Namespaces (one marker id each unless said): ``bodies`` (each dry structure as its shape,
semi-transparent, turned by its ``orientation``), ``panels`` (each panel as a flat plate),
``tanks`` (a translucent sphere per tank, red empty -> green full, scaled by fill),
``tank_labels`` (each tank's name and fill, above the stack over the tank, a line leading
down to it: ``tank_leaders``), ``com`` (an opaque sphere, visible through the
tanks), ``transfer_line`` (its waypoints, donor to receiver, cyan while flowing), ``omega``,
``angular_momentum``, ``torque_total`` (arrows from the COM), ``legend`` (a text marker per
line, below the stack: the arrows' magnitudes; one marker of several lines had its lines
overdraw each other in Lichtblick).

Arrow lengths show magnitude on a log scale: ``cap · extent · (log10(|v| / ref) + 3) / 4``,
clipped to [0, cap · extent], where ref is |ω| at the first sample for ω, ref_ω · tr(I)/3 for H
and ref_H · ref_ω (the torque that turns H by a radian in 1/|ω| s) for τ; so a length reads
from 10⁻³ to 10 times its reference and a tenfold change is a quarter of its cap. ω, H and τ
differ in width and cap (H the widest and translucent, ω the thinnest and longest), so when
they are parallel each is still seen: the thin arrow inside the wide one, and past its tip.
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
ARROW, CUBE, SPHERE, CYLINDER, LINE_STRIP, LINE_LIST, TEXT = 0, 1, 2, 3, 4, 5, 9
# name, colour, label; shaft diameter and longest length (of the extent), opacity
ARROWS = (('omega', (1.0, 0.2, 0.2), 'w'), ('angular_momentum', (0.2, 1.0, 0.2), 'H'),
          ('torque_total', (0.3, 0.5, 1.0), 'tau'))
_ARROW_LOOK = {'omega': (0.02, 1.0, 1.0), 'angular_momentum': (0.08, 0.7, 0.35),
               'torque_total': (0.045, 0.85, 0.8)}
DECADES = 4.0  # decades of magnitude an arrow's length spans (from 1e-3 to 10 times its ref)
_BODY_COLOURS = ((0.75, 0.75, 0.8), (0.85, 0.7, 0.45), (0.6, 0.75, 0.9), (0.8, 0.6, 0.8))
# the cylinder marker's axis is its z; a shape's axis 0/1 is x/y: turn z onto it
_TO_AXIS = {0: (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0),
            1: (math.sqrt(0.5), -math.sqrt(0.5), 0.0, 0.0), 2: (1.0, 0.0, 0.0, 0.0)}


LEGEND_WIDTH = 32  # characters per legend line: a fixed-size message (log/batch.py)
LEGEND_LINES = 3  # |ω|, |H|, |τ|: time and flow are on the viewer's bar and plots
LABEL_WIDTH = 22  # characters of a tank's label (its name, cut, and its fill)
TEXT_HEIGHT = 0.1  # of the extent: the layout's camera distance follows the extent too
LABEL_RADIUS = 1.05  # of the extent: tank labels sit outside everything drawn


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
        self.extent = extent(scenario)
        self.path = transfer_path(scenario)  # the line's waypoints, donor to receiver
        e = self.extent
        self.panels = [(p, _panel_quat(p)) for b in scenario.bodies for p in b.panels]
        self.array = types[MARKERS_TYPE](markers=(
            [self._body(i, b) for i, b in enumerate(scenario.bodies)]
            + [self._marker('panels', i, CUBE, scale=p.size + (0.01 * e,),
                            rgba=(0.15, 0.2, 0.6, 0.9)) for i, (p, _) in enumerate(self.panels)]
            + [self._marker('tanks', i, SPHERE, rgba=(0.5, 0.5, 0.1, 0.5))
               for i in range(len(scenario.tanks))]
            + [self._marker('tank_labels', i, TEXT, scale=(0.0, 0.0, 0.85 * TEXT_HEIGHT * e),
                            rgba=(1.0, 1.0, 0.85, 1.0)) for i in range(len(scenario.tanks))]
            + [self._marker('tank_leaders', 0, LINE_LIST, scale=(0.008 * e, 0.0, 0.0),
                            rgba=(0.3, 0.3, 0.3, 0.8), points=2 * len(scenario.tanks))]
            + [self._marker('com', 0, SPHERE, scale=(0.07 * e,) * 3, rgba=(1.0, 0.9, 0.1, 1.0)),
               self._marker('transfer_line', 0, LINE_STRIP, scale=(0.02 * e, 0.0, 0.0),
                            points=len(self.path))]
            + [self._arrow(name, colour) for name, colour, _ in ARROWS]
            + [self._marker('legend', line, TEXT, scale=(0.0, 0.0, TEXT_HEIGHT * e),
                            rgba=(1.0, 1.0, 1.0, 1.0)) for line in range(LEGEND_LINES)]))
        for label in (m for m in self.array.markers if m.ns == 'tank_labels'):
            label.text = ' ' * LABEL_WIDTH  # fixed width: a fixed-size message
        for line, legend in enumerate(self.array.markers[-LEGEND_LINES:]):
            legend.pose.position.z = -(1.1 + 1.6 * TEXT_HEIGHT * line) * e  # below the stack
            legend.text = ' ' * LEGEND_WIDTH
        self._refs = None  # the arrows' reference magnitudes, from the first sample
        self._targets = None  # path -> (object, attribute), resolved on first use

    def markers(self, sample):
        from .dynamics.output import Trajectory
        self._targets = refill(self.array, self.columns(Trajectory.from_samples([sample])),
                               self._targets)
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
        hinged = 0
        for panel, q_panel in self.panels:
            q, where = tr.quaternion.T, place(panel.position)
            if panel.hinge is not None:  # turned about its hinge by the sample's angle
                turn, arm = _hinge_turn(panel, tr.panel_angle[:, hinged])
                q, where = _multiply(q, turn), place(panel.hinge.root) + eci(arm)
                hinged += 1
            out.update(xyz_fields(f'markers[{k}].pose.position', where))
            out.update(_orientation(k, _multiply(q, q_panel)))
            k += 1
        tanks = [place(tank.position) for tank in self.scenario.tanks]
        sizes = []
        for i, tank in enumerate(self.scenario.tanks):
            fill = np.clip(tr.fuel[:, i] / tank.capacity, 0.0, 1.0)
            size = self._tank_size(tank) * (0.3 + 0.7 * np.cbrt(fill))  # volume ~ fill
            sizes.append(size)
            out.update(xyz_fields(f'markers[{k}].pose.position', tanks[i]))
            out.update({f'markers[{k}].scale.{a}': size for a in 'xyz'})
            out[f'markers[{k}].color.r'], out[f'markers[{k}].color.g'] = 1.0 - fill, fill
            k += 1
        labels = [self._label_at(i, tank) for i, tank in enumerate(tanks)]
        for i, tank in enumerate(self.scenario.tanks):  # outside the stack, not inside it
            out.update(xyz_fields(f'markers[{k}].pose.position', labels[i]))
            out[f'markers[{k}].text'] = _labels(tank.name, tr.fuel[:, i], tank.capacity)
            k += 1
        for i in range(len(tanks)):  # a line from each tank to its label
            out.update(xyz_fields(f'markers[{k}].points[{2 * i}]', tanks[i]))
            out.update(xyz_fields(f'markers[{k}].points[{2 * i + 1}]', labels[i]))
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
        if self._refs is None:
            self._refs = _references(tr)
        for name, _, _ in ARROWS:
            cap = _ARROW_LOOK[name][1] * self.extent
            out.update(xyz_fields(f'markers[{k}].points[1]',
                                  _log_length(vectors[name], self._refs[name], cap)))
            k += 1
        for line, texts in enumerate(self._legend(tr, vectors)):
            out[f'markers[{k + line}].text'] = texts
        return out

    # ----------------------------------------------------------------------------- markers

    def _legend(self, tr, vectors):
        """LEGEND_LINES arrays of fixed-width ASCII lines (LEGEND_WIDTH bytes), one per
        sample; formatted a column at a time from plain lists (numpy scalars format slowly)."""
        units = {'omega': 'rad/s', 'angular_momentum': 'N m s', 'torque_total': 'N m'}
        words = {'omega': 'omega', 'angular_momentum': 'H', 'torque_total': 'torque'}
        columns = []
        for (name, _, _), colour in zip(ARROWS, ('red', 'green', 'blue')):
            norm = np.sqrt(np.sum(vectors[name] * vectors[name], axis=1)).tolist()
            columns.append([f'{words[name]} ({colour}) {v:.4g} {units[name]}' for v in norm])
        width = LEGEND_WIDTH
        return [np.array([line[:width].ljust(width).encode() for line in column],
                         dtype=f'S{width}') for column in columns]

    def _label_at(self, i, at):
        """Where tank i's label goes: straight above the tank (eci axes, (N, 3) at), over
        everything drawn (LABEL_RADIUS extents up), so that nothing stands between it and the
        layout's camera, which looks down at 30°; tank i 0.15 extents higher than tank i - 1
        (two tanks one above the other, an RCS tank inside the donor, keep apart). The
        legend is below the stack."""
        e = self.extent
        return np.column_stack([at[:, 0], at[:, 1],
                                np.full(len(at), (LABEL_RADIUS + 0.15 * i) * e)])

    def _tank_size(self, tank):
        return 2 * tank.radius if tank.model == 'sphere' else 0.25 * self.extent

    def _arrow(self, name, colour):
        width, _, alpha = _ARROW_LOOK[name]
        e = self.extent
        return self._marker(name, 0, ARROW, scale=(width * e, 2 * width * e, 2.5 * width * e),
                            rgba=colour + (alpha,), points=2)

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


def _hinge_turn(panel, angle):
    """((4, N) scalar-first quaternions of the turn by angle (N,) rad about the panel's hinge
    axis, (N, 3) its centroid's arm from the hinge root in stack axes)."""
    e = np.array(panel.hinge.axis)
    half = 0.5 * np.asarray(angle, dtype=float)
    turn = np.vstack([np.cos(half), np.outer(e, np.sin(half))])
    d = np.array(panel.position) - np.array(panel.hinge.root)
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    arm = d * c + np.cross(e, d) * s + e * (e @ d) * (1.0 - c)
    return turn, arm


def _panel_quat(panel):
    """Scalar-first quaternion of a panel's frame (side a, side b, normal) in stack axes."""
    u, n = np.array(panel.axis), np.array(panel.normal)
    return matrix_to_quat(np.column_stack([u, np.cross(n, u), n]))


def refill(root, columns, targets=None):
    """Set each field path of columns in the message root to its first value; returns the
    {path: (object, attribute)} map, resolved once and given back on later calls."""
    targets = targets or {path: _target(root, path) for path in columns}
    for path, values in columns.items():
        obj, attr = targets[path]
        value = values[0]
        setattr(obj, attr, value.decode() if isinstance(value, bytes) else
                int(value) if attr in ('sec', 'nanosec') else float(value))
    return targets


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


def extent(scenario):
    """Largest distance of a body's surface or a panel's edge from the stack origin, m (a
    size for markers and the layout's camera: TRMM's wings reach 7.5 m, its bodies 4 m)."""
    far = 0.5
    for body in scenario.bodies:
        s = body.shape
        half = (max(s.size) / 2 if s.kind == 'box' else
                max(s.radius, s.length / 2) if s.kind == 'cylinder' else 0.0)
        far = max(far, math.sqrt(sum(c * c for c in body.position)) + half)
        for panel in body.panels:
            far = max(far, math.sqrt(sum(c * c for c in panel.position)) + max(panel.size) / 2)
    return far


def _references(tr):
    """The arrows' reference magnitudes from a trajectory's first sample (module text)."""
    omega = float(np.linalg.norm(tr.omega[0]))
    omega = omega if math.isfinite(omega) and omega > 1e-3 else 1e-3
    spin = float(np.trace(np.asarray(tr.inertia[0]).reshape(3, 3))) / 3.0
    h = omega * spin if math.isfinite(spin) and spin > 0.0 else omega
    return {'omega': omega, 'angular_momentum': h, 'torque_total': h * omega}


def _log_length(v, ref, cap):
    """(N, 3) vectors along v with length cap · clip((log10(|v|/ref) + 3) / DECADES, 0, 1):
    zero where v is zero or not finite."""
    n = np.sqrt(np.sum(v * v, axis=1))
    ok = (n > 0.0) & np.isfinite(n)
    with np.errstate(divide='ignore'):
        share = np.clip((np.log10(np.where(ok, n, ref) / ref) + 3.0) / DECADES, 0.0, 1.0)
    return np.where(ok[:, None], v * (cap * share / np.where(ok, n, 1.0))[:, None], 0.0)


def _labels(name, fuel, capacity):
    """A tank's label per sample, fixed width: its name (cut to fit) and fill in %."""
    fill = (100.0 * fuel / capacity).tolist() if capacity > 0 else [0.0] * len(fuel)
    head = name[:LABEL_WIDTH - 8]
    return np.array([f'{head} {v:5.1f} %'.ljust(LABEL_WIDTH).encode() for v in fill],
                    dtype=f'S{LABEL_WIDTH}')


def _multiply(a, b):
    """Hamilton product a ⊗ b of scalar-first quaternions (a's components may be arrays)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])
