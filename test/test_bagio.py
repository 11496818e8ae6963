"""Bag reading: numpy CDR decode against rosbags, both storages, ROS 1 bags, remapped topics,
damaged bags."""
from pathlib import Path
import shutil

import numpy as np
import pytest

from g25_dynamics import inputs, kernel
from g25_dynamics.joints import JOINT_NAMES
from g25_io import bags, contract, mcap, seatrial
from g25_io.cdr import IMU_DOUBLES, VECTOR3_DOUBLES, decode_joint_states, decode_stamped
from g25_io.mcap import TYPESTORE
from g25_monitor.nodes import simulator_node
from ros1_bags import write_ros1

TYPES = TYPESTORE.types
IMU_TYPE, JOINT_TYPE, WIND_TYPE = (t.type for t in contract.INPUTS)
IMU_TOPIC, JOINT_TOPIC = '/' + contract.DECK_IMU.name, '/' + contract.JOINT_COMMANDS.name
STORAGES = ('mcap', 'sqlite3')
T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope='module')
def trial_bags(tmp_path_factory):
    spec = seatrial.TrialSpec(duration_s=121.0, seed=11)
    root = tmp_path_factory.mktemp('trial')
    trials = {s: seatrial.write_trial(root / s, spec, s) for s in STORAGES}
    return root, spec, trials


def _header(stamp_ns, frame='deck'):
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return TYPES['std_msgs/msg/Header'](TYPES['builtin_interfaces/msg/Time'](sec, nsec), frame)


def _imu_msg(stamp_ns, accel, frame='deck'):
    v3, q = TYPES['geometry_msgs/msg/Vector3'], TYPES['geometry_msgs/msg/Quaternion']
    return TYPES[IMU_TYPE](_header(stamp_ns, frame), q(0.0, 0.0, 0.0, 1.0), np.zeros(9),
                                 v3(0.01, 0.02, 0.03), np.zeros(9), v3(*accel), np.zeros(9))


def _imu_topic(stamps, accels, topic=IMU_TOPIC, frame='deck'):
    raws = [TYPESTORE.serialize_cdr(_imu_msg(s, a, frame), IMU_TYPE)
            for s, a in zip(stamps, accels)]
    return topic, IMU_TYPE, contract.DECK_IMU.qos, np.asarray(stamps), raws


def _joint_topic(stamps, names, positions, velocities=()):
    raws = [TYPESTORE.serialize_cdr(TYPES[JOINT_TYPE](
        _header(s), list(names), np.asarray(p, float), np.asarray(velocities, float),
        np.zeros(0)), JOINT_TYPE) for s, p in zip(stamps, positions)]
    return JOINT_TOPIC, JOINT_TYPE, contract.JOINT_COMMANDS.qos, np.asarray(stamps), raws


def _stamps(n, rate_hz=200.0):
    return T0 + (np.arange(n) * 1e9 / rate_hz).astype(np.int64)


def _still(n):
    return [(0.0, 0.0, 9.81)] * n


@pytest.mark.parametrize('storage', STORAGES)
def test_generated_bag_reads_back_exactly(trial_bags, storage):
    root, spec, trials = trial_bags
    trial, data = trials[storage], bags.read_bag(root / storage)
    assert data.warnings == []
    assert data.messages == {'deck/imu': trial['imu_t'].size,
                             'gangway/joint_commands': trial['joints_t'].size,
                             'wind': trial['wind_t'].size}
    np.testing.assert_array_equal(data.imu.linear_acceleration, trial['linear_acceleration'])
    np.testing.assert_array_equal(data.imu.angular_velocity, trial['angular_velocity'])
    np.testing.assert_array_equal(data.imu.orientation, trial['orientation'])
    np.testing.assert_array_equal(
        data.imu.stamp_ns, spec.start_ns + np.round(trial['imu_t'] * 1e9).astype(np.int64))
    np.testing.assert_array_equal(data.joints.position, trial['position'])
    np.testing.assert_array_equal(data.joints.velocity, trial['velocity'])
    assert np.isnan(data.joints.effort).all()
    np.testing.assert_array_equal(data.wind.velocity, trial['wind'])
    assert data.imu.stamp_ns.dtype == np.int64 and (np.diff(data.imu.stamp_ns) > 0).all()
    # The generator logs every message at its stamp.
    for series in (data.imu, data.joints, data.wind):
        assert series.log_time_ns.dtype == np.int64
        np.testing.assert_array_equal(series.log_time_ns, series.stamp_ns)


@pytest.mark.parametrize('storage', STORAGES)
def test_numpy_decode_equals_rosbags(trial_bags, storage):
    root, _, _ = trial_bags
    by_type = {}
    for topic, msgtype, timestamp, raw in bags.iter_raw([root / storage]):
        by_type.setdefault(msgtype, []).append(raw)
    imu = [TYPESTORE.deserialize_cdr(r, IMU_TYPE) for r in by_type[IMU_TYPE]]
    stamp, values, frames, ok = decode_stamped(by_type[IMU_TYPE], IMU_DOUBLES)
    assert ok.all() and frames == {'deck'}
    np.testing.assert_array_equal(
        stamp, [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in imu])
    np.testing.assert_array_equal(values[:, 0:4], [[m.orientation.x, m.orientation.y,
                                                    m.orientation.z, m.orientation.w]
                                                   for m in imu])
    np.testing.assert_array_equal(values[:, 4:13], [m.orientation_covariance for m in imu])
    np.testing.assert_array_equal(values[:, 13:16], [[m.angular_velocity.x, m.angular_velocity.y,
                                                      m.angular_velocity.z] for m in imu])
    np.testing.assert_array_equal(values[:, 25:28], [
        [m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for m in imu])
    np.testing.assert_array_equal(values[:, 28:37], [m.linear_acceleration_covariance
                                                     for m in imu])
    wind = [TYPESTORE.deserialize_cdr(r, WIND_TYPE)
            for r in by_type[WIND_TYPE]]
    _, values, _, ok = decode_stamped(by_type[WIND_TYPE], VECTOR3_DOUBLES)
    assert ok.all()
    np.testing.assert_array_equal(values, [[m.vector.x, m.vector.y, m.vector.z] for m in wind])


def test_decode_handles_big_endian_and_other_frame_lengths():
    msgs = [_imu_msg(T0 + i, (i, -i, 9.81), frame) for i, frame in
            enumerate(['deck', 'd', 'a_longer_frame_id', '', 'deck'])]
    raws = [TYPESTORE.serialize_cdr(m, IMU_TYPE, little_endian=i % 2 == 0)
            for i, m in enumerate(msgs)]
    stamp, values, frames, ok = decode_stamped(raws, IMU_DOUBLES)
    assert ok.all() and frames == {'deck', 'd', 'a_longer_frame_id', ''}
    np.testing.assert_array_equal(stamp, T0 + np.arange(5))
    np.testing.assert_array_equal(values[:, 25:28], [[i, -i, 9.81] for i in range(5)])


def test_decode_rejects_a_wrong_layout():
    raws = [TYPESTORE.serialize_cdr(_imu_msg(T0, (0, 0, 9.81)), IMU_TYPE)]
    raws.append(bytes(raws[0])[:-8] + b'\0' * 16)
    _, values, _, ok = decode_stamped(raws, IMU_DOUBLES)
    assert ok.tolist() == [True, False] and np.isnan(values[1]).all()


def test_bare_mcap_file_and_relative_topic_names(tmp_path):
    bag = tmp_path / 'rel'
    bags.write_bag(bag, [_imu_topic(_stamps(50), _still(50), topic='deck/imu')], 'mcap')
    data = bags.read_bag(next(bag.glob('*.mcap')))
    assert data.imu.stamp_ns.size == 50 and data.messages['deck/imu'] == 50
    assert any('gangway/joint_commands' in w for w in data.warnings)
    assert any('wind' in w for w in data.warnings)


@pytest.mark.parametrize('storage', STORAGES)
def test_bag_without_joint_topic(tmp_path, storage):
    bags.write_bag(tmp_path / 'b', [_imu_topic(_stamps(20), _still(20))], storage)
    data = bags.read_bag(tmp_path / 'b')
    assert data.joints is None and data.wind is None and data.imu.stamp_ns.size == 20
    assert any('no sensor_msgs/msg/JointState messages on topic gangway/joint_commands' in w
               for w in data.warnings)


@pytest.mark.parametrize('storage', STORAGES)
def test_unknown_message_type_on_a_topic(tmp_path, storage):
    text = TYPESTORE.serialize_cdr(TYPES['std_msgs/msg/String']('hello'),
                                         'std_msgs/msg/String')
    topics = [(IMU_TOPIC, 'std_msgs/msg/String', contract.DECK_IMU.qos, [T0], [text]),
              _joint_topic(_stamps(5, 20.0), JOINT_NAMES, [(0.0, 0.0, 16.0)] * 5)]
    bags.write_bag(tmp_path / 'b', topics, storage)
    data = bags.read_bag(tmp_path / 'b')
    assert data.imu is None and data.joints.stamp_ns.size == 5
    assert any('topic /deck/imu: message type std_msgs/msg/String instead of '
               'sensor_msgs/msg/Imu; 1 messages ignored' in w for w in data.warnings)


@pytest.mark.parametrize('storage', STORAGES)
def test_nothing_usable_raises_naming_the_file(tmp_path, storage):
    text = TYPESTORE.serialize_cdr(TYPES['std_msgs/msg/String']('x'), 'std_msgs/msg/String')
    bags.write_bag(tmp_path / 'b', [('/chatter', 'std_msgs/msg/String',
                                      contract.JOINT_COMMANDS.qos, [T0], [text])], storage)
    with pytest.raises(ValueError, match=str(tmp_path / 'b')):
        bags.read_bag(tmp_path / 'b')


def test_not_a_bag_raises_naming_the_file(tmp_path):
    with pytest.raises(ValueError, match='no metadata.yaml'):
        bags.read_bag(tmp_path)
    (tmp_path / 'x.mcap').write_bytes(b'not an mcap file')
    with pytest.raises(ValueError, match='x.mcap: not an MCAP file'):
        bags.read_bag(tmp_path / 'x.mcap')


@pytest.mark.parametrize('storage', STORAGES)
def test_series_hold_every_message_as_recorded_in_arrival_order(tmp_path, storage):
    """Nothing is checked or dropped when a bag is read: a stamp going back stays (the stream
    rule refuses it, as live); the log time is kept and gives the order."""
    stamps = _stamps(10)
    stamps[6] = stamps[2]                           # stamped back, but received in order
    log = T0 + 5 * 10**9 + np.arange(10) * 10**6    # received 5 s later, 1 kHz
    topic, msgtype, qos, _, raws = _imu_topic(stamps, _still(10))
    # The same input under both names a recorder may write, received interleaved.
    bags.write_bag(tmp_path / 'b', [(topic, msgtype, qos, log[0::2], raws[0::2]),
                                    (topic.lstrip('/'), msgtype, qos, log[1::2], raws[1::2])],
                   storage)
    data = bags.read_bag(tmp_path / 'b')
    assert data.messages['deck/imu'] == 10
    np.testing.assert_array_equal(data.imu.log_time_ns, log)
    np.testing.assert_array_equal(data.imu.stamp_ns, stamps)
    merged, (part,) = bags.read_bags([tmp_path / 'b'])
    np.testing.assert_array_equal(part.imu.log_time_ns, log)
    assert merged.messages == data.messages and merged.imu is None


@pytest.mark.parametrize('storage', STORAGES)
def test_non_finite_values_are_kept_for_the_stream_rule(tmp_path, storage):
    accels = _still(10)
    accels[4] = (np.nan, 0.0, 9.81)
    joints = _joint_topic(_stamps(4, 20.0), JOINT_NAMES,
                          [(0.0, 0.0, 16.0), (np.nan, 0.1, 16.0), (0.0, 0.2, 16.0),
                           (np.nan, np.nan, np.nan)])
    bags.write_bag(tmp_path / 'b', [_imu_topic(_stamps(10), accels), joints], storage)
    data = bags.read_bag(tmp_path / 'b')
    assert data.imu.stamp_ns.size == 10 and np.isnan(data.imu.linear_acceleration[4, 0])
    # A NaN the message carries is given (the rule refuses it), unlike a value not carried.
    assert data.joints.given[:, :3].all() and not data.joints.given[:, 3:].any()
    assert np.isnan(data.joints.position[1, 0]) and not data.joints.refusal.any()


@pytest.mark.parametrize('storage', STORAGES)
def test_joint_subsets_any_order_and_unknown_names(tmp_path, storage):
    subset = _joint_topic(_stamps(3, 20.0), ['telescope', 'luff'], [(17.0, 0.1)] * 3,
                          velocities=(0.5, 0.01))
    unknown = _joint_topic(_stamps(2, 20.0) + 10**9, ['telescope', 'luff', 'winch'],
                           [(17.0, 0.1, 5.0)] * 2)
    bags.write_bag(tmp_path / 'b', [subset], storage)
    data = bags.read_bag(tmp_path / 'b')
    np.testing.assert_array_equal(data.joints.position[0], [0.1, np.nan, 17.0])
    np.testing.assert_array_equal(data.joints.velocity[0], [0.01, np.nan, 0.5])
    assert np.isnan(data.joints.effort).all()
    # Naming a joint that is not ours refuses the command whole, as the node does.
    bags.write_bag(tmp_path / 'c', [_imu_topic(_stamps(10), _still(10)), unknown], storage)
    data = bags.read_bag(tmp_path / 'c')
    assert data.joints.refusal.tolist() == [inputs.UNKNOWN_JOINT] * 2


def test_truncated_mcap_keeps_intact_chunks(trial_bags, tmp_path):
    root, _, trials = trial_bags
    full = bags.read_bag(root / 'mcap')
    source = next((root / 'mcap').glob('*.mcap')).read_bytes()
    rng = np.random.default_rng(0)
    cuts = sorted(rng.integers(len(source) // 4, len(source) - 1, size=3))
    for cut in cuts:
        shutil.copytree(root / 'mcap', tmp_path / str(cut))
        file = next((tmp_path / str(cut)).glob('*.mcap'))
        file.write_bytes(source[:cut])
        data = bags.read_bag(tmp_path / str(cut))
        assert any(f'truncated at byte {cut}' in w or 'damaged record' in w
                   for w in data.warnings)
        n = data.imu.stamp_ns.size
        assert 0 < n <= full.imu.stamp_ns.size
        np.testing.assert_array_equal(data.imu.linear_acceleration,
                                      full.imu.linear_acceleration[:n])
    # the rosbags reader refuses such a file: this is what the record scan is for
    from rosbags.rosbag2 import Reader
    with pytest.raises(Exception):
        with Reader(tmp_path / str(cuts[0])) as reader:
            list(reader.messages())


def test_the_bulk_chunk_walk_equals_the_record_by_record_walk(monkeypatch):
    """The compiled scan of a chunk's records (messages in bulk, schemas and channels
    one by one) finds what the general walk finds, record by record, on the bundled bag."""
    path = Path(__file__).parents[1] / 'bags/compensated_transfer/compensated_transfer.mcap'
    bulk = mcap.salvage_records(path)
    monkeypatch.setattr(mcap._Walk, '_chunk_records',
                        lambda walk, chunk: walk.records(chunk, 0, len(chunk), top=False))
    general = mcap.salvage_records(path)
    assert len(bulk.messages) == len(general.messages) == 55200
    assert bulk.messages.head.tobytes() == general.messages.head.tobytes()
    assert bulk.messages.data == general.messages.data
    assert (bulk.schemas, bulk.channels, bulk.damage) == \
        (general.schemas, general.channels, general.damage)


def test_mcap_cut_inside_the_first_chunk_is_unusable(trial_bags, tmp_path):
    root, _, _ = trial_bags
    source = next((root / 'mcap').glob('*.mcap')).read_bytes()
    (tmp_path / 'cut.mcap').write_bytes(source[:200])
    with pytest.raises(ValueError, match='cut.mcap: no usable'):
        bags.read_bag(tmp_path / 'cut.mcap')


def test_iter_raw_and_read_bags_merge_in_time_order(tmp_path):
    early, late = _stamps(40), _stamps(40) + 10**9 // 400     # interleaved
    bags.write_bag(tmp_path / 'a', [_imu_topic(late, _still(40))], 'sqlite3')
    bags.write_bag(tmp_path / 'b', [_imu_topic(early, _still(40))], 'mcap')
    times = [t for _, _, t, _ in bags.iter_raw([tmp_path / 'a', tmp_path / 'b'])]
    assert times == sorted(np.concatenate([early, late]).tolist())
    topics = {topic for topic, _, _, _ in bags.iter_raw([tmp_path / 'a'])}
    assert topics == {IMU_TOPIC}
    merged, parts = bags.read_bags([tmp_path / 'a', tmp_path / 'b'])
    assert merged.paths == [str(tmp_path / 'b'), str(tmp_path / 'a')]
    assert [p.imu.stamp_ns.tolist() for p in parts] == [early.tolist(), late.tolist()]
    assert merged.messages['deck/imu'] == 80


def _joint_reference(raws):
    """decode_joint_states by rosbags' deserialize_cdr and the node's converter
    (``simulator_node.joint_row``), message by message."""
    n = len(raws)
    stamp, values = np.zeros(n, dtype=np.int64), np.full((3, n, 3), np.nan)
    given, refusal = np.zeros((3, n, 3), dtype=bool), np.zeros(n, dtype=np.int64)
    for i, raw in enumerate(raws):
        msg = TYPESTORE.deserialize_cdr(raw, JOINT_TYPE)
        stamp[i] = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        try:
            row = simulator_node.joint_row(msg)
        except inputs.Refusal as exc:
            refusal[i] = inputs.REASONS.index(exc.reason) + 1
            continue
        bits = int(row[kernel.JOINT_GIVEN])
        for k in range(3):
            for j in range(3):
                if bits & (1 << (3 * k + j)):
                    values[k, i, j], given[k, i, j] = row[3 * k + j], True
    return stamp, values, given, refusal


def test_numpy_joint_decode_equals_rosbags(trial_bags):
    root, _, _ = trial_bags
    raws = [r for _, msgtype, _, r in bags.iter_raw([root / 'mcap'])
            if msgtype == JOINT_TYPE]
    rng = np.random.default_rng(3)
    joint_state = TYPES[JOINT_TYPE]
    for i, (names, p, v, e, frame) in enumerate([
            (['luff', 'slew', 'telescope'], [0.1, 0.2, 17.0], [], [], ''),
            (['telescope', 'luff'], [18.0, -0.1], [0.5, 0.01], [1e5, 2e3], 'base'),
            (['luff', 'slew', 'telescope', 'winch'], [0.0, 1.0, 16.5, 3.0], [], [0] * 4, 'x'),
            (['slew'], [2.0], [0.1], [], 'a_longer_frame'),
            (['luff', 'slew'], [0.1], [], [], ''),                        # malformed
            (['luff', 'slew'], [0.1, 0.2], [1.0], [], ''),                # malformed
            (['luf', 'slew', 'telescope'], [0.1, 0.2, 17.0], [], [], 'deck'),  # unknown
            ([], [], [], [], 'deck')]):
        for little in (True, False):
            stamp = _header(T0 + int(rng.integers(10**9)), frame)
            raws.append(TYPESTORE.serialize_cdr(joint_state(
                stamp, names, np.asarray(p, float), np.asarray(v, float), np.asarray(e, float)),
                JOINT_TYPE, little_endian=little))
    got, want = decode_joint_states(raws), _joint_reference(raws)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)
    # The refused: 'winch' and 'luf' name no joint of ours, two counts do not match the
    # names, and a command with no names (both byte orders each).
    assert [inputs.REASONS[c - 1] for c in got[3][-16:] if c] == \
        ['unknown_joint'] * 2 + ['malformed'] * 4 + ['unknown_joint'] * 2 + ['malformed'] * 2
    assert got[2][0, :-16].all()  # every generated command carries all three positions


def test_joint_message_that_does_not_parse_is_malformed():
    raw = TYPESTORE.serialize_cdr(TYPES[JOINT_TYPE](
        _header(T0), ['luff'], np.array([0.1]), np.zeros(0), np.zeros(0)), JOINT_TYPE)
    stamp, values, given, refusal = decode_joint_states(
        [raw, raw[:-4], b'\x00\x01\x00\x00' + b'\xff' * 20, b''])
    assert refusal.tolist() == [0, inputs.MALFORMED, inputs.MALFORMED, inputs.MALFORMED]
    assert values[0, 0, 0] == 0.1 and not given[:, 1:].any()


# ---------------------------------------------------------------- ROS 1 bags, remapping

def _series_equal(a, b):
    for name in ('imu', 'joints', 'wind'):
        x, y = getattr(a, name), getattr(b, name)
        for f in x.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(x, f), getattr(y, f), err_msg=f'{name}.{f}')


@pytest.mark.parametrize('compression', [None, 'bz2', 'lz4'])
def test_ros1_bag_reads_as_the_rosbag2_bag_of_its_messages(trial_bags, tmp_path, compression):
    root, _, _ = trial_bags
    messages = list(bags.iter_raw([root / 'mcap']))
    bag = write_ros1(tmp_path / 'trial.bag', messages, compression)
    data, expected = bags.read_bag(bag), bags.read_bag(root / 'mcap')
    assert data.warnings == [] and data.messages == expected.messages
    _series_equal(data, expected)
    # Converted to CDR (the ROS 1 header's seq dropped): the bytes the rosbag2 bag holds.
    assert [(t, m, s, r) for t, m, s, r in bags.iter_raw([bag])] == messages


def _unindexed(bag, path):
    """A copy of a ROS 1 bag as a killed recorder leaves it: its header's index_pos 0."""
    source = bytearray(bag.read_bytes())
    at = source.index(b'index_pos=') + len(b'index_pos=')
    source[at:at + 8] = bytes(8)
    path.write_bytes(source)
    return path


def test_ros1_bag_without_index_or_cut_short_gives_its_intact_chunks(trial_bags, tmp_path):
    root, _, _ = trial_bags
    messages = list(bags.iter_raw([root / 'mcap']))
    bag = write_ros1(tmp_path / 'trial.bag', messages, 'lz4')
    full = bags.read_bag(bag)
    # Not indexed (rosbags refuses it): the walk over its chunks finds every message.
    data = bags.read_bag(_unindexed(bag, tmp_path / 'active.bag'))
    assert len(data.warnings) == 1 and 'not indexed' in data.warnings[0]
    assert str(tmp_path / 'active.bag') in data.warnings[0]
    _series_equal(data, full)
    # Cut short: a prefix in log time, said so.
    source = bag.read_bytes()
    (tmp_path / 'cut.bag').write_bytes(source[:len(source) // 2])
    data = bags.read_bag(tmp_path / 'cut.bag')
    assert any(f'cut.bag: ROS 1 bag without a usable index' in w
               and f'truncated at byte {len(source) // 2}' in w for w in data.warnings)
    n = data.imu.stamp_ns.size
    assert 0 < n < full.imu.stamp_ns.size
    np.testing.assert_array_equal(data.imu.linear_acceleration, full.imu.linear_acceleration[:n])
    # Nothing usable, or not a ROS 1 bag at all: an error naming the file.
    (tmp_path / 'head.bag').write_bytes(source[:300])
    with pytest.raises(ValueError, match='head.bag: no usable'):
        bags.read_bag(tmp_path / 'head.bag')
    (tmp_path / 'notes.bag').write_text('not a bag\n')
    with pytest.raises(ValueError, match='notes.bag: not a ROS 1 bag'):
        bags.read_bag(tmp_path / 'notes.bag')


def test_ros1_messages_of_other_types_are_counted_not_read(tmp_path):
    text = TYPESTORE.serialize_cdr(TYPES['std_msgs/msg/String']('gust'), 'std_msgs/msg/String')
    topic, msgtype, _, stamps, raws = _imu_topic(_stamps(20), _still(20))
    messages = [(topic, msgtype, s, r) for s, r in zip(stamps.tolist(), raws)]
    messages += [('/wind', 'std_msgs/msg/String', T0 + i, text) for i in range(3)]
    data = bags.read_bag(write_ros1(tmp_path / 'b.bag', sorted(messages, key=lambda m: m[2])))
    assert data.imu.stamp_ns.size == 20
    assert any('topic /wind: message type std_msgs/msg/String instead of '
               'geometry_msgs/msg/Vector3Stamped; 3 messages ignored' in w for w in data.warnings)


def test_ros1_messages_that_do_not_convert_are_of_a_wrong_layout(tmp_path):
    """A ROS 1 connection of a contract type whose bytes are not of its layout (another
    definition under the same name): dropped with the warning a rosbag2 bag gives."""
    from rosbags.rosbag1 import Writer

    from ros1_bags import NOETIC, ros1_message

    writer = Writer(tmp_path / 'b.bag')
    writer.open()
    imu = writer.add_connection(IMU_TOPIC, IMU_TYPE, typestore=NOETIC)
    joints = writer.add_connection(JOINT_TOPIC, JOINT_TYPE, typestore=NOETIC)
    for i, stamp in enumerate(_stamps(10).tolist()):
        msg = NOETIC.serialize_ros1(ros1_message(_imu_msg(stamp, (0, 0, 9.81)), i), IMU_TYPE)
        writer.write(imu, stamp, bytes(msg)[:-8] if i in (3, 4) else msg)
        writer.write(joints, stamp, b'\x00' * 7)
    writer.close()
    data = bags.read_bag(tmp_path / 'b.bag')
    assert data.imu.stamp_ns.size == 8
    assert any('topic deck/imu: 2 messages of a wrong layout dropped (first at message 3)' in w
               for w in data.warnings)
    assert data.joints.refusal.tolist() == [inputs.MALFORMED] * 10


@pytest.mark.parametrize('storage', STORAGES)
def test_remap_reads_a_contract_topic_from_another_name(tmp_path, storage):
    stamps = _stamps(30)
    # /imu/data_raw is the deck; /deck/imu in this bag is some other IMU (2 g vertical).
    bags.write_bag(tmp_path / 'b', [_imu_topic(stamps, _still(30), topic='/imu/data_raw'),
                                    _imu_topic(stamps, [(0, 0, 19.62)] * 30),
                                    _imu_topic(stamps, _still(30), topic='imu/other')],
                   storage)
    plain = bags.read_bag(tmp_path / 'b')
    assert (plain.imu.linear_acceleration[:, 2] == 19.62).all()
    for name in ('/imu/data_raw', 'imu/data_raw'):    # matched with or without the '/'
        data = bags.read_bag(tmp_path / 'b', {'deck/imu': name})
        assert (data.imu.linear_acceleration[:, 2] == 9.81).all()
        assert data.messages['deck/imu'] == 30 and data.remap == {'deck/imu': name}
    # Absent: the topics of the type that no contract topic reads are listed, with the option.
    data = bags.read_bag(tmp_path / 'b', {'deck/imu': '/imu/data_raw',
                                          'gangway/joint_commands': '/arm/joints'})
    assert any('no sensor_msgs/msg/JointState messages on topic /arm/joints (read as '
               'gangway/joint_commands)' in w for w in data.warnings)
    with pytest.raises(ValueError) as error:
        bags.read_bag(tmp_path / 'b', {'deck/imu': '/vessel/imu'})
    assert ': no sensor_msgs/msg/Imu messages on topic /vessel/imu (read as deck/imu) (topics ' \
        'of that type: /imu/data_raw, imu/other; --remap deck/imu:=/imu/data_raw reads one);' \
        in str(error.value)
    # Measured topics are optional, unless named in the remap.
    data = bags.read_bag(tmp_path / 'b', {'g25/measured/tip_imu': '/imu/data_raw'})
    assert data.tip_imu.stamp_ns.size == 30
    assert any("field header.frame_id: ['deck'] instead of 'g25_tip'" in w
               and 'topic /imu/data_raw (read as g25/measured/tip_imu)' in w
               for w in data.warnings)


def test_the_topic_list_when_a_wanted_topic_is_absent(tmp_path):
    bags.write_bag(tmp_path / 'b', [_imu_topic(_stamps(10), _still(10), topic='/imu/data_raw'),
                                    _joint_topic(_stamps(3, 20.0), JOINT_NAMES,
                                                 [(0.0, 0.0, 16.0)] * 3)])
    data = bags.read_bag(tmp_path / 'b')
    assert f'{tmp_path / "b"}: no sensor_msgs/msg/Imu messages on topic deck/imu (topics of ' \
        'that type: /imu/data_raw; --remap deck/imu:=/imu/data_raw reads one)' in data.warnings
    # Contract topics are not offered: the measured tip IMU is no deck IMU.
    bags.write_bag(tmp_path / 'c', [_imu_topic(_stamps(10), _still(10),
                                               topic='/g25/measured/tip_imu', frame='g25_tip'),
                                    _joint_topic(_stamps(3, 20.0), JOINT_NAMES,
                                                 [(0.0, 0.0, 16.0)] * 3)])
    data = bags.read_bag(tmp_path / 'c')
    assert f'{tmp_path / "c"}: no sensor_msgs/msg/Imu messages on topic deck/imu' \
        in data.warnings


def test_a_bad_remap_names_the_topic(tmp_path):
    bags.write_bag(tmp_path / 'b', [_imu_topic(_stamps(10), _still(10))])
    for remap, problem in (({'deck/imus': '/x'}, "'deck/imus' is not an input or measured "
                            'topic of the contract (deck/imu, gangway/joint_commands, wind, '
                            'g25/measured/base_strain, g25/measured/tip_imu)'),
                           ({'g25/base_stress': '/x'}, "'g25/base_stress' is not an input"),
                           ({'deck/imu': '/'}, 'deck/imu: no topic name'),
                           ({'deck/imu': '/x', '/deck/imu': '/y'}, 'deck/imu remapped twice')):
        with pytest.raises(ValueError, match=problem.replace('(', r'\(').replace(')', r'\)')):
            bags.read_bags([tmp_path / 'b'], remap)
    assert bags.check_remap({'/wind': '/vessel/wind'}) == {'wind': '/vessel/wind'}


def test_reading_some_topics_decodes_only_those():
    """``topics``: the others are not decoded, counted or warned of (g25 calibrate reads the
    joint commands and the measured response, not the deck motion)."""
    path = Path(__file__).parents[1] / 'bags/measured_transfer'
    everything = bags.read_bag(path)
    some = bags.read_bag(path, topics={contract.JOINT_COMMANDS.name,
                                       contract.MEASURED_TIP_IMU.name})
    assert some.imu is None and some.wind is None and some.base_strain is None
    assert set(some.messages) == {contract.JOINT_COMMANDS.name, contract.MEASURED_TIP_IMU.name}
    assert not some.warnings and not everything.warnings
    for attr in ('joints', 'tip_imu'):
        for name, a in vars(getattr(some, attr)).items():
            np.testing.assert_array_equal(a, getattr(getattr(everything, attr), name))
