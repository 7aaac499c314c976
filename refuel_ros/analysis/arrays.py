"""A log as numpy arrays, one ``TopicArrays`` per topic (DESIGN.md §4 logs; any rosbag2 MCAP).

Times are header stamps (sim time for refuel_ros topics) in seconds. A message without a
header (refuel/transfer) gets the log time in a sim-time log; in a recorder log (wall-clock
log and publish times) it gets the stamp of the stamped message published last before it
(the same step), so every topic of a log plots on one time base.
Field arrays by message type (units as on the topics):

QuaternionStamped  quaternion (N, 4) as (w, x, y, z)
Vector3Stamped     vector (N, 3)
InertiaStamped     mass (N,), com (N, 3), inertia (N, 3, 3)
WrenchStamped      force (N, 3), torque (N, 3)
Float64MultiArray  data (N, k); ``labels`` from the first dimension's comma-separated label
Float64            data (N,)
Odometry           position (N, 3), orientation (N, 4) (w, x, y, z), linear (N, 3), angular (N, 3)
JointState         position, velocity, effort (N, k); ``labels`` every joint name, in the order
                   they first appear (a command may name some joints only: NaN where a
                   message does not give a joint's value)
Imu                orientation (N, 4) (w, x, y, z), angular_velocity (N, 3),
                   linear_acceleration (N, 3)
"""
from dataclasses import dataclass, field

import numpy as np

from ..log import BagReader


@dataclass
class TopicArrays:
    topic: str
    msgtype: str
    t: np.ndarray
    fields: dict
    labels: tuple = field(default=())
    frame_id: str = ''  # of the first message's header ('' without one)


def _xyz(v):
    return (v.x, v.y, v.z)


def _wxyz(q):
    return (q.w, q.x, q.y, q.z)


_EXTRACT = {
    'geometry_msgs/msg/QuaternionStamped': lambda m: {'quaternion': _wxyz(m.quaternion)},
    'geometry_msgs/msg/Vector3Stamped': lambda m: {'vector': _xyz(m.vector)},
    'geometry_msgs/msg/InertiaStamped': lambda m: {
        'mass': m.inertia.m, 'com': _xyz(m.inertia.com),
        'inertia': ((m.inertia.ixx, m.inertia.ixy, m.inertia.ixz),
                    (m.inertia.ixy, m.inertia.iyy, m.inertia.iyz),
                    (m.inertia.ixz, m.inertia.iyz, m.inertia.izz))},
    'geometry_msgs/msg/WrenchStamped': lambda m: {'force': _xyz(m.wrench.force),
                                                  'torque': _xyz(m.wrench.torque)},
    'std_msgs/msg/Float64MultiArray': lambda m: {'data': tuple(m.data)},
    'std_msgs/msg/Float64': lambda m: {'data': m.data},
    'nav_msgs/msg/Odometry': lambda m: {
        'position': _xyz(m.pose.pose.position), 'orientation': _wxyz(m.pose.pose.orientation),
        'linear': _xyz(m.twist.twist.linear), 'angular': _xyz(m.twist.twist.angular)},
    'sensor_msgs/msg/JointState': lambda m: {
        'name': tuple(m.name), 'position': tuple(m.position), 'velocity': tuple(m.velocity),
        'effort': tuple(m.effort)},
    'sensor_msgs/msg/Imu': lambda m: {
        'orientation': _wxyz(m.orientation), 'angular_velocity': _xyz(m.angular_velocity),
        'linear_acceleration': _xyz(m.linear_acceleration)},
}


def load_log(path, topics=None):
    """{topic: TopicArrays} for every topic of a supported type in the log at path."""
    bag = BagReader(path)
    wanted = [t for t, ty in bag.topics.items() if ty in _EXTRACT and t not in bag.foreign
              and (not topics or t in topics)]
    rows = {t: ([], [], []) for t in wanted}  # stamps, values, publish times
    labels, frames = {}, {}
    stamped_pub, stamped_sim = [], []  # publish time and stamp of every stamped message, s
    for topic, t_ns, pub_ns, data in bag.records(wanted):
        msg = bag.decode(topic, data, t_ns)
        header = getattr(msg, 'header', None)
        stamp = None
        if header is not None:
            stamp = header.stamp.sec + 1e-9 * header.stamp.nanosec
            stamped_pub.append(pub_ns * 1e-9)
            stamped_sim.append(stamp)
            frames.setdefault(topic, header.frame_id)
        rows[topic][0].append(stamp)
        rows[topic][1].append(_EXTRACT[bag.topics[topic]](msg))
        rows[topic][2].append(pub_ns * 1e-9)
        if topic not in labels and bag.topics[topic] == 'std_msgs/msg/Float64MultiArray':
            dims = msg.layout.dim
            labels[topic] = tuple(dims[0].label.split(',')) if dims else ()
    to_sim = _publish_to_stamp(np.array(stamped_pub), np.array(stamped_sim))
    out = {}
    for topic, (times, values, published) in rows.items():
        if not times:
            continue
        t = np.array(times, dtype=float) if times[0] is not None else to_sim(
            np.array(published))
        order = np.argsort(t, kind='stable')  # reception order may differ (a late history)
        if bag.topics[topic] == 'sensor_msgs/msg/JointState':
            labels[topic], fields = _joint_fields(values)
        else:
            fields = {k: np.array([v[k] for v in values], dtype=float) for k in values[0]}
        out[topic] = TopicArrays(topic, bag.topics[topic], t[order],
                                 {k: v[order] for k, v in fields.items()},
                                 labels.get(topic, ()), frames.get(topic, ''))
    return out


def _joint_fields(values):
    """(names, {field: (N, k)}) of JointState rows that may name different joints: a column
    per joint name in order of appearance, NaN where a message has no value for it."""
    names = list(dict.fromkeys(n for v in values for n in v['name']))
    column = {n: i for i, n in enumerate(names)}
    fields = {}
    for key in ('position', 'velocity', 'effort'):
        out = np.full((len(values), len(names)), np.nan)
        for row, v in enumerate(values):
            for n, x in zip(v['name'], v[key]):
                out[row, column[n]] = x
        fields[key] = out
    return tuple(names), fields


def _publish_to_stamp(published, stamp):
    """Publish time -> stamp time base. The identity in a sim-time log (publish time = stamp);
    else the stamp of the last stamped message published at or before (sim_node publishes a
    step's messages together, refuel/transfer after refuel/mass_properties; publish times are
    the publisher's own, kept also for a transient-local history that arrives in a burst)."""
    if len(published) == 0 or np.allclose(published, stamp, rtol=0.0, atol=1e-6):
        return lambda t: t
    order = np.argsort(published, kind='stable')
    published, stamp = published[order], stamp[order]

    def last_before(t):
        return stamp[np.clip(np.searchsorted(published, t, side='right') - 1, 0, None)]
    return last_before


def find(arrays, name):
    """The TopicArrays whose topic ends with name (namespaces vary), or None."""
    return next((a for t, a in arrays.items() if t == name or t.endswith('/' + name)), None)


def to_dataframe(topic_arrays):
    """A pandas DataFrame of one topic (needs pandas): column per component, index t."""
    import pandas as pd
    columns = {}
    for name, values in topic_arrays.fields.items():
        flat = values.reshape(len(values), -1)
        if flat.shape[1] == 1:
            columns[name] = flat[:, 0]
        else:
            names = [f'{name}_{i}' for i in range(flat.shape[1])]
            if name == 'data' and topic_arrays.labels:
                names = topic_arrays.labels
            elif topic_arrays.msgtype.endswith('/JointState'):
                names = [f'{joint}_{name}' for joint in topic_arrays.labels]
            columns.update({n: flat[:, i] for i, n in enumerate(names)})
    return pd.DataFrame(columns, index=pd.Index(topic_arrays.t, name='t_s'))
