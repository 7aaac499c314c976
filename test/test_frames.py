"""/tf and /tf_static in offline logs: the frames agree with the picture (refuel/markers) and
with the attitude by composition (an invariant, not the code's formula), and the schema is
the text rosbag2 writes for tf2_msgs/msg/TFMessage, byte for byte."""
import hashlib

import numpy as np
import pytest

from refuel_ros.frames import TF, TF_STATIC, TF_TYPE
from refuel_ros.log import BagReader, write_trajectory
from refuel_ros.log.schemas import SEPARATOR, installed_definition
from refuel_ros.log.types import schema_text
from refuel_ros.scenario import load_scenario
from refuel_ros.simulation import Simulator

# sha256 of tf2_msgs/msg/TFMessage.msg in ros2/geometry2 (read at 1b005c65, 0.39.1; the file
# is unchanged since it was renamed in 2015, so every distro installs these bytes)
GEOMETRY2_TFMESSAGE_SHA256 = 'f3fca610a59b31ee4c7b740522ecdd0fd8c76002170088111409e4df513f1dfc'


def _rotation(q):  # scalar-first unit quaternion -> matrix, written out independently
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _vec(v):
    return np.array([v.x, v.y, v.z])


def _quat(q):
    return np.array([q.w, q.x, q.y, q.z])


@pytest.fixture(scope='module')
def log(tmp_path_factory):
    scenario = load_scenario('trmm_100_arrays')
    tr = Simulator(scenario).advance(200.0, 1.0)
    path = tmp_path_factory.mktemp('tf') / 'trmm'
    write_trajectory(path, tr, scenario)
    return scenario, tr, path


def test_the_com_frame_sits_at_the_eci_origin_and_the_bodies_where_the_markers_draw_them(log):
    scenario, tr, path = log
    bag = BagReader(path)
    (_, t0, static), = bag.messages([TF_STATIC])
    assert t0 == 0
    bodies = {tf.child_frame_id: tf for tf in static.transforms}
    assert sorted(bodies) == sorted(f'body_{b.name}' for b in scenario.bodies)
    markers = {t: m for _, t, m in bag.messages(['/refuel/markers'])}
    tfs = list(bag.messages([TF]))
    assert len(tfs) == len(tr)
    for k, (_, t_ns, msg) in enumerate(tfs):
        stack, com = msg.transforms
        assert (stack.header.frame_id, stack.child_frame_id) == ('eci', 'stack')
        assert (com.header.frame_id, com.child_frame_id) == ('stack', 'stack_com')
        q = _quat(stack.transform.rotation)
        np.testing.assert_allclose(q, tr.quaternion[k], atol=0, rtol=0)
        r, origin = _rotation(q), _vec(stack.transform.translation)
        # eci <- stack <- stack_com: the COM at the origin of the (display) eci frame
        np.testing.assert_allclose(r @ _vec(com.transform.translation) + origin, 0.0,
                                   atol=1e-12)
        drawn = [m for m in markers[t_ns].markers if m.ns == 'bodies']
        for marker, body in zip(drawn, scenario.bodies):
            at = bodies[f'body_{body.name}'].transform.translation
            np.testing.assert_allclose(r @ _vec(at) + origin, _vec(marker.pose.position),
                                       atol=1e-9)


def test_tf_static_is_latched_and_tf_is_not(log):
    import yaml
    _, _, path = log
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
           for t in info['topics_with_message_count']}
    assert qos[TF_STATIC]['durability'] == 'transient_local' and qos[TF_STATIC]['depth'] == 1
    assert qos[TF]['durability'] == 'volatile'


def test_the_tfmessage_schema_is_rosbag2s_byte_for_byte(log):
    """rosbag2 writes the installed TFMessage.msg, then TransformStamped and its
    dependencies depth first (log/schemas.py); tf2_msgs is not on PyPI, so its one file is
    the upstream text, checked here by its hash."""
    _, _, path = log
    text = schema_text(TF_TYPE)
    head, rest = text.split('\n' + SEPARATOR, 1)
    assert hashlib.sha256(head.encode()).hexdigest() == GEOMETRY2_TFMESSAGE_SHA256
    assert 'MSG: geometry_msgs/TransformStamped\n' + installed_definition(
        'geometry_msgs/msg/TransformStamped') == rest
    from mcap.reader import make_reader
    with open(next(path.glob('*.mcap')), 'rb') as f:
        schemas = {s.name: s.data.decode() for s in make_reader(f).get_summary()
                   .schemas.values()}
    assert schemas[TF_TYPE] == text
