"""``g25 calibrate`` on a generated 20-minute bag whose measured base strain and tip IMU come
from a truth gangway (``g25 make-bag --truth``: k_r x0.8, eta x1.5, torsion stiffness GJ
x1.3 through G; uncompensated Hs 2.5 m and a 15 m/s wind excite the modes), while the model
keeps the defaults: the fit recovers the truth's base spring and torsion factor within 2 %
and its Kelvin-Voigt coefficient within 15 %, the calibrated
model's frequencies match the identified ones, the fitted parameter file is complete and
says where its values came from; a bag without measured response, or without a length held
long enough, is a one-line error naming what is missing; ``--remap`` reads the measured strain
from another topic."""
import json

import numpy as np
import pytest
import yaml

from g25_dynamics import calibration
from g25_io.params_file import default_params_path, load_params
from g25_monitor import cli

pytestmark = pytest.mark.slow  # minutes of sea trial, generated and identified

KR = 'base.rotational_stiffness_n_m_rad'
G = 'material.shear_modulus_pa'
FIT = ','.join([KR, calibration.ETA, G])


@pytest.fixture(scope='module')
def trial(tmp_path_factory):
    """(folder, truth parameters, a bag with measured response, one without)."""
    root = tmp_path_factory.mktemp('calibrate')
    data = yaml.safe_load(default_params_path().read_text())
    data['base']['rotational_stiffness_n_m_rad'] *= 0.8
    data['damping']['kelvin_voigt_eta_s'] *= 1.5
    data['material']['shear_modulus_pa'] *= 1.3
    (root / 'truth.yaml').write_text(yaml.safe_dump(data))
    common = ['--preset', 'uncompensated', '--wind-speed', '15', '--seed', '1']
    assert cli.main(['make-bag', str(root / 'measured'), '--duration', '1200', *common,
                     '--truth', str(root / 'truth.yaml')]) == 0
    assert cli.main(['make-bag', str(root / 'inputs'), '--duration', '300', *common]) == 0
    return root, load_params(root / 'truth.yaml'), root / 'measured', root / 'inputs'


def calibrate(capsys, *args):
    capsys.readouterr()
    status = cli.main(['calibrate', *map(str, args), '--json'])
    out, err = capsys.readouterr()
    return status, (json.loads(out) if status == 0 else None), err


def test_the_fit_recovers_the_truth(trial, capsys, tmp_path):
    root, truth, measured, _ = trial
    status, result, _ = calibrate(capsys, measured, '--fit', FIT,
                                  '--out', tmp_path / 'fitted.yaml', '--plot', tmp_path / 'plots')
    assert status == 0
    fitted = result['parameters']
    assert abs(fitted[KR]['after'] / calibration.value(truth, KR) - 1) < 0.02  # +0.48 %
    assert abs(fitted[G]['after'] / calibration.value(truth, G) - 1) < 0.02  # -0.16 %
    assert abs(fitted[calibration.ETA]['after'] / calibration.value(truth, calibration.ETA)
               - 1) < 0.15  # -7.8 %
    assert result['frequency_rms_error_after'] < result['frequency_rms_error_before'] / 5
    # Both planes identified at the length held longest (24 m), each matched to a model mode.
    planes = {m['plane'] for m in result['identified'] if m['model_mode'] is not None}
    assert planes == {'vertical', 'horizontal'}
    # The torsion-dominated first horizontal mode, seen by the tip IMU's rate about the boom.
    assert any(m['plane'] == 'horizontal' and m['model_mode'] == 0 for m in result['identified'])
    # The calibrated model's frequencies match the identified ones within their uncertainty.
    after = load_params(tmp_path / 'fitted.yaml')
    for mode in result['identified']:
        if mode['model_mode'] is None:
            continue
        model = calibration.model_frequencies_hz(after, mode['length_m'], mode['plane'],
                                                 mode['model_mode'] + 1)[-1]
        assert abs(model - mode['f_hz']) <= 3 * mode['f_std_hz'] + 1e-3 * mode['f_hz']
    # The file is the defaults' line for line, comments too, but for the header and the
    # fitted values, whose comments say where they came from.
    written = (tmp_path / 'fitted.yaml').read_text().splitlines()
    assert str(measured) in written[0]
    source = default_params_path().read_text().splitlines()
    changed = [(a, b) for a, b in zip(source, written[2:]) if a != b]
    assert len(written) == len(source) + 2 and len(changed) == 3
    for old, new in changed:
        assert new.split(':')[0] == old.split(':')[0] and '# [g25 calibrate]' in new
    assert calibration.value(after, KR) == fitted[KR]['after']
    assert (tmp_path / 'plots' / 'calibration.png').stat().st_size > 10_000


def test_a_bag_without_measured_response_is_a_one_line_error(trial, capsys):
    _, _, _, inputs = trial
    status, _, err = calibrate(capsys, inputs)
    assert status == 2 and err.count('\n') == 1
    assert 'no g25/measured/base_strain or g25/measured/tip_imu messages' in err


def test_lengths_not_held_long_enough_are_named(trial, capsys):
    _, _, measured, _ = trial
    status, _, err = calibrate(capsys, measured, '--min-seconds', '5000')
    assert status == 2 and err.count('\n') == 1
    assert 'no mode identified' in err and '24.00 m' in err and 'too short' in err


def test_remap_reads_the_measured_response_from_other_topics(tmp_path, capsys):
    """A short trial (no length held long enough: the error lists the lengths, so the
    response was read) with its strain recorded as /gauges/strain and its tip IMU as
    /tip/imu: the same as on the contract's names."""
    from g25_io import bags, contract

    assert cli.main(['make-bag', str(tmp_path / 'measured'), '--duration', '150', '--seed', '2',
                     '--truth', str(default_params_path()), '--json']) == 0
    recorded = {'/' + contract.MEASURED_BASE_STRAIN.name: '/gauges/strain',
                '/' + contract.MEASURED_TIP_IMU.name: '/tip/imu'}
    topics = {}
    for topic, msgtype, stamp, raw in bags.iter_raw([tmp_path / 'measured']):
        name = recorded.get(topic, topic)
        topics.setdefault(name, (msgtype, [], []))[1].append(stamp)
        topics[name][2].append(raw)
    bags.write_bag(tmp_path / 'gauges', [(t, m, contract.SENSOR_DATA, s, r)
                                         for t, (m, s, r) in topics.items()])
    _, _, plain = calibrate(capsys, tmp_path / 'measured')
    assert 'no mode identified' in plain and 'too short' in plain
    status, _, err = calibrate(capsys, tmp_path / 'gauges')
    assert status == 2 and 'no g25/measured/base_strain or g25/measured/tip_imu messages' in err
    status, _, err = calibrate(capsys, tmp_path / 'gauges',
                               '--remap', 'g25/measured/base_strain:=/gauges/strain',
                               '--remap', 'g25/measured/tip_imu:=/tip/imu')
    assert status == 2 and err.count('\n') == 1
    assert err == plain.replace(str(tmp_path / 'measured'), str(tmp_path / 'gauges'))


def test_a_bad_remap_is_a_one_line_error(tmp_path, capsys):
    """Refused before any bag is read."""
    for argument, problem in (('strain:=/gauges', "'strain' is not an input or measured topic"),
                              ('g25/measured/base_strain', 'expected FROM:=TO')):
        status, _, err = calibrate(capsys, tmp_path / 'none', '--remap', argument)
        assert status == 2 and err.count('\n') == 1
        assert err.startswith(f"g25 calibrate: error: --remap '{argument}': ") and problem in err


BUNDLED = default_params_path().parents[1] / 'bags'


def test_the_bundled_measured_bag_is_what_its_command_makes(tmp_path):
    """bags/README.md: the same command gives a byte-identical bag."""
    remade = tmp_path / 'measured_transfer'
    assert cli.main(['make-bag', str(remade), '--duration', '360', '--preset', 'uncompensated',
                     '--wind-speed', '15', '--seed', '4', '--truth',
                     str(BUNDLED / 'measured_transfer_truth.yaml'), '--json']) == 0
    for name in ('measured_transfer_0.mcap', 'metadata.yaml'):
        assert (remade / name).read_bytes() == (BUNDLED / 'measured_transfer' / name).read_bytes()


def test_the_bundled_measured_bag_calibrates_towards_its_truth(capsys):
    """Six minutes, 240 s of them at 24 m: k_r +0.3 %, G +2.9 %, eta -2.4 % (VALIDATION §8)."""
    truth = load_params(BUNDLED / 'measured_transfer_truth.yaml')
    status, result, _ = calibrate(capsys, BUNDLED / 'measured_transfer', '--fit', FIT)
    assert status == 0
    for name, bound in ((KR, 0.02), (G, 0.05), (calibration.ETA, 0.15)):
        assert abs(result['parameters'][name]['after'] / calibration.value(truth, name) - 1) \
            < bound, name
