"""No single message harms the simulator node (issue: always-on monitoring), over real DDS, each
hazard its own test: a deck sample stamped in 2038, a first deck sample stamped 0 and NaN, an
empty JointState, wind and deck readings of 1e300, a joint command stamped in 2038. The process
stays up, the refusal is counted under its reason, nothing published is non-finite, and the
valid samples after the bad one are applied (one bad stamp does not make the stream refuse what
follows). Inputs outside the model's envelope are applied and counted.
"""
import math
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from g25_io import contract
from ros_streams import Harness, header, imu_msg, joint_msg, start_monitor, stop, wait_until, \
    wind_msg

pytestmark = pytest.mark.ros

DECK, JOINTS, WIND = contract.DECK_IMU.name, contract.JOINT_COMMANDS.name, contract.WIND.name
G = [0.0, 0.0, 9.81]
LEVEL = [0.0, 0.0, 0.0, 1.0]
FAR_FUTURE_NS = 2147483647 * 10**9  # sec = INT32_MAX, 2038
STEP_NS = 5_000_000


def deck(stamp_ns, accel=G, gyro=(0.0, 0.0, 0.0)):
    return imu_msg(stamp_ns, accel, gyro, LEVEL)


# hazard: (topic, the bad message after the valid stamp t, reason, sent before any deck sample)
HAZARDS = {
    'first deck sample stamped 0 and NaN': (DECK, lambda t: deck(0, [math.nan, 0.0, 9.81]),
                                            'not_finite', True),
    'deck sample stamped 2038': (DECK, lambda t: deck(FAR_FUTURE_NS), 'stamp_future', False),
    'empty JointState': (JOINTS, lambda t: JointState(header=header(t, '')), 'malformed', False),
    'wind of 1e300 m/s': (WIND, lambda t: wind_msg(t, [1e300, 0.0, 0.0]), 'out_of_range', False),
    'deck sample of 1e300 m/s2': (DECK, lambda t: deck(t + 1, [1e300, 0.0, 9.81]),
                                  'out_of_range', False),
    'joint command stamped 2038': (JOINTS, lambda t: joint_msg(FAR_FUTURE_NS, [0.0, 0.0, 17.0]),
                                   'stamp_future', False),
}


def start_node(ros_env, tmp_path, name):
    harness = Harness(name)
    node = start_monitor(ros_env, {'length_spacing_m': 1.0, 'initial_telescope_m': 16.0,
                                   'diagnostics_period_s': 0.3},
                         module='g25_monitor.nodes.simulator_node',
                         log_path=tmp_path / 'node.log')
    return harness, node


def send(harness, topic, msg, pause=0.004):
    harness.pubs[topic].publish(msg)
    time.sleep(pause)


@pytest.mark.parametrize('hazard', HAZARDS)
def test_no_single_message_harms_the_simulator_node(ros_env, tmp_path, hazard):
    topic, bad, reason, first = HAZARDS[hazard]
    harness, node = start_node(ros_env, tmp_path, 'hazard_harness')
    try:
        harness.wait_connected()
        t = time.time_ns()
        if first:
            send(harness, topic, bad(t))
        # Two commands: the first record's pose and motion.
        for stamp in (t - 50_000_000, t):
            send(harness, JOINTS, joint_msg(stamp, [0.0, 0.0, 16.0]))
        for _ in range(50):
            t += STEP_NS
            send(harness, DECK, deck(t))
        if not first:
            send(harness, topic, bad(t))
        for _ in range(20):  # the valid stream goes on after it
            t += STEP_NS
            send(harness, DECK, deck(t))
        send(harness, JOINTS, joint_msg(t, [0.0, 0.0, 17.0]))  # a later command: accepted
        for _ in range(20):
            t += STEP_NS
            send(harness, DECK, deck(t))
        wait_until(lambda: harness.count(contract.BASE_STRESS.name) >= 90, 30.0, '90 outputs')
        assert node.poll() is None  # still running

        counters = harness.values
        # The last command applies once its deck sample leaves the reorder window.
        wait_until(lambda: counters().get('model joint telescope held') == '17', 10.0,
                   'diagnostics after the last command')
        values = counters()
        assert values[f'{topic} rejected {reason}'] == '1'
        assert sum(int(values[f'{name} rejected']) for name in (DECK, JOINTS, WIND)) == 1
        assert values['callback errors'] == '0'
        assert values['model records'] == '1'
        stress = np.array([[m.vector.x, m.vector.z]
                           for _, m in harness.received[contract.BASE_STRESS.name]])
        tip = np.array([[m.vector.x, m.vector.z]
                        for _, m in harness.received[contract.TIP_DEFLECTION.name]])
        assert len(stress) == 90 and np.isfinite(stress).all() and np.isfinite(tip).all()
        assert np.abs(stress).max() < 400e6  # the dead weight and a still deck, not 1e300
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                  for _, m in harness.received[contract.BASE_STRESS.name]]
        assert stamps == sorted(stamps) and stamps[-1] == t  # no record started at 0 or 2038
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()


def test_inputs_outside_the_envelope_are_applied_and_counted(ros_env, tmp_path):
    """A deck turning at 3 rad/s (no vessel deck does): applied, and its yaw acceleration loads
    the boom past yield; both counted as outside the model's envelope."""
    harness, node = start_node(ros_env, tmp_path, 'envelope_harness')
    try:
        harness.wait_connected()
        t = time.time_ns()
        for stamp in (t - 50_000_000, t):
            send(harness, JOINTS, joint_msg(stamp, [0.0, 0.0, 16.0]))
        for k in range(60):  # the last five turning at 3 rad/s
            t += STEP_NS
            send(harness, DECK, deck(t, gyro=(0.0, 0.0, 3.0 if k >= 55 else 0.0)))
        wait_until(lambda: harness.count(contract.BASE_STRESS.name) >= 60, 30.0, '60 outputs')
        counters = harness.values
        wait_until(lambda: counters().get(f'{DECK} received') == '60', 10.0, 'the counters')
        values = counters()
        assert values[f'{DECK} rejected'] == '0'
        assert values['outside envelope angular velocity'] == '5'
        assert values['outside envelope specific force'] == '0'
        stress = np.array([[m.vector.x, m.vector.z]
                           for _, m in harness.received[contract.BASE_STRESS.name]])
        assert np.isfinite(stress).all() and np.abs(stress[:-5]).max() < 355e6
        past_yield = int(np.sum(np.abs(stress).sum(axis=1) > 355e6))
        assert past_yield >= 1
        wait_until(lambda: counters().get('outside envelope base stress above yield')
                   == str(past_yield), 10.0, 'the outputs past yield counted')
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()


def test_a_stamp_jump_past_the_gap_rule_starts_a_new_record(ros_env, tmp_path):
    """Deck stamps jumping 40 s ahead (longer than max_gap_s, not ahead of the clock): before,
    998 of the next 1,000 valid samples were refused as stamp_backwards (the simulator stepped
    towards the jump); now a new record starts at the jump and every sample applies."""
    harness = Harness('jump_harness')
    node = start_monitor(ros_env, {'length_spacing_m': 1.0, 'diagnostics_period_s': 0.3,
                                   'reorder_window_s': 0.0},
                         module='g25_monitor.nodes.simulator_node',
                         log_path=tmp_path / 'node.log')
    try:
        harness.wait_connected()

        counters = harness.values
        t0 = time.time_ns() - 100 * 10**9
        # Two commands: the first record starts once it has a pose and a motion.
        events = [(JOINTS, t, joint_msg(t, [0.0, 0.0, 20.0])) for t in (t0 - 50_000_000, t0)]
        events += [(DECK, t0 + k * 5_000_000, deck(t0 + k * 5_000_000)) for k in range(200)]
        t1 = t0 + 40 * 10**9
        events += [(DECK, t1 + k * 5_000_000, deck(t1 + k * 5_000_000)) for k in range(1000)]
        harness.stream(events, iter([1] * 1200), window=8)

        wait_until(lambda: counters().get(f'{DECK} received') == '1200', 30.0,
                   'the diagnostics after the stream')
        values = counters()
        assert values[f'{DECK} rejected'] == '0'
        assert values['model records'] == '2'
        assert values['outputs published'] == '1200'
        assert values['deck/imu inferred dropped'] == '0'  # a gap is not a loss
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                  for _, m in harness.received[contract.BASE_STRESS.name]]
        assert stamps == [s for t, s, _ in events if t == DECK]
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()
