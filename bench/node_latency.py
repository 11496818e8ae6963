"""Latency and CPU of the simulator node at 200 Hz deck motion and 20 Hz joint commands.

Starts ``monitor`` (both nodes, one process) on loopback DDS in a random domain, publishes a
synthetic sea trial in real time (deck motion 200 Hz, joint commands 20 Hz, wind 10 Hz, from
5 s into the trial so the joints move), and reports

* the processing time of the simulator node's deck-motion callback (simulator step and both
  publishes), as the node itself measures it and reports it in ``/diagnostics``: p50 and p99
  over every sample of the run (from the node's histogram since start, bins 4 % wide, upper
  edge), the worst one-second window's p99, and the maximum;
* the CPU the monitor process used over the stream (user + system of all its threads, % of
  one core);
* the end-to-end latency from publishing a deck sample to receiving its base stress here;
* the start: from starting the process to its first base stress received (the stream
  already running; compiled code, grid and transitions cached by a start before);

and each figure against its target and as a ratio against a baseline run first in the same
process on the same stream: ``bench/minimal_relay.py``, a minimal rclpy node that only
republishes each deck sample as the two outputs (what DDS and rclpy cost a node on these
topics). The machine is shared: the load average before and after is printed with the figures.

With ``--measured`` the stream also carries ``g25/measured/base_strain`` at every deck stamp
(the model's own strain with the gauges' noise, ``g25_io.measured``) and the first mode is
identified every second on the last 45 s at one length (from 30 s on; the trial stands at 16 m
until 50 s): the worker process is busy for most of the stream's second half, the case the
node's callbacks must not feel.

    python bench/node_latency.py [--duration 20] [--measured] [--json]
"""
import argparse
import json
import os
from pathlib import Path
import random
import sys
import tempfile
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'test')]
TARGETS = {'processing p99 (ms)': (2.0, 0.5), 'cpu (% of one core)': (25.0, 10.0)}
"""Figure: (target, aim)."""


def percentile_ms(times_s, q):
    return float(np.percentile(np.asarray(times_s) * 1e3, q))


def run_stream(harness, process, events, ready):
    """Publish ``events`` in real time to ``process`` once ``ready()``; the deck stamps sent
    (with the time sent), the process's CPU share (% of one core) over the stream and the
    time from its start to its first base stress received (s)."""
    from g25_io import contract
    from ros_streams import process_cpu_s, wait_until
    started = time.monotonic()
    ready()
    sent = {}
    cpu0, wall0 = process_cpu_s(process.pid), time.monotonic()
    for topic, stamp_ns, msg in events:
        if topic not in harness.pubs:
            continue  # the measured strain, to the monitor only
        delay = wall0 + (stamp_ns - events[0][1]) * 1e-9 - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        if topic == contract.DECK_IMU.name:
            sent[stamp_ns] = time.monotonic()
        harness.pubs[topic].publish(msg)
    cpu1, wall1 = process_cpu_s(process.pid), time.monotonic()
    wait_until(lambda: harness.count(contract.BASE_STRESS.name) > 0, 10.0, 'a base stress')
    first = harness.received[contract.BASE_STRESS.name][0][0] - started
    return sent, 100.0 * (cpu1 - cpu0) / (wall1 - wall0), first


def latencies_ms(harness, sent):
    from g25_io import contract
    out = []
    for received, msg in harness.received[contract.BASE_STRESS.name]:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if stamp in sent:
            out.append((received - sent[stamp]) * 1e3)
    return np.array(out)


def with_measured_strain(events):
    """The events with a measured base-strain sample after each deck sample: the strain of the
    model's response to the same events (the stream rule, one push per message) over E, with
    the gauges' noise and drift."""
    from g25_dynamics import kernel
    from g25_dynamics.simulator import SimulatorConfig
    from g25_dynamics.stream import GangwayStream
    from g25_io import contract, measured
    from g25_io.params_file import load_params
    from g25_monitor.nodes import simulator_node
    from ros_streams import header
    from geometry_msgs.msg import Vector3, Vector3Stamped
    params = load_params()
    convert = {contract.JOINT_COMMANDS.name: (kernel.JOINTS, simulator_node.joint_row),
               contract.WIND.name: (kernel.WIND, simulator_node.wind_row),
               contract.DECK_IMU.name: (kernel.DECK, simulator_node.imu_row)}
    stream = GangwayStream(params, SimulatorConfig(),
                           {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0})
    stamps, stress = [], []
    for topic, stamp, msg in events:
        kind, row_of = convert[topic]
        result = stream.push([kind], [stamp], [row_of(msg)])
        stamps += result.stamp_ns.tolist()
        stress += result.outputs[:, [3, 4, 6]].tolist()
    stamps = np.array(stamps, np.int64)
    stress = np.array(stress)
    stress[:, 1] = 0.0
    strain = measured.STRAIN_GAUGES.read(stamps, stress / params.material.youngs_modulus_pa,
                                         np.random.default_rng(0))
    strain[:, 1] = 0.0
    at = dict(zip(stamps.tolist(), strain.tolist()))
    out = []
    for event in events:
        out.append(event)
        topic, stamp, _ = event
        if topic == contract.DECK_IMU.name and stamp in at:
            x, _, z = at[stamp]
            out.append((contract.MEASURED_BASE_STRAIN.name, stamp, Vector3Stamped(
                header=header(stamp, contract.BASE_FRAME), vector=Vector3(x=x, y=0.0, z=z))))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=20.0, help='stream length (s)')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--measured', action='store_true',
                        help='also stream measured base strain and track the first mode')
    parser.add_argument('--no-tracking', action='store_true',
                        help='with --measured: no identification (the measured input alone)')
    args = parser.parse_args()
    os.environ.update({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                       'ROS_DOMAIN_ID': str(random.SystemRandom().randint(1, 100)),
                       'AMENT_PREFIX_PATH': sys.prefix,
                       'PYTHONPATH': os.pathsep.join(filter(None, [str(REPO),
                                                                   os.environ.get('PYTHONPATH')]))})
    import subprocess

    import rclpy

    from g25_io import contract
    from ros_streams import Harness, start_monitor, stop, trial_inputs, wait_until

    rclpy.init()
    load_before = os.getloadavg()[0]
    events = trial_inputs(5.0, args.duration)
    if args.measured:
        events = with_measured_strain(events)
    with tempfile.TemporaryDirectory() as tmp:
        harness = Harness('bench')
        # The baseline: the minimal relay on the same stream.
        times_path = Path(tmp) / 'relay_times.txt'
        relay = subprocess.Popen([sys.executable, str(REPO / 'bench' / 'minimal_relay.py'),
                                  '--ros-args', '-p', f'times_path:={times_path}'],
                                 env=dict(os.environ))
        try:
            def relay_matched():
                wait_until(lambda: all(p.get_subscription_count() for p in harness.pubs.values())
                           and harness.subs[1].get_publisher_count(), 60.0, 'the relay')
                time.sleep(1.0)  # its readers matching ours (best effort)
            relay_sent, relay_cpu, relay_first = run_stream(harness, relay, events,
                                                            relay_matched)
            time.sleep(1.0)
        finally:
            stop(relay)
        relay_times = [float(x) for x in times_path.read_text().split()]
        relay_lat = latencies_ms(harness, relay_sent)
        for name in harness.received:
            harness.received[name].clear()
        # The monitor once to fill the caches, then timed.
        parameters = {'initial_telescope_m': 16.0, 'state_path': f'{tmp}/state.json',
                      'log_dir': f'{tmp}/logs'}
        if args.measured:
            parameters.update({'mode_tracking_period_s': 1.0, 'mode_tracking_window_s': 45.0,
                               'mode_tracking_min_s': 30.0})
            if args.no_tracking:  # longer than the trial stands
                parameters.update({'mode_tracking_window_s': 3600.0,
                                   'mode_tracking_min_s': 3600.0})
            topic = contract.MEASURED_BASE_STRAIN
            from geometry_msgs.msg import Vector3Stamped
            from g25_monitor.nodes.common import qos_profile
            harness.pubs[topic.name] = harness.node.create_publisher(
                Vector3Stamped, topic.name, qos_profile(topic.qos))
        warm = start_monitor(dict(os.environ), parameters)
        try:
            harness.wait_connected(timeout=120.0)
        finally:
            stop(warm)
        time.sleep(2.0)
        monitor = start_monitor(dict(os.environ), parameters)
        try:
            sent, cpu, first = run_stream(harness, monitor, events,
                                          lambda: harness.wait_connected(timeout=120.0))
            time.sleep(1.5)  # the last outputs and a diagnostics window
        finally:
            stop(monitor)
            harness.close()
    lat = latencies_ms(harness, sent)
    windows = [{kv.key: kv.value for kv in s.values}
               for _, arr in harness.received[contract.DIAGNOSTICS.name] for s in arr.status
               if s.name == '/simulator_node']
    windows = [w for w in windows if 'deck/imu callback_ms p50' in w]
    total = windows[-1]
    identifications = [int(w.get('first mode identifications', 0)) for w in windows]
    result = {
        'duration_s': args.duration,
        'measured': args.measured,
        'identifications': max(identifications) if args.measured else None,
        'deck_samples_sent': len(sent),
        'base_stress_received': int(lat.size),
        'callback_ms': {
            'p50': float(total['deck/imu callback_ms p50 since start']),
            'p99': float(total['deck/imu callback_ms p99 since start']),
            'samples': int(total['deck/imu callback_ms samples since start']),
            'worst_window_p99': max(float(w['deck/imu callback_ms p99']) for w in windows),
            'max': max(float(w['deck/imu callback_ms max']) for w in windows),
            'windows': len(windows)},
        'cpu_percent_of_one_core': cpu,
        'end_to_end_ms': {'p50': float(np.percentile(lat, 50)),
                          'p99': float(np.percentile(lat, 99)), 'max': float(lat.max())},
        'start_to_first_output_s': first,
        'baseline_minimal_relay': {
            'callback_ms': {'p50': percentile_ms(relay_times, 50),
                            'p99': percentile_ms(relay_times, 99)},
            'cpu_percent_of_one_core': relay_cpu,
            'end_to_end_ms': {'p50': float(np.percentile(relay_lat, 50)),
                              'p99': float(np.percentile(relay_lat, 99))},
            'start_to_first_output_s': relay_first},
        'cpu_count': os.cpu_count(),
        'load_average_1min': {'before': load_before, 'after': os.getloadavg()[0]},
    }
    base = result['baseline_minimal_relay']
    result['x_baseline'] = {
        'callback p99': result['callback_ms']['p99'] / base['callback_ms']['p99'],
        'cpu': cpu / base['cpu_percent_of_one_core'],
        'start to first output': first / relay_first}
    rclpy.try_shutdown()
    if args.json:
        print(json.dumps(result))
        return
    for key, value in result.items():
        print(f'{key}: {value}')
    for (name, (target, aim)), value in zip(TARGETS.items(), (
            result['callback_ms']['p99'], result['cpu_percent_of_one_core'])):
        verdict = ('meets the aim' if value < aim else 'meets the target' if value < target
                   else 'MISSES the target')
        print(f'{name}: {value:.3g} vs target < {target:g}, aim {aim:g}: {verdict}')


if __name__ == '__main__':
    main()
