"""ROS 2 message types without rclpy: rosbags' Kilted typestore (classes, CDR, schemas, hashes).

The CDR it writes is byte-compatible with rclpy's except for padding bytes, which Fast CDR
leaves uninitialised; decoding either gives the same values.
"""
import struct
from functools import lru_cache

from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

from .schemas import installed_definition


@lru_cache(maxsize=1)
def typestore():
    """The shared ROS 2 Kilted typestore."""
    return get_typestore(Stores.ROS2_KILTED)


def known(msgtype):
    """True for a type name the typestore holds (the ROS 2 Kilted messages)."""
    return msgtype in typestore().fielddefs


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
    """Message object from CDR bytes. Bytes past the message are ignored, as Fast CDR's
    reader ignores them: rclpy sizes a message with an empty sequence of 8-byte numbers (a
    JointState without positions) as if the sequence were aligned, and sends the difference as
    trailing bytes (ros2/rosbag2#1025), which rosbags' own reader refuses."""
    try:
        return typestore().deserialize_cdr(data, msgtype)
    except SerdeError:
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise
        definition = typestore().get_msgdef(msgtype)
        read = definition.deserialize_cdr_le if data[1] else definition.deserialize_cdr_be
        try:
            message, _ = read(data[4:], 0, definition.cls, typestore())
        except (struct.error, UnicodeDecodeError, ValueError) as exc:
            raise SerdeError(f'Could not deserialize {msgtype!r}: {exc}') from exc
        return message
