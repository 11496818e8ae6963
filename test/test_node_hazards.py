"""No single message harms the simulator node (issue: always-on monitoring), over real DDS: a
deck sample stamped in 2038, a first deck sample stamped 0 and NaN, an empty JointState, wind
and deck readings of 1e300, a joint command stamped in 2038. The process stays up, every
refusal is counted under its reason, nothing published is non-finite, and the valid samples
after each bad one are applied (one bad stamp does not make the stream refuse what follows).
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


def deck(stamp_ns, accel=G, gyro=(0.0, 0.0, 0.0)):
    return imu_msg(stamp_ns, accel, gyro, LEVEL)


def test_no_single_message_harms_the_simulator_node(ros_env, tmp_path):
    harness = Harness('hazard_harness')
    node = start_monitor(ros_env, {'length_spacing_m': 1.0, 'initial_telescope_m': 16.0,
                                   'diagnostics_period_s': 0.3},
                         module='g25_monitor.nodes.simulator_node',
                         log_path=tmp_path / 'node.log')
    try:
        harness.wait_connected()
        now = time.time_ns()
        sent = []

        def send(topic, msg, pause=0.004):
            harness.pubs[topic].publish(msg)
            sent.append(topic)
            time.sleep(pause)

        # The very first deck sample stamped 0, and NaN: refused, no record started at 0.
        send(DECK, deck(0, [math.nan, 0.0, 9.81]))
        t = now
        for _ in range(50):
            t += 5_000_000
            send(DECK, deck(t))
        bad = [(DECK, deck(FAR_FUTURE_NS)), (JOINTS, JointState(header=header(t, ''))),
               (WIND, wind_msg(t, [1e300, 0.0, 0.0])), (DECK, deck(t + 1, [1e300, 0.0, 9.81])),
               (JOINTS, joint_msg(FAR_FUTURE_NS, [0.0, 0.0, 17.0]))]
        for topic, msg in bad:
            send(topic, msg)
            for _ in range(20):  # the valid stream goes on after each
                t += 5_000_000
                send(DECK, deck(t))
        send(JOINTS, joint_msg(t, [0.0, 0.0, 17.0]))  # after the 2038 command: accepted
        for k in range(20):  # the last five turning at 3 rad/s: outside the envelope, applied
            t += 5_000_000
            send(DECK, deck(t, gyro=(0.0, 0.0, 3.0 if k >= 15 else 0.0)))
        valid_decks = 50 + 20 * len(bad) + 20
        wait_until(lambda: harness.count(contract.BASE_STRESS.name) >= valid_decks, 30.0,
                   f'{valid_decks} outputs')
        assert node.poll() is None  # still running

        counters = harness.values
        # The last command applies once its deck sample leaves the reorder window.
        wait_until(lambda: counters().get('model joint telescope held') == '17', 10.0,
                   'diagnostics after the last command')
        values = counters()
        assert values[f'{DECK} rejected not_finite'] == '1'
        assert values[f'{DECK} rejected stamp_future'] == '1'
        assert values[f'{DECK} rejected out_of_range'] == '1'
        assert values[f'{DECK} rejected stamp_backwards'] == '0'
        assert values[f'{JOINTS} rejected malformed'] == '1'
        assert values[f'{JOINTS} rejected stamp_future'] == '1'
        assert values[f'{WIND} rejected out_of_range'] == '1'
        assert values['callback errors'] == '0'
        assert values['model records'] == '1'
        assert values['model joint telescope held'] == '17'
        assert values['outside envelope angular velocity'] == '5'
        assert values['outside envelope specific force'] == '0'
        stress = np.array([[m.vector.x, m.vector.z]
                           for _, m in harness.received[contract.BASE_STRESS.name]])
        tip = np.array([[m.vector.x, m.vector.z]
                        for _, m in harness.received[contract.TIP_DEFLECTION.name]])
        assert len(stress) == valid_decks and np.isfinite(stress).all() and \
            np.isfinite(tip).all()
        # The dead weight and a still deck, not 1e300; then the 3 rad/s spin (its yaw
        # acceleration) loads the boom past yield: outside the envelope, counted.
        assert np.abs(stress[:-5]).max() < 400e6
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
