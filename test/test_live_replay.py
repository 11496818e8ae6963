"""Live replay (issue 6 item 4): a generated bag played over DDS to the monitor on sim time,
as ``ros2 bag play BAG --clock`` does, gives the damage of the offline ``g25 replay``."""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import bags, contract, replay, seatrial
from g25_io.params_file import load_params
from g25_monitor.cli import main
from ros_streams import Harness, start_monitor, stop, wait_until

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]
SPEC = seatrial.TrialSpec(duration_s=121.0, seed=31)
PLAY_S = 45.0
"""Seconds of the trial played: the unstow and luff moves and the slew, joints changing."""


def params_file(tmp_path):
    """config/monitor.yaml (the defaults, those of ``g25 replay``) with the state and the log
    in tmp_path and damage published every 0.2 s."""
    values = yaml.safe_load((REPO / 'config' / 'monitor.yaml').read_text())
    values['/**/fatigue_node']['ros__parameters'].update(
        state_path=str(tmp_path / 'state.json'), log_dir=str(tmp_path / 'logs'),
        publish_period_s=0.2, diagnostics_period_s=0.5)
    path = tmp_path / 'monitor.yaml'
    path.write_text(yaml.safe_dump(values))
    return path


def test_bag_played_with_clock_to_the_monitor_gives_the_offline_damage(ros_env, tmp_path,
                                                                       capsys):
    end = SPEC.start_ns + int(PLAY_S * 1e9)
    bag = tmp_path / 'trial'
    bags.write_bag(bag, [(t, m, q, s[s < end], r[:np.sum(s < end)]) for t, m, q, s, r in
                          seatrial.serialize_trial(seatrial.sample_trial(SPEC), SPEC)], 'mcap')
    events = [(topic.lstrip('/'), stamp, bytes(raw))
              for topic, _, stamp, raw in bags.iter_raw([bag])]
    first, last = events[0][1], events[-1][1]

    harness = Harness('live_replay_harness')
    harness.publish_clock(first)
    # The command of the README (live replay): -p use_sim_time applies to both nodes.
    monitor = start_monitor(ros_env, {'use_sim_time': True}, params_file=params_file(tmp_path),
                            log_path=tmp_path / 'monitor.log')
    try:
        harness.wait_connected()
        # Played as ros2 bag play does: in log-time order with /clock, joint commands and
        # wind at once; deck samples (best effort) paced so that none is dropped.
        # The monitor's 0.2 s reorder window holds 40 deck samples back: 8 more may be in
        # flight (more could overrun the best-effort queue while the executor is busy).
        # No pose is known before the first joint command: the deck samples stamped before
        # it give no output (stream rule 3).
        commanded = min(stamp for topic, stamp, _ in events
                        if topic == contract.JOINT_COMMANDS.name)
        harness.stream(events, (stamp >= commanded for topic, stamp, _ in events
                                if topic == contract.DECK_IMU.name),
                       window=48, clock=True, drain=False)
        params = load_params()
        record, offline = replay.timed_replay(
            [bag], params, SimulatorConfig(), parse_sn_curve('B1'),
            {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m},
            progress=False)
        # Every deck sample from the first joint command on gave its output, equal to the
        # offline one.
        stress = [m for _, m in harness.received[contract.BASE_STRESS.name]]
        assert record.stamp_ns[0] >= commanded and len(stress) == record.stamp_ns.size
        assert record.stamp_ns.size < offline['messages']['deck/imu']
        np.testing.assert_array_equal(
            [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in stress],
            record.stamp_ns)
        np.testing.assert_allclose(
            [[m.vector.x, m.vector.z] for m in stress],
            np.column_stack([record.outputs['base_stress_x_pa'],
                             record.outputs['base_stress_z_pa']]), rtol=1e-9, atol=1e-6)
        assert offline['damage'] > 0
        wait_until(lambda: harness.last(contract.DAMAGE.name) is not None and math.isclose(
            harness.last(contract.DAMAGE.name).data, offline['damage'], rel_tol=1e-9), 20.0,
            f'the offline damage {offline["damage"]!r}')
        assert harness.last(contract.REMAINING_LIFE.name).data == pytest.approx(
            offline['remaining_life_years'], rel=1e-6)
        # Both nodes on sim time: their diagnostics since the stream are stamped in bag time.
        harness.reset()
        wait_until(lambda: {s.name for _, a in harness.received[contract.DIAGNOSTICS.name]
                            for s in a.status} >= {'/simulator_node', '/fatigue_node'}, 10.0,
                   'diagnostics of both nodes')
        for _, array in harness.received[contract.DIAGNOSTICS.name]:
            stamp = array.header.stamp.sec * 10**9 + array.header.stamp.nanosec
            assert first <= stamp <= last, (array.status[0].name, stamp)
        assert stop(monitor) == 0
    finally:
        if monitor.poll() is None:
            monitor.kill()
        harness.close()
    # The monitor's own log bag, recorded on sim time, replays offline to the same damage.
    (log,) = sorted((tmp_path / 'logs').iterdir())
    assert main(['replay', str(log), '--json', '--no-progress']) == 0
    logged = json.loads(capsys.readouterr().out)
    assert logged['messages'] == offline['messages']
    assert logged['damage'] == pytest.approx(offline['damage'], rel=1e-9, abs=0)
