"""ros2msg schemas built from the installed interface files, as rosbag2 builds them.

A port of rosbag2_cpp's LocalMessageDefinitionSource (ros2/rosbag2, rosbag2_cpp/src/
rosbag2_cpp/message_definitions/local_message_definition_source.cpp): the root type's .msg
text as installed (share/<pkg>/msg/<Type>.msg, read raw), then for each dependency not yet
written, a newline, 80 '=', 'MSG: <pkg>/<Type>' and its text, depth first, siblings in sorted
order (a std::set there). The text keeps what the files say, defaults and comments included
(rosbags' generated text drops defaults: Quaternion's `float64 w 1` became `float64 w`).

No ROS import: the files are found along AMENT_PREFIX_PATH, then this Python's prefix (where
the PyPI ROS wheels install share/). When a file is missing (a plain pip install without the
ROS wheels) the schema falls back to rosbags' generated text, which lacks the defaults.
"""
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

SEPARATOR = '=' * 80 + '\n'
# rosbag2's MSG_FIELD_TYPE_REGEX and PRIMITIVE_TYPES
FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
              'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string'}
MAX_DEPTH = 50
# Interface files of types this package writes that the PyPI ROS wheels do not install: the
# text exactly as the package installs it, used only where it is not installed. tf2_msgs'
# TFMessage.msg, ros2/geometry2 (unchanged since 2015; test_rosbag2_compat checks its bytes).
NOT_ON_PYPI = {('tf2_msgs', 'TFMessage'): 'geometry_msgs/TransformStamped[] transforms\n'}


def prefixes():
    """Install prefixes searched for share/<pkg>/msg/*.msg, in order."""
    paths = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return paths + [sys.prefix]


def _split(name):
    """'geometry_msgs/msg/Vector3' or 'geometry_msgs/Vector3' -> ('geometry_msgs', 'Vector3')."""
    parts = name.split('/')
    return parts[0], parts[-1]


@lru_cache(maxsize=None)
def _msg_file(package, type_name, search):
    for prefix in search:
        path = Path(prefix) / 'share' / package / 'msg' / f'{type_name}.msg'
        if path.is_file():
            return path.read_bytes().decode('utf-8')
    return NOT_ON_PYPI.get((package, type_name))


def dependencies(text, package):
    """Sorted set of 'pkg/Type' names a .msg text uses (rosbag2's parse_msg_dependencies)."""
    found = set()
    for field_type in FIELD_TYPE.findall(text):
        if field_type in PRIMITIVES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


def installed_definition(msgtype, search=None):
    """The ros2msg schema text of msgtype from installed files, or None if one is missing."""
    search = tuple(search or prefixes())
    seen = set()

    def append(name, depth):
        package, type_name = _split(name)
        text = _msg_file(package, type_name, search)
        if text is None or depth <= 0:
            raise LookupError(name)
        out = text
        for dep in dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                out += '\n' + SEPARATOR + f'MSG: {dep}\n' + append(dep, depth - 1)
        return out

    try:
        return append(msgtype, MAX_DEPTH)
    except LookupError:
        return None
