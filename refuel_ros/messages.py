"""The one conversion from the simulator's output record to ROS messages (DESIGN.md §3).

It imports no ROS: message classes come from a ``types`` mapping (type name -> class), which
is rclpy's generated classes in sim_node (refuel_ros.ros.types) and rosbags' pure-Python
classes in offline runs (refuel_ros.log.types). Both accept the same keyword construction, so a
live node and ``refuel simulate`` publish identical content.

Frames: ``eci`` inertial, ``lvlh`` orbit frame, ``stack`` structure frame (origin at the docking
interface), ``stack_com`` stack axes at the moving centre of mass (where torques act).
"""
import numpy as np

from .dynamics.rotation import quat_to_matrix

ATTITUDE = 'refuel/attitude'
ANGULAR_VELOCITY = 'refuel/angular_velocity'
EULER = 'refuel/euler_321'
MASS_PROPERTIES = 'refuel/mass_properties'
TRANSFER = 'refuel/transfer'
TORQUE_PREFIX = 'refuel/torque/'
ODOMETRY = 'refuel/odometry'
CLOCK = '/clock'
FLOW_RATE_CMD = 'refuel/flow_rate_cmd'
CONTROL_TORQUE = 'refuel/control_torque'

TYPES = {
    ATTITUDE: 'geometry_msgs/msg/QuaternionStamped',
    ANGULAR_VELOCITY: 'geometry_msgs/msg/Vector3Stamped',
    EULER: 'geometry_msgs/msg/Vector3Stamped',
    MASS_PROPERTIES: 'geometry_msgs/msg/InertiaStamped',
    TRANSFER: 'std_msgs/msg/Float64MultiArray',
    ODOMETRY: 'nav_msgs/msg/Odometry',
    CLOCK: 'rosgraph_msgs/msg/Clock',
    FLOW_RATE_CMD: 'std_msgs/msg/Float64',
    CONTROL_TORQUE: 'geometry_msgs/msg/Vector3Stamped',
}
WRENCH = 'geometry_msgs/msg/WrenchStamped'
TRANSFER_LABELS = ('donor_fuel_kg', 'receiver_fuel_kg', 'flow_rate_kg_s', 'transferred_kg')


def torque_topic(source):
    """Topic of one torque source, e.g. refuel/torque/mass_flow."""
    return TORQUE_PREFIX + source


def output_topics(torque_sources):
    """{topic: type} of everything the simulator publishes, /clock included."""
    topics = {t: TYPES[t] for t in (ATTITUDE, ANGULAR_VELOCITY, EULER, MASS_PROPERTIES,
                                    TRANSFER, ODOMETRY, CLOCK)}
    topics.update({torque_topic(s): WRENCH for s in torque_sources})
    return topics


def stamp_ns(t):
    """Sim time t (s) as integer nanoseconds (the value on /clock and in every header)."""
    return int(round(t * 1e9))


class MessageBuilder:
    """Builds the messages of one output sample with the message classes of ``types``."""

    def __init__(self, types, donor_index, receiver_index):
        self.t = types
        self.donor = donor_index
        self.receiver = receiver_index

    def _time(self, ns):
        return self.t['builtin_interfaces/msg/Time'](sec=ns // 1_000_000_000,
                                                    nanosec=ns % 1_000_000_000)

    def _header(self, ns, frame):
        return self.t['std_msgs/msg/Header'](stamp=self._time(ns), frame_id=frame)

    def _vector(self, v, kind='geometry_msgs/msg/Vector3'):
        return self.t[kind](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def _quaternion(self, q):
        w, x, y, z = (float(c) for c in q)
        return self.t['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w)

    def _stamped_vector(self, ns, frame, v):
        return self.t['geometry_msgs/msg/Vector3Stamped'](header=self._header(ns, frame),
                                                         vector=self._vector(v))

    def messages(self, row):
        """[(topic, message)] for sample 0 of a Trajectory row, in publishing order."""
        ns = stamp_ns(row.t[0])
        t = self.t
        out = [
            (ATTITUDE, t[TYPES[ATTITUDE]](header=self._header(ns, 'eci'),
                                          quaternion=self._quaternion(row.quaternion[0]))),
            (ANGULAR_VELOCITY, self._stamped_vector(ns, 'stack', row.omega[0])),
            (EULER, self._stamped_vector(ns, row.euler_frame, row.euler_321[0])),
            (MASS_PROPERTIES, self._mass_properties(ns, row)),
            (TRANSFER, self._transfer(row)),
        ]
        zero = t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
        for source, torque in row.torques.items():
            wrench = t['geometry_msgs/msg/Wrench'](force=zero, torque=self._vector(torque[0]))
            out.append((torque_topic(source), t[WRENCH](header=self._header(ns, 'stack_com'),
                                                        wrench=wrench)))
        out.append((ODOMETRY, self._odometry(ns, row)))
        return out

    def clock(self, t_sim):
        """The /clock message for sim time t_sim (s)."""
        return self.t[TYPES[CLOCK]](clock=self._time(stamp_ns(t_sim)))

    def _mass_properties(self, ns, row):
        i = row.inertia[0]
        inertia = self.t['geometry_msgs/msg/Inertia'](
            m=float(row.mass[0]), com=self._vector(row.com[0]),
            ixx=float(i[0, 0]), ixy=float(i[0, 1]), ixz=float(i[0, 2]),
            iyy=float(i[1, 1]), iyz=float(i[1, 2]), izz=float(i[2, 2]))
        return self.t['geometry_msgs/msg/InertiaStamped'](header=self._header(ns, 'stack'),
                                                         inertia=inertia)

    def _transfer(self, row):
        t = self.t
        dim = t['std_msgs/msg/MultiArrayDimension'](label=','.join(TRANSFER_LABELS),
                                                     size=len(TRANSFER_LABELS),
                                                     stride=len(TRANSFER_LABELS))
        layout = t['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0)
        data = np.array([row.fuel[0, self.donor], row.fuel[0, self.receiver],
                         row.flow_rate[0], row.transferred[0]], dtype=np.float64)
        return t[TYPES[TRANSFER]](layout=layout, data=data)

    def _odometry(self, ns, row):
        """COM position in eci, attitude, and (as nav_msgs wants) the twist in the child frame."""
        t = self.t
        v_body = quat_to_matrix(row.quaternion[0]).T @ row.velocity[0]
        zeros = np.zeros(36)
        pose = t['geometry_msgs/msg/Pose'](
            position=self._vector(row.position[0], 'geometry_msgs/msg/Point'),
            orientation=self._quaternion(row.quaternion[0]))
        twist = t['geometry_msgs/msg/Twist'](linear=self._vector(v_body),
                                            angular=self._vector(row.omega[0]))
        return t[TYPES[ODOMETRY]](
            header=self._header(ns, 'eci'), child_frame_id='stack',
            pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=zeros),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=zeros.copy()))
