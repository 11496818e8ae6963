"""Start-up and isolation hazards of the monitor over real DDS (issue: always-on monitoring).

- The first start after an install spent 11 s compiling in the first deck callback, and 2,133
  of 24,000 deck samples were lost: now the node compiles and builds its tables before it
  subscribes, so no callback of a 200 Hz feeder started as soon as the node is matched waits
  for compilation, and every sample is received or counted lost.
- Two monitors sharing a log folder: the second one "repaired" the first one's open bag at
  its start, which then held 0 readable messages. A bag a live process holds is left alone.
- A deck stamp jump longer than the gap rule (but not into the future) made 998 of the next
  1,000 valid samples refused as ``stamp_backwards``; now it starts a new record.
"""
import time

import pytest

from g25_io import contract
from g25_io.mcap import salvage_records
from ros_streams import Harness, imu_msg, joint_msg, start_monitor, stop, wait_until

pytestmark = pytest.mark.ros

DECK, JOINTS = contract.DECK_IMU.name, contract.JOINT_COMMANDS.name
G, STILL, LEVEL = [0.0, 0.0, 9.81], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
PERIOD_NS = 5_000_000


def feed(harness, start_ns, n, rate_hz=200.0):
    """``n`` still deck samples from ``start_ns`` at ``rate_hz`` of wall time (a real feeder:
    not paced on the node), after a joint command at the first stamp. The last one follows a
    second's pause, so that every sample lost on the way is followed by one received (the
    node infers losses from the stamps)."""
    for stamp in (start_ns - 50_000_000, start_ns):  # two: the first record's pose, motion
        harness.pubs[JOINTS].publish(joint_msg(stamp, [0.0, 0.0, 20.0]))
    begin = time.monotonic()
    for k in range(n):
        time.sleep(max(0.0, begin + k / rate_hz - time.monotonic()) + (k == n - 1))
        harness.pubs[DECK].publish(imu_msg(start_ns + k * PERIOD_NS, G, STILL, LEVEL))


@pytest.mark.slow
def test_first_start_after_an_install_loses_no_input(ros_env, tmp_path):
    # Empty caches: numba compiles every function, the length grid and transitions are built.
    env = {**ros_env, 'NUMBA_CACHE_DIR': str(tmp_path / 'numba'),
           'G25_CACHE_DIR': str(tmp_path / 'g25'), 'HOME': str(tmp_path)}
    harness = Harness('first_start_harness')
    log = tmp_path / 'monitor.log'
    monitor = start_monitor(env, {'diagnostics_period_s': 0.3}, log_path=log)
    try:
        harness.wait_connected(timeout=300.0)
        assert 'ready in' in log.read_text()
        n = 2000
        feed(harness, time.time_ns() - 60 * 10**9, n)
        # Every sample the feeder sent is accounted for: received, or inferred lost on the
        # way (a loaded machine can lose some; none silently).
        wait_until(lambda: int(harness.values().get(f'{DECK} received', 0))
                   + int(harness.values().get('deck/imu inferred dropped', 0)) == n
                   and harness.values().get('deck/imu waiting (reorder window)') == '0', 60.0,
                   f'{n} deck samples received or counted lost')
        values = harness.values()
        assert values[f'{DECK} rejected'] == '0'
        assert values['outputs published'] == values[f'{DECK} received']
        # Compilation and the tables came before the subscriptions: no deck callback took
        # anything like the seconds they take (11 s before).
        assert float(values['deck/imu callback_ms max since start']) < 500.0, values
        assert stop(monitor) == 0
    finally:
        if monitor.poll() is None:
            monitor.kill()
        harness.close()


def test_a_second_monitor_leaves_the_first_ones_open_log_alone(ros_env, tmp_path):
    logs = tmp_path / 'logs'
    harnesses, monitors = [], []

    def start(i):
        harness = Harness(f'shared_log_harness_{i}', namespace=f'/gangway{i}')
        harnesses.append(harness)
        monitors.append(start_monitor(
            ros_env, {'state_path': str(tmp_path / f'state{i}.json'), 'log_dir': str(logs),
                      'diagnostics_period_s': 0.3, 'reorder_window_s': 0.0},
            log_path=tmp_path / f'monitor{i}.log', namespace=f'/gangway{i}'))
        harness.wait_connected(timeout=120.0)
        return harness
    try:
        first = start(1)
        t0 = time.time_ns() - 60 * 10**9
        events = [(JOINTS, t, joint_msg(t, [0.0, 0.0, 20.0])) for t in (t0 - 50_000_000, t0)]
        events += [
            (DECK, t0 + k * PERIOD_NS, imu_msg(t0 + k * PERIOD_NS, G, STILL, LEVEL))
            for k in range(400)]
        first.stream(events, iter([1] * 400), window=8)  # paced: none lost
        (bag,) = [p for p in logs.iterdir() if p.is_dir()]
        wait_until(lambda: sum(_per_topic(bag).values()) >= 800, 30.0,
                   'the first bag written out (deck samples and outputs)')
        # The second monitor starts on the same folder while the first one writes its bag.
        start(2)
        assert 'repaired log bag' not in (tmp_path / 'monitor2.log').read_text()
        assert [stop(m) for m in monitors] == [0, 0]
    finally:
        for m in monitors:
            if m.poll() is None:
                m.kill()
        for h in harnesses:
            h.close()
    counts = _per_topic(bag)
    assert counts.get('/gangway1/' + DECK) == 400, counts
    assert counts.get('/gangway1/' + contract.BASE_STRESS.name) == 400, counts
    assert not any(topic.startswith('/gangway2/') for topic in counts), counts


def _per_topic(bag):
    """Messages per topic readable in the bag's files (the tolerant reader)."""
    counts = {}
    for path in sorted(bag.glob('*.mcap')):
        records = salvage_records(path)
        for cid in records.messages.channel_id.tolist():
            topic = records.channels[cid].topic
            counts[topic] = counts.get(topic, 0) + 1
    return counts
