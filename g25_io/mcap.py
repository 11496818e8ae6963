"""MCAP files of rosbag2 bags: one tolerant reader, one writer, the live log and its recovery.

Reading (:func:`salvage_records`): a plain walk over the records of a file, no summary
section needed, so a file cut off at any byte (a killed writer, a copy cut short) gives the
messages of its intact chunks and says what was lost. Bag reading (:mod:`g25_io.bags`) and
log recovery (:func:`recover_bag`) both read with it.

Writing (:class:`McapFile`): one file, profile ros2, ros2msg schemas, CDR messages in zstd
chunks. :class:`BagLog` writes a rosbag2 bag of such files as it goes (the fatigue node's log,
``bags.write_bag(..., storage='mcap')``, the ``g25 replay --out`` bag); :func:`recover_bag`
rewrites the files a killed process left with it.

A log bag is a folder ``<root>/g25_<UTC time>/`` holding ``metadata.yaml`` and the files
``<bag>_0.mcap``, ``<bag>_1.mcap``, ...; a new file starts when the current one passes
``max_file_bytes`` or spans ``max_file_duration_s`` of log time. Messages are written as the
serialized bytes received (never re-serialized), so a log is itself a replayable bag.

Crash safety: the open chunk is closed and handed to the OS every ``flush_period_s`` (and
whenever it passes ``chunk_bytes``), so a killed process loses at most that much. A killed
process leaves its last file without a summary or footer and ``metadata.yaml`` as of the last
rotation; :func:`recover_bag` rewrites such a file from its complete chunks and rebuilds
``metadata.yaml`` from the files, after which ``rosbags`` and ``ros2 bag`` read the bag.
No rclpy here: the fatigue node feeds the log, tests and tools use all of it offline.
"""
from dataclasses import dataclass, field
from datetime import datetime, timezone
import functools
import math
import os
from pathlib import Path
import struct
import sys
import time
from typing import NamedTuple
import zlib

import lz4.frame
from mcap.writer import CompressionType, Writer
import numba
import numpy as np
from rosbags.typesys import Stores, get_typestore
import yaml

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
"""rosbags type store of ROS 2 Jazzy: message definitions, type hashes, (de)serialising."""

MAGIC = b'\x89MCAP0\r\n'
# rosbag2 writes an unset (infinite) duration as this many seconds and nanoseconds.
_INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def qos_profiles(qos):
    """The rosbag2 (metadata v9) offered-QoS list of a :class:`g25_io.contract.QosSpec`."""
    return [{
        'history': 'keep_last',
        'depth': qos.depth,
        'reliability': 'reliable' if qos.reliable else 'best_effort',
        'durability': 'transient_local' if qos.transient_local else 'volatile',
        'deadline': dict(_INFINITE),
        'lifespan': dict(_INFINITE),
        'liveliness': 'automatic',
        'liveliness_lease_duration': dict(_INFINITE),
        'avoid_ros_namespace_conventions': False,
    }]


# ---------------------------------------------------------------- reading

class Schema(NamedTuple):
    """An MCAP schema record: the message type name, its encoding and its definition."""

    name: str
    encoding: str
    data: bytes


class Channel(NamedTuple):
    """An MCAP channel record; ``metadata`` holds the rosbag2 ``offered_qos_profiles``."""

    topic: str
    message_encoding: str
    schema_id: int
    metadata: dict


_HEAD = np.dtype([('channel_id', '<u2'), ('sequence', '<u4'), ('log_time', '<u8'),
                  ('publish_time', '<u8')])
"""The fixed fields that start an MCAP message record (22 bytes, packed)."""


@dataclass
class Messages:
    """Message records of a file in file order, as columns.

    Attributes
    ----------
    head : structured array (n,) of ``channel_id``, ``sequence``, ``log_time`` and
        ``publish_time`` (ns).
    data : list (n,) of the serialized messages (bytes).
    """

    head: np.ndarray
    data: list

    def __len__(self):
        return len(self.data)

    @property
    def channel_id(self):
        return self.head['channel_id']

    @property
    def log_time(self):
        """Log times (ns, int64)."""
        return self.head['log_time'].astype(np.int64)


class Records(NamedTuple):
    """What :func:`salvage_records` found in a file.

    ``schemas`` and ``channels`` map record ids to `Schema` and `Channel`; ``messages`` are
    the `Messages` of every intact record; ``damage`` is '' for a whole file, else one line
    naming the file, where it is damaged and what was lost.
    """

    schemas: dict
    channels: dict
    messages: Messages
    damage: str


_RECORD = struct.Struct('<BQ')
_CHUNK = struct.Struct('<QQQI')  # start and end time, uncompressed size and CRC
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_DATA_END = \
    0x02, 0x03, 0x04, 0x05, 0x06, 0x0F
_FOOTER_BYTES = 9 + 20 + len(MAGIC)  # footer record (opcode, length, 20-byte body) and magic
_DECOMPRESS = {'': bytes, 'zstd': zstd.decompress, 'lz4': lz4.frame.decompress}
# What a record that is cut off or corrupt raises while it is parsed.
_DAMAGE = (ValueError, KeyError, struct.error, zstd.ZstdError, RuntimeError)


@numba.njit(cache=True)
def _scan_records(buf):
    """The records laid end to end in ``buf`` (uint8): opcode, body offset and body length
    of each whole one, and the offset where the walk stopped (``buf.size`` unless the last
    record is cut off). A compiled loop: a chunk holds thousands of small records."""
    end = buf.size
    capacity = end // 9 + 1
    ops = np.empty(capacity, np.uint8)
    bodies, lengths = np.empty(capacity, np.int64), np.empty(capacity, np.int64)
    count, offset = 0, 0
    while offset + 9 <= end:
        length = np.uint64(0)
        for b in range(8):
            length |= np.uint64(buf[offset + 1 + b]) << np.uint64(8 * b)
        if length > np.uint64(end - offset - 9):
            break
        ops[count], bodies[count], lengths[count] = buf[offset], offset + 9, np.int64(length)
        count += 1
        offset += 9 + np.int64(length)
    return ops[:count], bodies[:count], lengths[:count], offset


def _string(buf, offset):
    """A uint32-length-prefixed UTF-8 string at ``offset`` and the offset after it."""
    (length,) = _U32.unpack_from(buf, offset)
    return buf[offset + 4:offset + 4 + length].decode(), offset + 4 + length


class _Walk:
    """The records met so far by a walk over a file; ``at`` is the record being read."""

    def __init__(self):
        self.schemas, self.channels, self.heads, self.data = {}, {}, [], []
        self.at, self.data_end = 0, False

    def records(self, buf, offset, end, top=True):
        """Walk the records in ``buf[offset:end]``; return where the walk stopped (``end``
        unless a record is cut off or the data section ends)."""
        heads, data = self.heads, self.data
        while offset + 9 <= end:
            if top:
                self.at = offset
            opcode, length = _RECORD.unpack_from(buf, offset)
            body, stop = offset + 9, offset + 9 + length
            if stop > end:
                return offset
            if opcode == _OP_MESSAGE:
                if length < _HEAD.itemsize:
                    raise ValueError('a message record shorter than its fixed fields')
                heads.append(buf[body:body + _HEAD.itemsize])
                data.append(buf[body + _HEAD.itemsize:stop])
            elif opcode == _OP_CHUNK:
                self._chunk(buf, body)
            elif opcode == _OP_CHANNEL:
                channel, schema = struct.unpack_from('<HH', buf, body)
                topic, at = _string(buf, body + 4)
                encoding, at = _string(buf, at)
                (size,) = _U32.unpack_from(buf, at)
                at, metadata_end, metadata = at + 4, at + 4 + size, {}
                while at < metadata_end:
                    key, at = _string(buf, at)
                    metadata[key], at = _string(buf, at)
                self.channels[channel] = Channel(topic, encoding, schema, metadata)
            elif opcode == _OP_SCHEMA:
                (schema,) = _U16.unpack_from(buf, body)
                name, at = _string(buf, body + 2)
                encoding, at = _string(buf, at)
                (size,) = _U32.unpack_from(buf, at)
                self.schemas[schema] = Schema(name, encoding, buf[at + 4:at + 4 + size])
            elif opcode in (_OP_DATA_END, _OP_FOOTER):
                self.data_end = True
                return end
            offset = stop
        return offset

    def _chunk(self, buf, body):
        """Decompress, check and walk a chunk; all of its messages or none."""
        _, _, size, crc = _CHUNK.unpack_from(buf, body)
        compression, at = _string(buf, body + 28)
        (length,) = _U64.unpack_from(buf, at)
        chunk = _DECOMPRESS[compression](buf[at + 8:at + 8 + length])
        if len(chunk) != size:
            raise ValueError('a chunk does not decode to its stated size')
        if crc and zlib.crc32(chunk) != crc:
            raise ValueError('a chunk fails its CRC')
        heads, count = len(self.heads), len(self.data)
        try:
            if self._chunk_records(chunk) != size or self.data_end:
                raise ValueError('a chunk holds a cut-off record')
        except _DAMAGE:
            del self.heads[heads:], self.data[count:]
            raise

    def _chunk_records(self, chunk):
        """:meth:`records` of a decompressed chunk, its message records taken in bulk (the
        heads as one block); a chunk with a record the bulk walk does not take (a nested
        chunk, a data end, a message shorter than its fixed fields) goes the general way."""
        ops, bodies, lengths, stop = _scan_records(np.frombuffer(chunk, np.uint8))
        message = ops == _OP_MESSAGE
        if np.isin(ops, (_OP_CHUNK, _OP_DATA_END, _OP_FOOTER)).any() or \
                (lengths[message] < _HEAD.itemsize).any():
            return self.records(chunk, 0, len(chunk), top=False)
        for body, length in zip(bodies[~message].tolist(), lengths[~message].tolist()):
            self.records(chunk, body - 9, body + length, top=False)  # schemas, channels
        bodies, ends = bodies[message], bodies[message] + lengths[message]
        self.heads.append(np.frombuffer(chunk, np.uint8)[
            bodies[:, None] + np.arange(_HEAD.itemsize)].tobytes())
        self.data.extend([chunk[b:e] for b, e in zip((bodies + _HEAD.itemsize).tolist(),
                                                     ends.tolist())])
        return stop


def salvage_records(path):
    """Schemas, channels and messages of every intact record of a (possibly cut) MCAP file.

    The records are walked from the start; a chunk counts whole or not at all (its size and
    CRC are checked). The walk ends at the data section's end, at a record that is cut off or
    at the first damaged one; messages of a channel the file does not define are left out.

    Returns
    -------
    `Records`; its ``damage`` says where a file that is not whole stops and what was lost.

    Raises
    ------
    ValueError
        When the file is not MCAP (it does not start with the magic).
    """
    buf = Path(path).read_bytes()
    walk, damage = _Walk(), ''
    if buf[:len(MAGIC)] != MAGIC:
        if len(buf) >= len(MAGIC) or not MAGIC.startswith(buf):
            raise ValueError(f'{path}: not an MCAP file (bad magic)')
        damage = f'{path}: truncated at byte {len(buf)}, inside the magic; no messages'
    else:
        try:
            offset = walk.records(buf, len(MAGIC), len(buf))
        except _DAMAGE as exc:
            damage = (f'{path}: damaged record at byte {walk.at}: {exc}; messages from there on '
                      'are lost')
        else:
            if offset < len(buf):
                damage = (f'{path}: truncated at byte {len(buf)} (a record from byte {offset} '
                          'is cut off); the messages of the intact chunks were read')
            elif not walk.data_end:
                damage = (f'{path}: ends at byte {len(buf)} without its data end and summary '
                          '(the writer did not finish it); every complete chunk was read')
            elif not _footer(buf[-_FOOTER_BYTES:]):
                damage = (f'{path}: truncated at byte {len(buf)}, in the summary section; '
                          'every message was read')
    head = np.frombuffer(b''.join(walk.heads), dtype=_HEAD)
    data = walk.data
    known = np.isin(head['channel_id'], list(walk.channels))
    if not known.all():
        damage = '; '.join(filter(None, (damage, f'{path}: {np.sum(~known)} messages of '
                                          'channels the file does not define left out')))
        head, data = head[known], [d for d, k in zip(data, known) if k]
    return Records(walk.schemas, walk.channels, Messages(head, data), damage)


def _footer(tail):
    """Whether the bytes that end a file are a footer record and the magic."""
    return (len(tail) == _FOOTER_BYTES and tail[0] == _OP_FOOTER
            and _U64.unpack_from(tail, 1)[0] == 20 and tail[-len(MAGIC):] == MAGIC)


def finished(path):
    """Whether an MCAP file ends with its footer and the magic: its writer finished it."""
    with open(path, 'rb') as f:
        if os.fstat(f.fileno()).st_size < len(MAGIC) + _FOOTER_BYTES:
            return False
        f.seek(-_FOOTER_BYTES, os.SEEK_END)
        return _footer(f.read())


# ---------------------------------------------------------------- writing

@dataclass
class _FileStats:
    """What a file of a bag holds, for ``metadata.yaml``."""

    path: str
    start_ns: int = 0
    end_ns: int = 0
    count: int = 0
    per_topic: dict = field(default_factory=dict)

    def add(self, topic, log_time_ns):
        if self.count == 0 or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        self.end_ns = max(self.end_ns, log_time_ns)
        self.count += 1
        self.per_topic[topic] = self.per_topic.get(topic, 0) + 1

    @classmethod
    def of(cls, path, records):
        """The stats of the file ``path`` holding `Records` ``records``."""
        stats, times = cls(path.name, count=len(records.messages)), records.messages.log_time
        if times.size:
            stats.start_ns, stats.end_ns = int(times.min()), int(times.max())
        ids, counts = np.unique(records.messages.channel_id, return_counts=True)
        for cid, n in zip(ids.tolist(), counts.tolist()):
            topic = records.channels[cid].topic
            stats.per_topic[topic] = stats.per_topic.get(topic, 0) + n
        return stats


@functools.lru_cache(maxsize=None)
def ros2_schema(msgtype):
    """The ros2msg `Schema` of ``'pkg/msg/Type'`` (its definition with its dependencies)."""
    msgdef, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
    return Schema(msgtype, 'ros2msg', msgdef.encode())


class McapFile:
    """Writes one MCAP file: profile ros2, zstd chunks of ``chunk_bytes``, then the summary.

    Counts what it writes (``stats``) for ``metadata.yaml``.
    """

    def __init__(self, path, chunk_bytes=1 << 20):
        self.path = Path(path)
        self.stats = _FileStats(self.path.name)
        self._stream = open(self.path, 'wb')
        self._writer = Writer(self._stream, chunk_size=int(chunk_bytes),
                              compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library='g25_monitor')
        self._schema_ids = {}
        self._topics = {}

    def add_channel(self, channel, schema):
        """Register ``channel`` (a `Channel`; its ``schema_id`` is not used) with the
        `Schema` ``schema`` (None: no schema); return the channel id to write with."""
        if schema is None:
            schema_id = 0
        elif schema in self._schema_ids:
            schema_id = self._schema_ids[schema]
        else:
            schema_id = self._schema_ids[schema] = self._writer.register_schema(*schema)
        cid = self._writer.register_channel(channel.topic, channel.message_encoding, schema_id,
                                            channel.metadata)
        self._topics[cid] = channel.topic
        return cid

    def write(self, channel_id, data, log_time_ns, publish_time_ns, sequence):
        """Append one serialized message to the open chunk."""
        self._writer.add_message(channel_id, log_time=log_time_ns, data=bytes(data),
                                 publish_time=publish_time_ns, sequence=sequence)
        self.stats.add(self._topics[channel_id], log_time_ns)

    @property
    def size(self):
        """Bytes written to the file so far (the open chunk not included)."""
        return self._stream.tell()

    def flush(self):
        """Close the open chunk and hand everything written so far to the OS."""
        self._writer.flush()

    def close(self):
        """Write the summary and the footer and close the file."""
        self._writer.finish()
        self._stream.close()


def _write_metadata(bag_dir, files, topics):
    """Write ``metadata.yaml`` (rosbag2 v9) atomically. ``topics``: name -> (type, qos list)."""
    counted = [f for f in files if f.count]
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.end_ns for f in counted), default=0)
    info = {
        'version': 9,
        'storage_identifier': 'mcap',
        'relative_file_paths': [f.path for f in files],
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.count for f in files),
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': name,
                'type': msgtype,
                'serialization_format': 'cdr',
                'offered_qos_profiles': qos,
                'type_description_hash': TYPESTORE.hash_rihs01(msgtype),
            },
            'message_count': sum(f.per_topic.get(name, 0) for f in files),
        } for name, (msgtype, qos) in topics.items()],
        'compression_format': '',
        'compression_mode': '',
        'files': [{
            'path': f.path,
            'starting_time': {'nanoseconds_since_epoch': f.start_ns},
            'duration': {'nanoseconds': f.end_ns - f.start_ns},
            'message_count': f.count,
        } for f in files],
        'custom_data': {},
        'ros_distro': 'jazzy',
    }
    path = Path(bag_dir) / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False))
    os.replace(tmp, path)


def new_bag_dir(root, now=None):
    """A new, not yet existing bag folder under ``root`` named after the UTC time."""
    now = now or datetime.now(timezone.utc)
    base = Path(root) / f'g25_{now:%Y%m%d_%H%M%S}'
    candidate, n = base, 1
    while candidate.exists():
        candidate = base.with_name(f'{base.name}_{n}')
        n += 1
    return candidate


class BagLog:
    """Writes one rosbag2 MCAP bag as it goes.

    Parameters
    ----------
    bag_dir : the bag folder to create (must not exist).
    topics : ``[(resolved name, 'pkg/msg/Type', QosSpec)]``, the channels of every file.
    max_file_bytes, max_file_duration_s : a new file starts past this size (bytes) or log
        time span (s); None: never.
    chunk_bytes : a chunk is closed once it passes this (bytes).
    flush_period_s : the open chunk is written out at least this often (s of ``clock``).
    clock : the time source of the flush period (s).
    """

    def __init__(self, bag_dir, topics, *, max_file_bytes=None, max_file_duration_s=None,
                 chunk_bytes=64 * 1024, flush_period_s=0.5, clock=time.monotonic):
        self.bag_dir = Path(bag_dir)
        self.bag_dir.mkdir(parents=True)
        self._topics = {name: (msgtype, qos_profiles(qos)) for name, msgtype, qos in topics}
        self._max_bytes = math.inf if max_file_bytes is None else int(max_file_bytes)
        self._max_duration_ns = (math.inf if max_file_duration_s is None
                                 else int(max_file_duration_s * 1e9))
        self._chunk_bytes = int(chunk_bytes)
        self._flush_period = float(flush_period_s)
        self._clock = clock
        self._files = []
        self._file = None
        self._open_file()

    @property
    def files(self):
        """Paths of the bag's files so far."""
        return [self.bag_dir / f.path for f in self._files]

    def _open_file(self):
        self._file = McapFile(self.bag_dir / f'{self.bag_dir.name}_{len(self._files)}.mcap',
                              self._chunk_bytes)
        # Channels: topic -> [channel id, next sequence number].
        self._channels = {topic: [self._file.add_channel(Channel(topic, 'cdr', 0, {
            'offered_qos_profiles': yaml.safe_dump(qos, sort_keys=False)}),
            ros2_schema(msgtype)), 0] for topic, (msgtype, qos) in self._topics.items()}
        self._files.append(self._file.stats)
        self._last_flush = self._clock()
        _write_metadata(self.bag_dir, self._files, self._topics)

    def _close_file(self):
        self._file.close()
        self._file = None
        _write_metadata(self.bag_dir, self._files, self._topics)

    def write(self, topic, data, log_time_ns):
        """Append the serialized message ``data`` of ``topic`` received at ``log_time_ns``."""
        self.write_many(((topic, data, log_time_ns),))

    def write_many(self, messages):
        """Append ``(topic, serialized data, log_time_ns)`` messages in the order given."""
        file, channels = self._file, self._channels
        for topic, data, log_time_ns in messages:
            stats = file.stats
            if stats.count and (file.size >= self._max_bytes
                                or log_time_ns - stats.start_ns >= self._max_duration_ns):
                self._close_file()
                self._open_file()
                file, channels = self._file, self._channels
            channel = channels[topic]
            file.write(channel[0], data, log_time_ns, log_time_ns, channel[1])
            channel[1] += 1
        if self._clock() - self._last_flush >= self._flush_period:
            self.flush()

    def flush(self):
        """Close the open chunk and hand everything written so far to the OS."""
        self._file.flush()
        self._last_flush = self._clock()

    def close(self):
        """Finish the current file and write the final ``metadata.yaml``."""
        if self._file is not None:
            self._close_file()


# ---------------------------------------------------------------- recovery

def _rewrite(path, records):
    """Rewrite the MCAP file ``path`` holding only `Records` ``records``, whole."""
    tmp = path.with_suffix('.mcap.tmp')
    out = McapFile(tmp)
    ids = {cid: out.add_channel(c, records.schemas.get(c.schema_id))
           for cid, c in records.channels.items()}
    m = records.messages
    for (cid, sequence, log_time, publish_time), data in zip(m.head.tolist(), m.data):
        out.write(ids[cid], data, log_time, publish_time, sequence)
    out.close()
    os.replace(tmp, path)


def recover_bag(bag_dir):
    """Make a bag left by a killed process readable; return the files that were rewritten.

    Each file without a valid footer is rewritten from its complete chunks; then
    ``metadata.yaml`` is rebuilt from the files. A bag that was closed is left as it is.
    """
    bag_dir = Path(bag_dir)
    files = sorted(bag_dir.glob('*.mcap'), key=lambda p: int(p.stem.rsplit('_', 1)[-1]))
    broken = [p for p in files if not finished(p)]
    if not broken:
        return []
    stats, topics = [], {}
    for path in files:
        records = salvage_records(path)
        if path in broken:
            _rewrite(path, records)
        stats.append(_FileStats.of(path, records))
        for channel in records.channels.values():
            topics[channel.topic] = (records.schemas[channel.schema_id].name,
                                     yaml.safe_load(channel.metadata['offered_qos_profiles']))
    _write_metadata(bag_dir, stats, topics)
    return broken
