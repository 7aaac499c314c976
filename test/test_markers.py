"""refuel/markers: the picture follows the physics (closed forms on known attitudes and
states), live (rclpy) and offline (rosbags, numpy blocks) markers are the same, and sim_node
publishes them in frame eci at most markers_hz per wall second."""
import math

import numpy as np
import pytest

from refuel_ros.simulation import Simulator
from refuel_ros.log import BagReader, types, write_trajectory
from refuel_ros.log.batch import BatchEncoder
from refuel_ros.markers import ARROW, CUBE, MARKERS_TYPE, TEXT, MarkerBuilder
from refuel_ros.scenario import load_scenario, parse_scenario

import yaml


def _turned(name, yaw_deg):
    """A mission scenario at rest with attitude yaw_deg about eci z (no environment)."""
    data = yaml.safe_load(open(load_scenario(name).source))
    data['attitude'] = {'frame': 'eci', 'euler_321_deg': [0.0, 0.0, yaw_deg],
                        'angular_velocity': [0.0, 0.0, 0.02]}
    data['environment'] = {'gravity_gradient': False, 'drag': False, 'srp': False,
                           'plume': False}
    return parse_scenario(yaml.safe_dump(data), source='<markers test>')


def _by_ns(array):
    out = {}
    for m in array.markers:
        out.setdefault(m.ns, []).append(m)
    return out


def _p(point):
    return np.array([point.x, point.y, point.z])


def test_bodies_sit_where_the_attitude_puts_them():
    scenario = _turned('trmm_100', 90.0)  # stack x -> eci y
    sample = Simulator(scenario).sample()
    markers = _by_ns(MarkerBuilder(types.message_classes(), scenario).markers(sample))
    com = np.array(sample.com)
    for marker, body in zip(markers['bodies'], scenario.bodies):
        d = np.array(body.position) - com  # stack frame, about the COM
        expected = np.array([-d[1], d[0], d[2]])  # a 90° yaw about z
        np.testing.assert_allclose(_p(marker.pose.position), expected, atol=1e-12)
        assert marker.type == CUBE and marker.header.frame_id == 'eci'
        q = marker.pose.orientation
        assert (q.w, q.z) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)), abs=1e-12)
        assert tuple([marker.scale.x, marker.scale.y, marker.scale.z]) == body.shape.size
    np.testing.assert_allclose(_p(markers['com'][0].pose.position), 0.0)


def test_arrows_point_along_omega_h_and_torque_and_the_legend_gives_their_size():
    scenario = _turned('oe_astro_nextsat', 30.0)
    sample = Simulator(scenario).sample()
    builder = MarkerBuilder(types.message_classes(), scenario)
    markers = _by_ns(builder.markers(sample))
    yaw = math.radians(30.0)
    rot = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0],
                    [0, 0, 1]])
    omega_eci = rot @ np.array(sample.omega)
    arrow = markers['omega'][0]
    assert arrow.type == ARROW
    tip = _p(arrow.points[1])
    np.testing.assert_allclose(tip / np.linalg.norm(tip), omega_eci / np.linalg.norm(omega_eci),
                               atol=1e-12)
    h = np.array(sample.angular_momentum)
    tip = _p(markers['angular_momentum'][0].points[1])
    np.testing.assert_allclose(np.cross(tip, h), 0.0, atol=1e-9 * np.linalg.norm(h))
    assert np.dot(tip, h) > 0
    legend = markers['legend']
    assert {m.type for m in legend} == {TEXT}
    assert f'(red) {np.linalg.norm(sample.omega):.4g} rad/s' in legend[0].text
    assert f'(green) {np.linalg.norm(h):.4g} N m s' in legend[1].text


def test_tanks_go_from_red_to_green_as_they_fill():
    scenario = load_scenario('trmm_100')
    sim = Simulator(scenario)
    tr = sim.advance(2000.0, 100.0)
    columns = MarkerBuilder(types.message_classes(), scenario).columns(tr)
    k = len(scenario.bodies) + scenario.tank_index(scenario.transfer.target)
    fill = tr.fuel[:, scenario.tank_index(scenario.transfer.target)] / \
        scenario.tanks[scenario.tank_index(scenario.transfer.target)].capacity
    np.testing.assert_allclose(columns[f'markers[{k}].color.g'], fill)
    np.testing.assert_allclose(columns[f'markers[{k}].color.r'], 1.0 - fill)
    assert np.all(np.diff(columns[f'markers[{k}].scale.x']) > 0)  # the receiver grows


@pytest.mark.parametrize('name', ['centaur_10', 'trmm_100_arrays', 'centaur_10_offaxis_line'])
def test_live_and_offline_markers_are_the_same_message(name):
    pytest.importorskip('rclpy')
    from refuel_ros.ros.types import RclpyTypes
    from rclpy.serialization import serialize_message
    scenario = load_scenario(name)
    tr = Simulator(scenario).advance(30.0, 1.0)
    offline = MarkerBuilder(types.message_classes(), scenario)
    live = MarkerBuilder(RclpyTypes(), scenario)
    encoder = BatchEncoder(MARKERS_TYPE, offline.markers(tr.sample(0)))
    rows = encoder.encode(len(tr), offline.columns(tr))
    for i in range(len(tr)):
        data = serialize_message(live.markers(tr.sample(i)))
        canonical = types.serialize(types.deserialize(data, MARKERS_TYPE), MARKERS_TYPE)
        assert rows[i].tobytes() == canonical  # equal up to Fast CDR's padding bytes


def test_panels_turned_bodies_and_the_line_are_drawn_where_they_are():
    """trmm_100_arrays at yaw 90°: each wing is a flat plate at its centroid about the COM,
    its normal along the panel's; a turned body's marker carries its orientation; the line
    strip runs through every waypoint of centaur_10_offaxis_line."""
    data = yaml.safe_load(open(load_scenario('trmm_100_arrays').source))
    data['bodies'][0]['orientation'] = {'euler_321_deg': [0.0, 0.0, 30.0]}
    data['attitude'] = {'frame': 'eci', 'euler_321_deg': [0.0, 0.0, 90.0]}
    data['environment'] = {}
    data.pop('orbit')
    scenario = parse_scenario(yaml.safe_dump(data))
    sim = Simulator(scenario)
    sample = sim.sample()
    by_ns = _by_ns(MarkerBuilder(types.message_classes(), scenario).markers(sample))
    yaw90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for marker, panel in zip(by_ns['panels'], scenario.bodies[1].panels):
        assert marker.type == CUBE and (marker.scale.x, marker.scale.y) == panel.size
        assert np.allclose(_p(marker.pose.position),
                           yaw90 @ (np.array(panel.position) - sample.com), atol=1e-12)
        q = marker.pose.orientation
        from refuel_ros.dynamics.rotation import quat_to_matrix
        normal = quat_to_matrix((q.w, q.x, q.y, q.z)) @ [0.0, 0.0, 1.0]
        assert np.allclose(normal, yaw90 @ panel.normal, atol=1e-12)
    q = by_ns['bodies'][0].pose.orientation
    assert math.degrees(2 * math.atan2(q.z, q.w)) == pytest.approx(120.0)  # 90° + its 30°
    line = load_scenario('centaur_10_offaxis_line')
    strip = _by_ns(MarkerBuilder(types.message_classes(), line).markers(
        Simulator(line).sample()))['transfer_line'][0]
    assert len(strip.points) == 4  # donor centroid, two waypoints, receiver centroid


def test_offline_logs_carry_markers(tmp_path):
    scenario = load_scenario('oe_astro_nextsat')
    tr = Simulator(scenario).advance(20.0, 0.05)  # 20 Hz output, markers at 10 Hz
    write_trajectory(tmp_path / 'm', tr, scenario)
    bag = BagReader(tmp_path / 'm')
    assert bag.counts['/refuel/markers'] == 201
    t = [ns for _, ns, _ in bag.raw_messages(['/refuel/markers'])]
    assert np.allclose(np.diff(t), 100_000_000)


@pytest.mark.ros
def test_sim_node_publishes_markers_at_most_markers_hz(harness):
    pytest.importorskip('rclpy')
    from visualization_msgs.msg import MarkerArray
    h = harness(real_time_factor=0.0, markers_hz=5.0)
    got = []
    h.probe.create_subscription(MarkerArray, 'refuel/markers', got.append, 100)
    h.spin_until(lambda: len(h.node.markers_sent) >= 4)
    sent = np.array(h.node.markers_sent)  # the node's own send times
    # slots every 1/5 s from the first: on average 5 per second at most (one that goes out
    # late does not push the next ones back, so the rate holds at markers_hz)
    assert (len(sent) - 1) / (sent[-1] - sent[0]) <= 5.0 * 1.01
    assert h.node.steps > 10 * len(sent)  # flat out: most steps carry none
    h.spin_until(lambda: len(got) >= 1)
    assert all(m.header.frame_id == 'eci' for m in got[0].markers)


def test_arrow_lengths_grow_with_magnitude_and_parallel_arrows_stay_apart():
    """Lengths are monotonic in |v| (a log scale; 3/4 of the cap at the first sample's
    magnitude); ω, H and τ differ in width, and H, the widest, is translucent, so the thin
    arrow inside it shows when they are parallel (a principal-axis spin)."""
    scenario = load_scenario('centaur_10')  # spins down as the stack fills: |ω| falls
    tr = Simulator(scenario).advance(1500.0, 50.0)
    builder = MarkerBuilder(types.message_classes(), scenario)
    columns = builder.columns(tr)
    k = [m.ns for m in builder.array.markers].index('omega')
    tip = np.column_stack([columns[f'markers[{k}].points[1].{a}'] for a in 'xyz'])
    length = np.linalg.norm(tip, axis=1)
    speed = np.linalg.norm(tr.omega, axis=1)
    order = np.argsort(speed)
    assert np.all(np.diff(length[order]) >= -1e-12) and length.max() > length.min()
    from refuel_ros.markers import _ARROW_LOOK
    assert length[0] == pytest.approx(0.75 * _ARROW_LOOK['omega'][1] * builder.extent)
    arrows = {m.ns: m for m in builder.array.markers if m.type == ARROW}
    widths = {ns: m.scale.x for ns, m in arrows.items()}
    assert len(set(widths.values())) == 3
    widest = max(widths, key=widths.get)
    assert widest == 'angular_momentum' and arrows[widest].color.a < 0.5


def test_each_tank_is_named_outside_the_stack_and_the_com_is_opaque():
    scenario = load_scenario('oe_astro_nextsat_gnc')  # its RCS tank lies inside the donor
    sample = Simulator(scenario).sample()
    builder = MarkerBuilder(types.message_classes(), scenario)
    markers = _by_ns(builder.markers(sample))
    labels = markers['tank_labels']
    assert [m.text.split()[0] for m in labels] == [t.name for t in scenario.tanks]
    for m, tank in zip(labels, scenario.tanks):
        fill = 100.0 * tank.fuel / tank.capacity
        assert f'{fill:5.1f} %' in m.text
        assert np.linalg.norm(_p(m.pose.position)) >= builder.extent  # outside what is drawn
    spots = [tuple(np.round(_p(m.pose.position), 6)) for m in labels]
    assert len(set(spots)) == len(spots)  # two tanks in one direction still apart
    com = markers['com'][0]
    assert com.color.a == 1.0 and all(m.color.a < 1.0 for m in markers['tanks'])
