"""Crash-safe persistence of the fatigue state (g25_fatigue.state), with a SIGKILL test."""
import hashlib
import json
import os
from pathlib import Path
import random
import signal
import subprocess
import sys

import numpy as np
import pytest

import fatigue_kill_worker as worker
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import (SCHEMA_VERSION, Checkpointer, StateFileError, StateLock,
                              StateLocked, load_state, load_states, save_state)

REPO = Path(__file__).resolve().parent.parent
CURVE = parse_sn_curve('F1:seawater-cp', thickness_m=0.03, design_fatigue_factor=3.0)


def accumulated(n=300, seed=3):
    rng = np.random.default_rng(seed)
    accumulator = MinerAccumulator(CURVE, hysteresis_pa=2e5)
    accumulator.push(np.arange(n) * 0.1, 50e6 * rng.standard_normal(n),
                     30e6 * rng.standard_normal(n))
    return accumulator


def test_save_and_load_round_trip_exactly(tmp_path):
    path = tmp_path / 'fatigue.json'
    accumulator = accumulated()
    save_state(path, accumulator)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['fatigue.json']  # no temp left
    assert load_state(path, CURVE).state() == accumulator.state()
    save_state(path, accumulated(400))                                     # replaces it
    assert load_state(path, CURVE).samples == 400


def test_the_measured_accumulator_is_saved_beside_the_models(tmp_path):
    """Both accumulators in one file under one checksum, each restored exactly; a file
    without the measured part (written before it existed) loads with none."""
    path = tmp_path / 'fatigue.json'
    model, measured = accumulated(300, seed=3), accumulated(200, seed=4)
    save_state(path, model, measured)
    document = json.loads(path.read_text())
    assert document['state']['measured'] == measured.state()
    restored, restored_measured = load_states(path, CURVE)
    assert restored.state() == model.state()
    assert restored_measured.state() == measured.state()
    assert load_state(path, CURVE).state() == model.state()
    # Tampering with the measured part fails the checksum like any other part.
    _rewrite(path, lambda d: d['state']['measured']['damage'].__setitem__(0, 0.0))
    with pytest.raises(StateFileError, match='checksum'):
        load_states(path, CURVE)
    # A file of before: the model's state alone.
    save_state(path, model)
    assert 'measured' not in json.loads(path.read_text())['state']
    restored, restored_measured = load_states(path, CURVE)
    assert restored.state() == model.state() and restored_measured is None


def test_missing_file_is_a_first_start(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_state(tmp_path / 'none.json', CURVE)


def _rewrite(path, edit):
    document = json.loads(path.read_text())
    edit(document)
    path.write_text(json.dumps(document))


def _corruptions():
    yield 'not JSON', 'corrupt', lambda p: p.write_text('{"schema_version": 1, "sha'), \
        'not a valid state file'
    yield 'truncated', 'corrupt', lambda p: p.write_bytes(p.read_bytes()[:-40]), \
        'not a valid state file'
    yield 'empty', 'corrupt', lambda p: p.write_bytes(b''), 'not a valid state file'
    yield 'checksum', 'corrupt', \
        lambda p: _rewrite(p, lambda d: d['state']['damage'].__setitem__(0, 0.5)), \
        'checksum failed'
    yield 'schema', 'mismatch', \
        lambda p: _rewrite(p, lambda d: d.__setitem__('schema_version', SCHEMA_VERSION + 1)), \
        f'schema version {SCHEMA_VERSION + 1}'


@pytest.mark.parametrize('case, reason, corrupt, message', list(_corruptions()))
def test_bad_file_is_refused_named_and_moved_aside(tmp_path, case, reason, corrupt, message):
    path = tmp_path / 'fatigue.json'
    save_state(path, accumulated())
    corrupt(path)
    original = path.read_bytes()
    with pytest.raises(StateFileError) as info:
        load_state(path, CURVE)
    assert str(path) in str(info.value) and message in str(info.value)
    assert not path.exists()
    assert info.value.moved_to.name.startswith(f'fatigue.json.{reason}-')
    assert info.value.moved_to.read_bytes() == original      # kept as it was


def test_state_for_another_curve_is_refused(tmp_path):
    path = tmp_path / 'fatigue.json'
    save_state(path, accumulated())
    other = parse_sn_curve('F1:seawater-cp', thickness_m=0.03, design_fatigue_factor=2.0)
    with pytest.raises(StateFileError, match='saved for S-N curve') as info:
        load_state(path, other)
    assert info.value.moved_to.name.startswith('fatigue.json.mismatch-')


def test_checkpoint_policy_saves_every_interval_of_stream_time(tmp_path):
    path = tmp_path / 'fatigue.json'
    checkpointer = Checkpointer(path, interval_s=10.0)
    accumulator = MinerAccumulator(CURVE)
    saved = []
    for second in range(35):
        accumulator.push([float(second)], [1e6 * (-1) ** second], [0.0])
        saved.append(checkpointer.maybe_save(accumulator))
    assert [i for i, s in enumerate(saved) if s] == [10, 20, 30]
    assert load_state(path, CURVE).samples == 31


def reference_run():
    """Damage per hot spot after each chunk of an uninterrupted run of the worker's signal."""
    accumulator = MinerAccumulator(worker.CURVE)
    after = [accumulator.damage.tolist()]
    for index in range(worker.N_CHUNKS):
        accumulator.push(*worker.chunk(index))
        after.append(accumulator.damage.tolist())
    return after


@pytest.mark.slow
def test_sigkill_at_random_moments_loses_at_most_the_last_checkpoint_interval(tmp_path):
    """20 SIGKILLs; each restart loads a valid state equal to the uninterrupted run's after
    the same samples, at most one checkpoint interval behind the last sample the worker
    reported done; the final damage equals the uninterrupted run's exactly."""
    reference = reference_run()
    interval_samples = round(worker.INTERVAL_S / worker.DT_S)
    path = tmp_path / 'fatigue.json'
    env = dict(os.environ, PYTHONPATH=f'{REPO}{os.pathsep}{os.environ.get("PYTHONPATH", "")}')
    command = [sys.executable, str(Path(worker.__file__)), str(path)]
    rng = random.Random(4)
    reported = 0
    replayed = 0
    for kill in range(21):
        process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env)
        tag, samples, damage = process.stdout.readline().split(' ', 2)
        samples = int(samples)
        assert tag == 'loaded' and samples % worker.CHUNK == 0
        assert json.loads(damage) == reference[samples // worker.CHUNK]
        assert reported - interval_samples <= samples <= reported + worker.CHUNK
        replayed += samples < reported
        if kill == 20:
            break
        for _ in range(rng.randint(1, 60)):
            line = process.stdout.readline()
            assert line.startswith('at '), line
        process.send_signal(signal.SIGKILL)
        complete = process.stdout.read().split('\n')[:-1]  # a kill can cut the last line
        process.wait()
        reported = int(([line for line in complete if line.startswith('at ')] or [line])[-1][3:])
    out, _ = process.communicate(timeout=60)
    tag, samples, damage = out.strip().split('\n')[-1].split(' ', 2)
    assert tag == 'done' and int(samples) == worker.N_CHUNKS * worker.CHUNK
    assert json.loads(damage) == reference[-1]
    assert replayed > 0  # some kills did lose work after a checkpoint, which was replayed
    assert sorted(p.name for p in tmp_path.iterdir()) in (['fatigue.json'],
                                                          ['fatigue.json', 'fatigue.json.tmp'])


def test_a_state_file_from_before_coverage_loads_with_no_gaps(tmp_path):
    path = tmp_path / 'fatigue.json'
    accumulator = accumulated()
    state = accumulator.state()
    for key in ('gap_s', 'gap_count', 'gaps'):
        del state[key]
    canonical = json.dumps(state, sort_keys=True, separators=(',', ':'))
    path.write_text(json.dumps({'schema_version': SCHEMA_VERSION, 'state': state,
                                'sha256': hashlib.sha256(canonical.encode()).hexdigest()}))
    restored = load_state(path, CURVE)
    assert restored.gap_s == 0.0 and restored.covered_s == accumulator.elapsed_s
    restored.push([accumulator.last_time_s + 1.0], [0.0], [0.0])   # after a restart: a gap
    assert restored.gap_count == 1 and restored.gap_s == pytest.approx(1.0)


def test_one_holder_of_a_state_file(tmp_path):
    path = tmp_path / 'fatigue.json'
    lock = StateLock(path, 'pid 1, /a/fatigue_node')
    with pytest.raises(StateLocked, match='held by another process .pid 1, /a/fatigue_node.'):
        StateLock(path, 'pid 2, /b/fatigue_node')
    lock.release()
    StateLock(path, 'pid 2, /b/fatigue_node').release()
