"""Heavy and late traffic over real DDS (loopback, the domain of this test process): the nodes
run in subprocesses and are fed from a harness node in this process.

* A burst of 5,000 deck samples at once: the DDS queue (best effort, keep last 50) drops most
  of them before the simulator node sees them; its ``/diagnostics`` counters account for
  every one (applied + refused + inferred dropped).
* Joint commands arriving behind the deck samples of the next 100 ms (within the 0.2 s
  reorder window): the monitor's outputs and damage are those of the offline run of the same
  inputs in stamp order and of ``g25 replay`` of the monitor's own MCAP log.
* Joint commands later than the window: counted as late and applied when they arrive, as
  docs/INTERFACE.md section 3 says (neither in stamp order nor left out).
"""
import itertools
import json
import math
from pathlib import Path
import time

import numpy as np
import pytest
import yaml

from g25_dynamics import kernel
from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import contract, replay
from g25_io.params_file import load_params
from g25_monitor.cli import main
from g25_monitor.nodes import simulator_node
from ros_streams import Harness, imu_msg, joint_msg, start_monitor, stop, trial_inputs, \
    wait_until

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]

DECK, JOINTS, WIND = contract.DECK_IMU.name, contract.JOINT_COMMANDS.name, contract.WIND.name
STRESS, TIP = contract.BASE_STRESS.name, contract.TIP_DEFLECTION.name
TIMEOUT = 60.0
"""Seconds any wait on the nodes may take (the machine is shared and loaded)."""
PERIOD_NS = 5_000_000
"""The nominal deck period: 200 Hz, the sea trials' rate (``seatrial.TrialSpec.imu_hz``)."""
BURST = 5000
WINDOW_S = 0.2
"""The simulator node's default ``reorder_window_s``."""
FAST = {'length_spacing_m': 1.0, 'initial_telescope_m': 16.0, 'diagnostics_period_s': 0.2}
"""Simulator-node parameters of the tests that compare with a stream of their own."""
CONVERT = {JOINTS: (kernel.JOINTS, simulator_node.joint_row),
           WIND: (kernel.WIND, simulator_node.wind_row),
           DECK: (kernel.DECK, simulator_node.imu_row)}
PAUSE = None
"""In a list of messages to publish: stop until the node has applied everything sent (its
deck input then goes quiet for two windows, and it flushes the reorder window)."""


def deck(stamp_ns):
    """A deck sample at rest: gravity only, level."""
    return imu_msg(stamp_ns, [0.0, 0.0, 9.81], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])


def latest(harness, node='/simulator_node'):
    """The values of the last ``/diagnostics`` status of ``node``, by key ({} before one)."""
    statuses = harness.statuses(node)
    return {kv.key: kv.value for kv in statuses[-1].values} if statuses else {}


def wait_status(harness, predicate, what, timeout=TIMEOUT):
    """Until the simulator node's last two statuses satisfy ``predicate(last, previous)``;
    returns the last one's values."""
    found = {}

    def check():
        statuses = harness.statuses('/simulator_node')[-2:]
        if len(statuses) < 2:
            return False
        last, previous = ({kv.key: kv.value for kv in s.values} for s in statuses[::-1])
        if predicate(last, previous):
            found.update(last)
            return True
        return False
    wait_until(check, timeout, what)
    return found


def count(values, key):
    return int(values[key])


def accepted(values):
    """Deck samples received and not refused."""
    return count(values, f'{DECK} received') - count(values, f'{DECK} rejected')


def settled(more=lambda last: True):
    """A :func:`wait_status` predicate: nothing arrived between the last two statuses, the
    reorder window is empty and every deck sample accepted has been applied (published)."""
    def predicate(last, previous):
        return (last[f'{DECK} received'] == previous[f'{DECK} received']
                and last[f'{DECK} waiting (reorder window)'] == '0'
                and count(last, 'outputs published') == accepted(last) and more(last))
    return predicate


def send_until_counted(harness, topic, msg, timeout=TIMEOUT):
    """The handshake: publish ``msg`` again until the simulator node counts it received (a
    sample sent before its reader has matched this writer back is lost). Returns how often
    it was sent (the repeats of a deck sample are refused as stamp_backwards)."""
    key = f'{topic} received'
    wait_until(lambda: latest(harness), timeout, 'diagnostics of the simulator node')
    before = count(latest(harness), key)
    deadline = time.monotonic() + timeout
    for sent in itertools.count(1):
        harness.pubs[topic].publish(msg)
        try:
            wait_until(lambda: count(latest(harness), key) > before, 1.0, f'{topic} counted')
            return sent
        except AssertionError:
            if time.monotonic() > deadline:
                raise


def published_outputs(harness):
    """Stamps (ns) and ``[tip x, tip z, stress x, stress z]`` of the outputs received."""
    with harness.lock:
        stress = [m for _, m in harness.received[STRESS]]
        tip = [m for _, m in harness.received[TIP]]
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in stress])
    tip_stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in tip])
    np.testing.assert_array_equal(tip_stamps, stamps)
    return stamps, np.array([[t.vector.x, t.vector.z, s.vector.x, s.vector.z]
                             for t, s in zip(tip, stress)])


def longest_pause(harness):
    """The longest wall time between two outputs received, and after which: a pause of two
    windows makes the node flush the window (its input quiet), and the inputs stamped before
    the samples flushed then come late."""
    with harness.lock:
        times = np.array([t for t, _ in harness.received[STRESS]])
    pauses = np.diff(times)
    k = int(np.argmax(pauses))
    return f'longest pause between outputs {pauses[k]:.3f} s, after output {k} of {times.size}'


def columns(outputs):
    """``[tip x, tip z, stress x, stress z]`` of a :class:`Response` or of raw output rows."""
    if isinstance(outputs, np.ndarray):
        return outputs[:, [0, 1, 3, 6]]
    return np.column_stack([outputs[k] for k in ('tip_deflection_x_m', 'tip_deflection_z_m',
                                                 'base_stress_x_pa', 'base_stress_z_pa')])


def assert_same_outputs(got, expected, what, bound=1e-9):
    """Equal to ``bound`` of each output's peak; returns the largest relative difference."""
    assert got.shape == expected.shape, what
    peaks = np.abs(expected).max(axis=0)
    worst = float((np.abs(got - expected).max(axis=0) / peaks).max())
    assert worst <= bound, f'{what}: outputs differ by {worst:.3g} of their peak'
    return worst


def behind_deck(events, delay_ns, which=lambda k: True):
    """``events`` (stamp order) as published when each joint command for which ``which(k)``
    holds (k: its index among the commands) waits behind the deck samples stamped up to
    ``delay_ns`` after it; the first message is a deck sample (the handshake's)."""
    out, held, k = [], [], 0
    for event in events:
        if event[0] == JOINTS:
            late, k = which(k), k + 1
            if late:
                held.append(event)
                continue
        out.append(event)
        if event[0] == DECK:
            while held and held[0][1] + delay_ns <= event[1]:
                out.append(held.pop(0))
    out += held
    first = next(i for i, e in enumerate(out) if e[0] == DECK)
    return [out[first]] + out[:first] + out[first + 1:]


def arrival_run(stream, items):
    """The simulator node's stream rule on ``items`` as they arrive (its own converters, one
    push per message; :data:`PAUSE` flushes the window, as the quiet node does), the rest
    flushed at the end: stamps (ns), output rows, inputs counted late."""
    stamps, outputs, late = [], [], 0
    for item in items + [PAUSE]:
        if item is PAUSE:
            result = stream.flush()
        else:
            topic, stamp, msg = item
            kind, row_of = CONVERT[topic]
            result = stream.push([kind], [stamp], [row_of(msg)])
            assert result.codes[0] == 0, (topic, stamp)
            late += int(result.late[0])
        stamps.append(result.stamp_ns)
        outputs.append(result.outputs)
    return np.concatenate(stamps), np.concatenate(outputs), late


def test_a_burst_of_5000_deck_samples_is_accounted_for_to_the_sample(ros_env, tmp_path):
    """5,000 valid deck samples (consecutive stamps at 200 Hz) published as fast as this
    process can, after a handshake. Before: "Bursts of 5,000 messages were mostly dropped
    before the node saw them (524 of 5,000 deck samples arrived) and no counter records the
    loss." Now the simulator node's /diagnostics account for every one: applied (outputs
    published) + refused (all reasons) + inferred dropped = 5,000, plus the one valid sample
    sent after the burst (the samples lost at the end of a burst show only in the interval to
    the next one). Nothing published is NaN or inf, the node stays up and exits 0.

    The loss is inferred from the stamps (``sample_gaps.SampleGaps``). With the period
    the median of the intervals a burst (most intervals several periods, their median 10)
    gave 267 received + 316 inferred of 5,002; with the stamp grid fitted from a record's
    first intervals, the first one never counted and set the period: 241 + 1,307 of 5,001
    when the burst's first sample to come through was 15 periods after the handshake's."""
    harness = Harness('traffic_burst_harness')
    # The burst spans 25 s of stamps: with the default max_gap_s (5 s) a run of more than
    # 1,000 samples lost in it is a record gap, not counted as dropped (seen once: 102
    # received, 3,899 inferred, 1,000 in a new record's gap).
    node = start_monitor(ros_env, {**FAST, 'max_gap_s': 30.0},
                         module='g25_monitor.nodes.simulator_node', log_path=tmp_path / 'node.log')
    try:
        harness.wait_connected()
        t0 = time.time_ns() - 60 * 10**9  # every stamp in the past: none is stamp_future
        # Two joint commands first (the first record starts with the first deck sample, at
        # their pose), then that deck sample until it is counted; settled: no repeat of it
        # still on the way.
        for stamp in (t0 - 2 * PERIOD_NS, t0 - PERIOD_NS):
            send_until_counted(harness, JOINTS, joint_msg(stamp, [0.0, 0.0, 16.0]))
        send_until_counted(harness, DECK, deck(t0))
        before = wait_status(harness, settled(), 'the handshake sample applied')
        burst = [deck(t0 + k * PERIOD_NS) for k in range(1, BURST + 1)]
        publish = harness.pubs[DECK].publish
        started = time.monotonic()
        for msg in burst:
            publish(msg)
        burst_s = time.monotonic() - started
        after = wait_status(harness, settled(lambda last: count(last, f'{DECK} received')
                                             > count(before, f'{DECK} received')),
                            'the burst applied and the node idle again')
        # The loss after the last sample that came through shows in the interval to the next
        # one: valid samples, each the next stamp, until one is counted (one lost on the way
        # is inferred from that interval too).
        trailing = 0
        while True:
            trailing += 1
            publish(deck(t0 + (BURST + trailing) * PERIOD_NS))
            try:
                final = wait_status(harness, settled(
                    lambda last: count(last, f'{DECK} received')
                    > count(after, f'{DECK} received')), 'the sample after the burst', 2.0)
                break
            except AssertionError:
                assert trailing < 30, 'no deck sample after the burst came through'
        assert node.poll() is None  # still running

        def delta(key):
            return count(final, key) - count(before, key)
        received, refused = delta(f'{DECK} received'), delta(f'{DECK} rejected')
        applied, dropped = delta('outputs published'), delta(f'{DECK} inferred dropped')
        sent = BURST + trailing
        summary = (f'{sent} sent in {burst_s:.2f} s: {received} received, {applied} applied, '
                   f'{refused} refused, {dropped} inferred dropped')
        # The burst did overrun the node's queue (otherwise this proves nothing about loss).
        assert received < BURST, summary
        assert applied + refused == received, summary
        assert applied + refused + dropped == sent, summary
        assert refused == 0 and all(
            delta(f'{DECK} rejected {reason}') == 0 for reason in
            ('not_finite', 'out_of_range', 'unknown_joint', 'malformed', 'stamp_backwards',
             'stamp_future')), summary
        assert final['callback errors'] == '0'
        assert final['model records'] == '1'
        # Every output published reached us, all finite, stamped with burst stamps in order.
        total = count(final, 'outputs published')
        wait_until(lambda: harness.count(STRESS) == total and harness.count(TIP) == total,
                   TIMEOUT, f'{total} outputs')
        stamps, outputs = published_outputs(harness)
        assert np.isfinite(outputs).all()
        assert stamps[0] == t0 and np.all(np.diff(stamps) > 0)
        assert np.all((stamps - t0) % PERIOD_NS == 0)
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()


def test_the_monitor_counts_every_base_stress_its_simulator_published(ros_env, tmp_path):
    """The ``monitor`` process under a burst of 5,000 deck samples at once: its fatigue node
    counts exactly the base-stress samples its simulator node published, however many the
    burst made the simulator lose. Before, the fatigue node took them through DDS, and a
    process at the edge of its cores lost 12 % of its own samples on that queue (a
    two-gangway session, docs/OPERATIONS.md §6): peaks missing, damage never counted."""
    harness = Harness('traffic_in_process_harness')
    node = start_monitor(ros_env, {**FAST, 'max_gap_s': 30.0, 'log_enabled': False,
                                   'state_path': str(tmp_path / 'state.json')},
                         log_path=tmp_path / 'node.log')
    try:
        harness.wait_connected()
        t0 = time.time_ns() - 60 * 10**9
        for stamp in (t0 - 2 * PERIOD_NS, t0 - PERIOD_NS):
            send_until_counted(harness, JOINTS, joint_msg(stamp, [0.0, 0.0, 16.0]))
        send_until_counted(harness, DECK, deck(t0))
        wait_status(harness, settled(), 'the handshake sample applied')
        for k in range(1, BURST + 1):
            harness.pubs[DECK].publish(deck(t0 + k * PERIOD_NS))
        final = wait_status(harness, settled(lambda last: count(last, f'{DECK} received') > 1),
                            'the burst applied and the node idle again')
        published = count(final, 'outputs published')

        def fatigue():
            statuses = harness.statuses('/fatigue_node')
            return {kv.key: kv.value for kv in statuses[-1].values} if statuses else {}
        wait_until(lambda: fatigue().get('samples') == str(published), TIMEOUT,
                   f'the fatigue node counting the {published} samples published')
        assert fatigue()[f'{STRESS} publishers matched'] == 'in process'
        assert fatigue()['callback errors'] == '0'
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()


TRIAL = (4.0, 10.0)
"""Start and length (s) of the sea trial streamed: the unstow and the luff moves (the joints
move from 5 s)."""
LATE_NS = 100_000_000
"""Joint commands wait behind the deck samples of the next 100 ms: within the window."""


def monitor_params(tmp_path):
    """config/monitor.yaml (the defaults, those of ``g25 replay``) with the state and the log
    in tmp_path, damage every 0.2 s and diagnostics every 0.2 s."""
    values = yaml.safe_load((REPO / 'config' / 'monitor.yaml').read_text())
    values['/**/simulator_node']['ros__parameters'].update(diagnostics_period_s=0.2)
    values['/**/fatigue_node']['ros__parameters'].update(
        state_path=str(tmp_path / 'state.json'), log_dir=str(tmp_path / 'logs'),
        publish_period_s=0.2, diagnostics_period_s=0.5)
    path = tmp_path / 'monitor.yaml'
    path.write_text(yaml.safe_dump(values))
    return path


@pytest.fixture(scope='module')
def trial():
    """The sea trial of :data:`TRIAL`, ``[(topic, stamp ns, message)]`` in stamp order (made
    once: drawing a sea trial takes seconds)."""
    return trial_inputs(*TRIAL)


def test_joint_commands_late_within_the_window_give_the_offline_and_replay_outputs(
        ros_env, tmp_path, capsys, trial):
    """A 10 s sea trial (the unstow and luff moves) streamed to the monitor with every joint
    command published after the deck samples of the next 100 ms (late, within the 0.2 s
    reorder window). Before: "Joint commands queued behind heavy traffic on the same writer
    arrive after later deck samples and are applied late: live damage 6.12e-10, the same valid
    inputs offline 1.14e-10, the replay of the monitor's own log 1.18e-10." Now the published
    tip deflection and base stress at every deck stamp, and the damage, are those of the
    same inputs offline in stamp order (the stream rule, the damage counted as ``g25
    replay`` counts it) and of ``g25 replay`` of the monitor's own MCAP log. Bound 1e-9 of
    each output's peak and 1e-9 relative on the damage: the node and the replay run the
    same stream rule on the same values, so they should agree to the bit (this trial's base
    stress moves by 8.5 MPa and its damage by 4.7x, 1.47e-11 to 6.88e-11, when the commands
    are applied on arrival, as without the window). No command counted late.

    The deck samples are best effort (keep last 50): the harness sends one only once all but
    48 of the outputs due have come back (the window holds 40), so none is dropped."""
    events = trial
    published = behind_deck(events, LATE_NS)
    assert sum(e[0] == JOINTS for e in published) == sum(e[0] == JOINTS for e in events)
    n_deck = sum(e[0] == DECK for e in events)
    n_wind = sum(e[0] == WIND for e in events)
    params = load_params()
    curve = parse_sn_curve('B1')
    pose = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    # Offline: the same inputs in stamp order through the stream rule (the node's converters,
    # no window needed), the damage counted as g25 replay counts it.
    offline_ns, offline, _ = arrival_run(GangwayStream(params, SimulatorConfig(), pose), events)
    accumulator = MinerAccumulator(curve)
    replay.count_damage(accumulator, offline_ns,
                        Response.of(replay.stamp_seconds(offline_ns), offline))
    damage = accumulator.governing_damage
    assert offline_ns.size == n_deck and damage > 0

    harness = Harness('traffic_late_harness')
    monitor = start_monitor(ros_env, {}, params_file=monitor_params(tmp_path),
                            log_path=tmp_path / 'monitor.log')
    try:
        harness.wait_connected()
        sent = send_until_counted(harness, DECK, published[0][2])
        harness.stream(published[1:], itertools.repeat(1), window=48, drain=False)
        wait_until(lambda: harness.count(STRESS) >= n_deck and harness.count(TIP) >= n_deck,
                   TIMEOUT, f'{n_deck} outputs')
        stamps, live = published_outputs(harness)
        np.testing.assert_array_equal(stamps, offline_ns)
        values = wait_status(harness, lambda last, _: accepted(last) == n_deck and last[
            f'{DECK} waiting (reorder window)'] == '0', 'the counters of the whole stream')
        assert values[f'{JOINTS} late'] == '0', longest_pause(harness)
        # Refused: only repeats of the handshake's sample.
        assert count(values, f'{DECK} rejected') == count(
            values, f'{DECK} rejected stamp_backwards') < sent
        assert count(values, f'{JOINTS} received') == len(events) - n_deck - n_wind
        assert values['model records'] == '1'
        assert_same_outputs(live, columns(offline), 'live against offline')
        wait_until(lambda: harness.last(contract.DAMAGE.name) is not None and math.isclose(
            harness.last(contract.DAMAGE.name).data, damage, rel_tol=1e-9), TIMEOUT,
            f'the offline damage {damage!r} (have {harness.last(contract.DAMAGE.name)})')
        assert stop(monitor) == 0
    finally:
        if monitor.poll() is None:
            monitor.kill()
        harness.close()
    # The monitor's own log replays to the same outputs and damage.
    (log,) = sorted((tmp_path / 'logs').iterdir())
    logged = replay.replay([log], params, SimulatorConfig(), curve, pose, progress=False)
    np.testing.assert_array_equal(logged.stamp_ns, offline_ns)
    assert_same_outputs(columns(logged.outputs), live, 'log replay against live')
    capsys.readouterr()
    assert main(['replay', str(log), '--json', '--no-progress']) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary['messages'][JOINTS] == len(events) - n_deck - n_wind
    assert summary['damage'] == pytest.approx(damage, rel=1e-9, abs=0)


BEYOND_NS = 300_000_000
"""Later than the 0.2 s window."""
COMMAND_EVERY = 10
"""Of the trial's 20 Hz joint commands every 10th is sent (2 Hz; and the second, as the first
record waits for two): one 0.3 s late is not overtaken by the next (which would refuse it as
stamp_backwards)."""
BEYOND_TRIAL_S = 6.0
"""Seconds of the trial streamed (from its start, 4 s)."""
LATE_AT_S = (1.5, 2.5, 3.5)
"""Stamps of the commands sent late, from the start of the stream (5.5, 6.5 and 7.5 s of the
trial: the joints move)."""


def test_joint_commands_later_than_the_window_are_counted_late_and_applied_on_arrival(
        ros_env, tmp_path, trial):
    """Of 6 s of the sea trial with joint commands at 2 Hz, three commands (while the joints
    move) are published after the deck samples of the next 300 ms, later than the 0.2 s
    window.
    Before the window every late command was applied on arrival without a trace; now (docs/
    INTERFACE.md section 3) one later than the window "is not refused: it is applied before
    the next deck sample and counted as late". Checked: /diagnostics counts exactly those
    three as ``gangway/joint_commands late``; the outputs are those of the stream rule on
    the same arrivals (bound 1e-9 of each output's peak: the same code on the same values),
    and differ both from the stamp-order run and from the run without the three commands
    (so they were applied, and applied late).

    To make the arrival exact, the harness stops before each late command until the node
    has applied every deck sample sent (its input quiet, it flushes the window) and sends
    the command then; the arrival run flushes at the same points."""
    start = trial[0][1]
    events = [e for e in trial if e[1] < start + int(BEYOND_TRIAL_S * 1e9)]
    commands = [e for k, e in enumerate(e for e in events if e[0] == JOINTS)
                if k == 1 or k % COMMAND_EVERY == 0]
    events = [e for e in events if e[0] != JOINTS or e in commands]
    late_ns = [start + int(round(t * 1e9)) for t in LATE_AT_S]
    late = [e for e in commands if e[1] in late_ns]
    assert len(late) == len(LATE_AT_S)
    published = []
    for item in behind_deck(events, BEYOND_NS, lambda k: commands[k] in late):
        if item in late:
            published.append(PAUSE)
        published.append(item)
    n_deck = sum(e[0] == DECK for e in events)
    config = SimulatorConfig(length_spacing_m=FAST['length_spacing_m'])
    params = load_params()
    pose = {'luff': 0.0, 'slew': 0.0, 'telescope': FAST['initial_telescope_m']}

    def stream(window_s):
        return GangwayStream(params, config, pose, reorder_window_s=window_s)
    expected_ns, expected, expected_late = arrival_run(stream(WINDOW_S), published)
    assert expected_late == len(late) and expected_ns.size == n_deck
    in_order_ns, in_order, _ = arrival_run(stream(0.0), events)
    without_ns, without, _ = arrival_run(stream(0.0), [e for e in events if e not in late])
    np.testing.assert_array_equal(in_order_ns, expected_ns)
    np.testing.assert_array_equal(without_ns, expected_ns)

    harness = Harness('traffic_beyond_harness')
    node = start_monitor(ros_env, FAST, module='g25_monitor.nodes.simulator_node',
                         log_path=tmp_path / 'node.log')
    try:
        harness.wait_connected()
        sent = send_until_counted(harness, DECK, published[0][2])
        segments = [list(g) for pause, g in itertools.groupby(published[1:],
                                                             lambda e: e is PAUSE) if not pause]
        sent_decks = 1
        for k, segment in enumerate(segments):
            if k:  # a late command: sent once every deck sample sent has been applied
                wait_until(lambda: harness.count(STRESS) == sent_decks, TIMEOUT,
                           f'the {sent_decks} outputs before late command {k}')
            harness.stream(segment, itertools.repeat(1), window=48, drain=False)
            sent_decks += sum(e[0] == DECK for e in segment)
        wait_until(lambda: harness.count(STRESS) == n_deck and harness.count(TIP) == n_deck,
                   TIMEOUT, f'{n_deck} outputs')
        values = wait_status(harness, lambda last, _: count(last, f'{JOINTS} received')
                             == len(commands) and accepted(last) == n_deck,
                             'the counters of the whole stream')
        assert values[f'{JOINTS} late'] == str(len(late))
        assert values[f'{JOINTS} rejected'] == '0'
        assert count(values, f'{DECK} rejected') == count(
            values, f'{DECK} rejected stamp_backwards') < sent
        stamps, live = published_outputs(harness)
        np.testing.assert_array_equal(stamps, expected_ns)
        assert_same_outputs(live, columns(expected), 'live against the arrival run')
        for other, what in ((in_order, 'in stamp order'), (without, 'without them')):
            worst = float((np.abs(live - columns(other)).max(axis=0)
                           / np.abs(columns(other)).max(axis=0)).max())
            assert worst > 1e-3, f'the late commands changed nothing against the run {what}'
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()
