"""Test helper: ROS 1 bags of given messages, written with rosbags' ROS 1 writer and ROS 1 type
store (Noetic), independently of the reader under test (``g25_io.bags``, which converts ROS 1
bytes to CDR)."""
import dataclasses

from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from g25_io.mcap import TYPESTORE

NOETIC = get_typestore(Stores.ROS1_NOETIC)


def ros1_message(msg, seq):
    """The ROS 1 (Noetic) message of a deserialized ROS 2 message of the same fields: the
    one field ROS 1 has more, ``std_msgs/Header.seq``, is ``seq``."""
    cls = NOETIC.types[msg.__msgtype__]
    values = {}
    for f in dataclasses.fields(cls):
        value = getattr(msg, f.name, seq)
        values[f.name] = ros1_message(value, seq) if hasattr(value, '__msgtype__') else value
    return cls(**values)


def write_ros1(path, messages, compression=None):
    """A ROS 1 bag of ``(topic, msgtype, log time ns, CDR bytes)`` messages in log-time order,
    each re-serialized as ROS 1 with a header ``seq`` counting per topic; ``compression``
    ``'bz2'``, ``'lz4'`` or None (plain chunks). Returns ``path``."""
    writer = Writer(path)
    if compression:
        writer.set_compression(Writer.CompressionFormat[compression.upper()])
    writer.open()
    connections, seq = {}, {}
    for topic, msgtype, log_time, raw in messages:
        if topic not in connections:
            connections[topic] = writer.add_connection(topic, msgtype, typestore=NOETIC)
        seq[topic] = seq.get(topic, -1) + 1
        msg = ros1_message(TYPESTORE.deserialize_cdr(raw, msgtype), seq[topic])
        writer.write(connections[topic], log_time, NOETIC.serialize_ros1(msg, msgtype))
    writer.close()
    return path
