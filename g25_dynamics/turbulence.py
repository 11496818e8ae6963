"""Turbulent wind along the boom: the Frøya spectrum, Davenport coherence, coherent fields.

The along-wind fluctuation u'(y, t) at points y along the boom is a stationary Gaussian field
with the one-sided auto-spectrum of the Frøya model (:func:`froya_spectrum`, DNV-RP-C205
§2.3, the offshore wind spectrum) at every point, and between two points Δ apart the
coherency (the cross-spectrum over √(S S), real) of Davenport, exp(-c f Δ / U)
(:func:`davenport_coherency`). The boom lies across the wind it feels (the drag acts on the
wind's component normal to it), so Δ is a lateral separation; the boom is taken level (its
luff changes the separation into a partly vertical one, which Davenport's form with one decay
constant does not tell apart).

:func:`coherent_field` realises the field by the spectral representation (Shinozuka and
Deodatis 1991): per frequency the Cholesky factor of the cross-spectral matrix, random phases
from a seeded generator, one inverse FFT per point.
"""
import math

import numba
import numpy as np

FROYA_EXPONENT = 0.468
"""n of the Frøya spectrum (DNV-RP-C205 §2.3)."""
DAVENPORT_DECAY = 10.0
"""c of the Davenport coherency exp(-c f Δ / U) for a lateral separation: chosen within the
range 7 to 16 usually quoted for it (Davenport's 7.7 for vertical separations; the value is
a modelling choice, stated here and in docs/VALIDATION.md §6)."""
REFERENCE_HEIGHT_M = 10.0


def froya_spectrum(f, mean_speed_m_s, height_m=REFERENCE_HEIGHT_M):
    """One-sided auto-spectrum of the along-wind fluctuation (m^2/s) at frequency ``f`` (Hz).

    The Frøya model of DNV-RP-C205 §2.3 (the wind spectrum for offshore sites),

        S(f) = 320 (U0/10)^2 (z/10)^0.45 / (1 + f̃^n)^(5/(3n)),
        f̃ = 172 f (z/10)^(2/3) (U0/10)^(-3/4),  n = 0.468,

    with U0 (m/s) the 1-hour mean speed at 10 m and z (m) the height above the sea. Its
    high-frequency tail falls as f^(-5/3) (Kolmogorov's inertial range).
    """
    u, z = mean_speed_m_s / 10.0, height_m / 10.0
    reduced = 172.0 * np.asarray(f, dtype=float) * z ** (2.0 / 3.0) * u ** -0.75
    n = FROYA_EXPONENT
    return 320.0 * u * u * z ** 0.45 / (1.0 + reduced ** n) ** (5.0 / (3.0 * n))


def froya_intensity(mean_speed_m_s, height_m=REFERENCE_HEIGHT_M):
    """Turbulence intensity σ_u / U0 of the Frøya model (DNV-RP-C205 §2.3),
    0.06 (1 + 0.043 U0) (z/10)^-0.22, for the 1-hour mean U0 (m/s) at 10 m."""
    return 0.06 * (1.0 + 0.043 * mean_speed_m_s) * (height_m / 10.0) ** -0.22


def davenport_coherency(f, separation_m, mean_speed_m_s, decay=DAVENPORT_DECAY):
    """Coherency exp(-c f Δ / U) of the fluctuation at two points ``separation_m`` apart (m),
    at frequency ``f`` (Hz) and mean speed U (m/s); its square is the magnitude-squared
    coherence (what :func:`scipy.signal.coherence` estimates)."""
    return np.exp(-decay * np.abs(f * separation_m) / mean_speed_m_s)


def cross_spectral_factor(f, positions_m, mean_speed_m_s, height_m=REFERENCE_HEIGHT_M,
                          decay=DAVENPORT_DECAY):
    """Lower Cholesky factor H (F, P, P) of the cross-spectral matrix S(f) coh(f, |y_j - y_l|)
    of the points ``positions_m`` (P,) at each frequency ``f`` (F,) (Hz), H Hᵀ = S coh."""
    f = np.asarray(f, dtype=float)
    y = np.asarray(positions_m, dtype=float)
    separation = np.abs(y[:, None] - y[None, :])
    coherency = davenport_coherency(f[:, None, None], separation[None], mean_speed_m_s, decay)
    return np.sqrt(froya_spectrum(f, mean_speed_m_s, height_m))[:, None, None] * \
        np.linalg.cholesky(coherency)


def coherent_field(positions_m, samples, dt_s, mean_speed_m_s, seed,
                   height_m=REFERENCE_HEIGHT_M, decay=DAVENPORT_DECAY):
    """Along-wind fluctuation u' (samples, P) (m/s) at ``positions_m`` (P,) every ``dt_s`` (s).

    Spectral representation: u_j(t) = Σ_k Σ_m H_jm(f_k) √(2 Δf) cos(2π f_k t + φ_mk), f_k =
    k Δf (Δf = 1 / (samples dt), k = 1 up to below Nyquist), H the factor of
    :func:`cross_spectral_factor`, φ_mk independent and uniform on [0, 2π) from
    ``numpy.random.default_rng(seed)``. Its variance is Σ_k S(f_k) Δf, ∫ S df over the band,
    and its cross-spectrum S coh at each f_k; the series is periodic over its duration.
    """
    n_points = np.size(positions_m)
    count = (samples - 1) // 2
    df = 1.0 / (samples * dt_s)
    f = df * np.arange(1, count + 1)
    factor = cross_spectral_factor(f, positions_m, mean_speed_m_s, height_m, decay)
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, (count, n_points))
    amplitudes = np.einsum('kjm,km->kj', factor, np.exp(1j * phases)) * np.sqrt(2.0 * df)
    spectrum = np.zeros((samples // 2 + 1, n_points), dtype=complex)
    spectrum[1:count + 1] = amplitudes * (samples / 2.0)
    return np.fft.irfft(spectrum, n=samples, axis=0)


def zero_phase_filter(gain, half_taps, taper=False):
    """Symmetric FIRs (2 ``half_taps`` + 1, ...), centre at index ``half_taps``, of the real,
    even gains ``gain`` (M // 2 + 1, ...) on an rfft grid of M points (along axis 0): their
    impulse responses (the inverse transforms) truncated to ±``half_taps`` samples, by a
    rectangular window or, with ``taper``, a Hann window, plus that window times the constant
    that restores the DC gain ``gain[0]``. The rectangle keeps the core of a short response
    (the Lorentzian of exp(-a |f|)): its error lies below about 1 / (2 half_taps dt), where
    the cut tail's lay; the Hann window smooths the gain instead of rippling it, for a long
    response cut far out. docs/VALIDATION.md §6.3 gives the gain errors against the
    half-length."""
    size = 2 * (np.shape(gain)[0] - 1)
    t = np.arange(-half_taps, half_taps + 1)
    window = 0.5 * (1.0 + np.cos(np.pi * t / (half_taps + 1))) if taper else np.ones(t.size)
    window = window.reshape((-1,) + (1,) * (np.ndim(gain) - 1))
    taps = np.fft.irfft(gain, size, axis=0)[t % size] * window
    return taps + (gain[0] - np.sum(taps, axis=0)) * window / np.sum(window)


def _fir_grid(half_taps):
    """An rfft grid size for designing a FIR of ±``half_taps``: a power of two at least eight
    times its length, so that the gain's sampled response aliases little into it."""
    return 1 << int(np.ceil(np.log2(8 * (2 * half_taps + 1))))


class PointWindSpread:
    """A point wind measurement spread over the boom as the Gaussian field conditioned on it.

    For a sensor series u_s of the Frøya spectrum S at ``sensor_m`` and points ``positions_m``
    along the boom with Davenport's (real) coherency γ(f, Δ) = exp(-c f Δ / U), the field
    conditioned on the whole series is

        u_j = γ(f, Δ_js) u_s + r_j,   r independent of u_s with cross-spectrum
        S (γ(Δ_jk) - γ(Δ_js) γ(Δ_ks)),

    the conditional mean a zero-phase filter of the sensor series (:func:`zero_phase_filter`
    of the Lorentzian exp(-a |f|), ±``latency_s``). So the field at a row is the conditional
    field ``latency_s`` earlier: the filter's half that looks ahead is the rows since. The
    sensor's own point carries the measured velocity ``latency_s`` late exactly; so does the
    direction at every point.

    γ multiplies along a line (γ(Δ₁ + Δ₂) = γ(Δ₁) γ(Δ₂)), so points on either side of the
    sensor are independent given it and, on one side, the remainder is a chain from the
    sensor: each point's is its neighbour's towards the sensor through the zero-phase gain
    γ(gap) plus an innovation of spectrum S (1 - γ(gap)²). It is built as the sum, over the
    points m between a point k and the sensor (k included), of white noise through the one
    zero-phase filter γ(Δ_km) √(S (1 - γ(gap_m)²)) (±``memory_s``, Hann-tapered, DC gain 0),
    so that the truncations do not add up along the chain. The noise is seeded and ours, so
    it is drawn ahead and filtered in blocks (FFT, overlap-add): only the sensor series
    limits the latency.

    The mean speed U is the measured speed's exponential mean over ``mean_time_s`` (s), the
    plain mean of the rows so far while they span less. Rows are taken at the interval
    between them (taken as regular; a row at the previous one's stamp at the interval
    before); the filters are designed for U in steps of ``speed_step_m_s`` (redesigned when
    U is more than a step from the design's) and that interval to 1 ms. During the first
    ``latency_s`` of rows the wind before the record is taken as the first row's (the first
    row itself acts uniformly: no interval yet). Deterministic in the stream of rows: the
    same rows give the same field whatever the calls they come in.
    """

    def __init__(self, positions_m, sensor_m=0.0, seed=0, latency_s=20.0,
                 decay=DAVENPORT_DECAY, height_m=REFERENCE_HEIGHT_M, mean_time_s=600.0,
                 memory_s=120.0, speed_step_m_s=0.5):
        y = np.asarray(positions_m, dtype=float)
        self.distance = np.abs(y - sensor_m)
        side = np.sign(y - sensor_m)
        # path[k, m]: m lies between the sensor and k, on k's side (k included).
        self.path = (side[:, None] == side[None, :]) & (side[:, None] != 0) & \
            (self.distance[None, :] <= self.distance[:, None])
        # Each point's gap to its neighbour towards the sensor (or to the sensor).
        nearer = np.where(self.path & (self.distance[None, :] < self.distance[:, None]),
                          self.distance[None, :], 0.0)
        self.gap = self.distance - nearer.max(axis=1)
        self.separation = np.abs(y[:, None] - y[None, :])
        self.decay, self.height_m, self.latency_s = decay, height_m, latency_s
        self.mean_time_s, self.memory_s, self.speed_step = mean_time_s, memory_s, speed_step_m_s
        self.rng = np.random.default_rng(seed)
        self.mean_speed, self.last_stamp, self.interval = None, None, None
        self.elapsed, self.speed_level = 0.0, None
        self.rows = 0
        self.history = None   # (2 capacity, 4): speed and velocity, a doubled ring, newest first
        self.cursor = 0
        self.rest = np.zeros((0, y.size))   # the remainder from sample rest_start on
        self.rest_start = self.noise_next = self.rest_half = 0   # noise drawn to noise_next
        self._means, self._rest = {}, None

    def _key(self, mean_speed, dt):
        """The design's (speed step, interval in ms): the speed step kept until U is more than
        a step from it (a hysteresis, so that a U at a step's boundary does not redesign the
        filters at every row)."""
        level = self.speed_level
        if level is None or abs(mean_speed - level * self.speed_step) > self.speed_step:
            self.speed_level = level = round(mean_speed / self.speed_step)
        return level, round(dt * 1e3)

    def _design(self, key):
        """The design's mean speed (m/s, at least one step) and row interval (s)."""
        speed, dt = max(key[0] * self.speed_step, self.speed_step), max(key[1], 1) * 1e-3
        return speed, dt

    def _mean_filters(self, key):
        """(half taps K, gains (P, 2K + 1)): each point's zero-phase filter on the sensor."""
        if key not in self._means:
            speed, dt = self._design(key)
            half = max(int(round(self.latency_s / dt)), 1)
            f = np.fft.rfftfreq(_fir_grid(half), dt)
            gains = zero_phase_filter(davenport_coherency(
                f[:, None], self.distance[None], speed, self.decay), half).T.copy()
            # The sensor's points: the measured series itself.
            gains[self.distance == 0.0] = np.arange(2 * half + 1) == half
            self._means[key] = (half, gains)
        return self._means[key]

    def _rest_filters(self, key):
        """(half taps K_r, block grid N, pairs (k, m), their zero-phase filters' transforms on
        the N grid (N // 2 + 1, pairs)): γ(Δ_km) √(S (1 - γ(gap_m)²) / (2 dt)) for m on k's
        path, on unit white noise (whose one-sided spectrum is 2 dt). The newest design
        only."""
        if self._rest is None or self._rest[0] != key:
            speed, dt = self._design(key)
            half = max(int(round(self.memory_s / dt)), 1)
            # The blocks' grid: a block of 2 K_r noise samples and its output's ±K_r. It is
            # the design's too: the Hann-tapered filters' gains came out the same to 1e-5 of
            # S as on a grid four times finer.
            size = 1 << int(np.ceil(np.log2(4 * half + 1)))
            f = np.fft.rfftfreq(size, dt)[:, None]
            pairs = np.argwhere(self.path & (self.gap[None, :] > 0.0))
            k, m = pairs.T
            innovation = np.sqrt(froya_spectrum(f, speed, self.height_m) * -np.expm1(
                -2.0 * self.decay * f * self.gap[m] / speed) / (2.0 * dt))
            gains = davenport_coherency(f, self.separation[k, m], speed, self.decay) * innovation
            laid = np.zeros((size, len(pairs)))
            laid[np.arange(-half, half + 1) % size] = zero_phase_filter(gains, half, taper=True)
            transforms = np.fft.rfft(laid, axis=0).real   # real: the taps are even
            self._rest = (key, half, size, pairs, transforms)
        return self._rest[1:]

    def _remainder(self, key, sample):
        """The remainder (P,) at ``sample``: noise blocks drawn and filtered (FFT,
        overlap-add) until it is complete (no later block reaches it)."""
        while sample >= self.noise_next - self.rest_half:
            half, size, pairs, transforms = self._rest_filters(key)
            if self.noise_next == self.rest_start == 0:
                self.noise_next = self.rest_start = -half   # stationary from sample 0
            block = 2 * half   # short, so that each block's design is of the U of its time
            noise = np.zeros((size, self.gap.size))
            noise[half:half + block] = self.rng.standard_normal((block, self.gap.size))
            spectra = np.fft.rfft(noise, axis=0)
            mixed = np.zeros_like(spectra)
            for i, (k, m) in enumerate(pairs):
                mixed[:, k] += transforms[:, i] * spectra[:, m]
            first = self.noise_next - half   # the first sample of this block's output
            keep = self.rest[max(sample - self.rest_start, 0):]   # the samples yet to use
            start = max(sample, self.rest_start)
            span = block + 2 * half   # the block's output reaches no further
            rest = np.zeros((max(first + span, start + keep.shape[0]) - start, self.gap.size))
            rest[:keep.shape[0]] = keep
            skip = max(start - first, 0)   # already used (under a design of another K_r)
            rest[first + skip - start:first + span - start] += \
                np.fft.irfft(mixed, size, axis=0)[skip:span]
            self.rest, self.rest_start = rest, start
            self.noise_next += block
            self.rest_half = half
        return self.rest[sample - self.rest_start]

    def field(self, stamp_s, velocity):
        """(velocity (3,), factors (P,)) for the row at ``stamp_s`` (s) of the measured
        ``velocity`` (m/s): the measured velocity ``latency_s`` before and the factors on it
        at the points, each point's speed over the measured one."""
        velocity = np.array(velocity, dtype=float)
        speed = math.sqrt(velocity @ velocity)
        if self.mean_speed is None:
            self.mean_speed, self.last_stamp = speed, stamp_s
            self.history = np.tile(np.concatenate([[speed], velocity]), (2, 1))
            return velocity, np.ones(self.gap.size)
        if stamp_s > self.last_stamp:   # a row at the previous one's stamp: at its interval
            self.interval, self.last_stamp = stamp_s - self.last_stamp, stamp_s
        if self.interval is None:   # a second row at the first one's stamp
            return velocity, np.ones(self.gap.size)
        dt = self.interval
        # The mean of all rows so far until the exponential mean has its memory.
        self.elapsed += dt
        weight = max(-math.expm1(-dt / self.mean_time_s), dt / self.elapsed)
        self.mean_speed += weight * (speed - self.mean_speed)
        key = self._key(self.mean_speed, dt)
        half, gains = self._mean_filters(key)
        window = self._push(speed, velocity, gains.shape[1])
        speeds = _filter_step(gains, window[:, 0]) + self._remainder(key, self.rows)
        self.rows += 1
        delayed = window[half]
        if delayed[0] == 0.0:
            return delayed[1:].copy(), np.ones(self.gap.size)
        return delayed[1:].copy(), speeds / delayed[0]

    def _push(self, speed, velocity, taps):
        """Put the row newest into the doubled ring buffer, grown to at least ``taps`` rows
        (the older end padded with the oldest row: the wind before the record); the window
        (taps, 4) of the newest rows, newest first."""
        capacity = self.history.shape[0] // 2
        if taps > capacity:
            ordered = self.history[self.cursor:self.cursor + capacity]
            grown = np.vstack([ordered, np.repeat(ordered[-1:], taps - capacity, axis=0)])
            self.history, self.cursor, capacity = np.vstack([grown, grown]), 0, taps
        self.cursor = (self.cursor - 1) % capacity
        row = self.history[self.cursor]
        row[0], row[1:] = speed, velocity
        self.history[self.cursor + capacity] = row
        return self.history[self.cursor:self.cursor + taps]


@numba.njit(cache=True)
def _filter_step(gains, window):
    """Each point's filtered speed (P,): ``gains`` (P, taps) on the newest ``window``
    (taps,) of the sensor's speed, newest first (the filters are symmetric)."""
    points, taps = gains.shape
    out = np.zeros(points)
    for k in range(points):
        total = 0.0
        for t in range(taps):
            total += gains[k, t] * window[t]
        out[k] = total
    return out
