"""No single base-stress sample harms the fatigue node, over real DDS, each hazard its own test:
one of ±1e300 Pa (before: damage = inf, remaining life NaN, then the checkpoint writer crashed
the process), one stamped in 2038 (before: accepted and checkpointed, so every later sample
was refused, also after a restart), and after a restart one stamped before the last sample of
the resumed state (before: an exception out of the callback). The damage equals that of the
valid samples."""
import math
import time

from geometry_msgs.msg import Vector3, Vector3Stamped
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import contract
from ros_streams import Harness, describe, header, start_monitor, stop, wait_until

pytestmark = pytest.mark.ros

FAR_FUTURE_NS = 2147483647 * 10**9


def stress_msg(stamp_ns, x, z):
    return Vector3Stamped(header=header(stamp_ns, contract.BASE_FRAME),
                          vector=Vector3(x=float(x), y=0.0, z=float(z)))


# hazard: (the bad sample after the valid stamp t, the reason it is refused)
HAZARDS = {
    'sigma_x of 1e300 Pa': (lambda t: stress_msg(t + 1_000_000, 1e300, 0.0), 'out_of_range'),
    'sigma_z of -1e300 Pa': (lambda t: stress_msg(t + 1_000_000, 0.0, -1e300), 'out_of_range'),
    'stamped 2038': (lambda t: stress_msg(FAR_FUTURE_NS, 1e6, 1e6), 'stamp_future'),
}


@pytest.mark.parametrize('hazard', HAZARDS)
def test_no_single_base_stress_sample_harms_the_fatigue_node(ros_env, tmp_path, hazard):
    bad, reason = HAZARDS[hazard]
    harness = Harness('fatigue_hazard_harness')
    publisher = harness.node.create_publisher(
        Vector3Stamped, contract.BASE_STRESS.name,
        QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    parameters = {'state_path': str(tmp_path / 'state.json'), 'log_enabled': False,
                  'checkpoint_interval_s': 0.5, 'publish_period_s': 0.2,
                  'diagnostics_period_s': 0.3}
    start = time.time_ns()
    t = np.arange(600) * 5_000_000 + start
    sigma = 40e6 * np.sin(2 * np.pi * np.arange(600) / 40.0) * (1 + np.arange(600) / 300)
    # UDP only for the node: over Fast-DDS's shared memory a new reader now and then matches
    # and gets no data (eProsima/Fast-DDS#5053; CI saw the node log nothing at all, not even
    # the refused sample, in 3 of 4 runs); this test is about the node, not that transport.
    ros_env = {**ros_env, 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
    node = start_monitor(ros_env, parameters, module='g25_monitor.nodes.fatigue_node',
                         log_path=tmp_path / 'node.log')
    matched = f'{contract.BASE_STRESS.name} publishers matched'

    def counters():
        return harness.values('/fatigue_node')

    def readers(own=False):
        return {bytes(i.endpoint_gid) for i in harness.node.get_subscriptions_info_by_topic(
            '/' + contract.BASE_STRESS.name) if own or i.node_name != harness.node.get_name()}

    def wait_matched(what, stale=frozenset()):
        # Spinning and matched both ways: the node's reader to our writer (the node says so)
        # and our writer to every reader on the graph, the harness's own included (writer
        # and reader match each other separately; a sample sent before the writer has
        # matched a reader never reaches it: volatile). After a restart the stopped node's
        # last diagnostics and reader may still be on hand here, so also wait for a status
        # that has received nothing yet and a reader not seen before.
        wait_until(lambda: counters().get(matched, '0') != '0'
                   and counters().get(f'{contract.BASE_STRESS.name} received') == '0'
                   and readers() - stale and not readers() & stale
                   and publisher.get_subscription_count() == len(readers(own=True)), 60.0, what)
    try:
        wait_matched('the fatigue node')

        def send(messages):
            for msg in messages:
                publisher.publish(msg)
                time.sleep(0.002)
        first = [stress_msg(s, x, 0.5 * x) for s, x in zip(t[:300], sigma[:300])]
        send(first + [bad(t[299])]
             + [stress_msg(s, x, 0.5 * x) for s, x in zip(t[300:450], sigma[300:450])])
        wait_until(lambda: describe(harness)['samples'] == 450, 60.0, '450 samples counted')
        rejected = f'{contract.BASE_STRESS.name} rejected'
        wait_until(lambda: counters().get(f'{contract.BASE_STRESS.name} received') == '451',
                   10.0, 'the counters')
        assert counters()[f'{rejected} {reason}'] == '1'
        assert counters()[rejected] == '1'
        stale = readers()
        assert stop(node) == 0
        # Restart: a sample from before the resumed state's last one is refused, the rest go on.
        node = start_monitor(ros_env, parameters, module='g25_monitor.nodes.fatigue_node',
                             log_path=tmp_path / 'node.log')
        harness.reset()
        wait_matched('the restarted node', stale)
        send([stress_msg(t[440], 1e8, 1e8)]
             + [stress_msg(s, x, 0.5 * x) for s, x in zip(t[450:], sigma[450:])])
        wait_until(lambda: describe(harness)['samples'] == 600, 60.0, '600 samples counted')
        state = describe(harness)
        assert node.poll() is None
        reference = MinerAccumulator(parse_sn_curve('B1'))
        reference.push(t * 1e-9, sigma, 0.5 * sigma)
        assert math.isclose(max(state['damage'].values()) if isinstance(state['damage'], dict)
                            else state['damage'], reference.governing_damage, rel_tol=1e-9)
        wait_until(lambda: harness.count(contract.REMAINING_LIFE.name) > 0, 10.0, 'life')
        assert all(math.isfinite(m.data) or m.data == math.inf
                   for _, m in harness.received[contract.REMAINING_LIFE.name])
        wait_until(lambda: counters().get(f'{rejected} stamp_backwards') == '1', 10.0,
                   'the restarted counters')
        assert counters()['callback errors'] == '0'
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()
