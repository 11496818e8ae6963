"""Damping identification (g25_dynamics.damping) against analytic decays and the thesis 3.2.5."""
import math
from pathlib import Path

import numpy as np
import pytest

from g25_dynamics import beam, damping
from g25_io.params_file import load_params

OMEGA_N = 5.94   # rad/s, about the first vertical mode of the extended gangway
ZETA = 0.026     # the thesis's free-decay damping ratio
CONFIG = Path(__file__).resolve().parent.parent / 'config'


def decay(time_s, zeta=ZETA, omega_n=OMEGA_N, phase=0.3):
    """The free decay of eq. 2.10: e^(-ζ ω_n t) sin(ω_d t + phase)."""
    omega_d = omega_n * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * omega_n * time_s) * np.sin(omega_d * time_s + phase)


def test_thesis_free_decay_numbers():
    # Thesis 3.2.5: peaks of 57 and 41 two cycles apart give δ = 0.165, ζ = 0.026, η = 0.0089 s.
    delta = damping.log_decrement(57.0, 41.0, cycles=2)
    zeta = damping.damping_ratio(delta)
    assert delta == pytest.approx(0.165, abs=5e-4)
    assert zeta == pytest.approx(0.026, abs=5e-4)
    # η = 0.0089 s needs ω_n = 2ζ/η = 5.89 rad/s: the first vertical mode of the exchanged
    # parameter set (5.94 rad/s at 25 m) gives 0.0088 s, within 1 % of the thesis ...
    assert 2 * zeta / 0.0089 == pytest.approx(5.89, abs=0.01)
    assert damping.kelvin_voigt_eta(zeta, 5.89) == pytest.approx(0.0089, abs=5e-5)
    for config, eta_range in (('g25.yaml', (0.0087, 0.0090)),
                              ('g25_literal.yaml', (0.0050, 0.0058))):
        vertical, _ = beam.gangway_models(load_params(CONFIG / config), 25.0)
        omega_1 = beam.natural_frequencies(vertical, 1)[0][0]
        # ... while the literal set's 9.63 rad/s would give 0.0054 s, 40 % below it.
        assert eta_range[0] < damping.kelvin_voigt_eta(zeta, omega_1) < eta_range[1]


def test_damping_ratio_inverts_the_exact_decrement():
    # Successive peaks of eq. 2.10 are T_d apart: δ = ζ ω_n T_d = 2π ζ / sqrt(1 - ζ²).
    for zeta in (0.001, 0.026, 0.1, 0.3, 0.7):
        delta = 2 * math.pi * zeta / math.sqrt(1 - zeta**2)
        assert damping.damping_ratio(delta) == pytest.approx(zeta, rel=1e-12)


def test_decrement_fit_is_exact_on_exponential_peaks_even_with_a_missed_peak():
    period, delta = 1.07, 0.165
    cycles = np.array([0, 1, 2, 4, 5, 6, 9])  # peaks 3, 7 and 8 missed
    times = 0.4 + period * cycles
    values = 57.0 * np.exp(-delta * cycles)
    fitted_delta, fitted_period = damping.log_decrement_fit(times, values)
    assert fitted_delta == pytest.approx(delta, rel=1e-10)
    assert fitted_period == pytest.approx(period, rel=1e-10)


def test_peaks_are_refined_between_samples():
    fs = 20.0  # about 21 samples per period: a raw sample is up to half a sample off
    t = np.arange(0.0, 15.0, 1 / fs)
    times, _ = damping.find_decay_peaks(t, decay(t))
    omega_d = OMEGA_N * math.sqrt(1 - ZETA**2)
    # dy/dt = 0 where tan(ω_d t + phase) = ω_d / (ζ ω_n), once per damped period.
    first = (math.atan(omega_d / (ZETA * OMEGA_N)) - 0.3) / omega_d
    period = 2 * math.pi / omega_d
    exact = first + period * np.rint((times - first) / period)
    assert times.size >= 12
    assert np.max(np.abs(times - exact)) < 0.1 / fs


@pytest.mark.parametrize('seed', range(5))
def test_identification_recovers_zeta_from_a_noisy_decay(seed):
    t = np.arange(0.0, 20.0, 1 / 200.0)
    noise = 0.02 * np.random.default_rng(seed).standard_normal(t.size)  # 2 % of y0
    estimate = damping.identify_damping(t, decay(t) + noise)
    assert estimate.damping_ratio == pytest.approx(ZETA, rel=0.02)
    assert estimate.natural_frequency_rad_s == pytest.approx(OMEGA_N, rel=0.005)
    assert estimate.kelvin_voigt_eta_s == pytest.approx(2 * ZETA / OMEGA_N, rel=0.02)
    assert estimate.peak_times_s.size == estimate.peak_values.size >= 10


def test_identification_recovers_eta_from_the_gangway_free_decay():
    # The thesis test: 300 kg released from the tip of the extended gangway, C = ηK (eq. 4.17).
    # Modal superposition of the FE model: each mode decays with ζ_k = η ω_k / 2.
    params = load_params(CONFIG / 'g25.yaml')
    eta = params.damping.kelvin_voigt_eta_s
    vertical, _ = beam.gangway_models(params, 25.0)
    omega, shapes = beam.natural_frequencies(vertical, 4)   # mode 5 on is over-damped
    x0 = beam.static_deflection(vertical, beam.tip_load(vertical, -300.0 * 9.81))
    q0 = shapes.T @ vertical.M @ x0
    t = np.arange(0.0, 20.0, 1 / 100.0)
    zeta = eta * omega / 2
    omega_d = omega * np.sqrt(1 - zeta**2)
    q = q0 * np.exp(-np.outer(t, zeta * omega)) * (
        np.cos(np.outer(t, omega_d)) + zeta / np.sqrt(1 - zeta**2) * np.sin(np.outer(t, omega_d)))
    tip = q @ shapes[vertical.tip]
    estimate = damping.identify_damping(t, -tip)
    assert estimate.kelvin_voigt_eta_s == pytest.approx(eta, rel=0.02)
    assert estimate.natural_frequency_rad_s == pytest.approx(omega[0], rel=0.01)


@pytest.mark.parametrize('call', [
    lambda: damping.log_decrement(57.0, 0.0, 2),
    lambda: damping.log_decrement(57.0, 41.0, 0),
    lambda: damping.damping_ratio(0.0),
    lambda: damping.log_decrement_fit([0.0], [1.0]),
    lambda: damping.identify_damping(np.array([0.0, 0.1, 0.3] * 4), np.ones(12)),
])
def test_bad_input_is_refused(call):
    with pytest.raises(ValueError):
        call()
