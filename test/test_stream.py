"""The one stream rule (g25_dynamics.stream): the simulator node's per-message path and
``g25 replay`` give the same outputs from the same arrivals; time is integer nanoseconds, so
results depend on stamps only through their differences; a gap ends a record."""
import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from g25_dynamics import inputs, kernel
from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import replay, seatrial
from g25_io.params_file import load_params
from g25_monitor.nodes import simulator_node
from test_replay import write_messages

PARAMS = load_params(None)
CONFIG = SimulatorConfig()
POSE = {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
SPEC = seatrial.TrialSpec(duration_s=121.0, seed=5)
CROP_S = 45.0
"""Seconds of the trial used: the unstow, luff and slew moves."""
GAP_S = (22.0, 29.5)
"""Deck samples stamped in this span are left out: a 7.5 s gap, longer than max_gap_s."""


def stamped(raw, msgtype, stamp_ns):
    """A serialized message with its header stamp replaced."""
    msg = TYPESTORE.deserialize_cdr(raw, msgtype)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return TYPESTORE.serialize_cdr(msg, msgtype)


@pytest.fixture(scope='module')
def messages():
    """A sea trial as ``(topic, msgtype, log time, raw)`` with what a real recording holds:
    repeated deck stamps, joint commands stamped exactly at deck stamps, joint commands that
    arrive 20 ms early (ahead of four deck samples stamped before them, as an executor that
    serves the joint subscription first delivers them), and a deck gap of 7.5 s."""
    topics = seatrial.serialize_trial(seatrial.sample_trial(SPEC), SPEC)
    out = []
    (imu_topic, imu_type, _, imu_ns, imu_raw), (joint_topic, joint_type, _, joint_ns,
                                                joint_raw), wind = topics
    start, end = SPEC.start_ns, SPEC.start_ns + int(CROP_S * 1e9)
    for k, (t, raw) in enumerate(zip(imu_ns, imu_raw)):
        if GAP_S[0] <= (t - start) * 1e-9 < GAP_S[1] or t >= end:
            continue
        out.append((imu_topic, imu_type, int(t), raw))
        if k % 997 == 500:  # the same sample again, logged a microsecond later
            out.append((imu_topic, imu_type, int(t) + 1000, raw))
    for k, (t, raw) in enumerate(zip(joint_ns, joint_raw)):
        if t >= end:
            break
        if k % 7 == 3:  # stamped at a deck sample's stamp
            t = imu_ns[np.searchsorted(imu_ns, t)]
            raw = stamped(raw, joint_type, t)
        log = int(t) - (20_000_000 if k % 5 == 1 else 0)
        out.append((joint_topic, joint_type, log, raw))
    topic, msgtype, _, stamps, raws = wind
    out += [(topic, msgtype, int(t), raw) for t, raw in zip(stamps, raws) if t < end]
    return sorted(out, key=lambda m: m[2])


def per_message(messages, shift_ns=0, reorder_window_s=0.0, max_reorder_window_s=None):
    """The simulator node's path, without DDS: each message converted by the node's own
    converters and pushed alone, in the order it arrived (log time; at equal log times joint
    commands, wind, deck samples), the rest of the reorder window flushed at the end."""
    convert = {'deck/imu': (kernel.DECK, simulator_node.imu_row),
               'gangway/joint_commands': (kernel.JOINTS, simulator_node.joint_row),
               'wind': (kernel.WIND, simulator_node.wind_row)}
    rank = {kernel.JOINTS: 0, kernel.WIND: 1, kernel.DECK: 2}
    arrivals = sorted(messages, key=lambda m: (m[2], rank[convert[m[0].lstrip('/')][0]]))
    stream = GangwayStream(PARAMS, CONFIG, POSE, reorder_window_s=reorder_window_s,
                           max_reorder_window_s=max_reorder_window_s)
    stamps, outputs, codes, late = [], [], [], []
    for topic, msgtype, _, raw in arrivals:
        kind, row_of = convert[topic.lstrip('/')]
        msg = TYPESTORE.deserialize_cdr(raw, msgtype)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec + shift_ns
        result = stream.push([kind], [stamp], [row_of(msg)])
        codes.append(result.codes[0])
        late.append(result.late[0])
        stamps.append(result.stamp_ns)
        outputs.append(result.outputs)
    rest = stream.flush()
    stream.late = sum(late)
    return (np.concatenate(stamps + [rest.stamp_ns]), np.concatenate(outputs + [rest.outputs]),
            np.array(codes), stream)


def test_the_node_path_and_the_replay_give_identical_outputs(messages, tmp_path):
    bag = write_messages(tmp_path / 'trial', messages)
    record = replay.replay([bag], PARAMS, CONFIG, parse_sn_curve('B1'), POSE, progress=False)
    stamps, outputs, codes, stream = per_message(messages)
    np.testing.assert_array_equal(record.stamp_ns, stamps)
    offline = np.column_stack([record.outputs[k] for k in (
        'tip_deflection_x_m', 'tip_deflection_z_m', 'tip_torsion_rad')]
        + [record.outputs['section_stresses_pa'][:, :, 0],
           record.outputs['section_stresses_pa'][:, :, 1]])
    peaks = np.abs(outputs).max(axis=0)
    assert np.all(np.abs(offline - outputs) <= 1e-12 * peaks)
    # What the rule did to this recording: each repeated deck stamp refused, one gap.
    assert np.sum(codes == inputs.STAMP_BACKWARDS) == sum(
        1 for k in range(int(CROP_S * 200)) if k % 997 == 500
        and not GAP_S[0] <= k / 200 < GAP_S[1])
    assert record.records == stream.records == 2
    assert any('stamp_backwards' in w or 'not after' in w for w in record.bag.warnings)


def late_arrivals(messages, delay_ns):
    """``messages`` with every joint command and wind sample logged ``delay_ns`` after its
    stamp: behind the deck samples stamped after it (less than a joint period, so that each
    still comes after the one before it)."""
    return sorted(((topic, msgtype, log + (delay_ns if topic != '/deck/imu' else 0), raw)
                   for topic, msgtype, log, raw in messages), key=lambda m: m[2])


def test_the_reorder_window_puts_late_inputs_in_stamp_order(messages):
    """Joint commands and wind arriving 40 ms late, behind 8 deck samples: with the 0.2 s
    window the outputs are those of the stamp order (the replay's), none counted late;
    without a window or with 0.02 s they come out otherwise and are counted late."""
    in_order, expected, _, _ = per_message(messages)
    late = late_arrivals(messages, 40_000_000)
    stamps, outputs, _, stream = per_message(late, reorder_window_s=0.2)
    np.testing.assert_array_equal(stamps, in_order)
    np.testing.assert_array_equal(outputs, expected)
    assert stream.late == 0
    for window in (0.0, 0.02):
        _, outputs, _, stream = per_message(late, reorder_window_s=window)
        assert stream.late > 100 and not np.array_equal(outputs, expected)


def test_the_first_record_starts_at_the_first_commanded_pose():
    """Deck samples before any joint command wait for two (the pose, and its motion); the
    record then starts at the first one's pose (a monitor restarted mid-operation), not at
    the initial pose, at the first deck sample stamped at or after it: the earlier ones are
    passed over, counted (no pose is known for them); with one command it starts at that
    pose after max_gap_s, without any at the initial pose."""
    deck = inputs.deck_row([0.0, 0.0, 9.81])
    command = inputs.joint_command_row({'telescope': 24.0})
    stream = GangwayStream(PARAMS, CONFIG, POSE)  # initial pose: 16 m
    early = stream.push([kernel.DECK] * 10, np.arange(1, 11) * 5_000_000, [deck] * 10)
    assert not early.stamp_ns.size and not stream.started
    one = stream.push([kernel.JOINTS, kernel.DECK], [52_000_000, 55_000_000], [command, deck])
    assert not one.stamp_ns.size and not stream.started
    late = stream.push([kernel.JOINTS, kernel.DECK], [102_000_000, 105_000_000],
                       [command, deck])
    np.testing.assert_array_equal(late.stamp_ns, [55_000_000, 105_000_000])
    assert stream.records == 1 and stream.unposed == 10 and stream.origin_ns == 55_000_000
    at_rest = GangwayStream(PARAMS, CONFIG, POSE)  # the commands before the first sample
    reference = at_rest.push([kernel.JOINTS] * 2 + [kernel.DECK] * 12,
                             np.concatenate([[0, 1], np.arange(0, 12) * 5_000_000]),
                             [command] * 2 + [deck] * 12)
    assert at_rest.unposed == 0
    np.testing.assert_array_equal(late.outputs, reference.outputs[[0, 10]])
    single = GangwayStream(PARAMS, CONFIG, POSE)
    wait = single.push([kernel.JOINTS] + [kernel.DECK] * 999,
                       np.concatenate([[0], np.arange(1, 1000) * 5_000_000]),
                       [command] + [deck] * 999)
    assert not wait.stamp_ns.size  # the deck stamps span less than max_gap_s
    waited = single.push([kernel.DECK] * 201, np.arange(1000, 1201) * 5_000_000, [deck] * 201)
    assert waited.stamp_ns.size == 1200 and single.simulator.joint_targets['telescope'] == 24.0
    np.testing.assert_array_equal(waited.outputs[:12], reference.outputs)
    alone = GangwayStream(PARAMS, CONFIG, POSE)
    quiet = alone.push([kernel.DECK] * 1200, np.arange(1, 1201) * 5_000_000, [deck] * 1200)
    assert quiet.stamp_ns.size == 1200 and alone.simulator.joint_targets == \
        {**POSE, 'luff': 0.0, 'slew': 0.0}


def test_batches_of_any_size_give_the_same_outputs(messages):
    stamps, outputs, _, _ = per_message(messages)
    convert = {'deck/imu': (kernel.DECK, simulator_node.imu_row),
               'gangway/joint_commands': (kernel.JOINTS, simulator_node.joint_row),
               'wind': (kernel.WIND, simulator_node.wind_row)}
    rank = {kernel.JOINTS: 0, kernel.WIND: 1, kernel.DECK: 2}
    arrivals = sorted(messages, key=lambda m: (m[2], rank[convert[m[0].lstrip('/')][0]]))
    kinds, stamp_ns, rows = [], [], []
    for topic, msgtype, _, raw in arrivals:
        kind, row_of = convert[topic.lstrip('/')]
        msg = TYPESTORE.deserialize_cdr(raw, msgtype)
        kinds.append(kind)
        stamp_ns.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
        rows.append(row_of(msg))
    kinds, stamp_ns, rows = np.array(kinds), np.array(stamp_ns), np.array(rows)
    for batch in (kinds.size, 1234):
        stream = GangwayStream(PARAMS, CONFIG, POSE)
        results = [stream.push(kinds[i:i + batch], stamp_ns[i:i + batch], rows[i:i + batch])
                   for i in range(0, kinds.size, batch)]
        np.testing.assert_array_equal(np.concatenate([r.outputs for r in results]), outputs)


@pytest.mark.parametrize('start_s', [1, 4_102_444_800])  # near 0; 2100-01-01 (int64 ns)
def test_outputs_depend_on_stamp_differences_only(messages, start_s):
    """The same arrivals at the recording's epoch (2023) and shifted by whole seconds to start
    near 0 s and in the year 2100 (beyond what a ROS header's int32 seconds can carry; the
    stream keeps int64 nanoseconds): the same outputs within 1e-9 of each output's peak."""
    stamps, outputs, _, _ = per_message(messages)
    shift = start_s * 1_000_000_000 - (SPEC.start_ns // 1_000_000_000) * 1_000_000_000
    shifted_stamps, shifted, _, _ = per_message(messages, shift)
    np.testing.assert_array_equal(shifted_stamps - shift, stamps)
    assert np.all(np.abs(shifted - outputs) <= 1e-9 * np.abs(outputs).max(axis=0))


def test_a_gap_restarts_from_rest_at_the_pose_commanded(messages):
    """After the gap the outputs are those of a new stream started at the first sample after
    the gap, from rest at the joint targets and wind in force then."""
    stamps, outputs, _, stream = per_message(messages)
    first = np.searchsorted(stamps, SPEC.start_ns + int(GAP_S[1] * 1e9))
    # The same arrivals from the first deck sample after the gap on, into a stream that
    # starts at the pose and wind the first one reached at the gap.
    before = [m for m in messages if m[2] < stamps[first] and m[0] == '/deck/imu']
    pose_stream = per_message([m for m in messages if m[2] <= before[-1][2]])[3]
    targets, wind = pose_stream.simulator.joint_targets, pose_stream.simulator.wind
    fresh = GangwayStream(PARAMS, CONFIG, targets, constant_wind=wind)
    after = [m for m in messages if m[2] >= stamps[first] or m[0] != '/deck/imu'
             and m[2] > before[-1][2]]
    rank = {'/gangway/joint_commands': 0, '/wind': 1, '/deck/imu': 2}
    got = []
    for topic, msgtype, _, raw in sorted(after, key=lambda m: (m[2], rank[m[0]])):
        msg = TYPESTORE.deserialize_cdr(raw, msgtype)
        kind, row_of = {'/deck/imu': (kernel.DECK, simulator_node.imu_row),
                        '/gangway/joint_commands': (kernel.JOINTS, simulator_node.joint_row),
                        '/wind': (kernel.WIND, simulator_node.wind_row)}[topic]
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        got.append(fresh.push([kind], [stamp], [row_of(msg)]).outputs)
    got = np.concatenate(got)
    np.testing.assert_allclose(got[:100], outputs[first:first + 100], rtol=0, atol=1e-9 *
                               np.abs(outputs).max())
    assert stream.records == 2


def test_a_refused_message_changes_nothing_and_equal_stamps_go_joints_first():
    deck = inputs.deck_row([0.0, 0.0, 9.81])
    stream, twin = GangwayStream(PARAMS, CONFIG, POSE), GangwayStream(PARAMS, CONFIG, POSE)
    for s in (stream, twin):  # started: two joint commands gave the pose and its motion
        s.push([kernel.JOINTS, kernel.JOINTS, kernel.DECK], [10**9 - 50_000_000, 10**9, 10**9],
               [inputs.joint_command_row({'telescope': 16.0})] * 2 + [deck])
        assert s.started
    bad = [(kernel.DECK, 10**9, deck), (kernel.DECK, 2 * 10**9, inputs.deck_row([np.nan, 0, 0])),
           (kernel.JOINTS, 3 * 10**9, inputs.joint_command_row({'telescope': 30.0})),
           (kernel.WIND, 3 * 10**9, inputs.wind_row([1e300, 0, 0]))]
    result = stream.push(*zip(*bad))
    assert [inputs.REASONS[c - 1] for c in result.codes] == [
        'stamp_backwards', 'not_finite', 'out_of_range', 'out_of_range']
    assert not result.stamp_ns.size
    # A joint command stamped at a deck sample's stamp: arriving before that sample it goes
    # first; arriving after it, it waits for the next deck sample.
    command = inputs.joint_command_row({'telescope': 20.0})
    twin.push([kernel.JOINTS, kernel.DECK], [2 * 10**9] * 2, [command, deck])
    assert twin.simulator.joint_targets['telescope'] == 20.0
    stream.push([kernel.DECK, kernel.JOINTS], [2 * 10**9] * 2, [deck, command])
    assert stream.simulator.joint_targets['telescope'] == 16.0
    stream.push([kernel.DECK], [3 * 10**9], [deck])
    assert stream.simulator.joint_targets['telescope'] == 20.0


def test_the_window_grows_to_what_a_node_that_falls_behind_needs(messages):
    """Joint commands and wind 2 s behind the deck, as a starved node gets them (each topic
    as late as its queue is deep): with the window fixed at 0.2 s nearly all are applied
    late and the damage is hundreds of times the stamp order's; grown (to 0.2 s plus the
    lag of the first late one) only the first 2 s of them are late, and after the record
    that a deck gap ends the outputs are the stamp order's exactly."""
    in_order, expected, _, _ = per_message(messages)
    late = late_arrivals(messages, 2_000_000_000)
    curve = parse_sn_curve('B1')

    def damage(stamps, outputs):
        acc = MinerAccumulator(curve, 0.0, 5.0)
        series = Response.of(replay.stamp_seconds(stamps), outputs)
        return replay.count_damage(acc, stamps, series)[1][-1]

    stamps, fixed, _, stream = per_message(late, reorder_window_s=0.2)
    assert stream.late > 1000 and stream.window_ns == 200_000_000    # measured 1073
    assert damage(stamps, fixed) > 100 * damage(in_order, expected)  # measured 359x
    stamps, grown, _, stream = per_message(late, reorder_window_s=0.2, max_reorder_window_s=10)
    np.testing.assert_array_equal(stamps, in_order)
    # 40 joint commands and 20 wind samples a 2 s lag holds (measured 54 late).
    assert stream.late <= 60 and stream.window_ns == pytest.approx(2.2e9, abs=1e6)
    assert damage(stamps, grown) == pytest.approx(damage(in_order, expected), rel=1e-4)
    after_gap = stamps >= SPEC.start_ns + int(GAP_S[1] * 1e9)
    np.testing.assert_array_equal(grown[after_gap], expected[after_gap])
