"""ROS 2 message types without rclpy: rosbags' Kilted typestore (classes, CDR, schemas, hashes).

The CDR it writes is byte-compatible with rclpy's except for padding bytes, which Fast CDR
leaves uninitialised; decoding either gives the same values.
"""
from functools import lru_cache

from rosbags.typesys import Stores, get_typestore

from .schemas import installed_definition


@lru_cache(maxsize=1)
def typestore():
    """The shared ROS 2 Kilted typestore."""
    return get_typestore(Stores.ROS2_KILTED)


def message_classes():
    """Mapping type name ('geometry_msgs/msg/Vector3') -> message class."""
    return typestore().types


@lru_cache(maxsize=None)
def schema_text(msgtype):
    """ros2msg schema as rosbag2 writes it: the installed .msg files (log/schemas.py); rosbags'
    generated text (no defaults) only where they are not installed."""
    return installed_definition(msgtype) or typestore().generate_msgdef(msgtype, ros_version=2)[0]


def type_hash(msgtype):
    """RIHS01 type hash, as rclpy reports it in topic endpoint info."""
    return typestore().hash_rihs01(msgtype)


def serialize(message, msgtype):
    """CDR bytes (with the 4-byte encapsulation header) of a message."""
    return bytes(typestore().serialize_cdr(message, msgtype))


def deserialize(data, msgtype):
    """Message object from CDR bytes."""
    return typestore().deserialize_cdr(data, msgtype)
