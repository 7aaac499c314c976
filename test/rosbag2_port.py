"""How rosbag2 reads a log, ported line by line from its source (not from its docs):
ros2/rosbag2 at 25304dd3 (rolling, 0.29.0; jazzy has the same files).

* rosbag2_storage_mcap/src/mcap_storage.cpp  MCAPStorage::read_metadata()
* rosbag2_storage/include/rosbag2_storage/yaml.hpp  convert<BagMetadata>::decode and friends
* rosbag2_storage/src/rosbag2_storage/qos.cpp  convert<rclcpp::QoS>::decode (v9: names)
* rosbag2_storage/src/rosbag2_storage/metadata_io.cpp  read_metadata (metadata.yaml)

yaml-cpp's ``node["k"].as<T>()`` throws on a missing key or a wrong type; each ``_as`` call
below raises Rosbag2Error where it would.
"""
import yaml
from mcap.reader import make_reader
from mcap.records import Metadata

HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available')


class Rosbag2Error(Exception):
    """What yaml-cpp (InvalidNode, BadConversion) or MCAPStorage would throw."""


def _as(node, key, kind):
    if not isinstance(node, dict) or key not in node or node[key] is None:
        raise Rosbag2Error(f'InvalidNode: key {key!r} missing')
    value = node[key]
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise Rosbag2Error(f'BadConversion: {key}={value!r} is not an integer')
    if kind is str and isinstance(value, (dict, list)):
        raise Rosbag2Error(f'BadConversion: {key} is not a scalar')
    if kind is list and not isinstance(value, list):
        raise Rosbag2Error(f'BadConversion: {key} is not a sequence')
    if kind is dict and not isinstance(value, dict):
        raise Rosbag2Error(f'BadConversion: {key} is not a map')
    if kind is bool and not isinstance(value, bool):
        raise Rosbag2Error(f'BadConversion: {key} is not a bool')
    return value


def _policy(node, key, names):
    value = _as(node, key, str)
    if value not in names:  # rmw_*_policy_from_str returns UNKNOWN, then as<> fails
        raise Rosbag2Error(f'BadConversion: {key}={value!r}')
    return value


def decode_qos(node):
    """convert<rclcpp::QoS>::decode, v9 form (policy names, not numbers)."""
    history = _policy(node, 'history', HISTORY)
    if history == 'keep_last':
        _as(node, 'depth', int)
    _policy(node, 'reliability', RELIABILITY)
    _policy(node, 'durability', DURABILITY)
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        _as(_as(node, key, dict), 'sec', int)
        _as(node[key], 'nsec', int)
    _policy(node, 'liveliness', LIVELINESS)
    _as(node, 'avoid_ros_namespace_conventions', bool)
    return node


def decode_bag_metadata(node):
    """convert<rosbag2_storage::BagMetadata>::decode."""
    if not isinstance(node, dict):
        raise Rosbag2Error('BadConversion: the root is not a map')
    version = _as(node, 'version', int)
    _as(node, 'storage_identifier', str)
    _as(_as(node, 'duration', dict), 'nanoseconds', int)
    _as(_as(node, 'starting_time', dict), 'nanoseconds_since_epoch', int)
    _as(node, 'message_count', int)
    for info in _as(node, 'topics_with_message_count', list):
        topic = _as(info, 'topic_metadata', dict)
        for key in ('name', 'type', 'serialization_format'):
            _as(topic, key, str)
        if version >= 9:
            for qos in _as(topic, 'offered_qos_profiles', list):
                decode_qos(qos)
        elif version >= 4:
            _as(topic, 'offered_qos_profiles', str)
        if version >= 7:
            _as(topic, 'type_description_hash', str)
        _as(info, 'message_count', int)
    _as(node, 'relative_file_paths', list)
    if version >= 3:
        _as(node, 'compression_format', str)
        _as(node, 'compression_mode', str)
    if version >= 5:
        for entry in _as(node, 'files', list):
            _as(entry, 'path', str)
            _as(_as(entry, 'starting_time', dict), 'nanoseconds_since_epoch', int)
            _as(_as(entry, 'duration', dict), 'nanoseconds', int)
            _as(entry, 'message_count', int)
    if version >= 6:
        custom = node.get('custom_data') or {}  # yaml-cpp iterates a null node as empty
        if not isinstance(custom, dict) or not all(
                isinstance(v, str) for v in custom.values()):
            raise Rosbag2Error('BadConversion: custom_data is not a map of strings')
    if version >= 8:
        _as(node, 'ros_distro', str)
    return node


def read_metadata(mcap_path):
    """MCAPStorage::read_metadata(): what `ros2 bag info X.mcap` shows, or Rosbag2Error."""
    with open(mcap_path, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:  # statistics().value() throws
            raise Rosbag2Error('no Statistics record')
        metadata = {'version': 8}
        for index in summary.metadata_indexes:  # metadataIndexes().equal_range("rosbag2")
            if index.name != 'rosbag2':
                continue
            f.seek(index.offset)
            record = _metadata_record_at(f)
            serialized = record.metadata.get('serialized_metadata', '')
            if serialized:
                metadata = decode_bag_metadata(yaml.safe_load(serialized))
        topics = []
        stats = summary.statistics
        for channel_id, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise Rosbag2Error(f'Could not find schema for topic {channel.topic}')
            qos = channel.metadata.get('offered_qos_profiles')
            if qos is not None:  # to_rclcpp_qos_vector(str, version)
                for entry in yaml.safe_load(qos) or []:
                    decode_qos(entry)
            topics.append({'name': channel.topic, 'type': schema.name,
                           'serialization_format': channel.message_encoding,
                           'type_description_hash': channel.metadata.get('topic_type_hash', ''),
                           'message_count': stats.channel_message_counts.get(channel_id, 0)})
        metadata.update(message_count=stats.message_count,
                        duration={'nanoseconds': stats.message_end_time
                                  - stats.message_start_time},
                        starting_time={'nanoseconds_since_epoch': stats.message_start_time},
                        topics_with_message_count=topics)
        return metadata


def _metadata_record_at(f):
    """mcap::McapReader::ReadRecord + ParseMetadata at an offset (opcode 0x0C)."""
    from mcap.stream_reader import StreamReader
    for record in StreamReader(f, skip_magic=True).records:
        if not isinstance(record, Metadata):
            raise Rosbag2Error('metadata index points at a non-metadata record')
        return record
    raise Rosbag2Error('metadata index points past the end')


def read_metadata_yaml(path):
    """MetadataIo::read_metadata: metadata.yaml wraps the fields in rosbag2_bagfile_information."""
    with open(path, encoding='utf-8') as f:
        node = yaml.safe_load(f)
    return decode_bag_metadata(_as(node, 'rosbag2_bagfile_information', dict))
