"""A log as numpy arrays, one ``TopicArrays`` per topic (DESIGN.md §4 logs; any rosbag2 MCAP).

Times are header stamps (sim time for refuel_ros topics) in seconds. A message without a
header (refuel/transfer) gets the log time, which in a recorder log is the wall clock at
reception: there it is put on the stamps' time base, as the stamp of the stamped message
received nearest in log time (the same step), so every topic of a log plots on one time base.
Field arrays by message type (units as on the topics):

QuaternionStamped  quaternion (N, 4) as (w, x, y, z)
Vector3Stamped     vector (N, 3)
InertiaStamped     mass (N,), com (N, 3), inertia (N, 3, 3)
WrenchStamped      force (N, 3), torque (N, 3)
Float64MultiArray  data (N, k); ``labels`` from the first dimension's comma-separated label
Float64            data (N,)
Odometry           position (N, 3), orientation (N, 4) (w, x, y, z), linear (N, 3), angular (N, 3)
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
}


def load_log(path, topics=None):
    """{topic: TopicArrays} for every topic of a supported type in the log at path."""
    bag = BagReader(path)
    wanted = [t for t, ty in bag.topics.items() if ty in _EXTRACT and (not topics or t in topics)]
    rows = {t: ([], []) for t in wanted}
    labels, frames = {}, {}
    stamped_log, stamped_sim = [], []  # (log time, stamp) of stamped messages, s
    for topic, t_ns, msg in bag.messages(wanted):
        header = getattr(msg, 'header', None)
        if header is not None:
            stamp = header.stamp.sec + 1e-9 * header.stamp.nanosec
            stamped_log.append(t_ns * 1e-9)
            stamped_sim.append(stamp)
            frames.setdefault(topic, header.frame_id)
        rows[topic][0].append(stamp if header is not None else None)
        rows[topic][1].append(_EXTRACT[bag.topics[topic]](msg))
        rows[topic][1][-1]['_log'] = t_ns * 1e-9
        if topic not in labels and bag.topics[topic] == 'std_msgs/msg/Float64MultiArray':
            dims = msg.layout.dim
            labels[topic] = tuple(dims[0].label.split(',')) if dims else ()
    to_sim = _log_to_stamp(np.array(stamped_log), np.array(stamped_sim))
    out = {}
    for topic, (times, values) in rows.items():
        if not times:
            continue
        log_t = np.array([v.pop('_log') for v in values])
        t = np.array(times, dtype=float) if times[0] is not None else to_sim(log_t)
        keys = values[0].keys()
        out[topic] = TopicArrays(topic, bag.topics[topic], t,
                                 {k: np.array([v[k] for v in values], dtype=float) for k in keys},
                                 labels.get(topic, ()), frames.get(topic, ''))
    return out


def _log_to_stamp(log_t, stamp):
    """Log time -> stamp time base: the identity in a sim-time log (log time = stamp), else
    the stamp of the stamped message with the nearest log time."""
    if len(log_t) == 0 or np.allclose(log_t, stamp, rtol=0.0, atol=1e-6):
        return lambda t: t
    order = np.argsort(log_t, kind='stable')
    log_t, stamp = log_t[order], stamp[order]

    def nearest(t):
        i = np.clip(np.searchsorted(log_t, t), 1, len(log_t) - 1) if len(log_t) > 1 \
            else np.zeros(len(t), dtype=int)
        if len(log_t) > 1:
            i = np.where(np.abs(log_t[i - 1] - t) <= np.abs(log_t[i] - t), i - 1, i)
        return stamp[i]
    return nearest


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
            names = topic_arrays.labels if name == 'data' and topic_arrays.labels else \
                [f'{name}_{i}' for i in range(flat.shape[1])]
            columns.update({n: flat[:, i] for i, n in enumerate(names)})
    return pd.DataFrame(columns, index=pd.Index(topic_arrays.t, name='t_s'))
