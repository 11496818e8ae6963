"""The fatigue node's contract over real DDS: its own state folder per namespace, one process
per state file, a full disk that never ends the node, the save and describe services, coverage
and gaps (across a restart from an old state file), and life exhausted at D >= 1.

The node runs alone (``python -m g25_monitor.nodes.fatigue_node``); this process publishes
``g25/base_stress`` itself."""
import hashlib
import json
import math
from pathlib import Path
import re
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Vector3, Vector3Stamped
import pytest
from std_srvs.srv import Trigger

from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import load_state, save_state
from g25_io import contract
from g25_monitor.nodes.common import qos_profile
from ros_streams import Harness, header, stop, wait_until

pytestmark = pytest.mark.ros

MODULE = 'g25_monitor.nodes.fatigue_node'
FAST = {'checkpoint_interval_s': 1.0, 'publish_period_s': 0.2, 'diagnostics_period_s': 0.3}
T0_NS = 1_700_000_000 * 1_000_000_000
"""Stamp of the first sample of every test (an arbitrary epoch time)."""


def start_fatigue(env, parameters, namespace=None, log_path=None):
    """The fatigue node as a subprocess, optionally pushed into ``namespace``."""
    args = [sys.executable, '-m', MODULE, '--ros-args']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    for name, value in parameters.items():
        args += ['-p', f'{name}:={value}']
    out = open(log_path, 'ab') if log_path else subprocess.DEVNULL
    return subprocess.Popen(args, env=env, stdout=out, stderr=subprocess.STDOUT)


class Rig:
    """The harness plus a base-stress publisher and clients of one node's services."""

    def __init__(self, name, node='/fatigue_node'):
        self.harness = Harness(name)
        self.node_name = node
        self.pub = self.harness.node.create_publisher(
            Vector3Stamped, contract.BASE_STRESS.name, qos_profile(contract.BASE_STRESS.qos))
        self.clients = {s: self.harness.node.create_client(Trigger, f'{node}/{s}')
                        for s in ('save_state', 'describe_state')}

    def wait_status(self, predicate, what, timeout=30.0):
        def found():
            return any(predicate(s) for s in self.harness.statuses(self.node_name))
        wait_until(found, timeout, what)

    def call(self, service, timeout=30.0):
        client = self.clients[service]
        wait_until(client.service_is_ready, timeout, f'{service} to be offered')
        future = client.call_async(Trigger.Request())
        wait_until(future.done, timeout, f'the {service} response')
        return future.result()

    def describe(self):
        response = self.call('describe_state')
        assert response.success, response.message
        return json.loads(response.message)

    def publish(self, times_s, sigma_x_pa):
        """Publish base-stress samples stamped T0 + t, paced so that none is dropped, then
        wait until the node has accumulated them all."""
        def message(t, sx):
            return Vector3Stamped(header=header(T0_NS + round(t * 1e9), 'g25_base'),
                                  vector=Vector3(x=float(sx), y=0.0, z=0.0))
        # Reliable samples sent before the node's reader has matched this writer back are
        # lost: the first one is sent again until it is counted (its repeats are refused as
        # stamp_backwards, counted there, not as samples), then the rest.
        wait_until(lambda: self.pub.get_subscription_count() >= 2, 30.0, 'the node to subscribe')
        before = self.describe()['samples']
        deadline = time.monotonic() + 30.0
        while self.describe()['samples'] == before:
            assert time.monotonic() < deadline, 'the first sample never came through'
            self.pub.publish(message(times_s[0], sigma_x_pa[0]))
            time.sleep(0.2)
        for t, sx in zip(times_s[1:], sigma_x_pa[1:]):
            self.pub.publish(message(t, sx))
            time.sleep(0.002)
        wait_until(lambda: self.describe()['samples'] == before + len(times_s), 30.0,
                   'the node to accumulate every sample')

    def close(self):
        self.harness.close()


def alternating(t0_s, duration_s, amplitude_pa=50e6, rate_hz=100.0):
    """Samples of a stress alternating between +/- amplitude from t0 (s)."""
    n = int(round(duration_s * rate_hz))
    times = [t0_s + i / rate_hz for i in range(n)]
    return times, [amplitude_pa * (-1) ** i for i in range(n)]


def test_default_state_and_log_follow_the_namespace(ros_env, tmp_path):
    env = {**ros_env, 'HOME': str(tmp_path)}
    rigs = [Rig(f'ns_harness_{i}', f'/gangway{i}/fatigue_node') for i in (1, 2)]
    nodes = [start_fatigue(env, FAST, f'/gangway{i}', tmp_path / f'node{i}.log') for i in (1, 2)]
    root = tmp_path / '.local' / 'state' / 'g25_monitor'
    try:
        for i, rig in zip((1, 2), rigs):
            own = root / f'gangway{i}.fatigue_node'
            rig.wait_status(lambda s: {kv.key: kv.value for kv in s.values}.get('state_path')
                            == str(own / 'fatigue_state.json'), f'gangway{i} on its own file')
            assert rig.call('save_state').message.endswith(str(own / 'fatigue_state.json'))
        assert all(n.poll() is None for n in nodes)  # neither refused: no shared lock
    finally:
        assert [stop(n) for n in nodes] == [0, 0]
        for rig in rigs:
            rig.close()
    for i in (1, 2):
        own = root / f'gangway{i}.fatigue_node'
        assert (own / 'fatigue_state.json').exists()
        assert len(list((own / 'logs').iterdir())) == 1  # this node's one log bag
    assert not (root / 'fatigue_state.json').exists()


def test_a_second_node_on_the_same_state_file_exits_with_one_fatal_line(ros_env, tmp_path):
    state = tmp_path / 'state.json'
    parameters = {**FAST, 'state_path': str(state), 'log_enabled': False}
    rig = Rig('lock_harness')
    first = start_fatigue(ros_env, parameters)
    try:
        rig.wait_status(lambda s: True, 'the first node')
        second = start_fatigue(ros_env, parameters, '/other', tmp_path / 'second.log')
        assert second.wait(30) == 1
        lines = (tmp_path / 'second.log').read_text().strip().splitlines()
        assert len(lines) == 1, lines
        assert 'FATAL' in lines[0] and str(state) in lines[0]
        assert f'pid {first.pid}' in lines[0] and '/fatigue_node' in lines[0]
        assert first.poll() is None and rig.call('save_state').success
    finally:
        assert stop(first) == 0
        rig.close()
    # Once the first has ended, the file is free again.
    again = start_fatigue(ros_env, parameters)
    rig = Rig('lock_harness_2')
    try:
        rig.wait_status(lambda s: True, 'a node on the released file')
    finally:
        assert stop(again) == 0
        rig.close()


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs of 64 inodes (a real file system that fills up), unmounted afterwards."""
    mount = tmp_path / 'disk'
    mount.mkdir()
    result = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1m,nr_inodes=64', 'tmpfs', str(mount)],
                            capture_output=True, text=True)
    if result.returncode:
        pytest.skip(f'cannot mount a tmpfs here: {result.stderr.strip()}')
    yield mount
    subprocess.run(['umount', '-l', str(mount)], check=True)


def fill(directory):
    """Fill the file system of ``directory``: a file until no block is left, then empty files
    until no inode is left (tmpfs counts free blocks per CPU, so a process on another CPU may
    still find a few; a new file, such as the temporary one of a save, it cannot). Return
    the paths."""
    fillers = [directory / 'filler']
    with open(fillers[0], 'wb', buffering=0) as stream:
        try:
            while True:
                stream.write(b'\0' * 4096)
        except OSError:
            pass
    try:
        while True:
            fillers.append(directory / f'filler-{len(fillers)}')
            fillers[-1].touch()
    except OSError:
        fillers.pop()
    return fillers


def test_a_full_disk_never_ends_the_node_and_keeps_the_last_good_state(ros_env, tmp_path,
                                                                        small_disk):
    state = small_disk / 'state.json'
    parameters = {**FAST, 'state_path': str(state), 'log_dir': str(tmp_path / 'logs')}
    curve = parse_sn_curve('B1')
    rig = Rig('disk_harness')
    node = start_fatigue(ros_env, parameters, log_path=tmp_path / 'node.log')
    try:
        rig.publish(*alternating(0.0, 1.5))
        wait_until(lambda: state.exists() and load_state(Path(state), curve).samples > 0, 10.0,
                   'a first checkpoint')
        assert rig.call('save_state').message == f'saved fatigue state to {state}'
        good = state.read_bytes()
        fillers = fill(small_disk)
        rig.publish(*alternating(1.5, 2.0))
        rig.wait_status(lambda s: s.level == b'\x02' and 'ENOSPC' in s.message
                        and str(state) in s.message, 'ERROR naming ENOSPC and the file')
        response = rig.call('save_state')
        assert not response.success and 'ENOSPC' in response.message
        assert node.poll() is None
        assert state.read_bytes() == good                  # the last good state, intact
        assert {p.name for p in small_disk.iterdir()} - {p.name for p in fillers} \
            == {'state.json', 'state.json.lock'}                # no temporary file left
        assert rig.describe()['samples'] == 350              # still counting
        # Room again: the next checkpoint saves, and the ERROR clears.
        for filler in fillers:
            filler.unlink()
        rig.publish(*alternating(3.5, 1.5))
        wait_until(lambda: load_state(Path(state), curve).samples > 350, 10.0,
                   'the next checkpoint to save what was counted while full')
        rig.harness.reset()
        rig.wait_status(lambda s: s.level != b'\x02', 'the ERROR to clear')
        assert stop(node) == 0
        # A restart on a full disk resumes and counts; saving fails without ending it.
        fill(small_disk)
        rig.harness.reset()
        node = start_fatigue(ros_env, parameters, log_path=tmp_path / 'node.log')
        rig.publish(*alternating(5.0, 1.5))
        rig.wait_status(lambda s: 'ENOSPC' in s.message, 'ERROR after the full restart')
        assert rig.describe()['samples'] == 650 and node.poll() is None
    finally:
        assert stop(node) == 0
        rig.close()
    assert load_state(Path(state), curve).samples == 500     # kept, never a partial file
    assert 'Traceback' not in (tmp_path / 'node.log').read_text()


def old_state_file(path, curve):
    """A state file as written before coverage existed: 2 s of samples, no gap fields."""
    accumulator = MinerAccumulator(curve)
    times, stress = alternating(0.0, 2.0)
    accumulator.push([(T0_NS + round(t * 1e9)) * 1e-9 for t in times], stress,
                     [0.0] * len(times))
    save_state(path, accumulator)
    document = json.loads(path.read_text())
    for key in ('gap_s', 'gap_count', 'gaps'):
        del document['state'][key]
    canonical = json.dumps(document['state'], sort_keys=True, separators=(',', ':'))
    document['sha256'] = hashlib.sha256(canonical.encode()).hexdigest()
    path.write_text(json.dumps(document))
    return accumulator


def test_coverage_gaps_and_services_across_a_restart(ros_env, tmp_path):
    state = tmp_path / 'state.json'
    curve = parse_sn_curve('B1')
    old = old_state_file(state, curve)                     # samples 0 ... 1.99 s
    parameters = {**FAST, 'state_path': str(state), 'log_enabled': False}
    rig = Rig('coverage_harness')
    node = start_fatigue(ros_env, parameters)
    try:
        # Resumed at 1.99 s: the interval to the first sample (3 s) was downtime, a gap.
        rig.publish(*alternating(3.0, 2.0))
        # 5 ... 10.99 s without a sample: longer than max_gap_s, a gap; 3 s is not.
        rig.publish(*alternating(11.0, 1.0))
        rig.publish(*alternating(15.0, 1.0))
        described = rig.describe()
        gaps = (3.0 - 1.99) + (11.0 - 4.99)
        assert described['gap_count'] == 2
        assert described['gap_s'] == pytest.approx(gaps, abs=1e-5)
        assert described['first_stamp_s'] == pytest.approx(T0_NS * 1e-9)
        assert described['last_stamp_s'] == pytest.approx(T0_NS * 1e-9 + 15.99)
        assert described['covered_s'] == pytest.approx(15.99 - gaps, abs=1e-5)
        assert described['sn_curve'] == curve.to_dict()
        assert set(described['damage']) == set(described['residue_damage']) \
            == {'+x+z', '+x-z', '-x+z', '-x-z'}
        # One alternation of +-50 MPa from the old file to here (the residue carries on over
        # gaps and the restart): each reversal closes the range before it as a half cycle
        # holding the start point, so the residue is the last range and the pending last
        # sample, two halves of 100 MPa at every hot spot; B1 below its knee: m 5, log a 17.146.
        residue = 100.0 ** 5 / 10 ** 17.146
        for spot in described['residue_damage'].values():
            assert spot == pytest.approx(residue, rel=1e-12)
        # The remaining life is taken over the covered time: gaps are not calm.
        d = max(described['damage'].values())
        assert d > old.governing_damage
        assert described['remaining_life_years'] == pytest.approx(
            (1 - d) / (d / described['covered_s']) / (365.25 * 86400), rel=1e-9)
        def coverage(status):
            values = {kv.key: kv.value for kv in status.values}
            residues = [float(values.get(f'hot spot {spot} residue damage', 'nan'))
                        for spot in described['residue_damage']]
            return all(math.isclose(r, residue, rel_tol=1e-12) for r in residues) \
                and values.get('gap_count') == '2' and 'covered_s' in values[
                'remaining_life_basis'] and float(values['covered_s']) == pytest.approx(
                    15.99 - gaps, abs=1e-5) and float(values['gap_s']) == pytest.approx(
                        gaps, abs=1e-5)
        rig.wait_status(coverage, 'the coverage in /diagnostics')
        assert rig.call('save_state').message == f'saved fatigue state to {state}'
    finally:
        assert stop(node) == 0
        rig.close()
    saved = load_state(state, curve)
    assert saved.gap_count == 2 and saved.gaps[0] == pytest.approx(
        [T0_NS * 1e-9 + 1.99, T0_NS * 1e-9 + 3.0])


def test_life_is_zero_once_exhausted_never_negative(ros_env, tmp_path):
    # N = 1e8 / S^3 (S in MPa): a 200 MPa range does 0.08 each cycle.
    parameters = {**FAST, 'state_path': str(tmp_path / 'state.json'), 'log_enabled': False,
                  'sn_curve': 'm=3,log_a=8'}
    rig = Rig('life_harness')
    node = start_fatigue(ros_env, parameters)
    try:
        rig.publish(*alternating(0.0, 0.3, amplitude_pa=100e6))
        assert rig.describe()['remaining_life_years'] == 0.0
        wait_until(lambda: rig.harness.count(contract.DAMAGE.name) and
                   rig.harness.last(contract.DAMAGE.name).data >= 1.0, 10.0, 'D >= 1 published')
        wait_until(lambda: rig.harness.last(contract.REMAINING_LIFE.name).data == 0.0, 10.0,
                   'remaining life 0')
        rig.wait_status(lambda s: s.level == b'\x02' and 'life exhausted' in s.message,
                        'ERROR life exhausted')
        published = [m.data for name in (contract.DAMAGE.name, contract.REMAINING_LIFE.name)
                     for _, m in rig.harness.received[name]]
        assert all(v >= 0 for v in published)
        assert all(math.isfinite(v) for v in published if v != math.inf)
    finally:
        assert stop(node) == 0
        rig.close()
    assert load_state(tmp_path / 'state.json', parse_sn_curve('m=3,log_a=8')).governing_damage > 1


def test_base_stress_lost_on_the_way_is_counted_and_warned(ros_env, tmp_path):
    """A node that falls behind its inputs loses the oldest samples of its full queue, reliable
    ones too (seen live at load 6 to 9: 26,398 of 35,500 base-stress samples taken): their
    cycles are missing from the damage. Inferred from the stamps on the 100 Hz grid (every
    tenth sample from the fortieth on left out here: 26), counted, and a WARN."""
    parameters = {**FAST, 'state_path': str(tmp_path / 'state.json'), 'log_enabled': False}
    times, sigma = alternating(0.0, 3.0)
    kept = [k for k in range(len(times)) if k < 40 or k % 10 != 5]
    rig = Rig('dropped_harness')
    node = start_fatigue(ros_env, parameters)
    try:
        rig.publish([times[k] for k in kept], [sigma[k] for k in kept])

        def counted(status):
            values = {kv.key: kv.value for kv in status.values}
            return values.get(f'{contract.BASE_STRESS.name} inferred dropped') == '26'
        rig.wait_status(counted, 'the 26 lost samples in /diagnostics')
        # Each diagnostics window WARNs the samples lost in it.
        warned = [re.search(r'(\d+) base-stress samples missing \(lost on the way', s.message)
                  for s in rig.harness.statuses(rig.node_name)
                  if s.level == DiagnosticStatus.WARN]
        assert sum(int(m.group(1)) for m in warned if m) == 26
    finally:
        assert stop(node) == 0
        rig.close()
