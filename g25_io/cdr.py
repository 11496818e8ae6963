"""CDR decoding and encoding of the contract's messages, many at once, with numpy.

The fixed-layout messages (``Header header`` + float64s: sensor_msgs/Imu,
geometry_msgs/Vector3Stamped) are decoded and encoded straight from and to their CDR bytes;
JointState (variable layout) is decoded grouped by layout. Equal to rosbags'
``deserialize_cdr`` / ``serialize_cdr`` (test/test_bagio.py). Nothing here checks values:
a message that does not parse is marked, not dropped.
"""
import struct

import numpy as np

from g25_dynamics import inputs

IMU_DOUBLES = 37
"""float64s of sensor_msgs/Imu after the header: orientation 4 and its covariance 9, angular
velocity 3 and covariance 9, linear acceleration 3 and covariance 9."""
VECTOR3_DOUBLES = 3
"""float64s of geometry_msgs/Vector3Stamped after the header."""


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
    """Decode JointState CDR bytes into (n,3) arrays in joint order (luff, slew, telescope), vectorised.

    Messages are grouped by length; a group whose bytes outside the stamp and the float64
    arrays equal those of its first message (same names, same counts) shares its layout and
    is decoded at once with numpy; the others form groups of their own. Equal to rosbags'
    ``deserialize_cdr`` (test/test_bagio.py).

    Returns
    -------
    stamp_ns int64 (n,); values float64 (3, n, 3): position, velocity, effort, NaN where a
    message does not carry them; given bool (3, n, 3): where a message carries a value;
    refusal int64 (n,): 0, or the reason code (``g25_dynamics.inputs``) of a command the
    input rule refuses for its names or counts (:func:`g25_dynamics.inputs.joint_columns`:
    unknown, repeated or no names; position/velocity/effort lengths that do not match the
    names) or that does not parse (malformed).
    """
    n = len(raws)
    stamp = np.zeros(n, dtype=np.int64)
    values = np.full((3, n, 3), np.nan)
    given = np.zeros((3, n, 3), dtype=bool)
    refusal = np.zeros(n, dtype=np.int64)
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=n)
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        if length == 0:  # an empty message (e.g. a ROS 1 one that did not convert)
            refusal[rows] = inputs.MALFORMED
            continue
        block = np.frombuffer(b''.join([raws[i] for i in rows]), np.uint8).reshape(-1, length)
        while rows.size:
            layout = _joint_layout(block[0].tobytes())
            if layout is None or layout[3] != length:
                refusal[rows[0]] = inputs.MALFORMED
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
            sec = sub[:, 4:8].copy().view(order + 'i4')[:, 0].astype(np.int64)
            nsec = sub[:, 8:12].copy().view(order + 'u4')[:, 0].astype(np.int64)
            stamp[idx] = sec * 1_000_000_000 + nsec
            counts = [count for _, count in fields]
            try:
                columns = inputs.joint_columns(names)
            except inputs.Refusal as exc:
                refusal[idx] = inputs.REASONS.index(exc.reason) + 1
                continue
            if counts[0] != len(names) or any(c not in (0, len(names)) for c in counts[1:]):
                refusal[idx] = inputs.MALFORMED
                continue
            for k, (offset, count) in enumerate(fields):
                if count:
                    values[k, idx[:, None], columns] = \
                        sub[:, offset:offset + 8 * count].copy().view(order + 'f8')
                    given[k, idx[:, None], columns] = True
    return stamp, values, given, refusal
