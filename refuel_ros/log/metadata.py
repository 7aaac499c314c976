"""The YAML of a rosbag2 log: metadata.yaml (written whole or not at all), the offered QoS
profiles of its channels (rosbag2's metadata v9 form), and a loader that trusts no log's
bytes (no aliases, a size limit)."""
import json
import os
from pathlib import Path

import yaml

from ..errors import LogWriteError

_INFINITE = {'sec': 9223372036, 'nsec': 854775807}  # rosbag2's infinite duration


def qos_profile(reliable=True, transient_local=False, depth=10):
    """One offered-QoS entry in rosbag2's metadata v9 form."""
    return {
        'history': 'keep_last', 'depth': depth,
        'reliability': 'reliable' if reliable else 'best_effort',
        'durability': 'transient_local' if transient_local else 'volatile',
        'deadline': dict(_INFINITE), 'lifespan': dict(_INFINITE), 'liveliness': 'automatic',
        'liveliness_lease_duration': dict(_INFINITE), 'avoid_ros_namespace_conventions': False,
    }


_QOS_YAML = {}  # JSON of a profile list -> its YAML
QOS_YAML_MAX = 64 << 10  # characters of offered_qos_profiles read (a real one is < 2 KiB)


class _NoAliasLoader(yaml.SafeLoader):
    """A safe loader that refuses aliases: with them, a few hundred bytes expand into
    gigabytes (the billion-laughs file)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.events.AliasEvent):
            raise yaml.YAMLError('aliases are not taken here')
        return super().compose_node(parent, index)


def load_yaml(text, limit=QOS_YAML_MAX):
    """YAML found in a log (metadata, QoS), or None when it is not YAML a log may hold: over
    limit characters, malformed, or with aliases. Reading a log never trusts its bytes."""
    if not isinstance(text, str) or len(text) > limit:
        return None
    try:
        return yaml.load(text, Loader=_NoAliasLoader)  # noqa: S506 - a SafeLoader
    except (yaml.YAMLError, ValueError, RecursionError):
        return None


def parse_qos(text):
    """offered_qos_profiles as a list of dicts ([] when empty), or None when it is not one."""
    if text == '':
        return []
    value = load_yaml(text)
    return value if isinstance(value, list) else None


def write_metadata_yaml(directory, info):
    """metadata.yaml of a log directory, written whole or not at all (a temporary file,
    then a rename): a full disk leaves the previous file, or none, never a truncated one."""
    path = Path(directory) / 'metadata.yaml'
    tmp = path.with_name('.metadata.yaml.tmp')
    try:
        with open(tmp, 'w', encoding='utf-8') as f:
            yaml.safe_dump({'rosbag2_bagfile_information': info}, f, sort_keys=False)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise LogWriteError(f'{path}: writing failed: {exc.strerror or exc}') from None


def qos_yaml(qos):
    """offered_qos_profiles as the YAML string rosbag2 keeps in channel metadata (dumping
    costs ~10 ms, and most topics of a log share one profile list)."""
    key = json.dumps(qos, sort_keys=True)
    if key not in _QOS_YAML:
        _QOS_YAML[key] = yaml.safe_dump(qos, sort_keys=False)
    return _QOS_YAML[key]
