"""The SIGKILL campaign of ``bench/kill_campaign.py``, short: 5 kills of the monitor at random
moments while the real-time feeder runs on; every restart finds a valid state, the damage never
goes down, every restart gets ready, and a kill loses at most one checkpoint interval of input
plus the pipeline's lag at the kill and the time the monitor was down, and each restart's
first output comes within 2 s of its first deck sample and joint command."""
from pathlib import Path
import importlib.util

import pytest

# The bench module by its path: bench/ on sys.path would shadow the rainflow package with
# bench/rainflow.py for every test collected after this one.
_SPEC = importlib.util.spec_from_file_location(
    'kill_campaign', Path(__file__).resolve().parents[1] / 'bench' / 'kill_campaign.py')
kill_campaign = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(kill_campaign)

pytestmark = [pytest.mark.ros, pytest.mark.slow]

KILLS = 5
INTERVAL_S = 1.0
SLACK_S = 0.5
"""Scheduling on a shared 2-core machine: the first sample counted after the restart is a
little behind the feeder."""
LAG_SLACK_S = 2.0
"""The fatigue node, in the monitor's process behind its simulator, may lag the outputs this
test receives by more on a loaded machine (0.7 s seen at load average 7, 1.05 s at 8)."""


def test_five_kills_lose_no_state_and_at_most_a_checkpoint_interval(ros_env, tmp_path):
    result = kill_campaign.run_campaign(ros_env, tmp_path, KILLS, seed=1,
                                        checkpoint_interval_s=INTERVAL_S)
    per_kill = result['per_kill']
    assert result['feeder']['error'] is None and not result['feeder']['exhausted']
    assert result['corrupt_states'] == 0, result['corrupt_reasons']
    assert result['damage_decreases'] == 0
    assert result['restarts'] == KILLS and result['restarts_ready'] == KILLS
    assert result['dead_before_kill'] == 0 and result['tracebacks_in_log'] == 0
    assert result['final_exit_status'] == 0
    assert all(e['ready_log_s'] is not None for e in per_kill)
    # Within 2 s of having its inputs (its joint reader may match seconds after its deck
    # reader: 3 s seen, and once none came in 5 s, so the first record started after
    # max_gap_s without them, as the rule says).
    assert all(e['first_output_after_deck_s'] is not None for e in per_kill), per_kill
    for e in per_kill:
        if e['first_output_after_inputs_s'] is None:
            assert e['first_output_after_deck_s'] >= 5.0, e  # max_gap_s
        else:
            assert 0 <= e['first_output_after_inputs_s'] <= 2.0, e
    # Every kill's loss is known (the restart saved the gap it recorded) and bounded.
    assert result['lost_unresolved'] == 0, per_kill
    for entry in per_kill:
        # Lost: the input since the last checkpoint (one interval and what was in flight)...
        assert entry['since_checkpoint_s'] <= (INTERVAL_S + entry['lag_at_kill_s']
                                               + LAG_SLACK_S), entry
        # ... and the input of the downtime.
        assert 0 < entry['lost_s'] <= entry['since_checkpoint_s'] + entry['down_s'] + SLACK_S, \
            entry
    # The state moved on between kills, and the final state counts each restart as a gap.
    assert [e['samples'] for e in per_kill] == sorted(e['samples'] for e in per_kill)
    assert per_kill[-1]['samples'] > per_kill[0]['samples'] > 0
    assert result['final_damage'] >= per_kill[-1]['damage'] > 0
    assert result['final_gap_count'] >= KILLS
