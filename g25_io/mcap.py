"""The MCAP log: a rosbag2 bag in MCAP storage (ros2msg schemas, CDR), written as it goes.

A bag is a folder ``<root>/g25_<UTC time>/`` holding ``metadata.yaml`` and the files
``<bag>_0.mcap``, ``<bag>_1.mcap``, ...; a new file starts when the current one passes
``max_file_bytes`` or spans ``max_file_duration_s`` of log time. Messages are written as the
serialized bytes received (never re-serialized), so a log is itself a replayable bag.

Crash safety: the open chunk is closed and handed to the OS every ``flush_period_s`` (and
whenever it passes ``chunk_bytes``), so a killed process loses at most that much. A killed
process leaves its last file without a summary or footer and ``metadata.yaml`` as of the last
rotation; :func:`recover_bag` rewrites such a file from its complete chunks and rebuilds
``metadata.yaml`` from the files, after which ``rosbags`` and ``ros2 bag`` read the bag.
No rclpy here: the fatigue node feeds it, tests and tools use it offline.
"""
from dataclasses import dataclass, field
from datetime import datetime, timezone
import os
from pathlib import Path
import struct
import time

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_typestore
import yaml

MAGIC = b'\x89MCAP0\r\n'
_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# rosbag2 writes an unset (infinite) duration as this many seconds and nanoseconds.
_INFINITE = {'sec': 9223372036, 'nsec': 854775807}
# What reading a file cut short by a kill raises.
_TRUNCATED = (McapError, ValueError, EOFError, struct.error)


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


@dataclass
class _FileStats:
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
                'type_description_hash': _TYPESTORE.hash_rihs01(msgtype),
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
    """Writes one rosbag2 MCAP bag. ``topics``: ``[(resolved name, 'pkg/msg/Type', QosSpec)]``."""

    def __init__(self, bag_dir, topics, *, max_file_bytes, max_file_duration_s,
                 chunk_bytes=64 * 1024, flush_period_s=0.5, clock=time.monotonic):
        self.bag_dir = Path(bag_dir)
        self.bag_dir.mkdir(parents=True)
        self._topics = {name: (msgtype, qos_profiles(qos)) for name, msgtype, qos in topics}
        self._max_bytes = int(max_file_bytes)
        self._max_duration_ns = int(max_file_duration_s * 1e9)
        self._chunk_bytes = int(chunk_bytes)
        self._flush_period = float(flush_period_s)
        self._clock = clock
        self._files = []
        self._writer = None
        self._open_file()

    @property
    def files(self):
        """Paths of the bag's files so far."""
        return [self.bag_dir / f.path for f in self._files]

    def _open_file(self):
        name = f'{self.bag_dir.name}_{len(self._files)}.mcap'
        self._stream = open(self.bag_dir / name, 'wb')
        self._writer = Writer(self._stream, chunk_size=self._chunk_bytes,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library='g25_monitor')
        self._channels = {}
        self._sequence = {}
        for topic, (msgtype, qos) in self._topics.items():
            msgdef, _ = _TYPESTORE.generate_msgdef(msgtype, ros_version=2)
            schema_id = self._writer.register_schema(msgtype, 'ros2msg', msgdef.encode())
            self._channels[topic] = self._writer.register_channel(
                topic, 'cdr', schema_id,
                {'offered_qos_profiles': yaml.safe_dump(qos, sort_keys=False)})
            self._sequence[topic] = 0
        self._files.append(_FileStats(name))
        self._last_flush = self._clock()
        _write_metadata(self.bag_dir, self._files, self._topics)

    def _close_file(self):
        self._writer.finish()
        self._stream.close()
        self._writer = None
        _write_metadata(self.bag_dir, self._files, self._topics)

    def write(self, topic, data, log_time_ns):
        """Append the serialized message ``data`` of ``topic`` received at ``log_time_ns``."""
        self.write_many(((topic, data, log_time_ns),))

    def write_many(self, messages):
        """Append ``(topic, serialized data, log_time_ns)`` messages in the order given."""
        writer, stats = self._writer, self._files[-1]
        for topic, data, log_time_ns in messages:
            if stats.count and (self._stream.tell() >= self._max_bytes
                                or log_time_ns - stats.start_ns >= self._max_duration_ns):
                self._close_file()
                self._open_file()
                writer, stats = self._writer, self._files[-1]
            sequence = self._sequence[topic]
            writer.add_message(self._channels[topic], log_time=log_time_ns, data=bytes(data),
                               publish_time=log_time_ns, sequence=sequence)
            self._sequence[topic] = sequence + 1
            stats.add(topic, log_time_ns)
        if self._clock() - self._last_flush >= self._flush_period:
            self.flush()

    def flush(self):
        """Close the open chunk and hand everything written so far to the OS."""
        self._writer.flush()
        self._last_flush = self._clock()

    def close(self):
        """Finish the current file and write the final ``metadata.yaml``."""
        if self._writer is not None:
            self._close_file()


def _has_footer(path):
    with open(path, 'rb') as f:
        if os.fstat(f.fileno()).st_size < 2 * len(MAGIC):
            return False
        f.seek(-len(MAGIC), os.SEEK_END)
        if f.read() != MAGIC:
            return False
        f.seek(0)
        try:
            make_reader(f).get_summary()
        except _TRUNCATED:
            return False
    return True


def salvage_records(path):
    """Schemas, channels and messages of every complete chunk of a (possibly truncated) file."""
    schemas, channels, messages = {}, {}, []
    with open(path, 'rb') as f:
        records = StreamReader(f, validate_crcs=True).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except _TRUNCATED:  # the tail a killed writer left unfinished
                break
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                messages.append(record)
    return schemas, channels, messages


def recover_bag(bag_dir):
    """Make a bag left by a killed process readable; return the files that were rewritten.

    Each file without a valid footer is rewritten from its complete chunks; then
    ``metadata.yaml`` is rebuilt from the files. A bag that was closed is left as it is.
    """
    bag_dir = Path(bag_dir)
    files = sorted(bag_dir.glob('*.mcap'), key=lambda p: int(p.stem.rsplit('_', 1)[-1]))
    broken = [p for p in files if not _has_footer(p)]
    if not broken:
        return []
    for path in broken:
        schemas, channels, messages = salvage_records(path)
        tmp = path.with_suffix('.mcap.tmp')
        with open(tmp, 'wb') as stream:
            writer = Writer(stream, compression=CompressionType.ZSTD)
            writer.start(profile='ros2', library='g25_monitor')
            schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data)
                          for sid, s in schemas.items()}
            channel_ids = {cid: writer.register_channel(c.topic, c.message_encoding,
                                                        schema_ids[c.schema_id], c.metadata)
                           for cid, c in channels.items()}
            for m in messages:
                writer.add_message(channel_ids[m.channel_id], log_time=m.log_time,
                                   data=m.data, publish_time=m.publish_time,
                                   sequence=m.sequence)
            writer.finish()
        os.replace(tmp, path)
    stats, topics = [], {}
    for path in files:
        with open(path, 'rb') as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            fs = _FileStats(path.name)
            for channel in summary.channels.values():
                schema = summary.schemas[channel.schema_id]
                topics[channel.topic] = (schema.name,
                                         yaml.safe_load(channel.metadata['offered_qos_profiles']))
            for _, channel, message in reader.iter_messages():
                fs.add(channel.topic, message.log_time)
        stats.append(fs)
    _write_metadata(bag_dir, stats, topics)
    return broken
