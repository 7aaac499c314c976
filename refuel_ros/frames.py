"""/tf and /tf_static (tf2_msgs/TFMessage): the stack's frames, so a viewer that follows a TF
frame (RViz, Foxglove, Lichtblick) finds ``eci`` and can follow ``stack`` (no ROS import:
message classes come from a types mapping, as in messages.py and markers.py).

/tf, at the markers' rate:
- ``eci`` -> ``stack``: the attitude (stack axes in eci), and the stack origin placed so that
  the centre of mass is at the eci origin, as refuel/markers are drawn (both viewers render
  in float32: shapes 7e6 m from the origin jitter by metres);
- ``stack`` -> ``stack_com``: the centre of mass in stack coordinates, stack axes.

/tf_static, once at the start (transient local, as tf2's static broadcaster): ``stack`` ->
``body_<name>`` for each body, its position and shape axes (bodies[].orientation).
"""
import numpy as np

from .dynamics.rotation import matrix_to_quat, quat_rows
from .markers import FRAME, refill
from .messages import stamp_ns, stamps_ns, xyz_fields

TF, TF_STATIC = '/tf', '/tf_static'
TF_TYPE = 'tf2_msgs/msg/TFMessage'
STACK, STACK_COM = 'stack', 'stack_com'


def body_frame(body):
    return f'body_{body.name}'


class FrameBuilder:
    """The /tf message of output samples (``columns`` for many at once, for the offline
    writer's blocks; ``transforms(sample)`` one, refilled from the same columns: live and
    offline are equal) and the one /tf_static message."""

    def __init__(self, types, scenario):
        self.t = types
        self.scenario = scenario
        self.message = types[TF_TYPE](transforms=[self._transform(FRAME, STACK),
                                                  self._transform(STACK, STACK_COM)])
        self._targets = None

    def static(self, t_sim):
        """/tf_static: each body's frame in the stack frame, stamped t_sim."""
        transforms = []
        for body in self.scenario.bodies:
            tf = self._transform(STACK, body_frame(body), stamp_ns(t_sim))
            _set(tf.transform.translation, body.position)
            if body.orientation is not None:
                w, x, y, z = matrix_to_quat(np.array(body.orientation))
                _set_quat(tf.transform.rotation, (x, y, z, w))
            transforms.append(tf)
        return self.t[TF_TYPE](transforms=transforms)

    def transforms(self, sample):
        from .dynamics.output import Trajectory
        columns = self.columns(Trajectory.from_samples([sample]))
        self._targets = refill(self.message, columns, self._targets)
        return self.message

    def columns(self, tr):
        """{field path in the TFMessage: (N,) values} for every sample of a Trajectory."""
        q = np.asarray(tr.quaternion, dtype=float)
        rows = quat_rows(tuple(q.T))
        com = np.asarray(tr.com, dtype=float)
        origin = -np.stack([rows[i][0] * com[:, 0] + rows[i][1] * com[:, 1]
                            + rows[i][2] * com[:, 2] for i in range(3)], axis=1)
        sec, nanosec = np.divmod(stamps_ns(tr.t), 1_000_000_000)
        out = {}
        for k in range(2):
            out[f'transforms[{k}].header.stamp.sec'] = sec
            out[f'transforms[{k}].header.stamp.nanosec'] = nanosec
        out.update(xyz_fields('transforms[0].transform.translation', origin))
        for a, i in (('x', 1), ('y', 2), ('z', 3), ('w', 0)):
            out[f'transforms[0].transform.rotation.{a}'] = q[:, i]
        out.update(xyz_fields('transforms[1].transform.translation', com))
        return out

    def _transform(self, parent, child, ns=0):
        t = self.t
        return t['geometry_msgs/msg/TransformStamped'](
            header=t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](
                sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=parent),
            child_frame_id=child, transform=t['geometry_msgs/msg/Transform'](
                translation=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
                rotation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))


def _set(vector, values):
    vector.x, vector.y, vector.z = (float(v) for v in values)


def _set_quat(quaternion, xyzw):
    quaternion.x, quaternion.y, quaternion.z, quaternion.w = (float(v) for v in xyzw)
