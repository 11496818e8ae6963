"""Read and write the simulator's rosbag2 bags (MCAP or sqlite3 storage, version 9 = Jazzy);
read ROS 1 bags.

Reading returns structure-of-arrays series per input topic (docs/INTERFACE.md): `ImuSeries`,
`JointSeries`, `WindSeries` in a `BagData`, each in log-time (arrival) order with the log
time of every sample. MCAP files are read with the tolerant record walk of
:func:`g25_io.mcap.salvage_records`, sqlite3 bags with rosbags; ROS 1 ``.bag`` files with
rosbags, their messages of the contract's types converted to CDR (``ros1_to_cdr``: the ROS 1
header's ``seq`` dropped, the rest is the same wire layout). The messages are then decoded
many at once from their CDR bytes by :mod:`g25_io.cdr`, whatever the bag.

Topics are matched in both forms a recorder may write: relative (``deck/imu``) and
absolute in the root namespace (``/deck/imu``); the writer here uses the absolute form. A
remap ``{contract topic: recorded topic}`` (``g25 replay --remap FROM:=TO``, a fleet
manifest's ``remap``) reads a contract topic from another recorded name, matched the same way.

Damage in a bag is reported, not raised: a truncated MCAP yields its intact records; a
missing topic, a wrong message type or a message of a wrong layout each add a line to
``BagData.warnings``. The samples themselves are not checked here: the stream rule
(:mod:`g25_dynamics.stream`) admits or refuses each, as live. ValueError (naming the file)
only when nothing usable is left.
"""
import bz2
from dataclasses import dataclass, field
from functools import partial
import math
from pathlib import Path
import struct

import lz4.frame
import numpy as np
import yaml
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag1 import Reader as Ros1Reader, ReaderError as Ros1ReaderError
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.serde import SerdeError
from rosbags.typesys.msg import normalize_msgtype

from g25_io import contract
from g25_io.cdr import IMU_DOUBLES, VECTOR3_DOUBLES, decode_joint_states, decode_stamped
from g25_io.mcap import TYPESTORE, BagLog, salvage_records



@dataclass
class ImuSeries:
    """``deck/imu`` (or ``g25/measured/tip_imu``) messages as recorded, in log-time (arrival) order: header stamp (ns,
    int64), log time (ns, int64), (n,3) linear acceleration (m/s^2, gravity included), (n,3)
    angular velocity (rad/s), (n,4) orientation x, y, z, w, and whether the angular velocity
    is given. A field marked absent (its covariance starts with -1) is zeros. Nothing is
    checked or dropped here: the stream rule (``g25_dynamics.stream``) does that, as live.
    """

    stamp_ns: np.ndarray
    log_time_ns: np.ndarray
    linear_acceleration: np.ndarray
    angular_velocity: np.ndarray
    orientation: np.ndarray
    angular_velocity_given: np.ndarray


@dataclass
class JointSeries:
    """``gangway/joint_commands`` messages as recorded, in log-time order: header stamp (ns,
    int64), log time (ns, int64), (n,3) position, velocity, effort with columns in joint
    order (luff rad, slew rad, telescope m; velocity per s; effort N*m, N*m, N), NaN where a
    message does not carry it, ``given`` (n,9) where it does (position, velocity, effort),
    and ``refusal`` (n,): the reason code of a command refused for its names or counts (see
    :func:`g25_io.cdr.decode_joint_states`), else 0.
    """

    stamp_ns: np.ndarray
    log_time_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    given: np.ndarray
    refusal: np.ndarray


@dataclass
class WindSeries:
    """``wind`` messages as recorded, in log-time order: header stamp (ns, int64), log time
    (ns, int64), (n,3) velocity in deck (m/s)."""

    stamp_ns: np.ndarray
    log_time_ns: np.ndarray
    velocity: np.ndarray


@dataclass
class StrainSeries:
    """``g25/measured/base_strain`` messages as recorded, in log-time order: header stamp and
    log time (ns, int64), (n,3) strain in ``g25_base`` (dimensionless; x lateral, z vertical)."""

    stamp_ns: np.ndarray
    log_time_ns: np.ndarray
    strain: np.ndarray


@dataclass
class BagData:
    """What `read_bag` / `read_bags` found.

    Attributes
    ----------
    paths : the bags read, in the order their series were concatenated.
    imu, joints, wind : the series, or None when the bag has no usable sample of the topic.
    base_strain, tip_imu : the measured `StrainSeries` and `ImuSeries`, or None (optional:
        no warning when absent).
    messages : messages read per input topic (relative name), and per measured topic the
        bag has.
    warnings : one line per problem, naming the file, topic, field and message index.
    remap : {contract topic: recorded topic} the series were read with (`check_remap`).
    """

    paths: list
    imu: ImuSeries = None
    joints: JointSeries = None
    wind: WindSeries = None
    base_strain: StrainSeries = None
    tip_imu: ImuSeries = None
    messages: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    remap: dict = field(default_factory=dict)

    def topic(self, name):
        """A contract topic as warnings name it: ``deck/imu``, or ``/imu/data_raw (read as
        deck/imu)`` when it was read from another recorded name."""
        recorded = self.remap.get(name, name)
        return name if recorded.lstrip('/') == name else f'{recorded} (read as {name})'


# ---------------------------------------------------------------- writing

_INFINITE = QosTime(9223372036, 854775807)


def _rosbags_qos(qos):
    """The rosbags `Qos` of a :class:`g25_io.contract.QosSpec` (for the sqlite3 writer)."""
    return Qos(QosHistory.KEEP_LAST, qos.depth,
               QosReliability.RELIABLE if qos.reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if qos.transient_local else QosDurability.VOLATILE,
               _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False)


def write_bag(path, topics, storage='mcap'):
    """Write a rosbag2 bag (version 9) of serialized messages in log-time order.

    Parameters
    ----------
    path : output folder (must not exist); gets ``metadata.yaml`` and the storage file.
    topics : iterable of ``(topic, msgtype, qos, timestamps_ns, rawdata)``: the offered QoS
        (a :class:`g25_io.contract.QosSpec`), log times (ns, int array) and a list of CDR
        bytes of equal length.
    storage : ``'mcap'`` (zstd chunks, written by :class:`g25_io.mcap.BagLog` as the live
        log is) or ``'sqlite3'`` (written by rosbags).
    """
    topics = list(topics)
    times = np.concatenate([np.asarray(stamps, dtype=np.int64) for _, _, _, stamps, _ in topics])
    order = np.argsort(times, kind='stable').tolist()
    which = [k for k, (*_, data) in enumerate(topics) for _ in data]
    raws = [raw for *_, data in topics for raw in data]
    times = times.tolist()
    if storage == 'mcap':
        log = BagLog(path, [(topic, msgtype, qos) for topic, msgtype, qos, _, _ in topics],
                     chunk_bytes=1 << 20, flush_period_s=math.inf)
        log.write_many((topics[which[i]][0], raws[i], times[i]) for i in order)
        log.close()
    elif storage == 'sqlite3':
        writer = Writer(Path(path), version=9, storage_plugin=StoragePlugin.SQLITE3)
        writer.open()
        connections = [writer.add_connection(topic, msgtype, typestore=TYPESTORE,
                                             offered_qos_profiles=[_rosbags_qos(qos)])
                       for topic, msgtype, qos, _, _ in topics]
        for i in order:
            writer.write(connections[which[i]], times[i], raws[i])
        writer.close()
    else:
        raise ValueError(f'unknown rosbag2 storage {storage!r} (mcap or sqlite3)')


# ---------------------------------------------------------------- raw reading

@dataclass
class _Raw:
    """Raw messages of one bag, per topic: msgtype, log times (ns, int64) and CDR bytes;
    ``unread`` counts the messages of a topic not read (ROS 1, a type outside the contract)."""

    path: Path
    msgtypes: dict = field(default_factory=dict)
    times: dict = field(default_factory=dict)
    data: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    unread: dict = field(default_factory=dict)

    def add(self, topic, msgtype, times, data):
        """Append messages of ``topic``: their log times (ns) and CDR bytes, in file order."""
        if topic not in self.msgtypes:
            self.msgtypes[topic], self.data[topic] = msgtype, []
            self.times[topic] = np.zeros(0, dtype=np.int64)
        self.times[topic] = np.concatenate([self.times[topic], np.asarray(times, np.int64)])
        self.data[topic].extend(data)

    def count(self, topic):
        """Messages recorded on ``topic``, read or not."""
        return len(self.data[topic]) + self.unread.get(topic, 0)


def _storage_files(path):
    """Storage of a bag and its files: a rosbag2 folder (from metadata.yaml), a bare .mcap
    file or a ROS 1 .bag file."""
    path = Path(path)
    if path.is_file():
        if path.suffix == '.bag':
            return 'ros1', [path]
        if path.suffix != '.mcap':
            raise ValueError(f'{path}: not a rosbag2 folder, .mcap file or ROS 1 .bag file')
        return 'mcap', [path]
    meta = path / 'metadata.yaml'
    if not meta.is_file():
        raise ValueError(f'{path}: not a rosbag2 folder (no metadata.yaml), .mcap file or '
                         'ROS 1 .bag file')
    info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
    return info['storage_identifier'], [path / name for name in info['relative_file_paths']]


def _load_raw(path):
    storage, files = _storage_files(path)
    raw = _Raw(Path(path))
    if storage == 'mcap':
        for file in files:
            records = salvage_records(file)
            if records.damage:
                raw.warnings.append(records.damage)
            messages = records.messages
            ids, times = messages.channel_id, messages.log_time
            for cid in np.unique(ids).tolist():
                channel = records.channels[cid]
                schema = records.schemas.get(channel.schema_id)
                rows = np.flatnonzero(ids == cid)
                raw.add(channel.topic, schema.name if schema else '', times[rows],
                        [messages.data[i] for i in rows.tolist()])
    elif storage == 'sqlite3':
        found = {}
        with Reader(Path(path)) as reader:
            for conn, timestamp, data in reader.messages():
                entry = found.setdefault((conn.topic, conn.msgtype), ([], []))
                entry[0].append(timestamp)
                entry[1].append(data)
        for (topic, msgtype), (times, data) in found.items():
            raw.add(topic, msgtype, times, data)
    elif storage == 'ros1':
        _load_ros1(files[0], raw)
    else:
        raise ValueError(f'{path}: unsupported rosbag2 storage {storage!r}')
    return raw


# ---------------------------------------------------------------- ROS 1 bags

ROS1_CONVERTED = frozenset(t.type for t in contract.INPUTS + contract.MEASURED)
"""Message types whose ROS 1 messages are converted to CDR when read; messages of other
types are only counted (nothing reads them, and a camera topic would cost the most)."""


def _ros1_to_cdr(data, msgtype):
    """CDR bytes of a ROS 1 message of a contract type, b'' when it does not convert (a
    definition of another layout): the decoders then count it as of a wrong layout."""
    try:
        return bytes(TYPESTORE.ros1_to_cdr(data, msgtype))
    except SerdeError:
        return b''


def _load_ros1(path, raw):
    """The messages of a ROS 1 bag (format 2.0) into ``raw``: read with rosbags through its
    index; a bag rosbags refuses for its index (a recorder killed before writing it, a copy
    cut short) by a walk over its chunks (:func:`_walk_ros1`)."""
    try:
        reader = Ros1Reader(path)
        reader.open()
    except Ros1ReaderError as exc:
        with open(path, 'rb') as f:
            magic = f.read(13)
        if magic != b'#ROSBAG V2.0\n':
            raise ValueError(f'{path}: not a ROS 1 bag (format 2.0): {exc}') from None
        _walk_ros1(path, raw, exc)
        return
    found, count = {}, 0
    try:
        wanted = [c for c in reader.connections if c.msgtype in ROS1_CONVERTED]
        for c in reader.connections:
            if c.msgtype not in ROS1_CONVERTED:
                raw.add(c.topic, c.msgtype, [], [])
                raw.unread[c.topic] = raw.unread.get(c.topic, 0) + c.msgcount
        for conn, timestamp, data in reader.messages(wanted):
            entry = found.setdefault((conn.topic, conn.msgtype), ([], []))
            entry[0].append(timestamp)
            entry[1].append(_ros1_to_cdr(data, conn.msgtype))
            count += 1
    except (Ros1ReaderError, OSError, ValueError, EOFError, RuntimeError, KeyError,
            struct.error, AssertionError) as exc:
        # A chunk that does not decompress (lz4: RuntimeError) or parse (rosbags asserts a
        # record's time against its index): keep what came before it.
        raw.warnings.append(f'{path}: ROS 1 bag damaged after {count} messages ({exc}); '
                            'the messages before were read')
    finally:
        reader.close()
    for (topic, msgtype), (times, data) in found.items():
        raw.add(topic, msgtype, times, data)


_ROS1_OPS = {'msgdata': 2, 'chunk': 5, 'connection': 7}
"""ROS 1 record op codes the walk reads (bag format 2.0)."""
_DECOMPRESS = {'none': bytes, 'bz2': bz2.decompress, 'lz4': lz4.frame.decompress}


def _ros1_fields(buf):
    """The ``name=value`` fields of a ROS 1 record header (or connection data), as bytes."""
    fields, offset = {}, 0
    while offset + 4 <= len(buf):
        (length,) = struct.unpack_from('<I', buf, offset)
        name, _, value = bytes(buf[offset + 4:offset + 4 + length]).partition(b'=')
        fields[name.decode(errors='replace')] = value
        offset += 4 + length
    return fields


def _ros1_records(buf, offset):
    """(header fields, data, offset after) of the records of ``buf`` from ``offset``, up to
    the first that is cut off; then (None, None, offset of the cut record)."""
    while offset < len(buf):
        if offset + 4 > len(buf):
            yield None, None, offset
            return
        (head,) = struct.unpack_from('<I', buf, offset)
        start = offset + 8 + head
        if start > len(buf):
            yield None, None, offset
            return
        (size,) = struct.unpack_from('<I', buf, start - 4)
        if start + size > len(buf):
            yield None, None, offset
            return
        yield _ros1_fields(buf[offset + 4:start - 4]), buf[start:start + size], start + size
        offset = start + size


def _walk_ros1(path, raw, refusal):
    """The messages of a ROS 1 bag's complete chunks, in file order, without its index; a
    warning says why and what was lost."""
    buf = memoryview(path.read_bytes())
    connections, found, chunks = {}, {}, 0
    damage = None
    for fields, data, end in _ros1_records(buf, 13):
        if fields is None:
            damage = f'truncated at byte {len(buf)} (a record from byte {end} is cut off)'
            break
        try:
            op = fields['op'][0]
            if op == _ROS1_OPS['connection']:
                connections[struct.unpack('<I', fields['conn'])[0]] = fields, data
            if op != _ROS1_OPS['chunk']:
                continue
            compression = fields['compression'].decode(errors='replace')
            messages = []
            for inner, body, _ in _ros1_records(_DECOMPRESS[compression](data), 0):
                if inner is None:
                    raise ValueError('a record cut off inside the chunk')
                op = inner['op'][0]
                if op == _ROS1_OPS['connection']:
                    connections[struct.unpack('<I', inner['conn'])[0]] = inner, body
                elif op == _ROS1_OPS['msgdata']:
                    sec, nsec = struct.unpack('<II', inner['time'])
                    messages.append((struct.unpack('<I', inner['conn'])[0],
                                     sec * 1_000_000_000 + nsec, body))
        except (KeyError, IndexError, struct.error, OSError, ValueError, RuntimeError) as exc:
            damage = f'record at byte {end - len(data)} not readable ({exc!r})'
            break
        for conn, stamp, body in messages:
            entry = found.setdefault(conn, ([], []))
            entry[0].append(stamp)
            entry[1].append(body)
        chunks += 1
    for conn, (times, data) in found.items():
        if conn not in connections:
            continue
        fields, definition = connections[conn]
        topic = fields['topic'].decode(errors='replace')
        msgtype = normalize_msgtype(_ros1_fields(definition).get('type', b'').decode(
            errors='replace'))
        if msgtype in ROS1_CONVERTED:
            raw.add(topic, msgtype, times, [_ros1_to_cdr(d, msgtype) for d in data])
        else:
            raw.add(topic, msgtype, [], [])
            raw.unread[topic] = raw.unread.get(topic, 0) + len(data)
    raw.warnings.append(f'{path}: ROS 1 bag without a usable index (rosbags: {refusal})'
                        + (f'; {damage}' if damage else '')
                        + f'; the messages of the intact chunks ({chunks}) were read')


def iter_raw(paths):
    """Messages of several bags merged in log-time order.

    Parameters
    ----------
    paths : iterable of bag folders or .mcap files.

    Yields
    ------
    (topic, msgtype, timestamp_ns, rawdata) : the topic as recorded, the ROS type name, the
    log time (ns) and the CDR bytes.
    """
    keys, times, data = [], [], []
    for path in paths:
        raw = _load_raw(path)
        for topic, msgtype in raw.msgtypes.items():
            keys.extend([(topic, msgtype)] * len(raw.data[topic]))
            times.append(raw.times[topic])
            data.extend(raw.data[topic])
    if not keys:
        return
    times = np.concatenate(times)
    for i in np.argsort(times, kind='stable'):
        topic, msgtype = keys[i]
        yield topic, msgtype, int(times[i]), data[i]


# ---------------------------------------------------------------- decoding per topic
# Each function takes one input topic's messages in log-time order, decodes them
# (g25_io.cdr), warns of a message it cannot decode and returns the series of the others.

def _first(mask):
    return int(np.flatnonzero(mask)[0])


def _decoded(where, raws, doubles, warnings, frame=contract.DECK_FRAME):
    """Decode fixed-layout messages; warn of (and leave out) those of a wrong layout."""
    stamp, values, frames, keep = decode_stamped(raws, doubles)
    if not keep.all():
        warnings.append(f'{where}: {np.sum(~keep)} messages of a wrong layout dropped '
                        f'(first at message {_first(~keep)})')
    other = sorted(frames - {frame})
    if other:
        warnings.append(f'{where}: field header.frame_id: {other} instead of {frame!r}; '
                        f'samples used as if in {frame}')
    return stamp, values, keep


def _imu(where, raws, log_time, warnings, frame=contract.DECK_FRAME):
    stamp, values, keep = _decoded(where, raws, IMU_DOUBLES, warnings, frame)
    values = values[keep]
    orientation = values[:, 0:4].copy()
    orientation[values[:, 4] == -1] = 0.0  # a covariance starting with -1: absent
    return ImuSeries(stamp[keep], log_time[keep], values[:, 25:28], values[:, 13:16],
                     orientation, values[:, 16] != -1)


def _wind(where, raws, log_time, warnings):
    stamp, values, keep = _decoded(where, raws, VECTOR3_DOUBLES, warnings)
    return WindSeries(stamp[keep], log_time[keep], values[keep])


def _strain(where, raws, log_time, warnings):
    stamp, values, keep = _decoded(where, raws, VECTOR3_DOUBLES, warnings, contract.BASE_FRAME)
    return StrainSeries(stamp[keep], log_time[keep], values[keep])


def _joints(where, raws, log_time, warnings):
    stamp, values, given, refusal = decode_joint_states(raws)
    return JointSeries(stamp, log_time, values[0], values[1], values[2],
                       np.concatenate(given, axis=1), refusal)



# ---------------------------------------------------------------- reading

_INPUTS = {topic.name: (topic.type, attr, decode) for topic, attr, decode in (
    (contract.DECK_IMU, 'imu', _imu), (contract.JOINT_COMMANDS, 'joints', _joints),
    (contract.WIND, 'wind', _wind))}
"""Input topic (relative name): its message type, the `BagData` attribute and its decoder."""

_MEASURED = {topic.name: (topic.type, attr, decode) for topic, attr, decode in (
    (contract.MEASURED_BASE_STRAIN, 'base_strain', _strain),
    (contract.MEASURED_TIP_IMU, 'tip_imu', partial(_imu, frame=contract.TIP_FRAME)))}
"""Measured topics, as `_INPUTS`; optional: a bag without them is not warned of."""
_TOPICS = _INPUTS | _MEASURED
"""The topics a bag is read for; these a remap may read from another name."""


def _relative(topic):
    return topic.lstrip('/')


def check_remap(remap):
    """A remap ``{contract topic: recorded topic}`` checked, the contract names relative.

    Parameters
    ----------
    remap : dict or None. Keys: input or measured topics of the contract (``deck/imu``,
        ``gangway/joint_commands``, ``wind``, ``g25/measured/base_strain``,
        ``g25/measured/tip_imu``; a leading ``/`` is the same topic); values: the topic to
        read it from, as recorded (with or without the leading ``/``).

    Returns
    -------
    dict, empty for None.

    Raises
    ------
    ValueError
        Naming an unknown contract topic, one given twice, or an empty recorded name.
    """
    checked = {}
    for name, recorded in (remap or {}).items():
        topic = _relative(str(name))
        if topic not in _TOPICS:
            raise ValueError(f'{name!r} is not an input or measured topic of the contract '
                             f'({", ".join(_TOPICS)})')
        if topic in checked:
            raise ValueError(f'{topic} remapped twice')
        if not isinstance(recorded, str) or not _relative(recorded.strip()):
            raise ValueError(f'{topic}: no topic name to read it from (got {recorded!r})')
        checked[topic] = recorded.strip()
    return checked


def _read_as(remap):
    """{recorded name (relative): [contract topics read from it]} under a checked remap."""
    names = {}
    for topic in _TOPICS:
        names.setdefault(_relative(remap.get(topic, topic)), []).append(topic)
    return names


def _other_topics(raw, msgtype, remap):
    """Topics of ``raw`` with messages of ``msgtype`` that no contract topic reads or names:
    where a topic that is not found may have been recorded."""
    taken = set(_read_as(remap)) | {t.name for t in contract.ALL}
    return sorted(t for t, m in raw.msgtypes.items()
                  if m == msgtype and raw.count(t) and _relative(t) not in taken)


def read_bag(path, remap=None, topics=None):
    """Read one bag (a rosbag2 folder with MCAP or sqlite3 storage, a bare .mcap file or a
    ROS 1 .bag file).

    Parameters
    ----------
    path : the bag.
    remap : {contract topic: recorded topic} to read a contract topic from another name
        (:func:`check_remap`); the series, counts and warnings keep the contract's names.
    topics : the contract topics to decode (default every one); the others are neither
        decoded nor counted nor warned of.

    Returns
    -------
    BagData with the decoded `ImuSeries`, `JointSeries`, `WindSeries` (None if absent),
    the message counts per input topic and the warnings.

    Raises
    ------
    ValueError
        Naming the file, when it is not a bag or holds no usable sample of any input topic;
        naming the topic, for a bad remap.
    """
    remap = check_remap(remap)
    raw = _load_raw(path)
    data = BagData(paths=[str(path)], warnings=list(raw.warnings), remap=remap)
    for topic, (msgtype, attr, decode) in _TOPICS.items():
        if topics is not None and topic not in topics:
            continue
        name = remap.get(topic, topic)
        recorded = [t for t in raw.msgtypes if _relative(t) == _relative(name)]
        raws, times = [], [np.zeros(0, dtype=np.int64)]
        for t in recorded:
            if raw.msgtypes[t] != msgtype:
                data.warnings.append(f'{path}: topic {t}: message type {raw.msgtypes[t]} '
                                     f'instead of {msgtype}; {raw.count(t)} messages ignored')
                continue
            raws.extend(raw.data[t])
            times.append(raw.times[t])
        if topic in _MEASURED and not raws and topic not in remap:
            continue  # optional, unless asked for by name
        data.messages[topic] = len(raws)
        if not raws:
            others = _other_topics(raw, msgtype, remap)
            hint = (f' (topics of that type: {", ".join(others)}; '
                    f'--remap {topic}:={others[0]} reads one)') if others else ''
            data.warnings.append(f'{path}: no {msgtype} messages on topic {data.topic(topic)}'
                                 + hint)
            continue
        times = np.concatenate(times)
        if not np.all(times[1:] >= times[:-1]):  # recorded out of log-time order
            order = np.argsort(times, kind='stable')
            raws, times = [raws[i] for i in order], times[order]
        series = decode(f'{path}: topic {data.topic(topic)}', raws, times, data.warnings)
        if series.stamp_ns.size:
            setattr(data, attr, series)
    if data.imu is None and data.joints is None and data.wind is None:
        *others, last = _INPUTS
        raise ValueError(f'{path}: no usable {", ".join(others)} or {last} samples'
                         + ''.join(f'; {w}' for w in data.warnings))
    return data


def read_bags(paths, remap=None, topics=None):
    """Read several bags as one stream: `read_bag` each, in arrival order, with one remap
    (:func:`check_remap`; a bad one raises before any bag is read) and the same ``topics``.

    Bags are ordered by their first log time (then first stamp): the order a recorder wrote
    them in, which the stream rule then applies as one arrival sequence. A bag with nothing
    usable (not a bag, no usable sample) is skipped with a warning when another one is.

    Returns
    -------
    (merged, parts): ``merged`` a `BagData` of the paths used in order, the message counts
    summed and every warning, without series; ``parts`` the `BagData` of each bag used.

    Raises
    ------
    ValueError
        Of the first bag, when no bag is usable.
    """
    remap = check_remap(remap)
    parts, skipped = [], []
    for path in paths:
        try:
            parts.append(read_bag(path, remap, topics))
        except ValueError as exc:
            skipped.append(exc)
    if not parts:
        raise skipped[0]
    parts.sort(key=first_arrival)
    merged = BagData(paths=[p for b in parts for p in b.paths],
                     warnings=[f'{exc}; skipped' for exc in skipped]
                     + [w for b in parts for w in b.warnings], remap=remap)
    for topic in _INPUTS:
        if topics is None or topic in topics:
            merged.messages[topic] = sum(b.messages.get(topic, 0) for b in parts)
    return merged, parts


def first_arrival(bag):
    """(earliest log time, earliest stamp) (ns) of any series of a `BagData`."""
    series = [getattr(bag, a) for _, a, _ in _INPUTS.values() if getattr(bag, a) is not None]
    return (min(int(s.log_time_ns.min()) for s in series),
            min(int(s.stamp_ns.min()) for s in series))


def contract_raw(paths, remap=None):
    """The messages of several bags that reading them uses, on the contract's names.

    Parameters
    ----------
    paths : bags, as for :func:`iter_raw`.
    remap : {contract topic: recorded topic}, as for :func:`read_bags`.

    Yields
    ------
    (topic, timestamp_ns, rawdata) : in log-time order, each message recorded on the name an
    input or measured topic is read from (under ``remap``) with the contract's type, named
    by that contract topic (relative); a message another topic is remapped to as well comes
    once per such topic.
    """
    read_as = _read_as(check_remap(remap))
    for topic, msgtype, timestamp, rawdata in iter_raw(paths):
        for name in read_as.get(_relative(topic), ()):
            if _TOPICS[name][0] == msgtype:
                yield name, timestamp, rawdata
