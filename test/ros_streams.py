"""Test and bench helpers: sea-trial inputs as ROS messages, a monitor subprocess, and a
harness node that streams inputs over DDS without dropping any and collects the outputs."""
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion, Vector3, Vector3Stamped
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64, Header
from std_srvs.srv import Trigger

from g25_dynamics.joints import JOINT_NAMES
from g25_io import contract, seatrial



def header(stamp_ns, frame):
    h = Header(frame_id=frame)
    h.stamp.sec, h.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return h


def imu_msg(stamp_ns, accel, gyro, quat):
    return Imu(header=header(stamp_ns, contract.DECK_FRAME), orientation=Quaternion(
        x=float(quat[0]), y=float(quat[1]), z=float(quat[2]), w=float(quat[3])),
        angular_velocity=Vector3(x=float(gyro[0]), y=float(gyro[1]), z=float(gyro[2])),
        linear_acceleration=Vector3(x=float(accel[0]), y=float(accel[1]), z=float(accel[2])))


def joint_msg(stamp_ns, positions, names=JOINT_NAMES):
    return JointState(header=header(stamp_ns, ''), name=list(names),
                      position=[float(p) for p in positions])


def wind_msg(stamp_ns, velocity):
    return Vector3Stamped(header=header(stamp_ns, contract.DECK_FRAME), vector=Vector3(
        x=float(velocity[0]), y=float(velocity[1]), z=float(velocity[2])))


_ORDER = {contract.JOINT_COMMANDS.name: 0, contract.WIND.name: 1, contract.DECK_IMU.name: 2}


def trial_inputs(start_s, duration_s, seed=0, spec=None):
    """``duration_s`` of a synthetic sea trial (``g25_io.seatrial``) from ``start_s`` as
    ``[(topic, stamp_ns, msg)]`` in stamp order; at equal stamps joint commands and wind come
    before deck motion. The joints begin the transfer procedure at 5 s. ``spec``: the trial
    (a ``seatrial.TrialSpec``; default the default one of ``seed``, at least 121 s long)."""
    if spec is None:
        spec = seatrial.TrialSpec(duration_s=max(start_s + duration_s, 121.0), seed=seed)
    trial = seatrial.sample_trial(spec)
    stamp = lambda t: spec.start_ns + int(round(t * 1e9))  # noqa: E731
    events = [(contract.DECK_IMU.name, stamp(t), imu_msg(stamp(t), a, w, q)) for t, a, w, q in
              zip(trial['imu_t'], trial['linear_acceleration'], trial['angular_velocity'],
                  trial['orientation'])]
    events += [(contract.JOINT_COMMANDS.name, stamp(t), joint_msg(stamp(t), p))
               for t, p in zip(trial['joints_t'], trial['position'])]
    events += [(contract.WIND.name, stamp(t), wind_msg(stamp(t), v))
               for t, v in zip(trial['wind_t'], trial['wind'])]
    lo, hi = stamp(start_s), stamp(start_s + duration_s)
    events = [e for e in events if lo <= e[1] < hi]
    events.sort(key=lambda e: (e[1], _ORDER[e[0]]))
    return events


def offline_run(stream, events):
    """Feed ``events`` to a :class:`~g25_dynamics.stream.GangwayStream` as the simulator node
    does (its own message converters, one push per message): per deck event, the responses
    of the deck samples applied since the previous deck event (the reorder window and the wait
    for a first joint command can apply them on a later message), and the refusals per
    reason."""
    from g25_dynamics import inputs, kernel
    from g25_dynamics.simulator import Response
    from g25_monitor.nodes import simulator_node
    convert = {contract.JOINT_COMMANDS.name: (kernel.JOINTS, simulator_node.joint_row),
               contract.WIND.name: (kernel.WIND, simulator_node.wind_row),
               contract.DECK_IMU.name: (kernel.DECK, simulator_node.imu_row)}
    responses, refused, since = [], {}, []
    for topic, stamp, msg in events:
        kind, row_of = convert[topic]
        reason = None
        try:
            result = stream.push([kind], [stamp], [row_of(msg)])
            reason = inputs.REASONS[result.codes[0] - 1] if result.codes[0] else None
            # Stamped as rclpy gives seconds: sec + nanosec * 1e-9.
            since += [Response.of((s // 1_000_000_000) + (s % 1_000_000_000) * 1e-9, row)
                      for s, row in zip(result.stamp_ns.tolist(), result.outputs)]
        except inputs.Refusal as exc:
            reason = exc.reason
        if reason:
            refused[reason] = refused.get(reason, 0) + 1
        if topic == contract.DECK_IMU.name:
            responses.append(since)
            since = []
    if responses:
        responses[-1] += since
    return responses, refused


def start_monitor(env, parameters, module='g25_monitor.nodes.monitor', log_path=None,
                  params_file=None, namespace=None):
    """Start ``python -m <module> --ros-args [-r __ns:=NS] -p name:=value ...
    [--params-file FILE]``; stdout/stderr to log_path. A ``-p`` applies to every node of the
    process."""
    args = [sys.executable, '-m', module, '--ros-args']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    for name, value in parameters.items():
        args += ['-p', f'{name}:={value}']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    out = open(log_path, 'ab') if log_path else subprocess.DEVNULL
    return subprocess.Popen(args, env=env, stdout=out, stderr=subprocess.STDOUT)


def stop(process, sig=signal.SIGINT, timeout=20.0):
    """Send ``sig`` and wait for the process to end; return its exit status."""
    process.send_signal(sig)
    return process.wait(timeout)


def wait_until(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')
        time.sleep(0.001)  # a stream paced on outputs waits here once per message


class Harness:
    """A node publishing the contract inputs (and /clock) and collecting every output."""

    def __init__(self, name='harness', fresh_participant=False, namespace=None, deck_depth=50):
        # A fresh participant (its own rclpy context) has never met a killed monitor: the
        # participant of the first harness keeps the killed monitor's readers matched until
        # their lease runs out, and best-effort samples then go astray (seen with Fast DDS).
        self.context = None
        if fresh_participant:
            self.context = rclpy.Context()
            rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, namespace=namespace or '', context=self.context)
        self.prefix = namespace or ''
        """The namespace of the monitor it talks to (its topics are relative names)."""
        from rosgraph_msgs.msg import Clock
        self.clock_pub = self.node.create_publisher(Clock, '/clock', 10)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pubs = {
            # Reliable (rclpy's default) keep last: a sample not yet acknowledged when
            # ``deck_depth`` more are published is overwritten, reliable or not.
            contract.DECK_IMU.name: self.node.create_publisher(Imu, contract.DECK_IMU.name,
                                                               deck_depth),
            contract.JOINT_COMMANDS.name: self.node.create_publisher(
                JointState, contract.JOINT_COMMANDS.name, reliable),
            contract.WIND.name: self.node.create_publisher(Vector3Stamped, contract.WIND.name,
                                                           reliable),
        }
        self.received = {t.name: [] for t in contract.OUTPUTS}
        self.lock = threading.Lock()
        self.subs = [
            self.node.create_subscription(Vector3Stamped, contract.TIP_DEFLECTION.name,
                                          self._keep(contract.TIP_DEFLECTION.name), reliable),
            self.node.create_subscription(Vector3Stamped, contract.BASE_STRESS.name,
                                          self._keep(contract.BASE_STRESS.name), reliable),
            self.node.create_subscription(Float64, contract.DAMAGE.name,
                                          self._keep(contract.DAMAGE.name), latched),
            self.node.create_subscription(Float64, contract.REMAINING_LIFE.name,
                                          self._keep(contract.REMAINING_LIFE.name), latched),
            self.node.create_subscription(DiagnosticArray, contract.DIAGNOSTICS.name,
                                          self._keep(contract.DIAGNOSTICS.name), reliable),
        ]
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _keep(self, name):
        def keep(msg):
            with self.lock:
                self.received[name].append((time.monotonic(), msg))
        return keep

    def count(self, name):
        with self.lock:
            return len(self.received[name])

    def last(self, name):
        with self.lock:
            return self.received[name][-1][1] if self.received[name] else None

    def statuses(self, node):
        """The diagnostic statuses received from ``node`` (its fully qualified name)."""
        with self.lock:
            arrays = [arr for _, arr in self.received[contract.DIAGNOSTICS.name]]
        return [s for arr in arrays for s in arr.status if s.name == node]

    def values(self, node='/simulator_node'):
        """The key-value pairs of the last diagnostic status of ``node`` (its fully
        qualified name), or {} before the first."""
        statuses = self.statuses(node)
        return {kv.key: kv.value for kv in statuses[-1].values} if statuses else {}

    def reset(self):
        with self.lock:
            for values in self.received.values():
                values.clear()

    def endpoints(self):
        """Graph ids of the monitor's endpoints on our topics (to tell a restarted one)."""
        gids = set()
        for name in self.pubs:
            gids |= {bytes(i.endpoint_gid) for i in self.node.get_subscriptions_info_by_topic(
                f'{self.prefix}/{name}') if i.node_name != self.node.get_name()}
        for name in (contract.TIP_DEFLECTION.name, contract.BASE_STRESS.name):
            gids |= {bytes(i.endpoint_gid) for i in self.node.get_publishers_info_by_topic(
                f'{self.prefix}/{name}')}
        return gids

    def wait_connected(self, stale=frozenset(), timeout=60.0):
        """Until a monitor (not one with the ``stale`` endpoints, killed) has matched our
        publishers and subscribers. A killed process stays matched until its lease expires,
        so its endpoints are told apart by their graph ids."""
        def others(infos):
            return [i for i in infos if i.node_name != self.node.get_name()]

        def fresh(infos):
            return any(bytes(i.endpoint_gid) not in stale for i in others(infos))

        def matched(name, count, infos):
            # Seen in the graph is not yet matched: a sample published in between reaches only
            # the readers already matched (a killed one, say) and, best effort, is lost.
            found = others(infos(name))
            return fresh(found) and count >= len(found)

        subscriptions = lambda name: self.node.get_subscriptions_info_by_topic(  # noqa: E731
            f'{self.prefix}/{name}')
        publishers = lambda name: self.node.get_publishers_info_by_topic(  # noqa: E731
            f'{self.prefix}/{name}')
        wait_until(lambda: all(matched(name, pub.get_subscription_count(), subscriptions)
                               for name, pub in self.pubs.items())
                   and all(matched(name, sub.get_publisher_count(), publishers)
                           for name, sub in zip((contract.TIP_DEFLECTION.name,
                                                 contract.BASE_STRESS.name), self.subs[:2])),
                   timeout, 'the monitor to match the test publishers and subscribers')
        # Our writers may see the monitor's readers matched before those readers have matched
        # our writers; a best-effort sample sent in between is dropped by the reader. The
        # simulator node reports what its readers have matched.
        def readers_matched():
            for status in self.statuses(f'{self.prefix}/simulator_node'):
                values = {kv.key: kv.value for kv in status.values}
                if all(int(values.get(f'{name} publishers matched', 0)) > 0
                       for name in self.pubs):
                    return True
            return False
        wait_until(readers_matched, timeout, 'the simulator node to match the test publishers')

    def publish_clock(self, stamp_ns):
        from rosgraph_msgs.msg import Clock
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def stream(self, events, outputs_due, window=8, timeout=60.0, clock=False, stop_after=None,
               drain=True):
        """Publish ``events`` in order; a deck sample is sent only once all but ``window`` of
        the base-stress outputs due so far have arrived, so nothing is dropped, any other
        input only once all have arrived (``drain=False``: at once, as ``ros2 bag play``
        does). A message is a ROS message or its CDR bytes. Returns the
        number of events published (``stop_after`` ends early)."""
        due = 0
        base = self.count(contract.BASE_STRESS.name)
        responses = iter(outputs_due)  # per deck event: how many outputs it brings
        for n, (topic, stamp_ns, msg) in enumerate(events):
            if stop_after is not None and n >= stop_after:
                return n
            if clock:
                self.publish_clock(stamp_ns)
            # A joint command or wind sample waits until the node has no deck sample queued:
            # the executor takes one message per subscription in turn, so it would overtake
            # queued deck samples and apply before its stamp (the replay applies it in order).
            lag = window if topic == contract.DECK_IMU.name or not drain else 0
            wait_until(lambda: self.count(contract.BASE_STRESS.name) - base >= due - lag,
                       timeout, f'base stress {due - lag}')
            if topic == contract.DECK_IMU.name:
                due += next(responses)
            self.pubs[topic].publish(msg)
        wait_until(lambda: self.count(contract.BASE_STRESS.name) - base >= due, timeout,
                   f'all {due} base stress outputs (have {self.count(contract.BASE_STRESS.name) - base})')
        return len(events)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        if self.context is not None:
            rclpy.shutdown(context=self.context)


def process_cpu_s(pid):
    """User + system CPU time (s) of a process so far, from /proc."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def describe(harness, timeout=10.0):
    """The JSON of ``/fatigue_node/describe_state``, asked from the harness's node."""
    client = harness.node.create_client(Trigger, '/fatigue_node/describe_state')
    assert client.wait_for_service(timeout_sec=timeout)
    future = client.call_async(Trigger.Request())
    wait_until(future.done, timeout, 'describe_state')
    harness.node.destroy_client(client)
    return json.loads(future.result().message)
