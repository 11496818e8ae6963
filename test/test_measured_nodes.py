"""The measured response in the nodes, over real DDS: a sea trial streamed to ``monitor`` with
the base strain that gauges on a gangway of known parameters (the truth, ``g25_io.measured``)
would have read. With the model's own parameters the residual is the gauges' noise, the
tracked first mode sits on the model's and the measured damage is close to the model's; with
the base spring at 0.8x the tracked mode drifts by what the model predicts for that spring and
the status turns WARN. Refused measured samples are counted in both nodes and change
nothing; the outputs are those of the replay without any measured strain. The fatigue node
saves its measured accumulator beside the model's and resumes both after a restart, also from
a state file written before there was a measured part."""
import json
import math
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Vector3, Vector3Stamped
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from g25_dynamics import calibration, kernel
from g25_dynamics.simulator import SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import load_states, save_state
from g25_io import contract, measured, seatrial
from g25_io.params_file import load_params
from g25_monitor.nodes import simulator_node
from ros_streams import Harness, describe, header, offline_run, start_monitor, stop, \
    trial_inputs, wait_until

pytestmark = pytest.mark.ros

KR = 'base.rotational_stiffness_n_m_rad'
DECK, JOINTS, WIND = contract.DECK_IMU.name, contract.JOINT_COMMANDS.name, contract.WIND.name
STRESS, STRAIN = contract.BASE_STRESS.name, contract.MEASURED_BASE_STRAIN.name
SPEC = seatrial.TrialSpec(duration_s=240.0, seed=1, wind_speed=20.0,
                          sea=seatrial.SeaState(3.5, 5.0, heading_deg=135.0))
"""Compensated, Hs 3.5 m, Tp 5 s, 20 m/s: the deck's pulses and the wind excite the first
vertical mode above the gauge noise. The gangway extends to 24 m at 50.5 to 64.5 s and stands
there until 186.5 s."""
START_S, END_S = 55.0, 186.0
"""What is streamed: from the extension to the end of the stand at 24 m (the truth's response
is that of the same messages)."""
CONFIG = SimulatorConfig(length_spacing_m=1.0)
STOW = {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}
OVERRIDE = 'qos_overrides./' + STRAIN + '.subscription.'
NODE_PARAMS = {
    'reorder_window_s': 0.0, 'length_spacing_m': 1.0, 'initial_telescope_m': 16.0,
    'diagnostics_period_s': 0.5, 'joint_stale_s': 60.0, 'reject_log_period_s': 1.0,
    'mode_tracking_period_s': 5.0, 'mode_tracking_window_s': 150.0,
    'mode_tracking_min_s': 110.0, 'mode_drift_threshold': 0.03,
    'log_enabled': False, 'checkpoint_interval_s': 1.0, 'publish_period_s': 0.2,
    # Reliable and deep here: the test is about what the nodes do with every sample.
    OVERRIDE + 'reliability': 'reliable', OVERRIDE + 'depth': 1000,
}


def strain_msg(stamp_ns, x, z):
    return Vector3Stamped(header=header(stamp_ns, contract.BASE_FRAME),
                          vector=Vector3(x=float(x), y=0.0, z=float(z)))


def simulate(params, events):
    """(stamps ns, outputs (n, OUTPUTS)) of the events through the stream rule, one push per
    message as the simulator node makes them."""
    convert = {JOINTS: (kernel.JOINTS, simulator_node.joint_row),
               WIND: (kernel.WIND, simulator_node.wind_row),
               DECK: (kernel.DECK, simulator_node.imu_row)}
    stream = GangwayStream(params, CONFIG, STOW)
    stamps, outputs = [], []
    for topic, stamp, msg in events:
        kind, row_of = convert[topic]
        result = stream.push([kind], [stamp], [row_of(msg)])
        stamps += result.stamp_ns.tolist()
        outputs.append(result.outputs)
    return np.array(stamps, np.int64), np.vstack(outputs)


@pytest.fixture(scope='module')
def trial():
    """(input events, {k_r scale: (stamps ns, strain (n, 3))}): the strain the gauges of the
    truth read (its base stress over its E, with their noise and drift, ``g25_io.measured``),
    its base stress that of the same events through the stream rule with its parameters."""
    events = trial_inputs(START_S, END_S - START_S, spec=SPEC)
    params = load_params()
    strains = {}
    for scale in (1.0, 0.8):
        truth = calibration.with_values(params, {KR: scale * calibration.value(params, KR)})
        stamps, out = simulate(truth, events)
        stress = np.column_stack([out[:, 3], np.zeros(stamps.size), out[:, 6]])
        strain = measured.STRAIN_GAUGES.read(stamps, stress / truth.material.youngs_modulus_pa,
                                             np.random.default_rng(1))
        strain[:, 1] = 0.0
        strains[scale] = stamps, strain
        if scale == 1.0:
            strains['exact'] = stress[:, [0, 2]] / truth.material.youngs_modulus_pa
    return events, strains


def with_strain(events, stamps, strain, bad=False):
    """The events with a measured sample after each deck sample of its stamp; with ``bad``,
    after the 1000th one also a NaN, one at the same stamp and one of 1e300 (refused)."""
    at = dict(zip(stamps.tolist(), strain[:, [0, 2]].tolist()))
    out, valid, n = [], [], 0
    for event in events:
        out.append(event)
        topic, stamp, _ = event
        if topic == DECK and stamp in at:
            out.append((STRAIN, stamp, strain_msg(stamp, *at[stamp])))
            valid.append((stamp, *at[stamp]))
            n += 1
            if bad and n == 1000:
                out += [(STRAIN, stamp + 1, strain_msg(stamp + 1, math.nan, 0.0)),
                        (STRAIN, stamp, strain_msg(stamp, 1e-5, 1e-5)),
                        (STRAIN, stamp + 2, strain_msg(stamp + 2, 0.0, 1e300))]
    return out, valid


def stream(harness, events, outputs_due, lag=8, timeout=60.0):
    """Publish ``events`` in order: a deck sample once all but ``lag`` of the base-stress
    outputs due have arrived, a joint command or wind sample once all have (so the node
    applies them in stamp order, as the replay), a measured sample at once."""
    due, base = 0, harness.count(STRESS)
    outputs = iter(outputs_due)
    for topic, _, msg in events:
        if topic != STRAIN:
            behind = lag if topic == DECK else 0
            wait_until(lambda: harness.count(STRESS) - base >= due - behind, timeout,
                       f'base stress {due - behind}')
            if topic == DECK:
                due += next(outputs)
        harness.pubs[topic].publish(msg)
    wait_until(lambda: harness.count(STRESS) - base >= due, timeout, f'all {due} outputs')


def values_of(harness, node):
    return harness.values(node)


@pytest.mark.parametrize('scale', [1.0, 0.8])
def test_the_residual_the_tracked_mode_and_the_measured_damage(ros_env, tmp_path, trial, scale):
    events, strains = trial
    params = load_params()
    stamps, strain = strains[scale]
    merged, valid = with_strain(events, stamps, strain, bad=scale == 1.0)
    responses, _ = offline_run(GangwayStream(params, CONFIG, STOW), events)
    harness = Harness('measured_harness')
    harness.pubs[STRAIN] = harness.node.create_publisher(
        Vector3Stamped, STRAIN, QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    monitor = start_monitor(ros_env, {**NODE_PARAMS, 'state_path': str(tmp_path / 'state.json')},
                            log_path=tmp_path / 'monitor.log')
    try:
        harness.wait_connected()
        wait_until(lambda: harness.pubs[STRAIN].get_subscription_count() >= 2, 30.0,
                   'both nodes to subscribe to the measured strain')
        wait_until(lambda: all(values_of(harness, n).get(f'{STRAIN} publishers matched', '0')
                               != '0' for n in ('/simulator_node', '/fatigue_node')), 30.0,
                   'both nodes to match the measured strain publisher')
        started = time.monotonic()
        stream(harness, merged, [len(r) for r in responses])
        streamed_s = time.monotonic() - started
        # The outputs are the replay's without measured strain: it changes none.
        expected = [r for event in responses for r in event]
        got = np.array([[m.vector.x, m.vector.z] for _, m in harness.received[STRESS]])
        np.testing.assert_allclose(got, [[r.base_stress_x_pa, r.base_stress_z_pa]
                                         for r in expected], rtol=1e-9, atol=0.0)
        # The last identification covers the stand to its last sample.
        last_s = f'{stamps[stamps <= valid[-1][0]][-1] * 1e-9:.3f}'
        sim = lambda: values_of(harness, '/simulator_node')  # noqa: E731
        wait_until(lambda: sim().get('first mode last stamp_s') == last_s
                   and sim().get('first mode identifying') == 'false', 120.0,
                   'the identification of the whole stand')
        status = harness.statuses('/simulator_node')[-1]
        values = {kv.key: kv.value for kv in status.values}
        assert values[f'{STRAIN} received'] == str(len(valid) + (3 if scale == 1.0 else 0))
        assert int(values['residual samples matched']) + \
            int(values['residual samples unmatched']) == len(valid)
        assert int(values['residual window samples']) >= 11900  # 60 s at 200 Hz
        drift = float(values['first_mode_drift'])
        model_f = calibration.model_frequencies_hz(params, 24.0, 'vertical', 1)[0]
        truth = calibration.with_values(params, {KR: scale * calibration.value(params, KR)})
        predicted = calibration.model_frequencies_hz(truth, 24.0, 'vertical', 1)[0] / model_f - 1
        assert float(values['first_mode_model_f_hz']) == pytest.approx(model_f, rel=1e-5)
        assert float(values['first_mode_length_m']) == 24.0
        assert abs(drift - predicted) < 0.01, (drift, predicted)
        noise = measured.STRAIN_GAUGES.noise
        if scale == 1.0:
            # The residual is the gauges' noise; the lateral and vertical strain both agree.
            for c in 'xz':
                assert float(values[f'residual_strain_{c}_rms']) < 1.5 * noise
                assert float(values[f'residual_ratio_{c}']) < 0.4
            assert values['first mode drift warning'] == 'false'
            assert 'first vertical mode' not in status.message
            for reason in ('not_finite', 'stamp_backwards', 'out_of_range'):
                assert values[f'{STRAIN} rejected {reason}'] == '1'
        else:
            # The vertical base spring: the lateral strain agrees still, the vertical not.
            assert float(values['residual_strain_x_rms']) < 1.5 * noise
            assert float(values['residual_ratio_z']) > 0.8
            assert values['first mode drift warning'] == 'true'
            assert status.level == DiagnosticStatus.WARN
            assert 'below the model' in status.message and 'stiffness loss' in status.message
        # The fatigue node: the measured strain times E counted beside the model's damage.
        E = params.material.youngs_modulus_pa
        offline = MinerAccumulator(parse_sn_curve('B1'))
        t = np.array([v[0] for v in valid], np.int64)
        x, z = np.array([v[1:] for v in valid]).T
        offline.push(t * 1e-9, x * E, z * E)
        fatigue = lambda: values_of(harness, '/fatigue_node')  # noqa: E731
        wait_until(lambda: fatigue().get('measured_samples') == str(len(valid)), 20.0,
                   'every measured sample counted')
        f = fatigue()
        assert float(f['measured_damage']) == pytest.approx(offline.governing_damage,
                                                            rel=1e-9)
        model_damage = float(f['damage'])
        assert float(f['measured_damage_ratio']) == pytest.approx(
            offline.governing_damage / model_damage, rel=1e-9)
        if scale == 1.0:
            # The gauges' strain without their errors counts the model's damage exactly; their
            # noise (0.42 MPa rms times E) widens the rainflow ranges of this calm stand, whose
            # dynamic stress is a few MPa: the measured damage is that much higher.
            exact = MinerAccumulator(parse_sn_curve('B1'))
            exact.push(t * 1e-9, *(strains['exact'][np.searchsorted(stamps, t)] * E).T)
            assert exact.governing_damage == pytest.approx(model_damage, rel=1e-9)
            assert 1.0 < float(f['measured_damage_ratio']) < 1.5
            for reason in ('not_finite', 'stamp_backwards', 'out_of_range'):
                assert f[f'{STRAIN} rejected {reason}'] == '1'
        print(f'k_r x{scale}: streamed {streamed_s:.0f} s; drift {drift:+.4f} (predicted '
              f'{predicted:+.4f}, std {float(values["first_mode_f_std_hz"]) / model_f:.4f}); '
              f'residual x {values["residual_strain_x_rms"]} z {values["residual_strain_z_rms"]}'
              f', ratio x {values["residual_ratio_x"]} z {values["residual_ratio_z"]}; damage '
              f'ratio {f["measured_damage_ratio"]}, rate ratio {f["measured_damage_rate_ratio"]}')
        assert stop(monitor) == 0
    finally:
        if monitor.poll() is None:
            monitor.kill()
        harness.close()


def test_the_measured_accumulator_survives_a_restart_also_from_an_old_state_file(ros_env,
                                                                                tmp_path):
    curve = parse_sn_curve('B1')
    E = load_params().material.youngs_modulus_pa
    n = 600
    t = time.time_ns() - 60 * 10**9 + np.arange(n) * 5_000_000
    k = np.arange(n)
    sigma = 40e6 * np.sin(2 * np.pi * k / 40.0) * (1 + k / 300)
    strain = 1.1 * sigma / E  # the gauges read 10 % more than the model says
    # A state file of before: the model's part alone, 200 samples.
    state = tmp_path / 'state.json'
    old = MinerAccumulator(curve)
    old.push(t[:200] * 1e-9, sigma[:200], 0.5 * sigma[:200])
    save_state(state, old)
    assert 'measured' not in json.loads(state.read_text())['state']
    parameters = {'state_path': str(state), 'log_enabled': False, 'checkpoint_interval_s': 0.5,
                  'publish_period_s': 0.2, 'diagnostics_period_s': 0.3,
                  OVERRIDE + 'reliability': 'reliable', OVERRIDE + 'depth': 1000}
    env = {**ros_env, 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}  # see test_fatigue_node_hazards
    harness = Harness('measured_state_harness')
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {STRESS: harness.node.create_publisher(Vector3Stamped, STRESS, reliable),
            STRAIN: harness.node.create_publisher(Vector3Stamped, STRAIN, reliable)}

    def readers(topic):
        return {bytes(i.endpoint_gid) for i in harness.node.get_subscriptions_info_by_topic(
            '/' + topic) if i.node_name != harness.node.get_name()}

    def start(stale):
        node = start_monitor(env, parameters, module='g25_monitor.nodes.fatigue_node',
                             log_path=tmp_path / 'node.log')
        values = lambda: harness.values('/fatigue_node')  # noqa: E731
        wait_until(lambda: all(values().get(f'{topic} publishers matched', '0') != '0'
                               and values().get(f'{topic} received') == '0'
                               and readers(topic) - stale and not readers(topic) & stale
                               and pub.get_subscription_count() >= 1
                               for topic, pub in pubs.items()), 60.0, 'the fatigue node')
        return node

    def send(stress_range, strain_range, extra=()):
        for i in stress_range:
            pubs[STRESS].publish(strain_msg(t[i], sigma[i], 0.5 * sigma[i]))
            time.sleep(0.001)
        for i in strain_range:
            pubs[STRAIN].publish(strain_msg(t[i], strain[i], 0.5 * strain[i]))
            time.sleep(0.001)
        for msg in extra:
            pubs[STRAIN].publish(msg)

    node = start(frozenset())
    try:
        first = describe(harness)
        assert first['samples'] == 200 and first['measured'] is None  # the old file loads
        send(range(200, 400), range(0, 300))
        wait_until(lambda: (describe(harness)['measured'] or {}).get('samples') == 300
                   and describe(harness)['samples'] == 400, 30.0, 'both counted')
        stale = readers(STRESS) | readers(STRAIN)
        assert stop(node) == 0
        model, measured_part = load_states(state, curve)
        assert model.samples == 400 and measured_part.samples == 300
        harness.reset()
        node = start(stale)
        resumed = describe(harness)
        assert resumed['measured']['samples'] == 300
        assert list(resumed['measured']['damage'].values()) == measured_part.damage.tolist()
        # After the restart: one stamped before the resumed last one is refused, the rest go on.
        send(range(400, n), range(300, n))
        send((), (), extra=[strain_msg(t[-1], 0.0, 0.0)])  # the last stamp again
        wait_until(lambda: describe(harness)['measured']['samples'] == n
                   and describe(harness)['samples'] == n, 30.0, 'every sample counted')
        wait_until(lambda: harness.values('/fatigue_node').get(
            f'{STRAIN} rejected stamp_backwards') == '1', 10.0, 'the refusal counted')
        final = describe(harness)
        reference = MinerAccumulator(curve)
        reference.push(t * 1e-9, strain * E, 0.5 * strain * E)
        assert max(final['measured']['damage'].values()) == pytest.approx(
            reference.governing_damage, rel=1e-9)
        model_reference = MinerAccumulator(curve)
        model_reference.push(t * 1e-9, sigma, 0.5 * sigma)
        assert max(final['damage'].values()) == pytest.approx(model_reference.governing_damage,
                                                              rel=1e-9)
        # The gauges read 10 % more: compared (about 1.1^4 to 1.1^5 of the damage), not mixed.
        assert final['measured']['damage_ratio'] == pytest.approx(
            reference.governing_damage / model_reference.governing_damage, rel=1e-9)
        assert 1.1 ** 4 * 0.999 < final['measured']['damage_ratio'] < 1.1 ** 5 * 1.001
        assert final['measured']['gap_count'] == 1  # the restart's downtime
        assert stop(node) == 0
    finally:
        if node.poll() is None:
            node.kill()
        harness.close()
