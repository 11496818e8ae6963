"""The nodes' parameters and their place in the ROS graph, over real DDS on loopback (the
monitor as a subprocess, this process a probe node): the shipped params file under a namespace,
read-only and run-time parameters, a parameter dump restarted from, a QoS override on an input,
and the scope of the MCAP log beside a second monitor and a foreign node.

Every monitor runs with ``HOME`` in the test's folder (its default state and log folders are
there) and the real disk cache of the length grid (``G25_CACHE_DIR``)."""
import json
from pathlib import Path
import subprocess
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import pytest
import rclpy
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger
import yaml

from g25_dynamics.transitions import cache_dir
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import save_state
from g25_io import contract
from g25_io.mcap import salvage_records
from ros_streams import imu_msg, joint_msg, stop, wait_until

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]
MONITOR = 'g25_monitor.nodes.monitor'
TIMEOUT = 60.0
T0_NS = 1_700_000_000 * 1_000_000_000
"""Stamp of the first base-stress sample (an arbitrary epoch time)."""
FAST = ['-p', 'length_spacing_m:=1.0', '-p', 'reorder_window_s:=0.0']
"""A coarse length grid (a quick start) and no reorder window (inputs apply at once)."""
OWN_STATUS, RELAYED = 'g25', 'relay'
"""``hardware_id`` of the nodes' own statuses and of the copies the foreign node relays."""


def node_env(ros_env, tmp_path):
    """The DDS environment with ``HOME`` in ``tmp_path`` and the real length-grid cache."""
    home = tmp_path / 'home'
    home.mkdir(exist_ok=True)
    return {**ros_env, 'HOME': str(home), 'G25_CACHE_DIR': str(cache_dir())}


def default_dir(env, namespace):
    """The fatigue node's default folder under ``namespace`` (state file, ``logs/``)."""
    return (Path(env['HOME']) / '.local' / 'state' / 'g25_monitor'
            / f'{namespace.strip("/")}.fatigue_node')


class Monitor:
    """``python -m g25_monitor.nodes.monitor --ros-args ARGS``, stdout and stderr to files."""

    def __init__(self, env, folder, name, args):
        self.err = folder / f'{name}.err'
        with open(folder / f'{name}.out', 'ab') as out, open(self.err, 'ab') as err:
            self.process = subprocess.Popen([sys.executable, '-m', MONITOR, '--ros-args', *args],
                                            env=env, stdout=out, stderr=err)

    def stderr(self):
        return self.err.read_text()

    def alive(self):
        return self.process.poll() is None

    def stop(self):
        """SIGINT, then a kill if it does not end; the exit status of the SIGINT."""
        if not self.alive():
            return self.process.returncode
        try:
            return stop(self.process, timeout=30.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(10)
            raise


def wait_ready(probe, monitor, node):
    """Until ``node``'s parameter services are offered; a monitor that ends meanwhile (a
    fatal start-up line, a traceback) fails at once, with its stderr."""
    client = probe.parameters(node, wait=False)
    wait_until(lambda: client.services_are_ready() or not monitor.alive(), TIMEOUT,
               f'{node} to start')
    assert monitor.alive(), monitor.stderr()


def stop_all(monitors):
    """Stop every monitor (each one even if another fails); their exit statuses."""
    statuses, error = [], None
    for monitor in monitors:
        try:
            statuses.append(monitor.stop())
        except Exception as exc:  # noqa: BLE001 (stop the others first)
            statuses.append(None)
            error = error or exc
    if error is not None:
        raise error
    return statuses


def values_of(status):
    return {kv.key: kv.value for kv in status.values}


class Probe:
    """A node of this process: every ``/diagnostics`` status, the fatigue node's services,
    rclpy parameter clients of the monitor's nodes, publishers made on request."""

    def __init__(self, name):
        self.node = rclpy.create_node(name)
        self.lock = threading.Lock()
        self.received = []
        """``(monotonic time, DiagnosticStatus)`` of every status received."""
        self.node.create_subscription(DiagnosticArray, contract.DIAGNOSTICS.name, self._keep,
                                      QoSProfile(depth=100,
                                                 reliability=ReliabilityPolicy.RELIABLE))
        self.clients, self.parameter_clients = {}, {}
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _keep(self, array):
        now = time.monotonic()
        with self.lock:
            self.received += [(now, s) for s in array.status]

    def statuses(self, name, since=0.0):
        """The statuses of ``name`` (a fully qualified node name) received after ``since``."""
        with self.lock:
            return [s for t, s in self.received if s.name == name and t > since]

    def wait_status(self, name, predicate, what, since=0.0, timeout=TIMEOUT):
        """The first status of ``name`` received after ``since`` that satisfies ``predicate``."""
        found = []

        def check():
            found[:] = [s for s in self.statuses(name, since) if predicate(s)]
            return bool(found)
        wait_until(check, timeout, what)
        return found[0]

    def done(self, future, what, timeout=TIMEOUT):
        wait_until(future.done, timeout, what)
        return future.result()

    def trigger(self, node, service):
        key = f'{node}/{service}'
        client = self.clients.get(key) or self.clients.setdefault(
            key, self.node.create_client(Trigger, key))
        wait_until(client.service_is_ready, TIMEOUT, f'{key} to be offered')
        return self.done(client.call_async(Trigger.Request()), f'the {key} response')

    def describe(self, node):
        response = self.trigger(node, 'describe_state')
        assert response.success, response.message
        return json.loads(response.message)

    def parameters(self, node, wait=True):
        client = self.parameter_clients.get(node)
        if client is None:
            client = self.parameter_clients[node] = AsyncParameterClient(self.node, node)
        if wait:
            wait_until(client.services_are_ready, TIMEOUT, f'the parameter services of {node}')
        return client

    def get(self, node, names):
        """``{name: value}`` from the node's ``get_parameters`` service."""
        response = self.done(self.parameters(node).get_parameters(list(names)),
                             f'get_parameters of {node}')
        return {n: parameter_value_to_python(v) for n, v in zip(names, response.values)}

    def set(self, node, **values):
        """The ``SetParametersResult`` of each value, set with ``set_parameters``."""
        response = self.done(self.parameters(node).set_parameters(
            [Parameter(n, value=v) for n, v in values.items()]), f'set_parameters of {node}')
        return dict(zip(values, response.results))

    def dump(self, node):
        """Every parameter of ``node`` (ListParameters, then GetParameters) as a node entry of
        ``ros2 param dump``: dotted names nested, ``{node: {'ros__parameters': {...}}}``."""
        listed = self.done(self.parameters(node).list_parameters(),
                           f'list_parameters of {node}')
        names = sorted(listed.result.names)
        tree = {}
        for name, value in self.get(node, names).items():
            *parents, leaf = name.split('.')
            branch = tree
            for part in parents:
                branch = branch.setdefault(part, {})
            branch[leaf] = value
        return {node: {'ros__parameters': tree}}

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def seed_state(env, namespace, times_s, sigma_pa):
    """A fatigue state with the damage of base-stress samples stamped T0 + t, saved where the
    fatigue node of ``namespace`` resumes it (in ``monitor`` the fatigue node takes base
    stress from its own simulator only, so a probe cannot publish it any)."""
    accumulator = MinerAccumulator(parse_sn_curve('B1'), 0.0, 5.0)
    accumulator.push(T0_NS * 1e-9 + np.asarray(times_s), np.asarray(sigma_pa),
                     np.zeros(len(times_s)))
    path = default_dir(env, namespace) / 'fatigue_state.json'
    path.parent.mkdir(parents=True, exist_ok=True)
    save_state(path, accumulator)


def test_shipped_params_file_applies_under_a_namespace(ros_env, tmp_path):
    """The shipped ``config/monitor.yaml`` (keys as shipped, ``/**/fatigue_node:`` and
    ``/**/simulator_node:``), copied with one value changed per node (the fatigue node's
    ``state_path``, the simulator node's ``length_spacing_m``), given with
    ``-r __ns:=/gangway1 --params-file``: both values are in force (``get_parameters``) and the
    state file is where the changed ``state_path`` says (``~/describe_state``, ``/diagnostics``,
    ``~/save_state`` writes it there and nothing in the default folder).

    Before the fix the shipped file was keyed ``fatigue_node:`` and ``simulator_node:``: such
    a file is silently not applied under a namespace (its keys name ``/fatigue_node``), so the
    node reported ``state_path`` '' and saved to its default folder (this test with the keys
    made bare again: ``get_parameters`` gives ``{'state_path': ''}``). A file keyed that way is
    still not applied under a namespace, and the nodes still say nothing about it (checked by
    hand: no warning, no error), so that case has no test here."""
    env = node_env(ros_env, tmp_path)
    shipped = yaml.safe_load((REPO / 'config' / 'monitor.yaml').read_text())
    key = {k.rstrip('/').rsplit('/', 1)[-1]: k for k in shipped}
    state = tmp_path / 'site' / 'fatigue_state.json'
    fatigue = shipped[key['fatigue_node']]['ros__parameters']
    simulator = shipped[key['simulator_node']]['ros__parameters']
    assert fatigue['state_path'] != str(state) and simulator['length_spacing_m'] != 1.0
    fatigue['state_path'] = str(state)
    simulator['length_spacing_m'] = 1.0
    params = tmp_path / 'monitor.yaml'
    params.write_text(yaml.safe_dump(shipped, sort_keys=False))
    probe = Probe('params_probe')
    monitor = Monitor(env, tmp_path, 'monitor', ['-r', '__ns:=/gangway1', '--params-file',
                                                 str(params)])
    try:
        wait_ready(probe, monitor, '/gangway1/fatigue_node')
        assert probe.get('/gangway1/fatigue_node', ['state_path']) == {'state_path': str(state)}
        assert probe.get('/gangway1/simulator_node', ['length_spacing_m']) == {
            'length_spacing_m': 1.0}
        assert probe.describe('/gangway1/fatigue_node')['state_path'] == str(state)
        probe.wait_status('/gangway1/fatigue_node',
                          lambda s: values_of(s).get('state_path') == str(state),
                          'the changed state_path in /diagnostics')
        saved = probe.trigger('/gangway1/fatigue_node', 'save_state')
        assert saved.success and saved.message == f'saved fatigue state to {state}'
        assert state.exists()
        assert monitor.alive()
    finally:
        try:
            status = monitor.stop()
        finally:
            probe.close()
    assert status == 0
    assert not (default_dir(env, '/gangway1') / 'fatigue_state.json').exists()
    assert 'Traceback' not in monitor.stderr()


@pytest.mark.slow
def test_read_only_and_run_time_parameters_and_a_dump_restarted_from(ros_env, tmp_path):
    """``SetParameters`` of a read-only parameter (the fatigue node's ``sn_curve``, the
    simulator node's ``initial_telescope_m``) is refused (successful false, a reason) and the
    value reported afterwards (``get_parameters``, the S-N curve in ``~/describe_state``) is
    unchanged; the fatigue node's run-time ``damage_per_operational_cycle`` and
    ``diagnostics_period_s`` are applied and take effect: ``/diagnostics`` reports the
    remaining operational cycles of the damage counted, and comes every 0.1 s instead of
    every 60 s. Then every parameter of both nodes (ListParameters + GetParameters) is written
    as ``ros2 param dump`` writes it, and the monitor restarted from that file alone (in the
    same namespace: ``-r __ns:=/gangway1 --params-file DUMP``) starts without a traceback or a
    fatal line and resumes the same state (damage and samples by
    ``~/describe_state``), with the run-time values set before the dump.

    Before the fix every parameter could be set at run time and was ignored: setting
    ``sn_curve`` succeeded (and did nothing), ``damage_per_operational_cycle`` and
    ``diagnostics_period_s`` were accepted and changed nothing; a dump crashed or began a new
    state on restart. Against the code made to behave so: every parameter writable, and the
    set accepted (fails at ``sn_curve``); the values not applied (no 20 statuses in 45 s); the
    dump's ``qos_overrides.*`` taken for unknown parameters (the restart ends with a FATAL
    line)."""
    env = node_env(ros_env, tmp_path)
    fatigue, simulator = '/gangway1/fatigue_node', '/gangway1/simulator_node'
    args = ['-r', '__ns:=/gangway1', *FAST, '-p', 'diagnostics_period_s:=60.0']
    probe = Probe('runtime_probe')
    n = 200  # 2 s at 100 Hz, +/- 50 MPa: 99 closed cycles per hot spot
    seed_state(env, '/gangway1', [i / 100 for i in range(n)], [50e6 * (-1) ** i for i in range(n)])
    monitors = [Monitor(env, tmp_path, 'first', args)]
    try:
        wait_ready(probe, monitors[0], fatigue)
        counted = probe.describe(fatigue)
        damage = max(counted['damage'].values())
        assert damage > 0

        # Read-only: refused with a reason, nothing changed.
        refused = probe.set(fatigue, sn_curve='D')['sn_curve']
        assert not refused.successful and refused.reason, refused
        assert probe.get(fatigue, ['sn_curve']) == {'sn_curve': 'B1'}
        assert probe.describe(fatigue)['sn_curve'] == parse_sn_curve('B1').to_dict()
        refused = probe.set(simulator, initial_telescope_m=20.0)['initial_telescope_m']
        assert not refused.successful and refused.reason, refused
        assert probe.get(simulator, ['initial_telescope_m']) == {'initial_telescope_m': 25.0}

        # Run time: applied, and in effect in the next statuses.
        per_cycle = 1e-6
        since = time.monotonic()
        results = probe.set(fatigue, damage_per_operational_cycle=per_cycle,
                            diagnostics_period_s=0.1)
        assert all(r.successful for r in results.values()), results
        assert probe.get(fatigue, ['damage_per_operational_cycle', 'diagnostics_period_s']) == {
            'damage_per_operational_cycle': per_cycle, 'diagnostics_period_s': 0.1}
        # At a period of 60 s, 20 statuses would take 20 minutes.
        wait_until(lambda: len(probe.statuses(fatigue, since)) >= 20, 45.0,
                   '20 statuses at the new diagnostics period')
        cycles = values_of(probe.statuses(fatigue, since)[-1])['remaining operational cycles']
        assert float(cycles) == pytest.approx((1 - damage) / per_cycle, rel=1e-12)

        # The dump, and a restart from it alone.
        dump = {**probe.dump(fatigue), **probe.dump(simulator)}
        dumped = dump[fatigue]['ros__parameters']
        assert dumped['sn_curve'] == 'B1' and dumped['diagnostics_period_s'] == 0.1
        assert dumped['state_path'] == ''  # the default: the node's own folder
        dump_file = tmp_path / 'dump.yaml'
        dump_file.write_text(yaml.safe_dump(dump, sort_keys=False))
        before = probe.describe(fatigue)
        assert monitors[0].stop() == 0
        monitors.append(Monitor(env, tmp_path, 'restarted',
                                ['-r', '__ns:=/gangway1', '--params-file', str(dump_file)]))
        wait_ready(probe, monitors[1], fatigue)
        resumed = probe.describe(fatigue)
        assert resumed['state_path'] == before['state_path'] == str(
            default_dir(env, '/gangway1') / 'fatigue_state.json')
        assert resumed['samples'] == before['samples'] == n
        assert resumed['damage'] == pytest.approx(before['damage'], rel=1e-12, abs=0.0)
        assert probe.get(fatigue, ['damage_per_operational_cycle', 'diagnostics_period_s']) == {
            'damage_per_operational_cycle': per_cycle, 'diagnostics_period_s': 0.1}
        assert monitors[1].alive()
        started = monitors[1].stderr()  # the start from the dump, before any SIGINT
        assert 'Traceback' not in started and '[FATAL]' not in started, started
    finally:
        try:
            statuses = stop_all(monitors)
        finally:
            probe.close()
    assert statuses == [0] * len(monitors) == [0, 0]
    for monitor in monitors:
        assert 'Traceback' not in monitor.stderr(), monitor.stderr()


def subscription_reliability(probe, topic, node_name):
    """Reliability of the subscriptions of ``node_name`` on ``topic`` seen in the graph."""
    return [i.qos_profile.reliability for i in probe.node.get_subscriptions_info_by_topic(topic)
            if i.node_name == node_name]


@pytest.mark.slow
def test_qos_override_matches_a_best_effort_joint_publisher(ros_env, tmp_path):
    """A best-effort ``JointState`` publisher on ``/gangway3/gangway/joint_commands``: by
    default the simulator node's reliable reader is incompatible (the publisher's
    incompatible-QoS event fires, it has 0 matched subscriptions, the node reports 0
    publishers matched); started with
    ``qos_overrides./gangway3/gangway/joint_commands.subscription.reliability:=best_effort``
    the reader is best effort, matched, and the commands apply: the node counts them and,
    once deck samples come, the model stands at the commanded 18 m instead of the initial
    25 m.

    Before the fix a best-effort joint publisher could not be matched: the subscription took
    no QoS override (the parameter was ignored) and stayed reliable (this test against the
    subscriptions made without ``qos_overriding_options``: never matched in 60 s)."""
    env = node_env(ros_env, tmp_path)
    topic = '/gangway3/' + contract.JOINT_COMMANDS.name
    simulator = '/gangway3/simulator_node'
    args = ['-r', '__ns:=/gangway3', *FAST, '-p', 'log_enabled:=false',
            '-p', 'diagnostics_period_s:=0.2']
    override = f'qos_overrides.{topic}.subscription.reliability'
    probe = Probe('qos_probe')
    incompatible = []
    joints = probe.node.create_publisher(
        JointState, topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
        event_callbacks=PublisherEventCallbacks(incompatible_qos=incompatible.append))
    deck = probe.node.create_publisher(Imu, '/gangway3/' + contract.DECK_IMU.name, 50)
    monitors = [Monitor(env, tmp_path, 'default', args)]
    try:
        wait_ready(probe, monitors[0], simulator)
        # Default QoS: the node's reader is seen, and is incompatible.
        wait_until(lambda: incompatible, TIMEOUT, 'the incompatible-QoS event of the publisher')
        assert joints.get_subscription_count() == 0
        wait_until(lambda: subscription_reliability(probe, topic, 'simulator_node') == [
            ReliabilityPolicy.RELIABLE], TIMEOUT, 'the reliable reader in the graph')
        status = probe.wait_status(simulator, lambda s: True, 'a status of the simulator node')
        assert values_of(status)[f'{contract.JOINT_COMMANDS.name} publishers matched'] == '0'
        assert monitors[0].stop() == 0

        # With the override: matched, and the commands apply.
        monitors.append(Monitor(env, tmp_path, 'override',
                                [*args, '-p', f'{override}:=best_effort']))
        wait_ready(probe, monitors[1], simulator)
        wait_until(lambda: joints.get_subscription_count() == 1, TIMEOUT,
                   'the best-effort publisher to be matched')
        assert probe.get(simulator, [override]) == {override: 'best_effort'}
        wait_until(lambda: subscription_reliability(probe, topic, 'simulator_node') == [
            ReliabilityPolicy.BEST_EFFORT], TIMEOUT, 'the best-effort reader in the graph')
        received = f'{contract.JOINT_COMMANDS.name} received'

        def counted(s):
            return int(values_of(s)[received]) > 0
        deadline = time.monotonic() + TIMEOUT
        while not any(counted(s) for s in probe.statuses(simulator)):
            assert time.monotonic() < deadline, 'no joint command came through'
            joints.publish(joint_msg(time.time_ns(), [0.0, 0.0, 18.0]))
            time.sleep(0.2)
        status = probe.wait_status(simulator, counted, 'the joint commands counted')
        assert values_of(status)[f'{contract.JOINT_COMMANDS.name} publishers matched'] == '1'
        assert values_of(status)[f'{contract.JOINT_COMMANDS.name} rejected'] == '0'

        def at_pose(s):
            return float(values_of(s).get('model joint telescope', 'nan')) == 18.0
        deadline = time.monotonic() + TIMEOUT
        while not any(at_pose(s) for s in probe.statuses(simulator)):
            assert time.monotonic() < deadline, 'the model never stood at the commanded pose'
            deck.publish(imu_msg(time.time_ns(), [0.0, 0.0, 9.81], [0.0] * 3,
                                 [0.0, 0.0, 0.0, 1.0]))
            time.sleep(0.2)
        assert monitors[1].alive()
    finally:
        try:
            statuses = stop_all(monitors)
        finally:
            probe.close()
    assert statuses == [0, 0]
    for monitor in monitors:
        assert 'Traceback' not in monitor.stderr(), monitor.stderr()


def read_log(bag_dir):
    """``(topics of the channels, [(topic, message bytes)], damage notes)`` of every file of a
    log bag, read with the project's reader (:func:`g25_io.mcap.salvage_records`)."""
    topics, messages, damage = set(), [], []
    for path in sorted(Path(bag_dir).glob('*.mcap')):
        records = salvage_records(path)
        topics |= {c.topic for c in records.channels.values()}
        messages += [(records.channels[int(c)].topic, data) for c, data in
                     zip(records.messages.channel_id, records.messages.data)]
        damage += [records.damage] if records.damage else []
    return topics, messages, damage


def logged_statuses(messages):
    return [s for topic, data in messages if topic == contract.DIAGNOSTICS.name
            for s in deserialize_message(data, DiagnosticArray).status]


def test_log_holds_only_its_own_namespace_and_nodes(ros_env, tmp_path):
    """Two monitors, under ``/gangway1`` and ``/gangway2``, and a foreign node publishing
    ``/diagnostics`` arrays of a status of its own (``/foreign_node``) and relayed copies of
    both simulator nodes' statuses, while each namespace gets joint commands: after SIGINT,
    each fatigue node's MCAP log, read with ``g25_io.mcap.salvage_records``, is whole, has
    messages (its joint commands among them), holds only topics of its own namespace and
    ``/diagnostics``, and of ``/diagnostics`` only statuses of its own two nodes: their own,
    and the relayed copy of its simulator node's (which shows the foreign arrays reached the
    log), never ``/foreign_node`` nor the other monitor's.

    Before the fix the log recorded every node's ``/diagnostics`` on the network: the other
    monitor's statuses and the foreign node's were in each log (this test against a log that
    keeps every array: ``/gangway2/...`` and ``/foreign_node`` statuses in ``/gangway1``'s)."""
    env = node_env(ros_env, tmp_path)
    spaces = ('/gangway1', '/gangway2')
    probe = Probe('foreign_node')
    foreign = probe.node.create_publisher(DiagnosticArray, contract.DIAGNOSTICS.name, 10)
    joints = {ns: probe.node.create_publisher(JointState, f'{ns}/{contract.JOINT_COMMANDS.name}',
                                              10) for ns in spaces}
    array = DiagnosticArray(status=[
        DiagnosticStatus(name='/foreign_node', hardware_id='other', message='not a g25 node'),
        *[DiagnosticStatus(name=f'{ns}/simulator_node', hardware_id=RELAYED,
                           message='relayed by /foreign_node') for ns in spaces]])
    monitors = [Monitor(env, tmp_path, ns.strip('/'),
                        ['-r', f'__ns:={ns}', *FAST, '-p', 'diagnostics_period_s:=0.2',
                         '-p', 'log_flush_period_s:=0.1']) for ns in spaces]
    logs = {ns: default_dir(env, ns) / 'logs' for ns in spaces}
    joint_topic = {ns: f'{ns}/{contract.JOINT_COMMANDS.name}' for ns in spaces}

    def complete(ns):
        """Whether the log being written holds a joint command, the relayed status and
        statuses of both own nodes."""
        bags = list(logs[ns].glob('*/metadata.yaml'))
        if len(bags) != 1:
            return False
        _, messages, _ = read_log(bags[0].parent)
        names = {(s.name, s.hardware_id) for s in logged_statuses(messages)}
        return (any(topic == joint_topic[ns] for topic, _ in messages)
                and {(f'{ns}/simulator_node', RELAYED), (f'{ns}/simulator_node', OWN_STATUS),
                     (f'{ns}/fatigue_node', OWN_STATUS)} <= names)
    try:
        for ns, monitor in zip(spaces, monitors):
            wait_ready(probe, monitor, f'{ns}/fatigue_node')
        deadline = time.monotonic() + 2 * TIMEOUT
        while not all(complete(ns) for ns in spaces):
            assert time.monotonic() < deadline, 'the logs never held what was sent'
            assert all(m.alive() for m in monitors)
            foreign.publish(array)
            for ns in spaces:
                joints[ns].publish(joint_msg(time.time_ns(), [0.0, 0.0, 20.0]))
            time.sleep(0.2)
        # Each monitor's statuses go on meanwhile: a few more reach the other one's log.
        since = time.monotonic()
        wait_until(lambda: all(sum(s.hardware_id == OWN_STATUS for s in probe.statuses(
            f'{ns}/{node}', since)) >= 3 for ns in spaces for node in ('simulator_node',
                                                                      'fatigue_node')),
                   TIMEOUT, 'more statuses of both monitors')
    finally:
        try:
            statuses = stop_all(monitors)
        finally:
            probe.close()
    assert statuses == [0, 0]
    for ns, monitor in zip(spaces, monitors):
        assert 'Traceback' not in monitor.stderr(), monitor.stderr()
        (bag,) = [p.parent for p in logs[ns].glob('*/metadata.yaml')]
        topics, messages, damage = read_log(bag)
        assert damage == []  # closed cleanly: every file whole
        assert topics == {contract.DIAGNOSTICS.name} | {
            f'{ns}/{t.name}' for t in contract.ALL if t.name != contract.DIAGNOSTICS.name}
        assert {topic for topic, _ in messages} <= topics
        assert sum(topic == joint_topic[ns] for topic, _ in messages) >= 1
        logged = logged_statuses(messages)
        assert {s.name for s in logged} == {f'{ns}/simulator_node', f'{ns}/fatigue_node'}
        assert {s.hardware_id for s in logged} == {OWN_STATUS, RELAYED}
