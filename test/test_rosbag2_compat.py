"""Logs as rosbag2 reads them: its read_metadata ported from its source (rosbag2_port.py), and
schemas equal byte for byte to what rosbag2's local message-definition source writes."""
import hashlib
import re

import pytest
import yaml
from mcap.reader import make_reader

from refuel_ros.simulation import Simulator
from refuel_ros.log import BagReader, write_trajectory
from refuel_ros.log.bag import BagWriter
from refuel_ros.log.repair import repair
from refuel_ros.log.schemas import SEPARATOR, installed_definition, prefixes
from refuel_ros.log.types import schema_text
from refuel_ros.messages import output_topics
from refuel_ros.scenario import load_scenario
from rosbag2_port import Rosbag2Error, read_metadata, read_metadata_yaml

# sha256 of the ros2msg schema rcl_interfaces/msg/ParameterEvent that rosbag2 itself wrote
# into ros2/rosbag2's test bag rosbag2_storage_mcap/test/resources/...(topics_and_services
# .mcap, recorded 2023-10 on rolling; 2547 bytes); the Kilted .msg files are unchanged since.
ROSBAG2_PARAMETER_EVENT_SHA256 = \
    '5173d22f700c6c04f651cfa3a4c5bd15502a63e90821c7878956c15adbca533c'


@pytest.fixture(scope='module')
def offline_log(tmp_path_factory):
    scenario = load_scenario('trmm_100')
    trajectory = Simulator(scenario).advance(5.0, 0.5)
    path = tmp_path_factory.mktemp('rosbag2') / 'trmm'
    write_trajectory(path, trajectory, scenario)
    return path


def _mcap(path):
    return next(path.glob('*.mcap'))


def test_rosbag2_reads_the_metadata_record_from_its_root(offline_log):
    meta = read_metadata(_mcap(offline_log))
    bag = BagReader(offline_log)
    assert meta['version'] == 9 and meta['ros_distro'] == 'kilted'
    assert {t['name']: t['message_count'] for t in meta['topics_with_message_count']} \
        == bag.counts
    assert meta['message_count'] == sum(bag.counts.values())
    assert meta['custom_data']['scenario_name'] == 'trmm_100'
    assert meta['duration'] == {'nanoseconds': 5_000_000_000}
    assert read_metadata_yaml(offline_log / 'metadata.yaml')['message_count'] \
        == meta['message_count']


def test_records_are_a_placeholder_at_open_then_the_final_one(offline_log):
    with open(_mcap(offline_log), 'rb') as f:
        records = [dict(m.metadata) for m in make_reader(f).iter_metadata()
                   if m.name == 'rosbag2']
    first, last = (yaml.safe_load(r['serialized_metadata']) for r in records)
    assert len(records) == 2
    assert first['starting_time'] == {'nanoseconds_since_epoch': 2 ** 63 - 1}
    assert first['topics_with_message_count'] == []
    assert list(last) == ['version', 'storage_identifier', 'duration', 'starting_time',
                          'message_count', 'topics_with_message_count', 'compression_format',
                          'compression_mode', 'relative_file_paths', 'files', 'custom_data',
                          'ros_distro']  # rosbag2_storage/yaml.hpp encode order


def test_the_port_rejects_the_wrapped_record_we_used_to_write(tmp_path):
    bag = BagWriter(tmp_path / 'old')
    bag._add_rosbag2_record = lambda info: bag._mcap.add_metadata('rosbag2', {
        'serialized_metadata': yaml.safe_dump({'rosbag2_bagfile_information': info})})
    bag.close()
    with pytest.raises(Rosbag2Error, match="'version' missing"):
        read_metadata(tmp_path / 'old' / 'old_0.mcap')


def test_a_repaired_log_reads_in_rosbag2_too(tmp_path):
    scenario = load_scenario('oe_astro_nextsat')
    path = tmp_path / 'cut'
    write_trajectory(path, Simulator(scenario).advance(2.0, 0.5), scenario)
    data = _mcap(path).read_bytes()
    _mcap(path).write_bytes(data[:len(data) * 3 // 4])
    repair(path)
    meta = read_metadata(_mcap(path))
    assert meta['version'] == 9 and meta['message_count'] > 0


def _written_types():
    types = set(output_topics(('mass_flow', 'control', 'total')).values())
    return sorted(types | {'std_msgs/msg/Float64', 'diagnostic_msgs/msg/DiagnosticArray',
                           'visualization_msgs/msg/MarkerArray'})


def test_schema_equals_rosbag2s_own_byte_for_byte():
    text = installed_definition('rcl_interfaces/msg/ParameterEvent')
    assert hashlib.sha256(text.encode()).hexdigest() == ROSBAG2_PARAMETER_EVENT_SHA256


def _installed(name):
    package, type_name = name.split('/')[0], name.split('/')[-1]
    for prefix in prefixes():
        path = f'{prefix}/share/{package}/msg/{type_name}.msg'
        try:
            return open(path, 'rb').read().decode()
        except FileNotFoundError:
            continue
    raise AssertionError(f'{name} is not installed')


def test_vector3_stamped_schema_order_is_rosbag2s():
    # siblings sorted (a std::set), depth first: Vector3, then Header and its Time
    expected = (_installed('geometry_msgs/msg/Vector3Stamped')
                + '\n' + SEPARATOR + 'MSG: geometry_msgs/Vector3\n'
                + _installed('geometry_msgs/Vector3')
                + '\n' + SEPARATOR + 'MSG: std_msgs/Header\n' + _installed('std_msgs/Header')
                + '\n' + SEPARATOR + 'MSG: builtin_interfaces/Time\n'
                + _installed('builtin_interfaces/Time'))
    assert schema_text('geometry_msgs/msg/Vector3Stamped') == expected


@pytest.mark.parametrize('msgtype', _written_types())
def test_every_written_schema_is_the_installed_files(msgtype, offline_log):
    text = schema_text(msgtype)
    sections = text.split('\n' + SEPARATOR)
    assert sections[0] == _installed(msgtype)
    names = []
    for section in sections[1:]:
        header, body = section.split('\n', 1)
        name = header.removeprefix('MSG: ')
        assert body == _installed(name), name
        names.append(name)
    assert len(names) == len(set(names))  # each dependency once
    used = set(re.findall(r'^\s*([a-z_]+/[A-Za-z0-9]+)', text, re.M))
    assert used <= set(names)  # every package-qualified type used is defined


def test_quaternion_keeps_its_default_w_1(offline_log):
    with open(_mcap(offline_log), 'rb') as f:
        schemas = {s.name: s.data.decode() for s in make_reader(f).get_summary()
                   .schemas.values()}
    assert '\nfloat64 w 1\n' in schemas['geometry_msgs/msg/QuaternionStamped']
    for name, text in schemas.items():
        assert text == schema_text(name)
