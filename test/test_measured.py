"""The measured response of a known gangway (``g25_io.measured``, ``g25 make-bag --truth``):
the bag's base strain is what strain gauges at the boom foot of the truth gangway read (its
base stress, from the replay of the same inputs with its parameters, over its E, with the
gauges' noise and drift), its tip IMU reads the truth's tip motion (the twist rate about the
boom, with the gyroscope's errors), the inputs are those of the same trial without them, and
bags without a measured response read as before."""
import json

import numpy as np
import pytest
import yaml

from g25_dynamics.simulator import SimulatorConfig
from g25_io import bags, contract, measured, replay
from g25_io.params_file import default_params_path, load_params
from g25_monitor import cli

pytestmark = pytest.mark.slow  # minutes of sea trial, generated and identified

KR_SCALE = 0.8
START = {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}


@pytest.fixture(scope='module')
def truth_bags(tmp_path_factory):
    """(folder, the truth's parameter file, make-bag's JSON) of two 300 s bags of one trial:
    with the truth's measured base strain (k_r x0.8) and without."""
    root = tmp_path_factory.mktemp('truth')
    data = yaml.safe_load(default_params_path().read_text())
    data['base']['rotational_stiffness_n_m_rad'] *= KR_SCALE
    truth_file = root / 'truth.yaml'
    truth_file.write_text(yaml.safe_dump(data))
    outputs = {}
    for name, extra in (('with', ['--truth', str(truth_file)]), ('without', [])):
        args = cli.build_parser().parse_args(
            ['make-bag', str(root / name), '--duration', '300', '--seed', '3', *extra])
        outputs[name] = args.func(args)  # the command's JSON result
    return root, truth_file, outputs


def test_the_strain_is_the_truths_stress_over_e_with_the_gauges_errors(truth_bags):
    root, truth_file, outputs = truth_bags
    data = bags.read_bag(root / 'with')
    strain = data.base_strain
    assert strain is not None and not data.warnings
    assert outputs['with']['messages'][contract.MEASURED_BASE_STRAIN.name] == \
        strain.stamp_ns.size == data.messages[contract.MEASURED_BASE_STRAIN.name]
    truth = load_params(truth_file)
    _, _, stamps, out, _, _ = replay.simulate([root / 'without'], truth, SimulatorConfig(),
                                              START, progress=False)
    np.testing.assert_array_equal(strain.stamp_ns, stamps)
    E = truth.material.youngs_modulus_pa
    gauges = measured.STRAIN_GAUGES
    duration = (stamps[-1] - stamps[0]) * 1e-9
    bound = 5 * (gauges.noise + gauges.drift_per_sqrt_s * np.sqrt(duration))
    for column, output in ((0, 3), (2, 6)):
        error = strain.strain[:, column] - out[:, output] / E
        assert np.sqrt(np.mean(error**2)) < bound
        assert abs(np.std(np.diff(error)) / np.sqrt(2) / gauges.noise - 1) < 0.05
    assert np.all(strain.strain[:, 1] == 0.0)
    # The model under test (the default parameters) responds otherwise: what the twin sees.
    _, _, _, model, _, _ = replay.simulate([root / 'without'], load_params(), SimulatorConfig(),
                                           START, progress=False)
    assert np.sqrt(np.mean((model[:, 6] - out[:, 6])**2)) / E > 5 * gauges.noise  # 7.8x
    # The tip IMU: at the same stamps, without orientation; its rate about the boom is the
    # truth's tip twist rate (the state at the simulator step before each stamp, low-passed
    # at 10 Hz) plus the deck's slow rotation (smooth) and the gyroscope's white noise.
    tip = data.tip_imu
    np.testing.assert_array_equal(tip.stamp_ns, stamps)
    assert not tip.orientation.any() and tip.angular_velocity_given.all()
    dt = SimulatorConfig().time_step_s
    t, first, same = np.unique(np.floor((stamps - stamps[0]) * 1e-9 / dt + 1e-9) * dt,
                               return_index=True, return_inverse=True)
    twist = measured.low_passed(t, out[first, 2:3], measured.ELASTIC_BANDWIDTH_HZ)[:, 0]
    twist_rate = np.gradient(twist, t)[same]
    error = tip.angular_velocity[:, 1] - twist_rate
    gyro = measured.TIP_GYROSCOPE
    assert abs(np.std(np.diff(error)) / np.sqrt(2) / gyro.noise - 1) < 0.05
    assert np.std(twist_rate) > 5 * gyro.noise  # 6.6x in this calm compensated trial


def test_the_inputs_are_those_of_the_same_trial_without_it(truth_bags):
    root, _, outputs = truth_bags
    with_truth = {t: raw for t, _, _, raw in bags.iter_raw([root / 'with'])}
    assert outputs['with']['procedure'] == outputs['without']['procedure']
    inputs = [(t, raw) for t, _, _, raw in bags.iter_raw([root / 'with'])
              if t not in {'/' + m.name for m in contract.MEASURED}]
    assert inputs == [(t, raw) for t, _, _, raw in bags.iter_raw([root / 'without'])]
    assert with_truth


def test_a_bag_without_measured_response_reads_as_before(truth_bags):
    root, _, _ = truth_bags
    data = bags.read_bag(root / 'without')
    assert data.base_strain is None and data.tip_imu is None and not data.warnings
    assert not {m.name for m in contract.MEASURED} & set(data.messages)
    merged, _ = bags.read_bags([root / 'with'])
    assert set(merged.messages) == {t.name for t in contract.INPUTS}
    json.dumps(merged.messages)
