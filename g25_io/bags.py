"""Read and write the simulator's rosbag2 bags (MCAP or sqlite3 storage, version 9 = Jazzy).

Reading returns structure-of-arrays series per input topic (CONTRACT.md): `ImuSeries`,
`JointSeries`, `WindSeries` in a `BagData`. The fixed-layout messages (Imu,
Vector3Stamped) are decoded many at once with numpy straight from their CDR bytes, equal
to rosbags' ``deserialize_cdr``; JointState (variable layout) too, grouped by layout.

Topics are matched in both forms a recorder may write: relative (``deck/imu``) and
absolute in the root namespace (``/deck/imu``); the writer here uses the absolute form.

Damage in a bag is reported, not raised: a truncated MCAP yields its intact records, a
missing topic, a wrong message type, non-finite samples, stamps going backwards each add a
line to ``BagData.warnings`` naming the topic, field and message index, and bad samples are
dropped. ValueError (naming the file) only when nothing usable is left.
"""
from dataclasses import dataclass, field
import struct
import sys
from pathlib import Path

import numpy as np
import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd
import lz4.frame

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
"""rosbags type store of ROS 2 Jazzy, for (de)serialising JointState and the reference."""

IMU_TYPE = 'sensor_msgs/msg/Imu'
JOINT_TYPE = 'sensor_msgs/msg/JointState'
VECTOR3_STAMPED_TYPE = 'geometry_msgs/msg/Vector3Stamped'

IMU_TOPIC = '/deck/imu'
JOINT_TOPIC = '/gangway/joint_commands'
WIND_TOPIC = '/wind'
FRAME_ID = 'deck'

JOINT_NAMES = ('luff', 'slew', 'telescope')
"""JointState names (CONTRACT.md), the column order of every joint array here."""

_INFINITE = QosTime(9223372036, 854775807)


def _qos(reliability, depth):
    return Qos(QosHistory.KEEP_LAST, depth, reliability, QosDurability.VOLATILE, _INFINITE,
               _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False)


SENSOR_QOS = _qos(QosReliability.BEST_EFFORT, 50)
"""Offered QoS of ``deck/imu``: sensor data, best effort, keep last 50 (CONTRACT.md)."""
RELIABLE_QOS = _qos(QosReliability.RELIABLE, 10)
"""Offered QoS of ``gangway/joint_commands`` and ``wind``: reliable, keep last 10."""

_IMU_DOUBLES = 37  # orientation 4, covariance 9, angular velocity 3, cov 9, linear acc 3, cov 9
_VECTOR3_DOUBLES = 3


@dataclass
class ImuSeries:
    """``deck/imu`` samples: header stamp (ns, int64, increasing), (n,3) linear acceleration
    (m/s^2, gravity included), (n,3) angular velocity (rad/s), (n,4) orientation x, y, z, w.
    An orientation marked absent (covariance -1) is zeros; an absent angular velocity is the
    last one given (zeros before any).
    """

    stamp_ns: np.ndarray
    linear_acceleration: np.ndarray
    angular_velocity: np.ndarray
    orientation: np.ndarray


@dataclass
class JointSeries:
    """``gangway/joint_commands`` samples: header stamp (ns, int64, increasing) and (n,3)
    position, velocity, effort with columns in ``JOINT_NAMES`` order (luff rad, slew rad,
    telescope m; velocity per s; effort N*m, N*m, N), NaN where a message does not carry it.
    """

    stamp_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass
class WindSeries:
    """``wind`` samples: header stamp (ns, int64, increasing), (n,3) velocity in deck (m/s)."""

    stamp_ns: np.ndarray
    velocity: np.ndarray


@dataclass
class BagData:
    """What `read_bag` / `read_bags` found.

    Attributes
    ----------
    paths : the bags read, in the order their series were concatenated.
    imu, joints, wind : the series, or None when the bag has no usable sample of the topic.
    messages : messages read per input topic (relative name), before dropping bad samples.
    warnings : one line per problem, naming the file, topic, field and message index.
    """

    paths: list
    imu: ImuSeries = None
    joints: JointSeries = None
    wind: WindSeries = None
    messages: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


# ---------------------------------------------------------------- writing

def write_bag(path, topics, storage='mcap'):
    """Write a rosbag2 bag (version 9) of serialized messages in time order.

    Parameters
    ----------
    path : output folder (must not exist); gets ``metadata.yaml`` and one storage file.
    topics : iterable of ``(topic, msgtype, qos, timestamps_ns, rawdata)``: the offered
        `Qos` of the topic, log times (ns, int array) and a list of CDR bytes of equal length.
    storage : ``'mcap'`` (chunks zstd-compressed) or ``'sqlite3'``.
    """
    plugin = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}[storage]
    writer = Writer(Path(path), version=9, storage_plugin=plugin)
    if plugin == StoragePlugin.MCAP:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    connections, times, raws = [], [], []
    for topic, msgtype, qos, stamps, data in topics:
        conn = writer.add_connection(topic, msgtype, typestore=TYPESTORE,
                                     offered_qos_profiles=[qos])
        connections.extend([conn] * len(data))
        times.append(np.asarray(stamps, dtype=np.int64))
        raws.extend(data)
    times = np.concatenate(times)
    for i in np.argsort(times, kind='stable'):
        writer.write(connections[i], int(times[i]), raws[i])
    writer.close()


# ---------------------------------------------------------------- raw reading

@dataclass
class _Raw:
    """Raw messages of one bag, per topic: msgtype, log times (ns) and CDR bytes."""

    path: Path
    msgtypes: dict = field(default_factory=dict)
    times: dict = field(default_factory=dict)
    data: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def add(self, topic, msgtype, timestamp, raw):
        if topic not in self.msgtypes:
            self.msgtypes[topic], self.times[topic], self.data[topic] = msgtype, [], []
        self.times[topic].append(timestamp)
        self.data[topic].append(raw)


def _storage_files(path):
    """Storage files of a bag folder (from metadata.yaml) or of a bare .mcap file."""
    path = Path(path)
    if path.is_file():
        if path.suffix != '.mcap':
            raise ValueError(f'{path}: not a rosbag2 folder or .mcap file')
        return 'mcap', [path]
    meta = path / 'metadata.yaml'
    if not meta.is_file():
        raise ValueError(f'{path}: not a rosbag2 folder (no metadata.yaml) or .mcap file')
    info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
    return info['storage_identifier'], [path / name for name in info['relative_file_paths']]


def _load_raw(path):
    storage, files = _storage_files(path)
    raw = _Raw(Path(path))
    if storage == 'mcap':
        for file in files:
            _scan_mcap(file, raw)
    elif storage == 'sqlite3':
        with Reader(Path(path)) as reader:
            for conn, timestamp, data in reader.messages():
                raw.add(conn.topic, conn.msgtype, timestamp, data)
    else:
        raise ValueError(f'{path}: unsupported rosbag2 storage {storage!r}')
    return raw


_RECORD = struct.Struct('<BQ')
_MESSAGE = struct.Struct('<HIQ')
_CHUNK = struct.Struct('<QQQI')
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_MAGIC = b'\x89MCAP0\r\n'
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_DATA_END = 0x03, 0x04, 0x05, 0x06, 0x0F
_DECOMPRESS = {'': bytes, 'zstd': zstd.decompress, 'lz4': lz4.frame.decompress}


def _string(buf, offset):
    """A uint32-length-prefixed UTF-8 string at ``offset`` and the offset after it."""
    (length,) = _U32.unpack_from(buf, offset)
    return bytes(buf[offset + 4:offset + 4 + length]).decode(), offset + 4 + length


def _scan_records(buf, offset, end, raw, schemas, channels):
    """Walk MCAP records in ``buf[offset:end]``, adding messages to ``raw``.

    Returns the offset where the walk stopped (``end`` unless a record is cut off or the
    data section ends).
    """
    while offset + 9 <= end:
        opcode, length = _RECORD.unpack_from(buf, offset)
        body, stop = offset + 9, offset + 9 + length
        if stop > end:
            return offset
        if opcode == _OP_MESSAGE:
            channel, _, log_time = _MESSAGE.unpack_from(buf, body)
            topic, msgtype = channels[channel]
            raw.add(topic, msgtype, log_time, buf[body + 22:stop])
        elif opcode == _OP_CHANNEL:
            channel, schema = struct.unpack_from('<HH', buf, body)
            topic, _ = _string(buf, body + 4)
            channels[channel] = (topic, schemas.get(schema, ''))
        elif opcode == _OP_SCHEMA:
            (schema,) = _U16.unpack_from(buf, body)
            schemas[schema], _ = _string(buf, body + 2)
        elif opcode == _OP_CHUNK:
            _, _, size, _ = _CHUNK.unpack_from(buf, body)
            compression, at = _string(buf, body + 28)
            (clen,) = _U64.unpack_from(buf, at)
            chunk = _DECOMPRESS[compression](bytes(buf[at + 8:at + 8 + clen]))
            if len(chunk) != size or _scan_records(chunk, 0, size, raw, schemas, channels) != size:
                raise ValueError('a chunk does not decode to its stated size')
        elif opcode == _OP_DATA_END:
            return end
        offset = stop
    return offset


def _scan_mcap(file, raw):
    """Read every intact message of an MCAP file into ``raw``, in file order.

    A plain walk over the records: no summary section is needed, so a file cut off at any
    byte gives the messages of its intact chunks and a warning.
    """
    buf = memoryview(Path(file).read_bytes())
    if bytes(buf[:8]) != _MAGIC:
        raise ValueError(f'{file}: not an MCAP file (bad magic)')
    offset = 8
    try:
        offset = _scan_records(buf, 8, len(buf), raw, {}, {})
    except (ValueError, KeyError, struct.error, zstd.ZstdError, RuntimeError) as exc:
        raw.warnings.append(f'{file}: damaged record after byte {offset}: {exc}; '
                            'messages from there on are lost')
        return
    if offset < len(buf):
        raw.warnings.append(f'{file}: truncated at byte {len(buf)} (a record from byte {offset} '
                            'is cut off); the messages of the intact chunks were read')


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
            times.append(np.asarray(raw.times[topic], dtype=np.int64))
            data.extend(raw.data[topic])
    if not keys:
        return
    times = np.concatenate(times)
    for i in np.argsort(times, kind='stable'):
        topic, msgtype = keys[i]
        yield topic, msgtype, int(times[i]), data[i]


# ---------------------------------------------------------------- CDR decoding

def decode_stamped(raws, doubles):
    """Decode messages ``Header header`` + ``doubles`` float64 from CDR bytes, vectorised.

    A message is the 4-byte encapsulation header (CDR little or big endian), stamp sec
    int32 and nanosec uint32, frame_id (uint32 length including the NUL, the bytes), then
    padding to 8 (counted from after the encapsulation header) and the float64s. Messages
    are grouped by length; in a group every row has the same layout.

    Parameters
    ----------
    raws : list of bytes.
    doubles : number of float64 after the header (37 for Imu, 3 for Vector3Stamped).

    Returns
    -------
    stamp_ns : int64 (n,); values : float64 (n, doubles), NaN where undecodable;
    frame_ids : set of the frame_id strings; ok : bool (n,), False for messages of a wrong
    layout.
    """
    n = len(raws)
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=n)
    stamp = np.zeros(n, dtype=np.int64)
    values = np.full((n, doubles), np.nan)
    frames = set()
    ok = np.zeros(n, dtype=bool)
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        start = int(length) - 8 * doubles
        if start < 17:
            continue
        block = np.frombuffer(b''.join([raws[i] for i in rows]), np.uint8).reshape(-1, length)
        for kind, order in ((1, '<'), (0, '>')):
            mine = (block[:, 0] == 0) & (block[:, 1] == kind)
            sub = block if mine.all() else block[mine]  # (no copy in the usual case)
            strlen = sub[:, 12:16].copy().view(order + 'u4')[:, 0].astype(np.int64)
            fits = (4 + (12 + strlen + 7) // 8 * 8 == start) & (strlen >= 1)
            idx = rows[mine][fits]
            sub = sub if fits.all() else sub[fits]
            sec = sub[:, 4:8].copy().view(order + 'i4')[:, 0].astype(np.int64)
            nsec = sub[:, 8:12].copy().view(order + 'u4')[:, 0].astype(np.int64)
            stamp[idx] = sec * 1_000_000_000 + nsec
            values[idx] = sub[:, start:].copy().view(order + 'f8')
            ok[idx] = True
            frames.update(_frame_ids(sub[:, 16:start]))
    return stamp, values, frames, ok


def encode_stamped(stamp_ns, values, frame_id):
    """CDR bytes (little endian) of ``Header header`` + float64s, the inverse of `decode_stamped`.

    Parameters
    ----------
    stamp_ns : int (n,) header stamps (ns); values : float64 (n, doubles); frame_id : str.

    Returns
    -------
    list of bytes, one message per row (e.g. geometry_msgs/Vector3Stamped for 3 doubles).
    """
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
    values = np.ascontiguousarray(values, dtype='<f8')
    n, doubles = values.shape
    name = frame_id.encode() + b'\0'
    start = 4 + (12 + len(name) + 7) // 8 * 8
    block = np.zeros((n, start + 8 * doubles), dtype=np.uint8)
    block[:, 1] = 1  # CDR_LE encapsulation
    block[:, 4:8] = (stamp_ns // 1_000_000_000).astype('<i4').view(np.uint8).reshape(n, 4)
    block[:, 8:12] = (stamp_ns % 1_000_000_000).astype('<u4').view(np.uint8).reshape(n, 4)
    block[:, 12:16] = np.frombuffer(np.array(len(name), '<u4').tobytes(), np.uint8)
    block[:, 16:16 + len(name)] = np.frombuffer(name, np.uint8)
    block[:, start:] = values.view(np.uint8).reshape(n, 8 * doubles)
    return [row.tobytes() for row in block]


def _frame_ids(field_bytes):
    """Distinct frame_id strings in rows of (NUL-terminated, padded) frame_id bytes."""
    if field_bytes.shape[0] == 0:
        return set()
    rows = field_bytes if not (field_bytes == field_bytes[0]).all() else field_bytes[:1]
    return {bytes(r).split(b'\0', 1)[0].decode(errors='replace') for r in np.unique(rows, axis=0)}


def _joint_layout(raw):
    """Layout of one JointState CDR message, or None if it does not parse.

    Returns (byte order, names, [(offset, count)] of position, velocity and effort float64s,
    end offset). CDR alignment counts from after the 4-byte encapsulation header.
    """
    if len(raw) < 16 or raw[0] != 0 or raw[1] not in (0, 1):
        return None
    order = '<' if raw[1] == 1 else '>'
    u32 = struct.Struct(order + 'I')

    def align(offset, size):
        return 4 + (offset - 4 + size - 1) // size * size
    try:
        (length,) = u32.unpack_from(raw, 12)
        offset = align(16 + length, 4)
        (count,) = u32.unpack_from(raw, offset)
        offset += 4
        names = []
        for _ in range(count):
            offset = align(offset, 4)
            (length,) = u32.unpack_from(raw, offset)
            if length < 1 or offset + 4 + length > len(raw):
                return None
            names.append(bytes(raw[offset + 4:offset + 3 + length]).decode())
            offset += 4 + length
        fields = []
        for _ in range(3):
            offset = align(offset, 4)
            (count,) = u32.unpack_from(raw, offset)
            offset += 4
            if count:
                offset = align(offset, 8)
            fields.append((offset, count))
            offset += 8 * count
    except (struct.error, UnicodeDecodeError):
        return None
    return (order, names, fields, offset) if offset <= len(raw) else None


def decode_joint_states(raws):
    """Decode JointState CDR bytes into (n,3) arrays in ``JOINT_NAMES`` order, vectorised.

    Messages are grouped by length; a group whose bytes outside the stamp and the float64
    arrays equal those of its first message (same names, same counts) shares its layout and
    is decoded at once with numpy; the others form groups of their own. Equal to rosbags'
    ``deserialize_cdr`` (test/test_bagio.py).

    Returns
    -------
    stamp_ns int64 (n,); values float64 (3, n, 3): position, velocity, effort, NaN where a
    message does not carry them; given bool (3, n, 3): where a message carries a value;
    unknown : {joint name that is not ours: indices of the messages naming it}; malformed :
    indices of messages whose
    position/velocity/effort lengths do not match their names, or that do not parse.
    """
    n = len(raws)
    stamp = np.zeros(n, dtype=np.int64)
    values = np.full((3, n, 3), np.nan)
    given = np.zeros((3, n, 3), dtype=bool)
    unknown, malformed = {}, []
    column = {name: i for i, name in enumerate(JOINT_NAMES)}
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=n)
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        block = np.frombuffer(b''.join([raws[i] for i in rows]), np.uint8).reshape(-1, length)
        while rows.size:
            layout = _joint_layout(block[0].tobytes())
            if layout is None or layout[3] != length:
                malformed.append(int(rows[0]))
                rows, block = rows[1:], block[1:]
                continue
            order, names, fields, _ = layout
            structure = np.ones(int(length), dtype=bool)
            structure[4:12] = False
            for offset, count in fields:
                structure[offset:offset + 8 * count] = False
            same = (block[:, structure] == block[0, structure]).all(axis=1)
            idx, sub = rows[same], block[same]
            rows, block = rows[~same], block[~same]
            counts = [count for _, count in fields]
            if counts[0] != len(names) or any(c not in (0, len(names)) for c in counts[1:]):
                malformed.extend(idx.tolist())
                continue
            sec = sub[:, 4:8].copy().view(order + 'i4')[:, 0].astype(np.int64)
            nsec = sub[:, 8:12].copy().view(order + 'u4')[:, 0].astype(np.int64)
            stamp[idx] = sec * 1_000_000_000 + nsec
            for name in names:
                if name not in column:
                    unknown.setdefault(name, []).extend(idx.tolist())
            for k, (offset, count) in enumerate(fields):
                if not count:
                    continue
                doubles = sub[:, offset:offset + 8 * count].copy().view(order + 'f8')
                for j, name in enumerate(names):
                    if name in column:
                        values[k, idx, column[name]] = doubles[:, j]
                        given[k, idx, column[name]] = True
    malformed.sort()
    return stamp, values, given, unknown, malformed


# ---------------------------------------------------------------- checking

def _relative(topic):
    return topic.lstrip('/')


def _first(mask):
    return int(np.flatnonzero(mask)[0])


def _keep_finite(where, fields, keep, warnings):
    """Clear ``keep`` where any of the named (n,k) arrays has a non-finite value; warn."""
    for name, values in fields.items():
        bad = keep & ~np.isfinite(values).all(axis=1)
        if bad.any():
            warnings.append(f'{where}: field {name}: {bad.sum()} non-finite samples dropped '
                            f'(first at message {_first(bad)})')
            keep &= ~bad


def _keep_increasing(where, stamp, keep, warnings):
    """Clear ``keep`` where a kept stamp is not later than every kept stamp before it."""
    kept = np.flatnonzero(keep)
    s = stamp[kept]
    previous = np.maximum.accumulate(np.concatenate([[np.iinfo(np.int64).min], s[:-1]]))
    back = kept[s <= previous]
    if back.size:
        warnings.append(f'{where}: field header.stamp: {back.size} samples not later than an '
                        f'earlier one dropped (first at message {back[0]})')
        keep[back] = False


def _check_frame(where, frames, warnings):
    other = sorted(frames - {FRAME_ID})
    if other:
        warnings.append(f'{where}: field header.frame_id: {other} instead of {FRAME_ID!r}; '
                        'samples used as if in deck')


def _imu(where, raws, warnings):
    stamp, values, frames, keep = decode_stamped(raws, _IMU_DOUBLES)
    if not keep.all():
        warnings.append(f'{where}: {np.sum(~keep)} messages of a wrong layout dropped '
                        f'(first at message {_first(~keep)})')
    fields = {'orientation': values[:, 0:4], 'angular_velocity': values[:, 13:16],
              'linear_acceleration': values[:, 25:28]}
    _keep_finite(where, fields, keep, warnings)
    _keep_increasing(where, stamp, keep, warnings)
    _check_frame(where, frames, warnings)
    orientation, omega = fields['orientation'][keep], fields['angular_velocity'][keep]
    # A covariance starting with -1 marks the field absent (sensor_msgs/Imu): no orientation
    # is all zeros; no angular velocity holds the last one given, as the simulator node does.
    orientation[values[keep, 4] == -1] = 0.0
    given = values[keep, 16] != -1
    last_given = np.maximum.accumulate(np.where(given, np.arange(given.size), -1))
    omega = np.where((last_given >= 0)[:, None], omega[np.maximum(last_given, 0)], 0.0)
    return ImuSeries(stamp[keep], fields['linear_acceleration'][keep], omega, orientation)


def _wind(where, raws, warnings):
    stamp, values, frames, keep = decode_stamped(raws, _VECTOR3_DOUBLES)
    if not keep.all():
        warnings.append(f'{where}: {np.sum(~keep)} messages of a wrong layout dropped '
                        f'(first at message {_first(~keep)})')
    _keep_finite(where, {'vector': values}, keep, warnings)
    _keep_increasing(where, stamp, keep, warnings)
    _check_frame(where, frames, warnings)
    return WindSeries(stamp[keep], values[keep])


def _joints(where, raws, warnings):
    stamp, values, given, unknown, malformed = decode_joint_states(raws)
    keep = np.ones(len(raws), dtype=bool)
    # A command the simulator node would refuse whole is left out whole, so that replay and
    # the node see the same commands.
    if unknown:
        rows = sorted(set().union(*unknown.values()))
        warnings.append(f'{where}: field name: {len(rows)} messages naming unknown joints '
                        f'{sorted(unknown)} refused (first at message {rows[0]})')
        keep[rows] = False
    if malformed:
        warnings.append(f'{where}: {len(malformed)} messages whose position/velocity/effort '
                        f'do not match name dropped (first at message {malformed[0]})')
        keep[malformed] = False
    for name, v, g in zip(('position', 'velocity', 'effort'), values, given):
        bad = keep & (g & ~np.isfinite(v)).any(axis=1)
        if bad.any():
            warnings.append(f'{where}: field {name}: {bad.sum()} messages with a non-finite '
                            f'value refused (first at message {_first(bad)})')
            keep &= ~bad
    absent = keep & np.isnan(values[0]).all(axis=1)
    if absent.any():
        warnings.append(f'{where}: field position: {absent.sum()} messages without a position '
                        f'of {JOINT_NAMES} dropped (first at message {_first(absent)})')
        keep &= ~absent
    _keep_increasing(where, stamp, keep, warnings)
    return JointSeries(stamp[keep], values[0][keep], values[1][keep], values[2][keep])


_INPUTS = {_relative(IMU_TOPIC): (IMU_TYPE, 'imu', _imu),
           _relative(JOINT_TOPIC): (JOINT_TYPE, 'joints', _joints),
           _relative(WIND_TOPIC): (VECTOR3_STAMPED_TYPE, 'wind', _wind)}


def read_bag(path):
    """Read one bag (a rosbag2 folder with MCAP or sqlite3 storage, or a bare .mcap file).

    Returns
    -------
    BagData with the decoded `ImuSeries`, `JointSeries`, `WindSeries` (None if absent),
    the message counts per input topic and the warnings.

    Raises
    ------
    ValueError
        Naming the file, when it is not a bag or holds no usable sample of any input topic.
    """
    raw = _load_raw(path)
    data = BagData(paths=[str(path)], warnings=list(raw.warnings))
    for topic, (msgtype, attr, decode) in _INPUTS.items():
        recorded = [t for t in raw.msgtypes if _relative(t) == topic]
        raws, times = [], []
        for t in recorded:
            if raw.msgtypes[t] != msgtype:
                data.warnings.append(f'{path}: topic {t}: message type {raw.msgtypes[t]} '
                                     f'instead of {msgtype}; {len(raw.data[t])} messages ignored')
                continue
            raws.extend(raw.data[t])
            times.extend(raw.times[t])
        data.messages[topic] = len(raws)
        if not raws:
            data.warnings.append(f'{path}: no {msgtype} messages on topic {topic}')
            continue
        times = np.asarray(times, dtype=np.int64)
        if not np.all(times[1:] >= times[:-1]):  # recorded out of log-time order
            raws = [raws[i] for i in np.argsort(times, kind='stable')]
        series = decode(f'{path}: topic {topic}', raws, data.warnings)
        if series.stamp_ns.size:
            setattr(data, attr, series)
    if data.imu is None and data.joints is None and data.wind is None:
        raise ValueError(f'{path}: no usable deck/imu, gangway/joint_commands or wind samples'
                         + ''.join(f'; {w}' for w in data.warnings))
    return data


def read_bags(paths):
    """Read several bags as one record: `read_bag` each, concatenated in time order.

    Bags are ordered by their first stamp; samples of a later bag that are not later than
    the earlier bags' last stamp are dropped with a warning, as within a bag. A bag with
    nothing usable (not a bag, no usable sample) is skipped with a warning when another one
    is usable.

    Returns
    -------
    BagData over all bags; ``paths`` in the order used, ``messages`` summed.

    Raises
    ------
    ValueError
        Of the first bag, when no bag is usable.
    """
    bags, skipped = [], []
    for path in paths:
        try:
            bags.append(read_bag(path))
        except ValueError as exc:
            skipped.append(exc)
    if not bags:
        raise skipped[0]
    bags.sort(key=_first_stamp)
    merged = BagData(paths=[p for b in bags for p in b.paths],
                     warnings=[f'{exc}; skipped' for exc in skipped]
                     + [w for b in bags for w in b.warnings])
    for topic, (_, attr, _) in _INPUTS.items():
        merged.messages[topic] = sum(b.messages.get(topic, 0) for b in bags)
        parts = [getattr(b, attr) for b in bags if getattr(b, attr) is not None]
        if not parts:
            continue
        series = type(parts[0])(*(np.concatenate([getattr(p, f) for p in parts])
                                  for f in parts[0].__dataclass_fields__))
        keep = np.ones(series.stamp_ns.size, dtype=bool)
        _keep_increasing(f'topic {topic} across bags', series.stamp_ns, keep, merged.warnings)
        setattr(merged, attr, type(series)(*(getattr(series, f)[keep]
                                             for f in series.__dataclass_fields__)))
    return merged


def _first_stamp(bag):
    """Earliest header stamp (ns) of any series of a `BagData`."""
    return min(getattr(bag, a).stamp_ns[0] for _, a, _ in _INPUTS.values()
               if getattr(bag, a) is not None)
