"""The turbulent wind field against the formulas it is built from (docs/VALIDATION.md §6).

The generated field's auto-spectrum (Welch) against the Frøya spectrum, its coherence
(scipy.signal.coherence) against Davenport's, and its variance against ∫ S df, each over
frequency bands, with the errors the estimators leave at these record lengths.
"""
import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from g25_dynamics import turbulence

MEAN_SPEED = 20.0
DT = 0.05
SAMPLES = 2 ** 17
POSITIONS = np.linspace(0.0, 25.0, 8)
SEGMENT = 2048
BANDS = ((0.01, 0.1), (0.1, 0.5), (0.5, 2.0), (2.0, 9.0))


@pytest.fixture(scope='module')
def field():
    return turbulence.coherent_field(POSITIONS, SAMPLES, DT, MEAN_SPEED, seed=7)


def _band(f, lo, hi):
    return (f >= lo) & (f < hi)


def test_froya_spectrum_closed_form_points():
    """The formula at points worked by hand: S(0) = 320 (U0/10)^2 (z/10)^0.45, and where
    f̃ = 1 it is S(0) 2^(-5/(3n))."""
    s0 = 320.0 * 4.0 * 2.0 ** 0.45
    assert turbulence.froya_spectrum(0.0, 20.0, 20.0) == pytest.approx(s0, rel=1e-12)
    f_unit = 1.0 / (172.0 * 2.0 ** (2.0 / 3.0) * 2.0 ** -0.75)
    assert turbulence.froya_spectrum(f_unit, 20.0, 20.0) == pytest.approx(
        s0 * 2.0 ** (-5.0 / (3.0 * 0.468)), rel=1e-12)
    # The inertial range: S ~ f^(-5/3) far above the peak.
    f = np.array([1.0e4, 1.0e5])
    s = turbulence.froya_spectrum(f, 20.0)
    assert np.log(s[1] / s[0]) / np.log(10.0) == pytest.approx(-5.0 / 3.0, abs=0.01)


def test_auto_spectrum_matches_froya(field):
    """Welch's estimate at every point within 5 % of the Frøya spectrum, band means."""
    f, P = scipy.signal.welch(field, fs=1.0 / DT, nperseg=SEGMENT, axis=0)
    target = turbulence.froya_spectrum(f, MEAN_SPEED)
    for lo, hi in BANDS:
        m = _band(f, lo, hi)
        ratio = np.mean(P[m] / target[m, None], axis=0)
        assert np.all(np.abs(ratio - 1.0) < 0.05), (lo, hi, ratio)


def test_coherence_matches_davenport(field):
    """Magnitude-squared coherence of every pair against exp(-2 c f Δ / U), band means
    within 0.03 (the estimator's positive bias (1 - γ²)² / K over K segments is ~0.01)."""
    worst = 0.0
    for j in range(POSITIONS.size):
        for k in range(j + 1, POSITIONS.size):
            f, C = scipy.signal.coherence(field[:, j], field[:, k], fs=1.0 / DT,
                                          nperseg=SEGMENT)
            target = turbulence.davenport_coherency(f, POSITIONS[k] - POSITIONS[j],
                                                    MEAN_SPEED) ** 2
            for lo, hi in BANDS[:3]:
                m = _band(f, lo, hi)
                worst = max(worst, abs(np.mean(C[m] - target[m])))
    assert worst < 0.03


def test_variance_is_integral_of_spectrum(field):
    """The first point's variance is Σ S(f_k) Δf exactly (one factor per frequency, the
    cosines orthogonal over the period); every point's within 5 % of ∫ S df over the band
    f_1 to Nyquist."""
    df = 1.0 / (SAMPLES * DT)
    f = df * np.arange(1, (SAMPLES - 1) // 2 + 1)
    discrete = np.sum(turbulence.froya_spectrum(f, MEAN_SPEED)) * df
    assert np.var(field[:, 0]) == pytest.approx(discrete, rel=1e-9)
    band = scipy.integrate.quad(turbulence.froya_spectrum, df / 2, 0.5 / DT,
                                args=(MEAN_SPEED,), limit=400)[0]
    assert np.all(np.abs(np.var(field, axis=0) / band - 1.0) < 0.05)


def test_cross_spectral_factor_reproduces_matrix():
    f = np.array([0.05, 0.5, 5.0])
    H = turbulence.cross_spectral_factor(f, POSITIONS, MEAN_SPEED)
    separation = np.abs(POSITIONS[:, None] - POSITIONS[None, :])
    for i, fi in enumerate(f):
        target = turbulence.froya_spectrum(fi, MEAN_SPEED) * \
            turbulence.davenport_coherency(fi, separation, MEAN_SPEED)
        np.testing.assert_allclose(H[i] @ H[i].T, target, rtol=1e-12, atol=1e-14)


def test_seeded():
    a = turbulence.coherent_field(POSITIONS, 1024, DT, MEAN_SPEED, seed=3)
    b = turbulence.coherent_field(POSITIONS, 1024, DT, MEAN_SPEED, seed=3)
    c = turbulence.coherent_field(POSITIONS, 1024, DT, MEAN_SPEED, seed=4)
    assert np.array_equal(a, b) and not np.allclose(a, c)


# -- a point measurement spread over the boom ----------------------------------------------

SPREAD_DT = 0.1
SPREAD_SAMPLES = 2 ** 16
SPREAD_SETTLE = 6000   # the mean's start (its first 600 s)
LATENCY = 20.0
DELAY = int(round(LATENCY / SPREAD_DT))
SPREAD_BANDS = ((0.03, 0.1, 0.14, 0.045, 0.04), (0.1, 0.5, 0.07, 0.04, 0.03),
                (0.5, 2.0, 0.03, 0.03, 0.03), (2.0, 5.0, 0.03, None, None))
"""(f lo, f hi, bounds on the band-mean error of the spectrum (relative), of the co-coherence
and of the magnitude-squared coherence (absolute)), set from the measured errors
(docs/VALIDATION.md §6.3)."""


def _spread_series(measured, sensor, seed=1, latency=LATENCY):
    """The spread speeds (rows, P) of a measured speed series at 10 Hz along x."""
    spreader = turbulence.PointWindSpread(POSITIONS, sensor, seed=seed, latency_s=latency)
    out = []
    for k, s in enumerate(measured):
        velocity, factors = spreader.field(k * SPREAD_DT, (s, 0.0, 0.0))
        out.append(factors * velocity[0])
    return np.array(out)


@pytest.fixture(scope='module', params=[0.0, 12.5], ids=['sensor at the hinge', 'mid-boom'])
def spread(request):
    """A Frøya series at the sensor, 1.8 h at 10 Hz, spread over the eight wind points; the
    measured series returned delayed by the latency, beside the spread."""
    sensor = request.param
    measured = MEAN_SPEED + turbulence.coherent_field([sensor], SPREAD_SAMPLES, SPREAD_DT,
                                                      MEAN_SPEED, seed=5)[:, 0]
    speeds = _spread_series(measured, sensor)
    return sensor, measured[SPREAD_SETTLE - DELAY:-DELAY], speeds[SPREAD_SETTLE:]


def test_spread_carries_the_measurement_latency_late_at_the_sensor():
    """The sensor's point is the measured velocity L late exactly, direction included; before
    L of rows the first row's (the wind before the record), the first row itself uniform."""
    rng = np.random.default_rng(2)
    spreader = turbulence.PointWindSpread(POSITIONS, 0.0, seed=1, latency_s=LATENCY)
    measured = np.column_stack([MEAN_SPEED + rng.normal(size=600), rng.normal(size=600),
                                np.zeros(600)])
    out = [spreader.field(k * SPREAD_DT, v) for k, v in enumerate(measured)]
    velocities = np.array([v for v, _ in out])
    np.testing.assert_array_equal(velocities[DELAY:], measured[:-DELAY])
    np.testing.assert_array_equal(velocities[:DELAY], np.tile(measured[0], (DELAY, 1)))
    assert all(np.all(factors[0] == 1.0) for _, factors in out)
    np.testing.assert_array_equal(out[0][1], np.ones(POSITIONS.size))
    assert np.std([factors[-1] for _, factors in out[DELAY:]]) > 0.01


@pytest.mark.slow
def test_spread_sensor_point_and_spectrum(spread):
    """The sensor's point is the delayed series; every point's Welch spectrum against Frøya."""
    sensor, measured, speeds = spread
    for k in np.flatnonzero(POSITIONS == sensor):
        np.testing.assert_array_equal(speeds[:, k], measured)
    f, P = scipy.signal.welch(speeds - speeds.mean(0), fs=1 / SPREAD_DT, nperseg=1024, axis=0)
    target = turbulence.froya_spectrum(f, MEAN_SPEED)
    for lo, hi, bound, _, _ in SPREAD_BANDS:
        m = _band(f, lo, hi)
        ratio = np.mean(P[m] / target[m, None], axis=0)
        assert np.all(np.abs(ratio - 1.0) < bound), (lo, hi, ratio)


@pytest.mark.slow
def test_spread_co_coherence_is_davenport(spread):
    """The co-coherence (the cross-spectrum's real part over √(S S), what sums into a mode's
    force) against Davenport's γ, and the magnitude-squared coherence against γ², with the
    delayed sensor series and between points on either side of it."""
    sensor, measured, speeds = spread
    pairs = [(measured, speeds[:, k], POSITIONS[k] - sensor) for k in range(POSITIONS.size)
             if POSITIONS[k] != sensor]
    pairs.append((speeds[:, 1], speeds[:, 6], POSITIONS[6] - POSITIONS[1]))
    for a, b, separation in pairs:
        f, cross = scipy.signal.csd(a, b, fs=1 / SPREAD_DT, nperseg=1024)
        _, Pa = scipy.signal.welch(a, fs=1 / SPREAD_DT, nperseg=1024)
        _, Pb = scipy.signal.welch(b, fs=1 / SPREAD_DT, nperseg=1024)
        gamma = turbulence.davenport_coherency(f, separation, MEAN_SPEED)
        for lo, hi, _, co_bound, msc_bound in SPREAD_BANDS[:3]:
            m = _band(f, lo, hi)
            co = np.mean(cross.real[m] / np.sqrt(Pa[m] * Pb[m]) - gamma[m])
            msc = np.mean(np.abs(cross[m]) ** 2 / (Pa[m] * Pb[m]) - gamma[m] ** 2)
            assert abs(co) < co_bound and abs(msc) < msc_bound, (separation, lo, hi, co, msc)


@pytest.mark.parametrize('latency, bounds', [(10.0, (0.11, 0.035, 0.009)),
                                             (20.0, (0.03, 0.010, 0.003))])
def test_zero_phase_filter_has_the_gain(latency, bounds):
    """The truncated Lorentzian of the farthest point (25 m, 20 m/s) against exp(-c f Δ / U):
    DC gain kept, band-max gain error at 0.03 to 0.1, 0.1 to 0.5, 0.5 to 2 Hz."""
    half = int(round(latency / SPREAD_DT))
    f = np.fft.rfftfreq(8 * (2 * half + 1), SPREAD_DT)
    gain = turbulence.davenport_coherency(f, 25.0, MEAN_SPEED)
    taps = turbulence.zero_phase_filter(gain, half)
    assert np.sum(taps) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(taps, taps[::-1], atol=1e-15)
    response = np.abs(np.fft.rfft(taps, f.size * 2 - 2))   # |.|: the centre's delay
    for (lo, hi), bound in zip(((0.03, 0.1), (0.1, 0.5), (0.5, 2.0)), bounds):
        m = _band(f, lo, hi)
        assert np.max(np.abs(response[m] - gain[m])) < bound, (lo, hi)


def test_tapered_filter_has_the_gain():
    """The remainder's filter of the farthest point's innovation, Hann-tapered to ±120 s at
    10 Hz: its power against S (1 - γ²) γ², relative to S, above 0.03 Hz; DC gain 0."""
    half = int(round(120.0 / SPREAD_DT))
    f = np.fft.rfftfreq(8 * (2 * half + 1), SPREAD_DT)
    spectrum = turbulence.froya_spectrum(f, MEAN_SPEED)
    gain = np.sqrt(spectrum * (1.0 - turbulence.davenport_coherency(f, 3.57, MEAN_SPEED) ** 2)) \
        * turbulence.davenport_coherency(f, 21.43, MEAN_SPEED)
    taps = turbulence.zero_phase_filter(gain, half, taper=True)
    assert abs(np.sum(taps)) < 1e-9
    response = np.abs(np.fft.rfft(taps, f.size * 2 - 2))
    m = f >= 0.03
    assert np.max(np.abs(response[m] ** 2 - gain[m] ** 2) / spectrum[m]) < 5e-4


@pytest.mark.slow
def test_spread_generalised_force_spectrum(spread):
    """What a mode feels: the spectrum of Σ w_j u_j (w = 1, the uniform drag; w = y, its
    moment about the hinge) against S Σ_jk w_j w_k γ(Δ_jk), the co-spectra summed. The causal
    filters' phase put this 13 to 68 % low at 0.03 to 2 Hz (docs/VALIDATION.md §6.3)."""
    _, _, speeds = spread
    separation = np.abs(POSITIONS[:, None] - POSITIONS[None, :])
    for weights in (np.ones(POSITIONS.size), POSITIONS):
        f, P = scipy.signal.welch((speeds - speeds.mean(0)) @ weights, fs=1 / SPREAD_DT,
                                  nperseg=1024)
        coherency = turbulence.davenport_coherency(f[:, None, None], separation[None],
                                                   MEAN_SPEED)
        target = turbulence.froya_spectrum(f, MEAN_SPEED) * \
            np.einsum('j,fjk,k->f', weights, coherency, weights)
        for lo, hi, bound, _, _ in SPREAD_BANDS:
            m = _band(f, lo, hi)
            assert abs(np.mean(P[m] / target[m]) - 1.0) < bound, (lo, hi)
