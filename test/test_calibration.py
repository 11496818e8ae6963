"""Model updating (``g25_dynamics.calibration``): the base spring and the Kelvin-Voigt
coefficient fitted to modes across lengths recover those of a known "truth" gangway (k_r x0.8,
eta x1.5, the targets of the calibrated twin), exactly from its exact modes and within the
fit's own uncertainty from modes with identification-sized errors. The truth's modes come
from the finite-element model at the truth's parameters, the fit starts at the defaults."""
import numpy as np
import pytest

from g25_dynamics import calibration
from g25_io.params_file import load_params

pytestmark = pytest.mark.slow  # every fit solves the FE eigenproblems hundreds of times

KR = 'base.rotational_stiffness_n_m_rad'
G = 'material.shear_modulus_pa'
LENGTHS = (16.0, 20.0, 25.0)
MODES = {'vertical': 2, 'horizontal': 3}


@pytest.fixture(scope='module')
def params():
    return load_params()


def truth_modes(truth, f_error=0.0, zeta_error=0.0, seed=0):
    """The truth's lowest modes per plane and length, with relative errors of these sizes
    (and as their standard errors)."""
    rng = np.random.default_rng(seed)
    eta = calibration.value(truth, calibration.ETA)
    modes = []
    for length in LENGTHS:
        for plane, count in MODES.items():
            for f in calibration.model_frequencies_hz(truth, length, plane, count):
                zeta = eta * np.pi * f  # zeta = eta omega / 2
                modes.append(calibration.Identified(
                    length, plane, f * (1 + f_error * rng.standard_normal()),
                    zeta * (1 + zeta_error * rng.standard_normal()),
                    max(f_error, 1e-6) * f, max(zeta_error, 1e-6) * zeta))
    return modes


def test_dotted_keys_read_and_set(params):
    changed = calibration.with_values(params, {KR: 1.0e9, calibration.ETA: 0.01})
    assert calibration.value(changed, KR) == 1.0e9
    assert calibration.value(changed, calibration.ETA) == 0.01
    assert calibration.value(params, KR) != 1.0e9  # the original is unchanged
    assert changed.main_boom == params.main_boom


@pytest.mark.parametrize('f_error, zeta_error, bound_kr, bound_eta', [
    (0.0, 0.0, 1e-6, 1e-6),     # exact modes: the fit is exact
    (0.003, 0.1, 0.02, 0.15),   # identification-sized errors: the 2 % and 15 %
])
def test_the_fit_recovers_the_truth(params, f_error, zeta_error, bound_kr, bound_eta):
    truth = calibration.with_values(params, {
        KR: 0.8 * calibration.value(params, KR), G: 1.3 * calibration.value(params, G),
        calibration.ETA: 1.5 * calibration.value(params, calibration.ETA)})
    modes = truth_modes(truth, f_error, zeta_error)
    fit = calibration.fit_parameters(params, modes, [KR, G, calibration.ETA])
    # Each identified mode was matched to the model mode it came from.
    assert fit.mode_index == [i for _ in LENGTHS for n in MODES.values() for i in range(n)]
    for name, bound in ((KR, bound_kr), (G, bound_kr), (calibration.ETA, bound_eta)):
        true = calibration.value(truth, name)
        assert abs(fit.values[name] / true - 1) <= bound
        if f_error:
            assert abs(fit.values[name] - true) <= 3 * fit.std[name]
    assert fit.rms_error_after_hz < fit.rms_error_before_hz
    assert calibration.value(fit.params, KR) == fit.values[KR]


def test_a_fit_the_modes_cannot_determine_is_refused(params):
    """As many matched modes as stiffness parameters leaves no check of the fit; a parameter
    no matched mode depends on (the torsion factor from vertical modes) is not fitted."""
    vertical = [m for m in truth_modes(params) if m.plane == 'vertical']
    with pytest.raises(ValueError, match='2 stiffness parameters to fit need more matched '
                                         'modes than that, 2 matched: vertical'):
        calibration.fit_parameters(params, vertical[:2], [KR, G])
    with pytest.raises(ValueError, match=f'^{G}: none of the matched modes depends on it'):
        calibration.fit_parameters(params, vertical, [KR, G])
