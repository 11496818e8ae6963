"""``g25 replay`` on bags the tests generate, in MCAP and sqlite3 storage and as ROS 1 bags: the
contract's JSON, storage independence, several bags as one accumulator, the ``--out`` bag and
report, ``--remap``, deck gaps, and bad bags (a clear line each, partial results where
anything is usable)."""
import json
import math
from pathlib import Path
import shutil
import subprocess
import sys

from mcap.reader import make_reader
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from g25_fatigue.miner import hot_spot_stresses
from g25_fatigue.rainflow import StreamingRainflow
from g25_fatigue.sn_curve import parse_sn_curve
from g25_dynamics.simulator import SimulatorConfig
from g25_io import bags, contract, replay, seatrial
from g25_io.mcap import TYPESTORE
from g25_io.params_file import load_params
from g25_monitor.cli import main
from ros1_bags import write_ros1

STORAGES = ('mcap', 'sqlite3')
SPEC = seatrial.TrialSpec(duration_s=121.0, seed=21)
INPUTS = ('deck/imu', 'gangway/joint_commands', 'wind')
OUTPUTS = ('g25/tip_deflection', 'g25/base_stress', 'g25/fatigue/damage', 'g25/remaining_life')
IMU_TOPIC, JOINT_TOPIC, WIND_TOPIC = ('/' + t.name for t in contract.INPUTS)
QOS = {'/' + t.name: t.qos for t in contract.INPUTS}
SUMMARY_KEYS = {'bag', 'duration_s', 'messages', 'max_abs_tip_deflection_m',
                'max_abs_base_stress_pa', 'damage', 'residue_damage', 'remaining_life_years',
                'coverage', 'realtime_factor'}


CROP_S = 40.0
"""Seconds of the trial in the test bags: the unstow and luff moves and part of the slew."""


@pytest.fixture(scope='module')
def trial(tmp_path_factory):
    """The first CROP_S of SPEC's trial in both storages: (folder, message counts and deck
    stamps, the raw messages in log-time order)."""
    root = tmp_path_factory.mktemp('replay')
    end = SPEC.start_ns + int(CROP_S * 1e9)
    topics = [(topic, msgtype, qos, stamps[stamps < end], raws[:np.sum(stamps < end)])
              for topic, msgtype, qos, stamps, raws in
              seatrial.serialize_trial(seatrial.sample_trial(SPEC), SPEC)]
    for storage in STORAGES:
        bags.write_bag(root / storage, topics, storage)
    expected = {'messages': {t.lstrip('/'): len(raws) for t, _, _, _, raws in topics},
                'deck_stamp_ns': topics[0][3]}
    return root, expected, list(bags.iter_raw([root / 'mcap']))


def write_messages(path, messages, storage='mcap'):
    """A bag of ``(topic, msgtype, log time, raw)`` messages; the QoS of the contract."""
    topics = {}
    for topic, msgtype, stamp, raw in messages:
        entry = topics.setdefault(topic, (msgtype, [], []))
        entry[1].append(stamp)
        entry[2].append(raw)
    bags.write_bag(path, [(topic, msgtype, QOS.get(topic, contract.WIND.qos), stamps, raws)
                           for topic, (msgtype, stamps, raws) in topics.items()], storage)
    return path


def run(capsys, *args):
    """``g25 replay ARGS --json --no-progress`` in-process: (exit status, JSON or None,
    stderr lines)."""
    status = main(['replay', *map(str, args), '--json', '--no-progress'])
    out, err = capsys.readouterr()
    return status, (json.loads(out) if out.strip() else None), err.splitlines()


def replayed(capsys, *args, expect=None):
    """The JSON of a replay that must succeed without a warning (or with the one holding
    ``expect``)."""
    status, result, err = run(capsys, *args)
    assert status == 0 and err == ([] if expect is None else [
        line for line in err if expect in line]), err
    return result


def assert_contract(result, bag, expected):
    assert set(result) == SUMMARY_KEYS
    assert result['bag'] == str(bag)
    stamps = expected['deck_stamp_ns']
    assert isinstance(result['duration_s'], float)
    assert result['duration_s'] == pytest.approx((stamps[-1] - stamps[0]) * 1e-9, abs=2e-9)
    assert result['messages'] == expected['messages']
    assert all(isinstance(v, int) for v in result['messages'].values())
    for key in ('max_abs_tip_deflection_m', 'max_abs_base_stress_pa'):
        assert set(result[key]) == {'x', 'z'}
        assert all(isinstance(v, float) and v > 0 for v in result[key].values())
    for key in ('damage', 'remaining_life_years', 'realtime_factor'):
        assert isinstance(result[key], float) and math.isfinite(result[key]) and result[key] > 0
    assert result['damage'] < 1


def read_back(bag):
    """Messages per topic of a bag read with rosbags (every message deserialized) and, the
    same, with the mcap reader; and the deserialized messages of the output topics."""
    counts, outputs = {}, {}
    with AnyReader([Path(bag)], default_typestore=TYPESTORE) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            topic = connection.topic.lstrip('/')
            counts[topic] = counts.get(topic, 0) + 1
            if topic in OUTPUTS:
                outputs.setdefault(topic, []).append(msg)
    mcap_counts = {}
    for path in sorted(Path(bag).glob('*.mcap')):
        with open(path, 'rb') as f:
            for _, channel, _ in make_reader(f).iter_messages():
                topic = channel.topic.lstrip('/')
                mcap_counts[topic] = mcap_counts.get(topic, 0) + 1
    assert mcap_counts == counts
    return counts, outputs


def test_contract_json_output_bag_and_report_in_a_subprocess(trial, tmp_path, capsys):
    root, arrays, _ = trial
    out = tmp_path / 'out'
    proc = subprocess.run([sys.executable, '-m', 'g25_monitor.cli', 'replay', str(root / 'mcap'),
                           '--out', str(out), '--json'], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert_contract(result, root / 'mcap', arrays)
    assert 'warning' not in proc.stderr and 'error' not in proc.stderr
    assert 'replay' in proc.stderr  # the tqdm bar, on stderr only

    # The output bag: every input and output topic, read with rosbags and with mcap.
    counts, outputs = read_back(out / 'bag')
    assert {t: counts[t] for t in INPUTS} == result['messages']
    n_deck = result['messages']['deck/imu']
    assert counts['g25/tip_deflection'] == counts['g25/base_stress'] == n_deck
    assert set(counts) == set(INPUTS) | set(OUTPUTS)
    stress = np.array([[m.vector.x, m.vector.y, m.vector.z] for m in outputs['g25/base_stress']])
    tip = np.array([[m.vector.x, m.vector.y, m.vector.z] for m in outputs['g25/tip_deflection']])
    assert {m.header.frame_id for m in outputs['g25/base_stress']} == {'g25_base'}
    assert not stress[:, 1].any() and not tip[:, 1].any()
    assert np.abs(stress[:, 0]).max() == result['max_abs_base_stress_pa']['x']
    assert np.abs(stress[:, 2]).max() == result['max_abs_base_stress_pa']['z']
    assert np.abs(tip[:, 2]).max() == result['max_abs_tip_deflection_m']['z']
    # Outputs are stamped with their inputs: the deck stamps of the input bag.
    np.testing.assert_array_equal(
        [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in outputs['g25/base_stress']],
        arrays['deck_stamp_ns'])
    # Damage once a second of stamp time, increasing, the last one the summary's.
    damage = [m.data for m in outputs['g25/fatigue/damage']]
    assert len(damage) == counts['g25/remaining_life'] == math.ceil(result['duration_s'])
    assert damage[-1] == result['damage'] and np.all(np.diff(damage) >= 0)
    assert outputs['g25/remaining_life'][-1].data == result['remaining_life_years']
    # The residue's damage, counted apart from the replay's accumulator: each hot spot of the
    # output stress through one rainflow counter, the governing one (most closed damage) its
    # residue closed as half cycles at the end.
    curve = parse_sn_curve('B1')
    closed, residue = [], []
    for sigma in hot_spot_stresses(stress[:, 0], stress[:, 2]):
        counter = StreamingRainflow()
        cycles = counter.push(sigma)
        closed.append(curve.damage(cycles[:, 0], cycles[:, 2]))
        cycles = counter.close()
        residue.append(curve.damage(cycles[:, 0], cycles[:, 2]))
    governing = int(np.argmax(closed))
    assert result['damage'] == pytest.approx(closed[governing], rel=1e-9, abs=0)
    assert result['residue_damage'] == pytest.approx(residue[governing], rel=1e-9, abs=0)
    assert result['residue_damage'] > 0
    # The report: a PNG image.
    png = (out / 'report.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and png[12:16] == b'IHDR'
    assert int.from_bytes(png[16:20], 'big') > 400 and int.from_bytes(png[20:24], 'big') > 400

    # The output bag replays to the same result.
    again = replayed(capsys, out / 'bag')
    assert again['messages'] == result['messages']
    assert again['damage'] == pytest.approx(result['damage'], rel=1e-9, abs=0)
    for key in ('duration_s', 'max_abs_tip_deflection_m', 'max_abs_base_stress_pa',
                'remaining_life_years'):
        assert again[key] == pytest.approx(result[key], rel=1e-9, abs=0), key


def test_both_storages_give_the_same_result(trial, capsys):
    root, arrays, _ = trial
    results = {s: replayed(capsys, root / s) for s in STORAGES}
    for storage, result in results.items():
        assert_contract(result, root / storage, arrays)
    mcap, sqlite = results['mcap'], results['sqlite3']
    assert sqlite['damage'] == pytest.approx(mcap['damage'], rel=1e-12, abs=0)
    for key in ('duration_s', 'messages', 'max_abs_tip_deflection_m', 'max_abs_base_stress_pa',
                'remaining_life_years'):
        assert sqlite[key] == pytest.approx(mcap[key], rel=1e-12, abs=0), key


def test_several_bags_continue_one_accumulator_in_time_order(trial, tmp_path, capsys):
    root, _, messages = trial
    whole = replayed(capsys, root / 'mcap')
    seam = messages[len(messages) // 2][2]
    first = write_messages(tmp_path / 'first', [m for m in messages if m[2] < seam], 'mcap')
    second = write_messages(tmp_path / 'second', [m for m in messages if m[2] >= seam],
                            'sqlite3')
    # Given out of order, replayed in time order as one record: at the seam the simulator
    # and the rainflow counter carry on, so the split changes nothing (the input stream is
    # the same rows); the summed damages of separate replays are not the whole's.
    split = replayed(capsys, second, first)
    assert split['bag'] == [str(second), str(first)]
    assert split['messages'] == whole['messages']
    assert split['duration_s'] == whole['duration_s']
    assert split['damage'] == pytest.approx(whole['damage'], rel=1e-9, abs=0)
    assert split['max_abs_base_stress_pa'] == whole['max_abs_base_stress_pa']
    # The second bag alone starts with a deck sample before its first joint command.
    apart = replayed(capsys, first)['damage'] + replayed(
        capsys, second, expect='1 samples stamped before the first joint command')['damage']
    assert not math.isclose(apart, whole['damage'], rel_tol=1e-6)
    # Bags that overlap (a recorder restarted): the repeated samples are refused, named.
    overlap = write_messages(tmp_path / 'overlap', [m for m in messages
                                                    if m[2] < seam + 2 * 10**9], 'mcap')
    status, result, err = run(capsys, overlap, second)
    assert status == 0
    assert result['damage'] == pytest.approx(whole['damage'], rel=1e-9, abs=0)
    assert any('topic deck/imu: message 0 refused (stamp_backwards)' in line for line in err)


# ---------------------------------------------------------------- bad bags

def damaged(messages, topic, stamp_from=None, nan_accel=()):
    """``messages`` with some of ``topic`` damaged, log times as recorded:
    ``stamp_from[i] = j`` gives message i the header stamp of message j (counted on the
    topic), ``nan_accel`` the messages whose linear_acceleration.y becomes NaN."""
    mine = [k for k, m in enumerate(messages) if m[0] == topic]
    out = list(messages)
    for i, j in (stamp_from or {}).items():
        t, msgtype, log_time, raw = out[mine[i]]
        # CDR: 4 bytes encapsulation, then header.stamp sec (int32) and nanosec (uint32)
        out[mine[i]] = (t, msgtype, log_time, raw[:4] + messages[mine[j]][3][4:12] + raw[12:])
    for i in nan_accel:
        t, msgtype, log_time, raw = out[mine[i]]
        msg = TYPESTORE.deserialize_cdr(raw, msgtype)
        msg.linear_acceleration.y = math.nan
        out[mine[i]] = (t, msgtype, log_time, TYPESTORE.serialize_cdr(msg, msgtype))
    return out


def without(messages, topic, indices):
    """``messages`` less the messages of ``topic`` at the given indices (counted on the topic)."""
    kept, n = [], 0
    for m in messages:
        if m[0] == topic:
            n += 1
            if n - 1 in indices:
                continue
        kept.append(m)
    return kept


def assert_warned(err, *parts):
    """Every stderr line is one warning; one of them holds all of ``parts``."""
    assert err and all(line.startswith('g25 replay: warning: ') for line in err), err
    assert any(all(p in line for p in parts) for line in err), (parts, err)


@pytest.mark.parametrize('storage', STORAGES)
def test_stamps_backwards_and_nan_samples_are_refused_and_named(trial, tmp_path, capsys,
                                                                storage):
    _, expected, messages = trial
    bad = damaged(damaged(messages, IMU_TOPIC, {6000: 5990}, nan_accel=(3000, 3001)),
                  JOINT_TOPIC, {500: 490})
    bag = write_messages(tmp_path / 'bad', bad, storage)
    status, result, err = run(capsys, bag)
    assert status == 0
    assert_warned(err, str(bag), 'topic deck/imu: message 6000 refused (stamp_backwards)',
                  'not after the last accepted one')
    assert_warned(err, str(bag), 'topic gangway/joint_commands: message 500 refused '
                  '(stamp_backwards)')
    for i in (3000, 3001):
        assert_warned(err, str(bag), f'topic deck/imu: message {i} refused (not_finite)',
                      'linear_acceleration.y is not finite')
    assert result['messages'] == expected['messages']
    # The partial result: exactly that of the bag without the dropped samples.
    clean = without(without(messages, IMU_TOPIC, {3000, 3001, 6000}),
                    JOINT_TOPIC, {500})
    expected = replayed(capsys, write_messages(tmp_path / 'clean', clean, storage))
    assert result['damage'] == expected['damage']
    assert result['max_abs_base_stress_pa'] == expected['max_abs_base_stress_pa']


def test_inputs_outside_the_envelope_are_applied_and_counted(trial, tmp_path, capsys):
    """A spell of 3 rad/s gyro readings (no vessel deck turns so fast; a hand-held IMU does):
    applied, one warning with the count, and the run goes on to its result."""
    _, expected, messages = trial
    mine = [k for k, m in enumerate(messages) if m[0] == IMU_TOPIC][1000:1050]
    spun = list(messages)
    for k in mine:
        topic, msgtype, log_time, raw = spun[k]
        msg = TYPESTORE.deserialize_cdr(raw, msgtype)
        msg.angular_velocity.z = 3.0
        spun[k] = (topic, msgtype, log_time, TYPESTORE.serialize_cdr(msg, msgtype))
    status, result, err = run(capsys, write_messages(tmp_path / 'spun', spun))
    assert status == 0 and result['messages'] == expected['messages']
    assert_warned(err, "outside the model's envelope: 50 deck samples with angular velocity")


@pytest.mark.parametrize('storage', STORAGES)
def test_unknown_message_types_and_a_missing_joint_topic(trial, tmp_path, capsys, storage):
    _, expected, messages = trial
    counts = expected['messages']
    text = TYPESTORE.serialize_cdr(TYPESTORE.types['std_msgs/msg/String']('gust'),
                                         'std_msgs/msg/String')
    strange = [(t, 'std_msgs/msg/String', s, text) if t == WIND_TOPIC else (t, m, s, r)
               for t, m, s, r in messages]
    strange.append(('/chatter', 'std_msgs/msg/String', messages[5][2], text))
    status, result, err = run(capsys, write_messages(tmp_path / 'strange', strange, storage),
                              '--out', tmp_path / 'out')
    assert status == 0
    assert_warned(err, 'topic /wind: message type std_msgs/msg/String instead of '
                  f'geometry_msgs/msg/Vector3Stamped; {counts["wind"]} messages ignored')
    assert result['messages']['wind'] == 0
    # The output bag leaves them out too: every message in it reads as its declared type.
    written, _ = read_back(tmp_path / 'out' / 'bag')
    assert 'wind' not in written and 'chatter' not in written
    assert written['deck/imu'] == written['g25/base_stress'] == counts['deck/imu']
    calm = replayed(capsys, write_messages(tmp_path / 'calm', [
        m for m in messages if m[0] != WIND_TOPIC], storage), expect='on topic wind')
    assert result['damage'] == calm['damage']

    status, result, err = run(capsys, write_messages(tmp_path / 'nojoints', [
        m for m in messages if m[0] != JOINT_TOPIC], storage))
    assert status == 0
    assert_warned(err, 'no sensor_msgs/msg/JointState messages on topic gangway/joint_commands')
    assert result['messages'] == {**counts, 'gangway/joint_commands': 0}
    assert result['damage'] > 0 and math.isfinite(result['remaining_life_years'])


def test_truncated_mcap_gives_the_result_of_its_intact_part(trial, tmp_path, capsys):
    root, _, _ = trial
    source = next((root / 'mcap').glob('*.mcap')).read_bytes()
    cut = int(np.random.default_rng().integers(len(source) // 3, 2 * len(source) // 3))
    bag = tmp_path / 'cut'
    shutil.copytree(root / 'mcap', bag)
    file = next(bag.glob('*.mcap'))
    file.write_bytes(source[:cut])
    status, result, err = run(capsys, bag)
    assert status == 0, err
    assert_warned(err, str(file), f'truncated at byte {cut}')
    full = replayed(capsys, root / 'mcap')
    assert 0 < result['messages']['deck/imu'] < full['messages']['deck/imu']
    assert 0 < result['duration_s'] < full['duration_s']
    # What survives is a prefix in log time: the result is that of a clean bag of it.
    intact = list(bags.iter_raw([bag]))
    assert result['messages']['deck/imu'] == sum(m[0] == IMU_TOPIC for m in intact)
    expected = replayed(capsys, write_messages(tmp_path / 'prefix', intact))
    assert result['damage'] == expected['damage'] > 0


def test_nothing_usable_is_one_error_line_and_a_non_zero_exit(trial, tmp_path, capsys):
    root, _, messages = trial
    (tmp_path / 'notes.mcap').write_text('not a bag\n')
    (tmp_path / 'folder').mkdir()
    source = next((root / 'mcap').glob('*.mcap')).read_bytes()
    (tmp_path / 'head.mcap').write_bytes(source[:300])
    joints_only = write_messages(tmp_path / 'joints_only', [
        m for m in messages if m[0] == JOINT_TOPIC], 'sqlite3')
    for bag, problem in ((tmp_path / 'notes.mcap', 'not an MCAP file'),
                         (tmp_path / 'folder', 'not a rosbag2 folder'),
                         (tmp_path / 'missing', 'not a rosbag2 folder'),
                         (tmp_path / 'head.mcap', 'no usable'),
                         (joints_only, 'no usable deck/imu samples')):
        status, result, err = run(capsys, bag)
        assert status != 0 and result is None, bag
        assert len(err) == 1 and err[0].startswith('g25 replay: error: '), err
        assert str(bag) in err[0] and problem in err[0], err


def test_an_unusable_bag_among_usable_ones_is_a_warning(trial, tmp_path, capsys):
    root, _, _ = trial
    (tmp_path / 'notes.mcap').write_text('not a bag\n')
    status, result, err = run(capsys, root / 'mcap', tmp_path / 'notes.mcap')
    assert status == 0
    assert_warned(err, str(tmp_path / 'notes.mcap'), 'not an MCAP file', 'skipped')
    assert result['damage'] == replayed(capsys, root / 'mcap')['damage']


# ---------------------------------------------------------------- real archives

FIGURES = ('duration_s', 'messages', 'max_abs_tip_deflection_m', 'max_abs_base_stress_pa',
           'damage', 'residue_damage', 'remaining_life_years', 'coverage')


def renamed(messages, names):
    """``messages`` with their topics renamed by ``names`` {old: new}."""
    return [(names.get(t, t), *rest) for t, *rest in messages]


def test_remap_reads_the_deck_from_another_topic(trial, tmp_path, capsys):
    root, expected, messages = trial
    whole = replayed(capsys, root / 'mcap')
    bag = write_messages(tmp_path / 'raw', renamed(messages, {IMU_TOPIC: '/imu/data_raw'}))
    # Without the remap: one line naming the bag, the topic, and the topic it may be on.
    status, result, err = run(capsys, bag)
    assert status == 2 and result is None and len(err) == 1
    assert err[0].startswith(f'g25 replay: error: {bag}: no usable deck/imu samples')
    assert (f'{bag}: no sensor_msgs/msg/Imu messages on topic deck/imu (topics of that type: '
            '/imu/data_raw; --remap deck/imu:=/imu/data_raw reads one)') in err[0]
    # With it: exactly the figures of the same trial on deck/imu.
    out = tmp_path / 'out'
    remapped = replayed(capsys, bag, '--remap', 'deck/imu:=/imu/data_raw', '--out', out)
    assert {k: remapped[k] for k in FIGURES} == {k: whole[k] for k in FIGURES}
    # The --out bag holds the inputs on the contract's names, and replays without a remap.
    written, _ = read_back(out / 'bag')
    assert set(written) == set(INPUTS) | set(OUTPUTS)
    assert {t: written[t] for t in INPUTS} == expected['messages']
    again = replayed(capsys, out / 'bag')
    assert {k: again[k] for k in FIGURES} == {k: whole[k] for k in FIGURES}
    # Every input remapped, names as a recorder of another namespace wrote them.
    names = {IMU_TOPIC: '/vessel/imu', JOINT_TOPIC: 'gw2/joint_commands',
             WIND_TOPIC: '/met/wind'}
    bag = write_messages(tmp_path / 'all', renamed(messages, names), 'sqlite3')
    result = replayed(capsys, bag, '--remap', 'deck/imu:=/vessel/imu', '--remap',
                      'gangway/joint_commands:=/gw2/joint_commands', '--remap', 'wind:=met/wind')
    assert {k: result[k] for k in FIGURES} == {k: whole[k] for k in FIGURES}


def test_remap_names_the_recorded_topic_in_warnings(trial, tmp_path, capsys):
    _, _, messages = trial
    bad = damaged(renamed(messages, {IMU_TOPIC: '/imu/data_raw'}), '/imu/data_raw',
                  nan_accel=(3000,))
    bag = write_messages(tmp_path / 'bad', bad)
    status, _, err = run(capsys, bag, '--remap', 'deck/imu:=/imu/data_raw')
    assert status == 0
    assert_warned(err, str(bag), 'topic /imu/data_raw (read as deck/imu): message 3000 refused '
                  '(not_finite)')


@pytest.mark.parametrize('argument, problem', [
    ('deck/imu=/imu/data_raw', "--remap 'deck/imu=/imu/data_raw': expected FROM:=TO"),
    (':=/imu/data_raw', "--remap ':=/imu/data_raw': expected FROM:=TO"),
    ('deck/imu:=', "--remap 'deck/imu:=': expected FROM:=TO"),
    ('imu:=/imu/data_raw', "--remap 'imu:=/imu/data_raw': 'imu' is not an input or measured "
     'topic of the contract (deck/imu, gangway/joint_commands, wind, '
     'g25/measured/base_strain, g25/measured/tip_imu)'),
    ('g25/tip_deflection:=/tip', "'g25/tip_deflection' is not an input or measured topic"),
])
def test_a_bad_remap_is_one_error_line(trial, capsys, argument, problem):
    root, _, _ = trial
    status, result, err = run(capsys, root / 'mcap', '--remap', argument)
    assert status == 2 and result is None
    assert len(err) == 1 and err[0].startswith('g25 replay: error: ') and problem in err[0], err
    status, result, err = run(capsys, root / 'mcap', '--remap', 'wind:=/a', '--remap',
                              '/wind:=/b')
    assert status == 2 and err == ["g25 replay: error: --remap '/wind:=/b': wind remapped twice"]


@pytest.mark.parametrize('compression', [None, 'lz4'])
def test_a_ros1_bag_gives_the_damage_of_the_rosbag2_bag(trial, tmp_path, capsys, compression):
    root, expected, messages = trial
    bag = write_ros1(tmp_path / 'trial.bag', messages, compression)
    result, whole = replayed(capsys, bag), replayed(capsys, root / 'mcap')
    assert_contract(result, bag, expected)
    assert result['damage'] == pytest.approx(whole['damage'], rel=1e-12, abs=0)
    for key in FIGURES:
        assert result[key] == pytest.approx(whole[key], rel=1e-12, abs=0), key
    # Remapped too, and as a bag killed before it wrote its index (one warning, same figures).
    raw = write_ros1(tmp_path / 'raw.bag', renamed(messages, {IMU_TOPIC: '/imu/data_raw'}))
    source = bytearray(raw.read_bytes())
    at = source.index(b'index_pos=') + len(b'index_pos=')
    source[at:at + 8] = bytes(8)
    (tmp_path / 'active.bag').write_bytes(source)
    remapped = replayed(capsys, tmp_path / 'active.bag', '--remap', 'deck/imu:=/imu/data_raw',
                        expect='ROS 1 bag without a usable index')
    assert {k: remapped[k] for k in FIGURES} == {k: result[k] for k in FIGURES}


def test_a_truncated_or_foreign_ros1_bag_is_a_warning_or_one_error_line(trial, tmp_path,
                                                                       capsys):
    _, _, messages = trial
    source = write_ros1(tmp_path / 'trial.bag', messages, 'bz2').read_bytes()
    cut = len(source) * 2 // 3
    (tmp_path / 'cut.bag').write_bytes(source[:cut])
    status, result, err = run(capsys, tmp_path / 'cut.bag')
    assert status == 0
    assert_warned(err, str(tmp_path / 'cut.bag'), 'ROS 1 bag without a usable index',
                  f'truncated at byte {cut}')
    assert 0 < result['messages']['deck/imu'] < len([m for m in messages if m[0] == IMU_TOPIC])
    (tmp_path / 'notes.bag').write_text('#ROSBAG V1.2\nold\n')
    (tmp_path / 'head.bag').write_bytes(source[:100])
    for bag, problem in ((tmp_path / 'notes.bag', 'not a ROS 1 bag (format 2.0)'),
                         (tmp_path / 'head.bag', 'no usable')):
        status, result, err = run(capsys, bag)
        assert status == 2 and result is None
        assert len(err) == 1 and err[0].startswith(f'g25 replay: error: {bag}: {problem}'), err


def test_every_deck_gap_longer_than_max_gap_is_a_warning(trial, tmp_path, capsys):
    _, _, messages = trial
    deck = [m[2] for m in messages if m[0] == IMU_TOPIC]
    before, after = deck[3000], deck[3000 + 1300]  # 6.5 s without deck samples
    holed = [m for m in messages if m[0] != IMU_TOPIC or not before < m[2] < after]
    bag = write_messages(tmp_path / 'holed', holed)
    status, result, err = run(capsys, bag)
    assert status == 0
    gap = [line for line in err if 'gap of' in line]
    assert gap == [f'g25 replay: warning: {bag}: topic deck/imu: gap of '
                   f'{(after - before) * 1e-9:.3f} s after the sample stamped {before} ns '
                   '(longer than max_gap_s 5 s): not covered, the dynamics restart after it']
    # (the accumulator's float seconds of the stamps resolve about 0.2 us)
    assert result['coverage']['gap_s'] == pytest.approx((after - before) * 1e-9, abs=1e-6)
    # At a seam between bags (a recorder stopped for a while), naming both.
    seam = deck[3000] + 1
    first = write_messages(tmp_path / 'first', [m for m in holed if m[2] < seam])
    second = write_messages(tmp_path / 'second', [m for m in holed if m[2] >= seam], 'sqlite3')
    status, split, err = run(capsys, second, first)
    assert status == 0 and split['coverage'] == result['coverage']
    assert_warned(err, f'{first}: topic deck/imu: gap of {(after - before) * 1e-9:.3f} s after '
                  f'the sample stamped {before} ns to the first sample of {second}')
    # No gap, no line: the deck at its 200 Hz, the joints at 20 Hz do not count.
    assert not any('gap of' in line for line in run(capsys, write_messages(
        tmp_path / 'whole', messages))[2])


def test_gap_lines_are_capped_per_bag_with_a_count(trial, tmp_path):
    """Seven gaps of 0.3 s against a 0.2 s limit: five lines and one for the other two."""
    _, _, messages = trial
    deck = [m[2] for m in messages if m[0] == IMU_TOPIC]
    holes = [(deck[k], deck[k + 60]) for k in range(1000, 8000, 1000)]
    holed = [m for m in messages if m[0] != IMU_TOPIC
             or not any(a < m[2] < b for a, b in holes)]
    bag = write_messages(tmp_path / 'holed', holed)
    params = load_params()
    pose = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    record = replay.replay([bag], params, SimulatorConfig(), parse_sn_curve('B1'), pose,
                           progress=False, max_gap_s=0.2)
    lines = [w for w in record.bag.warnings if 'gap' in w]
    assert len(lines) == replay.MAX_REFUSAL_LINES + 1
    for (a, b), line in zip(holes, lines[:-1]):
        assert line.startswith(f'{bag}: topic deck/imu: gap of {(b - a) * 1e-9:.3f} s after '
                               f'the sample stamped {a} ns (longer than max_gap_s 0.2 s)')
    rest = sum(b - a for a, b in holes[replay.MAX_REFUSAL_LINES:]) * 1e-9
    assert lines[-1] == f'{bag}: topic deck/imu: 2 more gaps longer than 0.2 s ({rest:.3f} s in all)'
    assert record.accumulator.gap_count == len(holes)
