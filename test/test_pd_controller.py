"""The example controller: quaternion-feedback law, and closing the loop with sim_node."""
import math
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from refuel_ros.ros.pd_controller import PdController, pd_torque  # noqa: E402
from refuel_ros.ros.sim_node import SimNode  # noqa: E402

pytestmark = pytest.mark.ros


def test_pd_law_restores_a_small_rotation_and_damps_rate():
    angle = 0.02
    q = (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))  # 0.02 rad about z
    tau = pd_torque(q, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), kp=3.0, kd=0.0)
    assert tau == pytest.approx((0.0, 0.0, -3.0 * 2 * math.sin(angle / 2)), rel=1e-15)
    assert pd_torque((1.0, 0, 0, 0), (1.0, 0, 0, 0), (0.1, -0.2, 0.3), 3.0, 10.0) == \
        pytest.approx((-1.0, 2.0, -3.0))
    # q and −q are the same attitude: the law takes the short way either way
    assert pd_torque(tuple(-c for c in q), (1.0, 0, 0, 0), (0, 0, 0), 3.0, 0.0) == \
        pytest.approx(tau)


def test_controller_closes_the_loop_with_sim_node_in_lockstep(ros_context):
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('real_time_factor', value=0.0), Parameter('lockstep', value=True)])
    controller = PdController(context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sim)
    executor.add_node(controller)
    w0 = np.linalg.norm(sim.sim.omega)
    deadline = time.monotonic() + 60
    try:
        while sim.steps < 1000:
            assert time.monotonic() < deadline, 'closed loop too slow'
            sim.spin_once(executor, max_wait=0.01)
        assert sim.lockstep_timeouts == 0
        assert np.linalg.norm(sim.sim.omega) < 0.3 * w0
        assert sim.commands.controller == 'fresh'
    finally:
        executor.shutdown()
        controller.destroy_node()
        sim.destroy_node()


def test_controller_ignores_states_it_cannot_use(ros_context):
    """NaN, zero and huge attitudes or rates from anyone on the domain: each one is counted
    and not acted on, no non-finite torque is ever published; the usable step is answered, and
    the step whose torque overflows with no torque (a lockstep node goes on)."""
    from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
    from rclpy.node import Node
    controller = PdController(context=ros_context)
    probe = Node('pd_probe', context=ros_context)
    torques = []
    probe.create_subscription(Vector3Stamped, 'refuel/control_torque', torques.append, 100)
    att = probe.create_publisher(QuaternionStamped, 'refuel/attitude', 100)
    rate = probe.create_publisher(Vector3Stamped, 'refuel/angular_velocity', 100)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(controller)
    executor.add_node(probe)

    def spin_until(predicate):
        deadline = time.monotonic() + 30
        while not predicate():
            assert time.monotonic() < deadline
            executor.spin_once(timeout_sec=0.01)
    try:
        spin_until(lambda: att.get_subscription_count() and rate.get_subscription_count()
                   and controller.pub.get_subscription_count())

        def send(stamp, q_xyzw, omega):
            msg = QuaternionStamped()
            msg.header.stamp.nanosec = stamp
            msg.quaternion.x, msg.quaternion.y, msg.quaternion.z, msg.quaternion.w = \
                map(float, q_xyzw)
            att.publish(msg)
            out = Vector3Stamped()
            out.header.stamp.nanosec = stamp
            out.vector.x, out.vector.y, out.vector.z = omega
            rate.publish(out)
        # steps 1-3: unusable attitudes; 4-5: unusable rates; 6: usable; 7: overflowing
        bad = [(math.nan, 0, 0, 1), (0, 0, 0, 0), (math.inf, 0, 0, 1)]
        for k, q in enumerate(bad, start=1):
            send(k, q, (0.0, 0.0, 0.0))
        send(4, (0, 0, 0, 1), (math.nan, 0.0, 0.0))
        send(5, (0, 0, 0, 1), (math.inf, 0.0, 0.0))
        send(6, (1e308, 1e308, 0, 0), (0.1, -0.2, 0.3))
        send(7, (0, 0, 0, 1), (1e308, -1e308, 0.0))
        spin_until(lambda: controller.ignored == 6 and controller.answered == 2)
        half = math.sqrt(0.5)  # step 6's attitude, normalised without overflow, as (w, x, y, z)
        assert controller.gnc.law.target == pytest.approx((0.0, half, half, 0.0))
        spin_until(lambda: len(torques) >= 2)  # the usable step, and 7's with no torque
        assert [m.header.stamp.nanosec for m in torques] == [6, 7]
        assert (torques[1].vector.x, torques[1].vector.y, torques[1].vector.z) == (0, 0, 0)
        assert all(math.isfinite(c) for m in torques for c in (m.vector.x, m.vector.y,
                                                               m.vector.z))
    finally:
        executor.shutdown()
        probe.destroy_node()
        controller.destroy_node()


def test_controller_accepts_a_noise_free_tracker_axis_and_restarts_after_a_reset(ros_context):
    """A star tracker without roll noise gives a singular, semi-definite covariance: a usable
    fix. Stamps going back on refuel/angular_velocity (refuel/reset) restart the estimator and
    the sensor schedule (both found by review)."""
    from geometry_msgs.msg import Vector3Stamped
    from sensor_msgs.msg import Imu
    from refuel_ros.ros.pd_controller import _covariance
    assert _covariance(np.diag([1e-10, 1e-10, 0.0]))
    assert not _covariance(np.diag([1e-10, -1e-10, 0.0]))
    assert not _covariance(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    controller = PdController(context=ros_context, parameter_overrides=[
        Parameter('scenario', value='oe_astro_nextsat_gnc'),
        Parameter('actuator', value='wheels'), Parameter('feedback', value='sensors')])
    try:
        def stamped(msg, ns):
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            return msg
        for ns in (0, 10_000_000):
            controller._on_wheels(stamped(__import__('sensor_msgs.msg', fromlist=['JointState'])
                                          .JointState(name=['rw1', 'rw2', 'rw3', 'rw4'],
                                                      velocity=[0.0] * 4), ns))
            imu = stamped(Imu(), ns)
            controller._on_imu(imu)
            if ns == 0:
                fix = stamped(Imu(), ns)
                fix.orientation.w = 1.0
                fix.orientation_covariance = [1e-10, 0.0, 0.0, 0.0, 1e-10, 0.0, 0.0, 0.0, 0.0]
                controller._on_star_tracker(fix)
            controller._on_rate(stamped(Vector3Stamped(), ns))
        assert controller.answered == 2 and controller.ignored == 0
        assert controller.gnc.estimator.ready
        before = controller.gnc
        controller._on_rate(stamped(Vector3Stamped(), 0))  # back to t = 0
        assert controller.gnc is not before and not controller.gnc.estimator.ready
        assert controller.last_answered == -1
    finally:
        controller.destroy_node()
