"""``g25 fleet`` on a real Dask local cluster of 2 worker processes, against ``g25 replay``.

Two gangways of three bags each: A, a recording split in two contiguous bags (90 s and
60 s) and a broken file; B, three transfers apart by almost 8 minutes, the IMU recorded on
``/imu/data_raw`` (the manifest's ``remap``), one a ROS 1 ``.bag`` and one sqlite3. Every
figure is that of ``g25 replay`` of the same bags: within 1e-9 for B, within the warm-up
bound of docs/VALIDATION.md §9 for A's contiguous pair. Then the outputs (parquet rows, state
files that ``load_state`` and a real ``fatigue_node`` resume), a rerun into the same folder
(nothing replayed, the same figures), a run whose worker is killed by SIGKILL at its first
replay task (the same result) and the report in headless Chromium.
"""
import dataclasses
import json
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import load_state
from g25_io import bags, fleet, replay, seatrial
from g25_io.params_file import load_params
from g25_monitor.cli import main
from ros1_bags import write_ros1

pytestmark = pytest.mark.slow

CONTIGUOUS_BOUND = 1e-3
"""Relative difference of damage, residue damage and remaining life of a contiguous pair
with the 60 s warm-up from the one stream of g25 replay, at most (docs/VALIDATION.md §9)."""
MANIFEST = """gangways:
  - id: A
    bags: [A/part_*, A/broken.mcap]
  - id: B
    bags: [B/*]
    sn_curve: D
    remap: {deck/imu: /imu/data_raw}
"""


def imu_renamed(spec):
    """The topics of a sea trial with the IMU recorded on /imu/data_raw."""
    topics = seatrial.serialize_trial(seatrial.sample_trial(spec), spec)
    return [('/imu/data_raw' if t == '/deck/imu' else t, m, q, s, r) for t, m, q, s, r in topics]


@pytest.fixture(scope='module')
def case(tmp_path_factory):
    root = tmp_path_factory.mktemp('fleet')
    seatrial.write_split_trial(root / 'A', seatrial.TrialSpec(duration_s=150.0, seed=1), 90.0)
    (root / 'A' / 'broken.mcap').write_bytes(b'\x89MCAP0\r\n' + b'garbage' * 100)
    start = seatrial.TrialSpec().start_ns
    (root / 'B').mkdir()
    bags.write_bag(root / 'B' / 'b1', imu_renamed(seatrial.TrialSpec(duration_s=125.0, seed=2)))
    topics = imu_renamed(seatrial.TrialSpec(duration_s=125.0, seed=3, start_ns=start + 600 * 10**9))
    write_ros1(root / 'B' / 'b2.bag', sorted(
        ((t, m, int(s), r) for t, m, _, stamps, raws in topics for s, r in zip(stamps, raws)),
        key=lambda message: message[2]))
    bags.write_bag(root / 'B' / 'b3', imu_renamed(seatrial.TrialSpec(
        duration_s=125.0, seed=4, start_ns=start + 1200 * 10**9)), 'sqlite3')
    (root / 'manifest.yaml').write_text(MANIFEST)
    return root


def g25(*args):
    """``g25 ARGS`` in a new process, which must succeed: (exit status, stdout, stderr)."""
    done = subprocess.run([sys.executable, '-m', 'g25_monitor.cli', *map(str, args)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.returncode, done.stdout, done.stderr


@pytest.fixture(scope='module')
def first_run(case):
    _, stdout, stderr = g25('fleet', case / 'manifest.yaml', '--workers', 2, '--out',
                            case / 'out', '--json')
    return json.loads(stdout), stderr


@pytest.fixture(scope='module')
def replays(case):
    """``g25 replay`` of each gangway's bags, as the command runs it."""
    params, curve = load_params(), {'A': 'B1', 'B': 'D'}
    initial = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    paths = {'A': sorted((case / 'A').glob('part_*')) + [case / 'A' / 'broken.mcap'],
             'B': sorted((case / 'B').iterdir())}
    remap = {'A': None, 'B': {'deck/imu': '/imu/data_raw'}}
    return {g: replay.timed_replay(paths[g], params, SimulatorConfig(), parse_sn_curve(curve[g]),
                                   initial, progress=False, remap=remap[g])[1] for g in paths}


def figures(gangway):
    return {'damage': gangway['damage'], 'residue_damage': gangway['residue_damage'],
            'remaining_life_years': gangway['remaining_life_years'],
            'duration_s': gangway['duration_s'], **gangway['coverage']}


@pytest.mark.parametrize('gangway, bound', [('A', CONTIGUOUS_BOUND), ('B', 1e-9)])
def test_every_figure_is_that_of_g25_replay_of_the_bags(first_run, replays, gangway, bound):
    result, _ = first_run
    mine, theirs = figures(result['gangways'][gangway]), figures(replays[gangway])
    for name in ('duration_s', 'covered_s', 'gap_s'):
        assert math.isclose(mine[name], theirs[name], rel_tol=1e-9, abs_tol=1e-9), name
    for name in ('damage', 'residue_damage', 'remaining_life_years'):
        assert math.isclose(mine[name], theirs[name], rel_tol=bound), \
            (name, mine[name], theirs[name])
    assert result['gangways'][gangway]['bags'] == (2 if gangway == 'A' else 3)
    assert theirs['gap_s'] > 900 if gangway == 'B' else theirs['gap_s'] == 0


def test_the_broken_bag_is_listed_and_the_rest_goes_on(first_run, case):
    result, stderr = first_run
    assert result['workers'] == 2 and result['wall_s'] > 0
    assert [f['bag'] for f in result['failed']] == [str(case / 'A' / 'broken.mcap')]
    assert 'broken.mcap: no usable' in result['failed'][0]['error']
    assert 'broken.mcap: left out' in stderr and 'b2.bag (longer than max_gap_s' in stderr


def test_parquet_has_a_row_per_bag(first_run, case):
    result, _ = first_run
    table = pq.read_table(case / 'out' / 'fleet.parquet').to_pylist()
    assert list(table[0]) == ['gangway', 'bag', 'start_s', 'end_s', 'duration_s',
                              'deck_samples', 'damage', 'error']
    assert [(r['gangway'], Path(r['bag']).name) for r in table] == [
        ('A', 'part_000'), ('A', 'part_001'), ('A', 'broken.mcap'), ('B', 'b1'), ('B', 'b2.bag'),
        ('B', 'b3')]
    for gangway in ('A', 'B'):
        rows = [r for r in table if r['gangway'] == gangway and r['error'] is None]
        assert math.isclose(sum(r['damage'] for r in rows),
                            result['gangways'][gangway]['damage'], rel_tol=1e-12)
        assert all(r['end_s'] - r['start_s'] == pytest.approx(r['duration_s']) for r in rows)
        assert all(b['start_s'] >= a['end_s'] for a, b in zip(rows, rows[1:]))
    assert [r['deck_samples'] for r in table[:2]] == [18000, 12000]
    broken = table[2]
    assert broken['error'] and broken['damage'] is None and broken['deck_samples'] is None


def test_state_files_resume_with_the_same_damage(first_run, case):
    result, _ = first_run
    for gangway, curve in (('A', 'B1'), ('B', 'D')):
        accumulator = load_state(case / 'out' / gangway / 'state.json', parse_sn_curve(curve))
        assert accumulator.governing_damage == result['gangways'][gangway]['damage']
        assert accumulator.remaining_life_years == \
            result['gangways'][gangway]['remaining_life_years']
        assert accumulator.gap_s == result['gangways'][gangway]['coverage']['gap_s']


@pytest.mark.ros
def test_a_fatigue_node_resumes_from_a_state_file(first_run, case, ros_env, tmp_path):
    from test_fatigue_node_contract import FAST, Rig, start_fatigue
    from ros_streams import stop

    result, _ = first_run
    state = tmp_path / 'state.json'
    shutil.copy(case / 'out' / 'B' / 'state.json', state)
    node = start_fatigue(ros_env, {**FAST, 'state_path': str(state), 'sn_curve': 'D',
                                   'log_enabled': False}, log_path=tmp_path / 'node.log')
    rig = Rig('fleet_resume')
    try:
        described = rig.describe()
    finally:
        assert stop(node) == 0
        rig.close()
    assert max(described['damage'].values()) == result['gangways']['B']['damage']
    assert described['gap_s'] == result['gangways']['B']['coverage']['gap_s']


def test_a_rerun_replays_nothing_and_gives_the_same_figures(first_run, case):
    result, _ = first_run
    kept = {p: p.stat().st_mtime_ns for p in (case / 'out' / 'bags').iterdir()}
    _, stdout, stderr = g25('fleet', case / 'manifest.yaml', '--workers', 2, '--out',
                            case / 'out', '--json')
    assert json.loads(stdout)['gangways'] == result['gangways']
    assert '5 of 5 bags already done' in stderr
    assert {p: p.stat().st_mtime_ns for p in (case / 'out' / 'bags').iterdir()} == kept


def test_a_worker_killed_mid_run_changes_nothing(first_run, case, tmp_path):
    from distributed import Client, LocalCluster, WorkerPlugin

    marker = tmp_path / 'killed'

    class KillAtFirstReplay(WorkerPlugin):
        """SIGKILL of its worker process at the first replay task any worker starts."""

        def __init__(self, marker):
            self.marker = str(marker)

        def transition(self, key, start, finish, **kwargs):
            if finish != 'executing' or not str(key).startswith('replay-'):
                return
            try:
                fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os.kill(os.getpid(), signal.SIGKILL)

    result, _ = first_run
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.register_plugin(KillAtFirstReplay(marker))
        _, stdout, _ = g25('fleet', case / 'manifest.yaml', '--scheduler',
                           cluster.scheduler_address, '--workers', 2, '--out',
                           tmp_path / 'out', '--json')
        killed = int(marker.read_text())
        alive = client.run(os.getpid)
    assert killed not in alive.values()  # the worker was killed and the nanny started another
    again = json.loads(stdout)
    assert again['gangways'] == result['gangways'] and again['failed'] == result['failed']
    assert pq.read_table(tmp_path / 'out' / 'fleet.parquet').to_pylist() == \
        pq.read_table(case / 'out' / 'fleet.parquet').to_pylist()


def test_bad_manifests_are_one_line_naming_the_field(tmp_path, capsys):
    cases = {
        'gangways: []\n': 'gangways: expected a list',
        'gangways:\n  - bags: [x]\n': 'gangways[0]: id is required',
        'gangways:\n  - {id: A, bags: [nothing*]}\n': "gangways[0].bags: 'nothing*' matches nothing",
        'gangways:\n  - {id: A, bags: [m.yaml], sn_curve: Q7}\n': 'gangways[0].sn_curve:',
        'gangways:\n  - {id: A, bags: [m.yaml], remap: {deck/xyz: /a}}\n': 'gangways[0].remap:',
        'gangways:\n  - {id: A, bags: [m.yaml], colour: red}\n': "unknown key 'colour'",
        'gangways:\n  - {id: A, bags: [m.yaml]}\n  - {id: A, bags: [m.yaml]}\n': "'A' comes twice",
        'gangways:\n  - {id: ../up, bags: [m.yaml]}\n': 'is not a folder name',
        'gangways: [\n': 'not valid YAML',
    }
    for text, message in cases.items():
        (tmp_path / 'm.yaml').write_text(text)
        status = main(['fleet', str(tmp_path / 'm.yaml'), '--json'])
        stdout, stderr = capsys.readouterr()
        assert status == 2 and stdout == '', text
        assert len(stderr.strip().splitlines()) == 1, stderr
        assert stderr.startswith(f'g25 fleet: error: {tmp_path / "m.yaml"}: ') and message in stderr


def chromium_console(chromium, page, screenshot, profile):
    """The console lines of ``page`` rendered by headless Chromium into ``screenshot``."""
    done = subprocess.run([chromium, '--headless', '--disable-gpu', '--no-sandbox',
                           f'--user-data-dir={profile}', '--hide-scrollbars',
                           '--window-size=1000,1100', f'--screenshot={screenshot}',
                           '--enable-logging=stderr', '--v=0', page.as_uri()],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return [line for line in done.stderr.splitlines() if 'CONSOLE' in line]


def test_report_renders_in_headless_chromium_without_console_errors(first_run, case, tmp_path):
    chromium = shutil.which('chromium') or shutil.which('chromium-browser')
    if chromium is None:
        pytest.skip('chromium is not installed (apt-get install -y chromium)')
    page = case / 'out' / 'report.html'
    text = page.read_text()
    assert 'http://' not in text and 'https://' not in text and '<img' in text
    assert all(f'>{g}<' in text for g in ('A', 'B')) and 'broken.mcap' in text
    shot = tmp_path / 'report.png'
    console = chromium_console(chromium, page, shot, tmp_path / 'profile')
    assert not [line for line in console if 'error' in line.lower()], console
    assert shot.stat().st_size > 10_000
    # The check sees what it looks for: a page that logs an error and misses an image.
    bad = tmp_path / 'bad.html'
    bad.write_text('<html><body><img src="missing.png"><script>console.error("boom")</script>'
                   '</body></html>')
    console = chromium_console(chromium, bad, tmp_path / 'bad.png', tmp_path / 'profile')
    assert any('boom' in line for line in console), console


def test_a_task_on_another_step_grid_than_its_record_runs_again():
    task = fleet.BagTask('b', 's', ('a',), ('r',), 60.0, None, 'p', 'q', 'B1', ())
    tasks = [dataclasses.replace(task, bag=name, step_phase_ns=phase)
             for name, phase in (('b0', None), ('b1', 7), ('b2', 7), ('b3', 7), ('b4', 9))]
    results = [{'continues': False, 'record_origin_ns': 2_500_000 * 4 + 5},  # the first record
               {'continues': True, 'record_origin_ns': None},   # guessed 7, in force 5
               None,                                            # failed: passes the grid on
               {'continues': False, 'record_origin_ns': 2_500_000 * 9 + 7},  # after a gap
               {'continues': True, 'record_origin_ns': None}]   # guessed 9, in force 7
    again = fleet.step_origins(tasks, results)
    assert [(k, t.bag, t.step_phase_ns) for k, t in again] == [(1, 'b1', 5), (4, 'b4', 7)]
    assert again[0][1].key != tasks[1].key  # the grid is part of what a result depends on
