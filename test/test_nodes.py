"""The nodes over real DDS (loopback, a random domain): the monitor as a subprocess, fed a
sea trial from this process, compared with the offline pipeline; SIGKILL and resume; the
transient-local late subscriber; refused messages; the MCAP log read back; a corrupt state."""
import math
from pathlib import Path
import shutil
import signal

from mcap.reader import make_reader
import numpy as np
import pytest
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import Float64

from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import load_state
from g25_io import contract
from g25_io.mcap import salvage_records
from g25_io.params_file import load_params
from g25_dynamics.stream import GangwayStream
from ros_streams import (Harness, imu_msg, joint_msg, offline_run, start_monitor, stop,
                         trial_inputs, wait_until)

pytestmark = pytest.mark.ros

INITIAL = {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}
# No reorder window: the harness paces the stream on the outputs of each deck sample (the
# window is tested in test_node_hazards.py over DDS and in test_stream.py).
SIM_PARAMS = {'reorder_window_s': 0.0, 'length_spacing_m': 1.0, 'initial_telescope_m': 16.0,
              'deck_stale_s': 0.5,
              'joint_stale_s': 5.0, 'diagnostics_period_s': 0.5, 'reject_log_period_s': 1.0}
CONTRACT_TOPICS = {('/' + t.name).replace('//', '/') for t in contract.ALL}


def offline_pipeline():
    return GangwayStream(load_params(), SimulatorConfig(length_spacing_m=1.0), INITIAL)


def fatigue_params(tmp_path):
    return {'state_path': str(tmp_path / 'state.json'), 'checkpoint_interval_s': 1.0,
            'log_dir': str(tmp_path / 'logs'), 'publish_period_s': 0.2,
            'diagnostics_period_s': 0.5}


def with_invalid(events):
    """Insert one message of each kind of refusal into ``events`` (after the 100th)."""
    topic, stamp, _ = events[100]
    jc, imu = contract.JOINT_COMMANDS.name, contract.DECK_IMU.name
    last_imu = max(s for t, s, _ in events[:101] if t == imu)
    bad = [(jc, stamp, joint_msg(stamp, [math.nan, 0.0, 16.0])),
           (jc, stamp, joint_msg(stamp, [1.0, 0.0, 16.0])),
           (jc, stamp, joint_msg(stamp, [0.0, 0.0, 16.0], ['luff', 'slew', 'boom'])),
           (imu, last_imu, imu_msg(last_imu - 1_000_000, [0.0, 0.0, 9.8], [0.0] * 3,
                                   [0.0, 0.0, 0.0, 1.0])),
           (imu, last_imu, imu_msg(last_imu, [math.nan, 0.0, 9.8], [0.0] * 3,
                                   [0.0, 0.0, 0.0, 1.0]))]
    return events[:101] + bad + events[101:]


def assert_outputs_equal(received, responses):
    """Received tip deflection and base stress equal the offline responses (1e-9 relative)."""
    expected = [r for event in responses for r in event]
    tip = [m for _, m in received[contract.TIP_DEFLECTION.name]]
    stress = [m for _, m in received[contract.BASE_STRESS.name]]
    assert len(tip) == len(stress) == len(expected)
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in stress])
    np.testing.assert_array_equal(stamps, [r.stamp_s for r in expected])
    assert {m.header.frame_id for m in tip + stress} == {'g25_base'}
    got = np.array([[t.vector.x, t.vector.y, t.vector.z, s.vector.x, s.vector.y, s.vector.z]
                    for t, s in zip(tip, stress)])
    want = np.array([[r.tip_deflection_x_m, 0.0, r.tip_deflection_z_m, r.base_stress_x_pa, 0.0,
                      r.base_stress_z_pa] for r in expected])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0.0)


def assert_close(a, b):
    assert a == b or math.isclose(a, b, rel_tol=1e-9), (a, b)


def published_life(harness):
    """The last published (damage, remaining life)."""
    return (harness.last(contract.DAMAGE.name).data, harness.last(contract.REMAINING_LIFE.name).data)


def fed_fatigue(accumulator, received):
    """``accumulator`` fed the received base stress one sample at a time."""
    for _, msg in received[contract.BASE_STRESS.name]:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        accumulator.push(np.array([stamp]), np.array([msg.vector.x]), np.array([msg.vector.z]))
    return accumulator


def read_bag(bag):
    """Per-topic message counts of a bag read with rosbags (every message deserialized) and
    with the mcap reader, and the log times per topic."""
    counts, times = {}, {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        metadata_counts = {c.topic: c.msgcount for c in reader.connections}
        for connection, log_time, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            times.setdefault(connection.topic, []).append(log_time)
        assert {c.topic for c in reader.connections} == CONTRACT_TOPICS
    mcap_counts = {}
    for path in sorted(Path(bag).glob('*.mcap')):
        with open(path, 'rb') as f:
            for _, channel, _ in make_reader(f).iter_messages():
                mcap_counts[channel.topic] = mcap_counts.get(channel.topic, 0) + 1
    assert mcap_counts == counts
    assert {k: v for k, v in metadata_counts.items() if v} == counts
    return counts, times


def input_counts(events):
    counts = {}
    for topic, _, _ in events:
        counts['/' + topic] = counts.get('/' + topic, 0) + 1
    return counts


def test_monitor_stream_kill_resume_and_log(ros_env, tmp_path):
    events = trial_inputs(4.0, 10.0)
    stamp_s = lambda e: e[1] * 1e-9 - events[0][1] * 1e-9  # noqa: E731
    seg1 = with_invalid([e for e in events if stamp_s(e) < 4.0])
    seg2 = [e for e in events if 4.0 <= stamp_s(e) < 7.0]
    seg3 = [e for e in events if stamp_s(e) >= 7.0]
    curve = parse_sn_curve('B1')
    parameters = {**SIM_PARAMS, **fatigue_params(tmp_path)}
    log = tmp_path / 'monitor.log'
    harness = Harness()
    monitor = start_monitor(ros_env, parameters, log_path=log)
    try:
        # Run A: a stream with one refused message of each kind; outputs equal the offline run.
        harness.wait_connected()
        responses, refused = offline_run(offline_pipeline(), seg1)
        assert refused == {'not_finite': 2, 'out_of_range': 1, 'unknown_joint': 1,
                           'stamp_backwards': 1}
        harness.stream(seg1, [len(r) for r in responses])
        assert_outputs_equal(harness.received, responses)
        offline = fed_fatigue(MinerAccumulator(curve), harness.received)
        assert offline.governing_damage > 0
        wait_until(lambda: published_life(harness) == pytest.approx(
            (offline.governing_damage, offline.remaining_life_years), rel=1e-9, abs=0.0), 10.0,
            'the damage and remaining life of the offline run')
        # Refusals counted per reason; the stream went on (all outputs above); stale deck.
        wait_until(lambda: any('deck motion stale' in s.message and s.level == b'\x01'
                               for s in harness.statuses('/simulator_node')), 10.0,
                   'a stale-deck warning')
        values = {kv.key: kv.value for kv in harness.statuses('/simulator_node')[-1].values}
        jc, imu = contract.JOINT_COMMANDS.name, contract.DECK_IMU.name
        assert values[f'{jc} rejected not_finite'] == '1'
        assert values[f'{jc} rejected out_of_range'] == '1'
        assert values[f'{jc} rejected unknown_joint'] == '1'
        assert values[f'{imu} rejected stamp_backwards'] == '1'
        assert values[f'{imu} rejected not_finite'] == '1'
        assert values['outputs published'] == str(len(harness.received[contract.BASE_STRESS.name]))
        fatigue_values = {kv.key: kv.value for kv in harness.statuses('/fatigue_node')[-1].values}
        for spot in ('+x+z', '+x-z', '-x+z', '-x-z'):
            assert float(fatigue_values[f'hot spot {spot} cycles']) > 0
        # A late subscriber gets the last remaining life at once: transient local.
        info = harness.node.get_publishers_info_by_topic('/' + contract.REMAINING_LIFE.name)
        assert [i.qos_profile.durability for i in info] == [DurabilityPolicy.TRANSIENT_LOCAL]
        late_node = rclpy.create_node('late_subscriber')
        got = []
        late_node.create_subscription(Float64, contract.REMAINING_LIFE.name,
                                      lambda m: got.append(m.data), QoSProfile(
                                          depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                          durability=DurabilityPolicy.TRANSIENT_LOCAL))
        for _ in range(100):
            rclpy.spin_once(late_node, timeout_sec=0.05)
            if got:
                break
        late_node.destroy_node()
        assert got and got[0] == harness.last(contract.REMAINING_LIFE.name).data

        # SIGKILL in the middle of the next stream.
        responses2, _ = offline_run(offline_pipeline(), seg1 + seg2)
        deck_events = len([e for e in seg2 if e[0] == imu])
        harness.stream(seg2, [len(r) for r in responses2[-deck_events:]],
                       stop_after=len(seg2) // 2)
        stale = harness.endpoints()
        monitor.send_signal(signal.SIGKILL)
        monitor.wait(10)
        shutil.copy(tmp_path / 'state.json', tmp_path / 'saved.json')
        saved = load_state(tmp_path / 'saved.json', curve)
        seg1_outputs = sum(len(r) for r in responses)
        assert seg1_outputs < saved.samples <= seg1_outputs + len(seg2) // 2
        saved_damage = saved.governing_damage
        (bag_a,) = sorted((tmp_path / 'logs').iterdir())
        # The killed file reads with the mcap stream reader up to its last complete chunk.
        salvaged = [salvage_records(p)[2] for p in sorted(bag_a.glob('*.mcap'))]
        assert sum(len(m) for m in salvaged) >= len(seg1)

        # Run B on sim time from /clock: damage resumes from the saved state.
        harness.close()
        harness = Harness('harness_b', fresh_participant=True)
        harness.publish_clock(seg3[0][1])
        monitor = start_monitor(ros_env, {**parameters, 'use_sim_time': True}, log_path=log)
        harness.wait_connected(stale)
        wait_until(lambda: harness.count(contract.DAMAGE.name) > 0, 20.0, 'the resumed damage')
        assert harness.last(contract.DAMAGE.name).data == saved_damage
        responses3, _ = offline_run(offline_pipeline(), seg3)
        harness.stream(seg3, [len(r) for r in responses3], clock=True)
        assert_outputs_equal(harness.received, responses3)
        resumed = fed_fatigue(saved, harness.received)
        assert resumed.governing_damage > saved_damage
        wait_until(lambda: published_life(harness) == pytest.approx(
            (resumed.governing_damage, resumed.remaining_life_years), rel=1e-9, abs=0.0), 10.0,
            'the damage and remaining life of the resumed run')
        outputs_b = {'/' + contract.TIP_DEFLECTION.name: harness.count(contract.TIP_DEFLECTION.name),
                     '/' + contract.BASE_STRESS.name: harness.count(contract.BASE_STRESS.name)}
        assert stop(monitor) == 0
    finally:
        if monitor.poll() is None:
            monitor.kill()
        harness.close()
    # Shutdown saved the state of every sample.
    final = load_state(tmp_path / 'state.json', curve)
    assert final.samples == resumed.samples
    assert_close(final.governing_damage, resumed.governing_damage)
    # Bag A, repaired at B's start, holds every message of run A's first stream at least.
    bag_b = next(p for p in sorted((tmp_path / 'logs').iterdir()) if p != bag_a)
    counts_a, _ = read_bag(bag_a)
    for topic, n in input_counts(seg1).items():
        assert n <= counts_a[topic] <= n + len(seg2)
    # Bag B, closed cleanly, holds exactly what went over the wire, logged on sim time.
    counts_b, times_b = read_bag(bag_b)
    assert {k: counts_b[k] for k in input_counts(seg3)} == input_counts(seg3)
    assert {k: counts_b[k] for k in outputs_b} == outputs_b
    assert all(counts_b['/' + t.name.lstrip('/')] > 0
               for t in (contract.DAMAGE, contract.REMAINING_LIFE, contract.DIAGNOSTICS))
    imu_times = np.array(times_b['/' + contract.DECK_IMU.name])
    assert seg3[0][1] <= imu_times.min() and imu_times.max() <= seg3[-1][1]


def test_corrupt_state_is_refused_until_an_operator_acts(ros_env, tmp_path):
    state = tmp_path / 'state.json'
    state.write_text('{"schema_version": 1, "sha256": "0", "state": {')
    parameters = {**fatigue_params(tmp_path), 'log_enabled': False}
    harness = Harness('corrupt_harness')
    try:
        for attempt, expected in (('first', 'moved aside'), ('second', 'lie beside it')):
            node = start_monitor(ros_env, parameters, module='g25_monitor.nodes.fatigue_node')
            try:
                wait_until(lambda: any(expected in s.message and s.level == b'\x02'
                                       for s in harness.statuses('/fatigue_node')), 30.0,
                           f'the {attempt} refusal in /diagnostics')
                assert harness.count(contract.DAMAGE.name) == 0
            finally:
                assert stop(node) == 0
            assert not state.exists()
            harness.reset()
        (aside,) = tmp_path.glob('state.json.corrupt-*')
        assert aside.read_text() == '{"schema_version": 1, "sha256": "0", "state": {'
        node = start_monitor(ros_env, {**parameters, 'start_new_state': True},
                             module='g25_monitor.nodes.fatigue_node')
        try:
            wait_until(lambda: harness.count(contract.DAMAGE.name) > 0
                       and harness.count(contract.REMAINING_LIFE.name) > 0, 30.0,
                       'a new damage and remaining life')
            assert harness.last(contract.DAMAGE.name).data == 0.0
            assert harness.last(contract.REMAINING_LIFE.name).data == math.inf
        finally:
            assert stop(node) == 0
        assert load_state(state, parse_sn_curve('B1')).samples == 0
        assert aside.exists()
    finally:
        harness.close()

