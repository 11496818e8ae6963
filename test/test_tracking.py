"""The live comparison's rules (``g25_dynamics.tracking``), pure: measured samples matched to
the model's by stamp (interpolated between its outputs, never across a gap of its record),
the window's residual against known signals; the newest run at one length; the choice of the
identified first vertical mode; the drift warning's hysteresis; and the contract's input rule
on measured strain (``g25_dynamics.inputs``, the one both nodes apply)."""
import math

import numpy as np
import pytest

from g25_dynamics import inputs, tracking
from g25_dynamics.calibration import Identified

T0 = 1_700_000_000 * 10**9
STEP = 5_000_000  # 200 Hz


def test_measured_samples_between_model_outputs_are_interpolated():
    t = T0 + STEP * np.arange(2000)
    model = np.column_stack([1e-6 * np.arange(2000), -2e-6 * np.arange(2000)])  # linear
    residual = tracking.StrainResidual(window_s=5.0)
    # Measured half a step later, the model plus an offset: exact under interpolation.
    for k in range(1999):
        residual.add_measured(int(t[k] + STEP // 2), (k + 0.5) * 1e-6 + 3e-6,
                              -2e-6 * (k + 0.5) - 1e-6)
    residual.update()
    # The model has not passed them: none matched; those waiting longer than the window for
    # it (a model not running) are left out.
    assert residual.summary() is None and residual.unmatched == 998
    residual.add_model(t, model)
    residual.update()
    r = residual.summary()
    assert residual.matched == 1001 and residual.unmatched == 998
    assert r.samples == 1001 and r.span_s == pytest.approx(5.0)  # the last 5 s
    np.testing.assert_allclose(r.residual_mean, [3e-6, -1e-6], rtol=1e-9)
    np.testing.assert_allclose(r.residual_rms, 0.0, atol=1e-15)
    np.testing.assert_allclose(r.ratio, 0.0, atol=1e-9)
    np.testing.assert_allclose(r.measured_rms, np.array([1e-6, 2e-6]) * np.std(np.arange(1001)),
                               rtol=1e-9)


def test_noise_and_gaps():
    rng = np.random.default_rng(0)
    t = T0 + STEP * np.arange(4000)
    t[2000:] += 10 * 10**9  # the model's record ends: a 10 s gap
    signal = np.column_stack([np.sin(t * 1e-9), np.cos(t * 1e-9)]) * 1e-4
    residual = tracking.StrainResidual(window_s=60.0, max_gap_s=5.0)
    residual.add_model(t, signal)
    noise = 2e-6 * rng.standard_normal((4000, 2))
    for k in range(4000):
        residual.add_measured(int(t[k]), *(signal[k] + noise[k]))
    residual.add_measured(int(t[1999] + 3 * 10**9), 0.0, 0.0)  # in the model's gap
    residual.add_measured(int(t[-1] + STEP), 0.0, 0.0)  # after the model's last: waits
    residual.update()
    r = residual.summary()
    assert residual.matched == 4000 and residual.unmatched == 1
    np.testing.assert_allclose(r.residual_rms, 2e-6, rtol=0.05)
    np.testing.assert_allclose(r.ratio, r.residual_rms / r.measured_rms)


def test_the_newest_run_at_one_length():
    run = tracking.SteadyRun(window_s=10.0)
    for k in range(3000):  # 15 s at 16 m, then 20 m from 5 s on, with a 2 s stop at 12 s
        t = T0 + k * STEP + (2 * 10**9 if k >= 2400 else 0)
        run.add(t, float(k), -float(k), 16.0 if k < 1000 else 20.0 + 0.01 * (k % 3))
    assert run.length_m == 20.0
    assert run.duration_s == pytest.approx(2.995)  # since the stop
    stamps, strain, length = run.window()
    assert length == 20.01  # the median, to 0.01 m
    assert stamps[0] == T0 + 2400 * STEP + 2 * 10**9 and strain[0, 0] == 2400.0
    assert strain.shape == (600, 2) and np.all(strain[:, 1] == -strain[:, 0])


def test_the_window_is_the_last_window_s():
    run = tracking.SteadyRun(window_s=10.0)
    for k in range(20000):  # 100 s
        run.add(T0 + k * STEP, 0.0, 0.0, 24.0)
    stamps, _, _ = run.window()
    assert run.duration_s == pytest.approx(99.995)
    assert (stamps[-1] - stamps[0]) * 1e-9 == pytest.approx(10.0)


def test_the_first_vertical_mode_is_the_best_determined_below_the_second():
    model = [1.0, 6.1]
    modes = [Identified(24.0, 'vertical', 0.97, 0.02, 0.004, 0.01),
             Identified(24.0, 'vertical', 0.93, 0.02, 0.002, 0.01),  # nearer 0 std/f: chosen
             Identified(24.0, 'horizontal', 0.95, 0.02, 0.0001, 0.01),
             Identified(24.0, 'vertical', 6.0, 0.02, 0.001, 0.01)]
    assert tracking.first_vertical_mode(modes, model).f_hz == 0.93
    # 30 % below the model's (beyond calibration.match_modes' 15 %) is still the first mode.
    assert tracking.first_vertical_mode(
        [Identified(24.0, 'vertical', 0.7, 0.02, math.nan, 0.01)], model).f_hz == 0.7
    assert tracking.first_vertical_mode(modes[2:], model) is None


def test_the_drift_warning_and_its_hysteresis():
    alarm = tracking.DriftAlarm(threshold=0.05)
    assert [alarm.update(d) for d in (-0.01, -0.049, -0.051, -0.045, None, -0.041,
                                      -0.039, 0.08, -0.06)] == \
        [False, False, True, True, True, True, False, False, True]


@pytest.mark.parametrize('strain, reason', [
    ((math.nan, 0.0), 'not_finite'), ((0.0, math.inf), 'not_finite'),
    ((1e300, 0.0), 'out_of_range'), ((0.0, -0.05), 'out_of_range'),  # 0.05 E = 10.5 GPa
])
def test_measured_strain_is_refused_whole_under_one_reason(strain, reason):
    last = inputs.last_stamps()
    row = inputs.strain_row(*strain, 2.1e11)
    code, column = inputs.admit_one(inputs.MEASURED_STRAIN, T0, row, last)
    assert inputs.REASONS[code - 1] == reason
    assert last[inputs.MEASURED_STRAIN] == inputs.last_stamps()[0]  # nothing moved
    assert 'g25/measured/base_strain: vector.' in str(
        inputs.refusal(inputs.MEASURED_STRAIN, row, code, column))


def test_measured_strain_stamps():
    last = inputs.last_stamps()
    row = inputs.strain_row(1e-4, -4e-2, 2.1e11)  # 8.4 GPa: within the bound
    assert inputs.admit_one(inputs.MEASURED_STRAIN, T0, row, last) == (0, -1)
    for stamp in (T0, T0 - 1):  # one sample per instant
        code, _ = inputs.admit_one(inputs.MEASURED_STRAIN, stamp, row, last)
        assert inputs.REASONS[code - 1] == 'stamp_backwards'
    code, _ = inputs.admit_one(inputs.MEASURED_STRAIN, T0 + 10**9, row, last, T0 + 10**8)
    assert inputs.REASONS[code - 1] == 'stamp_future'
    assert last[inputs.MEASURED_STRAIN] == T0
    assert last[inputs.STRESS] == inputs.last_stamps()[0]  # the model's stream is its own
