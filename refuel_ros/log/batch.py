"""CDR for many messages of one fixed-size type at once, with numpy (offline log writing).

Every type refuel_ros writes has a fixed size within a run (its strings and sequences keep
their lengths from step to step), so each message is a template's bytes with its numbers
written at fixed offsets. The template is serialized by rosbags (log/types.py), so padding,
strings and lengths are rosbags' own; the offsets come from walking the type's definition
with CDR's alignment rules (XCDR1, little endian: a primitive aligned to its size, counted
after the 4-byte encapsulation header; a string or sequence is a uint32 length first).
test_batch_encoding.py checks every topic against rosbags message by message.
"""
import numpy as np
from rosbags.typesys.store import Nodetype

from . import types

HEADER_BYTES = 4
_PRIMITIVES = {  # name: (bytes, numpy dtype)
    'bool': (1, 'u1'), 'byte': (1, 'u1'), 'char': (1, 'u1'), 'int8': (1, 'i1'),
    'uint8': (1, 'u1'), 'int16': (2, '<i2'), 'uint16': (2, '<u2'), 'int32': (4, '<i4'),
    'uint32': (4, '<u4'), 'int64': (8, '<i8'), 'uint64': (8, '<u8'), 'float32': (4, '<f4'),
    'float64': (8, '<f8')}


class BatchEncoder:
    """encode(n, {field path: (n,) values}) -> (n, size) uint8 CDR rows of msgtype, equal to
    the template message with those fields replaced. Paths: 'header.stamp.sec', 'vector.x',
    'pose.covariance[3]', 'data[0]', 'markers[2].text' (a string: bytes values of the
    template's length, since the length prefix is the template's)."""

    def __init__(self, msgtype, template):
        self.msgtype = msgtype
        self.template = np.frombuffer(types.serialize(template, msgtype), dtype=np.uint8)
        fields, end = _layout(msgtype, template, 0, '')
        self.covered = _covered(fields, end)
        if end + HEADER_BYTES != len(self.template):
            raise AssertionError(f'{msgtype}: CDR layout walk ends at {end + HEADER_BYTES}, '
                                 f'rosbags wrote {len(self.template)} bytes')
        self.fields = {path: (offset + HEADER_BYTES, np.dtype(dtype))
                       for path, offset, dtype in fields}

    @property
    def size(self):
        return len(self.template)

    def encode(self, n, columns):
        rows = np.tile(self.template, (n, 1))
        for path, values in columns.items():
            offset, dtype = self.fields[path]
            rows[:, offset:offset + dtype.itemsize].view(dtype)[:, 0] = values
        return rows


def padding(msgtype, message):
    """[(start, end)] byte ranges of the CDR of message (a rosbags message of msgtype) that
    are alignment padding: the bytes Fast CDR leaves uninitialised."""
    encoder = BatchEncoder(msgtype, message)
    gaps, pos = [], HEADER_BYTES
    for start, end in encoder.covered:
        if start > pos:
            gaps.append((pos, start))
        pos = max(pos, end)
    if pos < encoder.size:
        gaps.append((pos, encoder.size))
    return gaps


def _covered(fields, end):
    """Sorted (start, end) byte ranges, header included, that hold data: numbers, string
    bytes with their length and NUL, sequence lengths (recorded by _layout as 'len' and
    'str' entries beside the numbers)."""
    ranges = []
    for path, offset, dtype in fields:
        width = np.dtype(dtype).itemsize if not str(dtype).startswith('S') else \
            int(str(dtype)[1:]) + 1
        ranges.append((offset + HEADER_BYTES, offset + HEADER_BYTES + width))
    return sorted(ranges)


def _align(pos, size):
    return pos + (-pos % size)


def _layout(msgtype, value, pos, path):
    """([(path, offset, dtype)], end position) of msgtype's numeric fields, from pos."""
    fields = []
    for name, (kind, detail) in types.typestore().fielddefs[msgtype][1]:
        pos = _field(kind, detail, getattr(value, name), pos, path + name, fields)
    return fields, pos


def _field(kind, detail, value, pos, path, fields):
    if kind == Nodetype.NAME:
        sub, pos = _layout(detail, value, pos, path + '.')
        fields.extend(sub)
        return pos
    if kind == Nodetype.BASE:
        base = detail[0]
        if base in ('string', 'wstring'):
            if base == 'wstring':
                raise NotImplementedError(f'{path}: wstring')
            size = len(value.encode())
            pos = _align(pos, 4)
            fields.append((f'{path}#length', pos, '<u4'))
            pos += 4
            if size:  # its bytes (values of exactly this length: the length prefix is fixed)
                fields.append((path, pos, f'S{size}'))
            else:
                fields.append((f'{path}#nul', pos, 'u1'))
            return pos + size + 1
        size, dtype = _PRIMITIVES[base]
        pos = _align(pos, size)
        fields.append((path, pos, dtype))
        return pos + size
    (element_kind, element_detail), count = detail
    if kind == Nodetype.SEQUENCE:
        pos = _align(pos, 4)
        fields.append((f'{path}#count', pos, '<u4'))
        pos += 4
        count = len(value)
    for i in range(count):
        pos = _field(element_kind, element_detail, value[i], pos, f'{path}[{i}]', fields)
    return pos
