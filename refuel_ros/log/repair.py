"""``refuel log repair LOG``: rebuild a log whose writer died before finishing (SIGKILL, power).

An unfinished MCAP file has no summary or footer, so indexed readers (rosbags, ros2 bag)
refuse it. Its complete chunks are still readable in order: this streams every record up to
the first damaged one and writes a complete file with the same schemas, channels (QoS, type
hashes), messages and metadata records, then metadata.yaml. The damaged file is kept beside it
as ``*.mcap.broken``.
"""
from pathlib import Path

import yaml
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from ..errors import RefuelError
from .bag import RUN_METADATA, BagWriter


def _salvage(path):
    """(schemas, channels, messages, metadata) readable from a possibly truncated file."""
    schemas, channels, messages, metadata = {}, {}, [], {}
    with open(path, 'rb') as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
        except Exception:  # noqa: BLE001 - any decoding error marks the end of good data
            pass
    return schemas, channels, messages, metadata


def repair(log):
    """Rebuild the log directory log in place; returns the number of messages kept."""
    log = Path(log)
    files = sorted(log.glob('*.mcap')) if log.is_dir() else []
    if not files:
        raise RefuelError(f'{log}: no .mcap file to repair (give the log directory)')
    broken = files[0].with_suffix('.mcap.broken')
    files[0].rename(broken)
    schemas, channels, messages, metadata = _salvage(broken)
    if not channels:
        broken.rename(files[0])
        raise RefuelError(f'{files[0]}: nothing readable to recover')
    writer = BagWriter(log, metadata.get(RUN_METADATA), file_name=files[0].name)
    for channel in channels.values():
        qos = yaml.safe_load(channel.metadata.get('offered_qos_profiles', '[]')) or None
        schema = schemas[channel.schema_id]
        writer.add_topic(channel.topic, schema.name, qos=qos,
                         type_hash=channel.metadata.get('topic_type_hash'),
                         schema=schema.data.decode())
    for message in messages:
        writer.write(channels[message.channel_id].topic, message.log_time, message.data,
                     message.sequence)
    writer.close()
    return len(messages)
