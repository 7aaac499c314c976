"""The one conversion from the simulator's output record to ROS messages (DESIGN.md §3).

It imports no ROS: message classes come from a ``types`` mapping (type name -> class), which
is rclpy's generated classes in sim_node (refuel_ros.ros.types) and rosbags' pure-Python
classes in offline runs (refuel_ros.log.types). Both accept the same keyword construction, so a
live node and ``refuel simulate`` publish identical content.

Frames: ``eci`` inertial, ``lvlh`` orbit frame, ``stack`` structure frame (origin at the docking
interface), ``stack_com`` stack axes at the moving centre of mass (where torques act).
"""
import numpy as np

from .dynamics.rotation import rotate_to_body, rotate_to_body_many

ATTITUDE = 'refuel/attitude'
ANGULAR_VELOCITY = 'refuel/angular_velocity'
EULER = 'refuel/euler_321'
MASS_PROPERTIES = 'refuel/mass_properties'
TRANSFER = 'refuel/transfer'
TORQUE_PREFIX = 'refuel/torque/'
ODOMETRY = 'refuel/odometry'
ANGULAR_MOMENTUM = 'refuel/angular_momentum'
ENERGY = 'refuel/energy'
SLOSH = 'refuel/slosh'
WHEELS = 'refuel/wheels'
PANELS = 'refuel/panels'
WHEEL_CMD = 'refuel/wheel_cmd'
THRUSTER_CMD = 'refuel/thruster_cmd'
IMU = 'refuel/imu'
STAR_TRACKER = 'refuel/star_tracker'
CLOCK = '/clock'
FLOW_RATE_CMD = 'refuel/flow_rate_cmd'
CONTROL_TORQUE = 'refuel/control_torque'
DIAGNOSTICS = '/diagnostics'
DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
OK, WARN = 0, 1  # diagnostic_msgs/DiagnosticStatus levels
PLANNED_STOPS = ('amount transferred', 'amount returned')  # the transfer did what it was for


def flow_status(reason):
    """(level, message) of /diagnostics for a flow stop reason (None: flowing or never
    started): a planned finish (the amount reached, whatever else was reached with it) is OK;
    a transfer cut short (donor empty, receiver full before the amount) is a WARN."""
    if reason is None:
        return OK, 'running'
    if any(part in PLANNED_STOPS for part in reason.split(' and ')):
        return OK, f'transfer done: {reason}'
    return WARN, f'flow stopped: {reason}'


TYPES = {
    ATTITUDE: 'geometry_msgs/msg/QuaternionStamped',
    ANGULAR_VELOCITY: 'geometry_msgs/msg/Vector3Stamped',
    EULER: 'geometry_msgs/msg/Vector3Stamped',
    MASS_PROPERTIES: 'geometry_msgs/msg/InertiaStamped',
    TRANSFER: 'std_msgs/msg/Float64MultiArray',
    ODOMETRY: 'nav_msgs/msg/Odometry',
    ANGULAR_MOMENTUM: 'geometry_msgs/msg/Vector3Stamped',
    ENERGY: 'std_msgs/msg/Float64MultiArray',
    SLOSH: 'std_msgs/msg/Float64MultiArray',
    WHEELS: 'sensor_msgs/msg/JointState',
    PANELS: 'sensor_msgs/msg/JointState',
    WHEEL_CMD: 'sensor_msgs/msg/JointState',
    THRUSTER_CMD: 'sensor_msgs/msg/JointState',
    IMU: 'sensor_msgs/msg/Imu',
    STAR_TRACKER: 'sensor_msgs/msg/Imu',
    CLOCK: 'rosgraph_msgs/msg/Clock',
    FLOW_RATE_CMD: 'std_msgs/msg/Float64',
    CONTROL_TORQUE: 'geometry_msgs/msg/Vector3Stamped',
}
WRENCH = 'geometry_msgs/msg/WrenchStamped'
TRANSFER_LABELS = ('donor_fuel_kg', 'receiver_fuel_kg', 'flow_rate_kg_s', 'transferred_kg')
ENERGY_LABELS = ('kinetic_energy_j', 'rotational_energy_j', 'slosh_potential_energy_j')
# with hinged panels the third is every spring's: the slosh masses' and the hinges'
SPRING_ENERGY_LABELS = ENERGY_LABELS[:2] + ('spring_potential_energy_j',)


def torque_topic(source):
    """Topic of one torque source, e.g. refuel/torque/mass_flow."""
    return TORQUE_PREFIX + source


def output_topics(torque_sources, slosh=False, wheels=False, panels=False):
    """{topic: type} of everything the simulator publishes every step, /clock included; slosh,
    wheels, panels: whether the scenario has slosh masses (refuel/slosh), reaction wheels
    (refuel/wheels) and hinged panels (refuel/panels). The sensors' topics are
    ``sensor_topics``."""
    topics = {t: TYPES[t] for t in (ATTITUDE, ANGULAR_VELOCITY, EULER, MASS_PROPERTIES,
                                    TRANSFER, ODOMETRY, ANGULAR_MOMENTUM, ENERGY, CLOCK)}
    if slosh:
        topics[SLOSH] = TYPES[SLOSH]
    if wheels:
        topics[WHEELS] = TYPES[WHEELS]
    if panels:
        topics[PANELS] = TYPES[PANELS]
    topics.update({torque_topic(s): WRENCH for s in torque_sources})
    return topics


def sensor_topics(sensors):
    """{topic: type} of the sensors present in a scenario's ``sensors`` block: published at
    their own rates (refuel/imu, refuel/star_tracker)."""
    topics = {}
    if sensors.imu is not None:
        topics[IMU] = TYPES[IMU]
    if sensors.star_tracker is not None:
        topics[STAR_TRACKER] = TYPES[STAR_TRACKER]
    return topics


def stamp_ns(t):
    """Sim time t (s) as integer nanoseconds (the value on /clock and in every header)."""
    return int(round(t * 1e9))


class MessageBuilder:
    """Fills the messages of one output sample, made with the message classes of ``types``.

    The messages are built once and refilled by every ``messages()`` call (all headers share one
    stamp object), because constructing nested ROS messages costs more than the physics step:
    publish or serialize them before the next call.
    """

    def __init__(self, types, donor_index, receiver_index, torque_sources, slosh_labels=(),
                 wheel_names=(), panel_names=()):
        self.t = types
        self.donor = donor_index
        self.receiver = receiver_index
        self._stamp = self._time(0)
        t = types
        self.attitude = t[TYPES[ATTITUDE]](header=self._header('eci'),
                                           quaternion=self._quaternion((1.0, 0.0, 0.0, 0.0)))
        self.omega = self._stamped_vector('stack')
        self.euler = self._stamped_vector('eci')
        self.unwrap = Unwrap()  # refuel/euler_321 continuous across the samples given
        self.inertia = t['geometry_msgs/msg/InertiaStamped'](
            header=self._header('stack'), inertia=t['geometry_msgs/msg/Inertia'](
                m=0.0, com=self._vector(), ixx=0.0, ixy=0.0, ixz=0.0, iyy=0.0, iyz=0.0,
                izz=0.0))
        self.transfer = self._labelled(TRANSFER_LABELS)
        self.momentum = self._stamped_vector('eci')
        self.energy = self._labelled(SPRING_ENERGY_LABELS if panel_names else ENERGY_LABELS)
        self.slosh = self._labelled(slosh_labels) if slosh_labels else None
        self.wheels = self._joints(wheel_names) if wheel_names else None
        self.panels = self._joints(panel_names) if panel_names else None
        self.wrenches = {s: t[WRENCH](header=self._header('stack_com'),
                                      wrench=t['geometry_msgs/msg/Wrench'](
                                          force=self._vector(), torque=self._vector()))
                         for s in torque_sources}
        self.odometry = self._odometry_template()
        self._clock = t[TYPES[CLOCK]](clock=self._stamp)
        self._imu_msg = self._tracker_msg = None  # made at the first reading

    # ----------------------------------------------------------------------------- templates

    def _time(self, ns):
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self.t['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec)

    def _header(self, frame):
        return self.t['std_msgs/msg/Header'](stamp=self._stamp, frame_id=frame)

    def _vector(self, kind='geometry_msgs/msg/Vector3'):
        return self.t[kind](x=0.0, y=0.0, z=0.0)

    def _quaternion(self, q):
        w, x, y, z = (float(c) for c in q)
        return self.t['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w)

    def _labelled(self, labels):
        """Float64MultiArray of one dimension whose label names every entry."""
        t = self.t
        n = len(labels)
        dim = t['std_msgs/msg/MultiArrayDimension'](label=','.join(labels), size=n, stride=n)
        return t['std_msgs/msg/Float64MultiArray'](
            layout=t['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0),
            data=np.zeros(n))

    def _joints(self, names):
        """JointState of the named wheels (rotor angle, speed relative to the body, motor
        torque) or hinged panels (angle, rate, the hinge spring and damper's torque). (Every
        array filled: rclpy pads a message with an empty float64 array.)"""
        n = len(names)
        return self.t['sensor_msgs/msg/JointState'](
            header=self._header('stack'), name=list(names), position=np.zeros(n),
            velocity=np.zeros(n), effort=np.zeros(n))

    def _imu(self, orientation_cov=None, rate_cov=None, accel_cov=None):
        """sensor_msgs/Imu in frame stack; a covariance of None is 'not provided' (element 0
        set to −1, the message's convention)."""
        t = self.t

        def cov(c):
            out = np.zeros(9)
            if c is None:
                out[0] = -1.0
            else:
                out[:] = np.asarray(c, dtype=float).ravel()
            return out
        return t['sensor_msgs/msg/Imu'](
            header=self._header('stack'), orientation=self._quaternion((1.0, 0.0, 0.0, 0.0)),
            orientation_covariance=cov(orientation_cov), angular_velocity=self._vector(),
            angular_velocity_covariance=cov(rate_cov), linear_acceleration=self._vector(),
            linear_acceleration_covariance=cov(accel_cov))

    def sensor_messages(self, readings, suite):
        """[(topic, message)] for one SensorSuite reading (sensors/suite.py): refuel/imu with
        the gyro and specific force (no orientation), refuel/star_tracker with the measured
        attitude (no rate, no acceleration) or, blinded by the Sun, with none (its
        orientation_covariance[0] = −1); nothing for a device not due."""
        out = []
        if readings.gyro is not None:
            if self._imu_msg is None:
                rate_var, accel_var = suite.imu.covariances()
                self._imu_msg = self._imu(None, np.eye(3) * rate_var, np.eye(3) * accel_var)
            self.set_stamp(readings.t)
            _set(self._imu_msg.angular_velocity, readings.gyro)
            _set(self._imu_msg.linear_acceleration, readings.accel)
            out.append((IMU, self._imu_msg))
        if readings.attitude is not None or readings.outage:
            if self._tracker_msg is None:
                self._tracker_msg = self._imu(suite.tracker.covariance, None, None)
                self._tracker_cov = np.array(self._tracker_msg.orientation_covariance)
            msg = self._tracker_msg
            self.set_stamp(readings.t)
            q = msg.orientation
            if readings.outage:
                q.w, q.x, q.y, q.z = 1.0, 0.0, 0.0, 0.0
                msg.orientation_covariance = np.array([-1.0] + [0.0] * 8)
            else:
                q.w, q.x, q.y, q.z = (float(c) for c in readings.attitude)
                msg.orientation_covariance = self._tracker_cov.copy()
            out.append((STAR_TRACKER, msg))
        return out

    def _stamped_vector(self, frame):
        vector_stamped = self.t['geometry_msgs/msg/Vector3Stamped']
        return vector_stamped(header=self._header(frame), vector=self._vector())

    def _odometry_template(self):
        t = self.t
        pose = t['geometry_msgs/msg/Pose'](position=self._vector('geometry_msgs/msg/Point'),
                                           orientation=self.attitude.quaternion)
        twist = t['geometry_msgs/msg/Twist'](linear=self._vector(), angular=self.omega.vector)
        return t[TYPES[ODOMETRY]](
            header=self._header('eci'), child_frame_id='stack',
            pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](
                twist=twist, covariance=np.zeros(36)))

    # ----------------------------------------------------------------------------- filling

    def set_stamp(self, t_sim):
        """Set the shared header stamp to sim time t_sim (s)."""
        ns = stamp_ns(t_sim)
        self._stamp.sec = ns // 1_000_000_000
        self._stamp.nanosec = ns % 1_000_000_000

    def clock(self, t_sim):
        """The /clock message for sim time t_sim (s)."""
        self.set_stamp(t_sim)
        return self._clock

    def diagnostics(self, t_sim, name, hardware_id, level, message, values):
        """A /diagnostics DiagnosticArray of one status (values: {key: value}) at t_sim."""
        t = self.t
        ns = stamp_ns(t_sim)
        status = t['diagnostic_msgs/msg/DiagnosticStatus'](
            level=level, name=name, message=message, hardware_id=hardware_id,
            values=[t['diagnostic_msgs/msg/KeyValue'](key=str(k), value=str(v))
                    for k, v in values.items()])
        header = t['std_msgs/msg/Header'](stamp=self._time(ns), frame_id='')
        return t[DIAGNOSTICS_TYPE](header=header, status=[status])

    def messages(self, sample):
        """[(topic, message)] for one output Sample, in publishing order."""
        self.set_stamp(sample.t)
        q = sample.quaternion
        quat = self.attitude.quaternion
        quat.w, quat.x, quat.y, quat.z = q
        _set(self.omega.vector, sample.omega)
        self.euler.header.frame_id = sample.euler_frame
        _set(self.euler.vector, self.unwrap.block(sample.euler_321)[0].tolist())
        self._fill_inertia(sample)
        self.transfer.data = np.array(
            [sample.fuel[self.donor], sample.fuel[self.receiver], sample.flow_rate,
             sample.transferred], dtype=np.float64)
        out = [(ATTITUDE, self.attitude), (ANGULAR_VELOCITY, self.omega), (EULER, self.euler),
               (MASS_PROPERTIES, self.inertia), (TRANSFER, self.transfer)]
        for source, torque in sample.torques.items():
            _set(self.wrenches[source].wrench.torque, torque)
            _set(self.wrenches[source].wrench.force, sample.forces[source])
            out.append((torque_topic(source), self.wrenches[source]))
        # nav_msgs wants the twist in the child frame: linear velocity in stack axes.
        _set(self.odometry.pose.pose.position, sample.position)
        _set(self.odometry.twist.twist.linear, rotate_to_body(q, sample.velocity))
        out.append((ODOMETRY, self.odometry))
        _set(self.momentum.vector, sample.angular_momentum)
        self.energy.data = np.array([sample.kinetic_energy, sample.rotational_energy,
                                     sample.potential_energy], dtype=np.float64)
        out += [(ANGULAR_MOMENTUM, self.momentum), (ENERGY, self.energy)]
        if self.slosh is not None:
            self.slosh.data = np.array(sample.slosh, dtype=np.float64)
            out.append((SLOSH, self.slosh))
        if self.wheels is not None:
            self.wheels.position = np.array(sample.wheel_angle, dtype=np.float64)
            self.wheels.velocity = np.array(sample.wheel_speed, dtype=np.float64)
            self.wheels.effort = np.array(sample.wheel_torque, dtype=np.float64)
            out.append((WHEELS, self.wheels))
        if self.panels is not None:
            self.panels.position = np.array(sample.panel_angle, dtype=np.float64)
            self.panels.velocity = np.array(sample.panel_rate, dtype=np.float64)
            self.panels.effort = np.array(sample.panel_torque, dtype=np.float64)
            out.append((PANELS, self.panels))
        return out

    def _fill_inertia(self, sample):
        msg = self.inertia.inertia
        i = sample.inertia
        msg.m = sample.mass
        _set(msg.com, sample.com)
        msg.ixx, msg.ixy, msg.ixz = i[0]
        msg.iyy, msg.iyz, msg.izz = i[1][1], i[1][2], i[2][2]


def _set(vector, values):
    vector.x, vector.y, vector.z = values


def stamps_ns(t):
    """stamp_ns for an array of sim times (np.rint rounds half to even, as round() does)."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


class Unwrap:
    """refuel/euler_321 continuous: each angle moves from the one before by less than π
    (the 2π multiple nearest the last value is added), so a tumble reads as lines whose
    slope is the rate, not a comb of ±π wraps; the angles still give the same rotation.
    Whole turns are counted as integers and added once, v = w + 2π·n, so one sample at a
    time (live) and a block at a time (offline) give the same bits."""

    def __init__(self):
        self.restart()

    def restart(self):
        """A new run (refuel/reset): continue from the first angles as they are."""
        self._last = None  # (3,) wrapped angles of the sample before
        self._turns = np.zeros(3)

    def block(self, wrapped):
        """(N, 3) wrapped angles -> continuous ones, after the samples seen before."""
        w = np.asarray(wrapped, dtype=float).reshape(-1, 3)
        if len(w) == 0:
            return w
        before = w[:1] if self._last is None else self._last[None, :]
        steps = np.rint((np.vstack([before, w[:-1]]) - w) / (2.0 * np.pi))
        steps[~np.isfinite(steps)] = 0.0  # a NaN angle starts no turn
        turns = self._turns + np.cumsum(steps, axis=0)
        self._last, self._turns = w[-1].copy(), turns[-1].copy()
        return w + (2.0 * np.pi) * turns


def message_columns(tr, donor, receiver, unwrap=None):
    """MessageBuilder.messages for every sample of a Trajectory at once: [(topic, {field
    path: (N,) values})] in publishing order, /clock first; the fields not listed keep the
    values of MessageBuilder's messages (frame ids, layout, zero covariances). Used by the
    offline writer (log/batch.py); test_batch_encoding.py checks it gives the same bytes.
    unwrap: the Unwrap of the samples before (a trajectory written a block at a time)."""
    unwrap = unwrap or Unwrap()
    ns = stamps_ns(tr.t)
    sec, nanosec = np.divmod(ns, 1_000_000_000)
    stamp = {'header.stamp.sec': sec, 'header.stamp.nanosec': nanosec}
    q = tr.quaternion
    out = [(CLOCK, {'clock.sec': sec, 'clock.nanosec': nanosec}),
           (ATTITUDE, {**stamp, **_xyzw('quaternion', q)}),
           (ANGULAR_VELOCITY, {**stamp, **xyz_fields('vector', tr.omega)}),
           (EULER, {**stamp, **xyz_fields('vector', unwrap.block(tr.euler_321))}),
           (MASS_PROPERTIES, {**stamp, 'inertia.m': tr.mass, **xyz_fields('inertia.com', tr.com),
                              **{f'inertia.i{name}': tr.inertia[:, r, c] for name, r, c in (
                                  ('xx', 0, 0), ('xy', 0, 1), ('xz', 0, 2), ('yy', 1, 1),
                                  ('yz', 1, 2), ('zz', 2, 2))}}),
           (TRANSFER, {'data[0]': tr.fuel[:, donor], 'data[1]': tr.fuel[:, receiver],
                       'data[2]': tr.flow_rate, 'data[3]': tr.transferred})]
    for source, torque in tr.torques.items():
        out.append((torque_topic(source), {**stamp, **xyz_fields('wrench.torque', torque),
                                           **xyz_fields('wrench.force', tr.forces[source])}))
    out.append((ODOMETRY, {**stamp, **xyz_fields('pose.pose.position', tr.position),
                           **_xyzw('pose.pose.orientation', q),
                           **xyz_fields('twist.twist.linear', rotate_to_body_many(q, tr.velocity)),
                           **xyz_fields('twist.twist.angular', tr.omega)}))
    out.append((ANGULAR_MOMENTUM, {**stamp, **xyz_fields('vector', tr.angular_momentum)}))
    out.append((ENERGY, {f'data[{i}]': v for i, v in enumerate(
        (tr.kinetic_energy, tr.rotational_energy, tr.potential_energy))}))
    if tr.slosh_labels:
        out.append((SLOSH, {f'data[{i}]': tr.slosh[:, i] for i in range(len(tr.slosh_labels))}))
    for topic, names, arrays in (
            (WHEELS, tr.wheel_names, (tr.wheel_angle, tr.wheel_speed, tr.wheel_torque)),
            (PANELS, tr.panel_names, (tr.panel_angle, tr.panel_rate, tr.panel_torque))):
        if names:
            columns = {**stamp}
            for field, values in zip(('position', 'velocity', 'effort'), arrays):
                columns.update({f'{field}[{i}]': values[:, i] for i in range(len(names))})
            out.append((topic, columns))
    return out


def xyz_fields(path, values):
    """{path.x: values[:, 0], path.y: ..., path.z: ...} of (N, 3) values."""
    return {f'{path}.{axis}': values[:, i] for i, axis in enumerate('xyz')}


def _xyzw(path, q):
    """Scalar-first (w, x, y, z) rows as geometry_msgs' x, y, z, w fields."""
    return {f'{path}.{axis}': q[:, i] for axis, i in (('x', 1), ('y', 2), ('z', 3), ('w', 0))}
