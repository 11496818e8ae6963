"""The model beside the measured response, live (issue 14): the residual between the model's
and the measured base strain over a sliding window, and the first vertical mode tracked by
identification from the measured strain, with its drift from the model's and the warning a
stiffness loss raises.

Strain is nominal outer-fibre strain at the base section (dimensionless), x from lateral and
z from vertical bending, as ``g25/measured/base_strain``; the model's is its base stress over
Young's modulus. Stamps are integer nanoseconds, durations seconds, frequencies Hz. Nothing
here knows ROS: the simulator node feeds these and reports what they give.
"""
from collections import namedtuple
import math

import numpy as np

from g25_dynamics import calibration

Residual = namedtuple('Residual', ['samples', 'span_s', 'residual_rms', 'residual_mean',
                                   'measured_rms', 'measured_mean', 'ratio'])
"""The residual r = measured - predicted strain over the window, per component (x, z) as
(2,) arrays: ``residual_rms`` and ``measured_rms`` about their window means (the dynamic
parts; the static part of the strain, the dead weight, would otherwise hide them),
``residual_mean`` the offset (gauge zero and drift, a dead-weight error), ``measured_mean``
the measured static part, ``ratio`` = residual_rms / measured_rms (NaN where the measured
strain does not vary); ``samples`` matched and the stamp time ``span_s`` they cover (s)."""


class StrainResidual:
    """Measured strain samples matched to the model's at the same stamps, and the residual
    over the last ``window_s`` of stamp time.

    A measured sample at stamp t is matched once the model has passed t: to the model's
    strain linearly interpolated between its two outputs around t (exactly the output at
    t, where there is one), if those are at most ``max_gap_s`` apart (the same record of the
    model). One that no model output brackets (before the model's first output, in a gap
    of the model, or waiting while the model has no output for ``window_s``) is counted in
    :attr:`unmatched` and left out.

    Parameters
    ----------
    window_s : float
        Stamp time of the sliding window (s).
    max_gap_s : float
        Longest interval between model outputs to interpolate across (s): the simulator's
        ``max_gap_s``, beyond which its record ends.
    """

    def __init__(self, window_s=60.0, max_gap_s=5.0):
        self.window_ns = int(round(window_s * 1e9))
        self.max_gap_ns = int(round(max_gap_s * 1e9))
        self._model = []  # chunks of (stamps ns, strain (n, 2)) not yet consolidated
        self._model_t = np.zeros(0, np.int64)
        self._model_s = np.zeros((0, 2))
        self._pending = []  # measured (stamp ns, x, z) not yet matched
        self._t = np.zeros(0, np.int64)
        self._r = np.zeros((0, 2))
        self._m = np.zeros((0, 2))
        self.matched = 0
        """Measured samples matched so far."""
        self.unmatched = 0
        """Measured samples no model output bracketed (left out)."""

    def add_model(self, stamps_ns, strain):
        """The model's strain (n, 2: x, z) at its output stamps (n,), in stamp order."""
        if len(stamps_ns):
            self._model.append((np.array(stamps_ns, np.int64), np.array(strain, float)))

    def add_measured(self, stamp_ns, strain_x, strain_z):
        """One measured sample, admitted by the input rule (stamps increase)."""
        self._pending.append((stamp_ns, strain_x, strain_z))

    def update(self):
        """Match the measured samples the model has passed; trim to the window."""
        if self._model:
            self._model_t = np.concatenate([self._model_t] + [t for t, _ in self._model])
            self._model_s = np.vstack([self._model_s] + [s for _, s in self._model])
            self._model = []
        if self._pending:
            stamps = np.array([p[0] for p in self._pending], np.int64)
            pending = np.array([p[1:] for p in self._pending], dtype=float).reshape(-1, 2)
            model_t = self._model_t
            last = model_t[-1] if model_t.size else np.iinfo(np.int64).min
            ready = stamps <= last
            t, values = stamps[ready], pending[ready]
            if t.size:
                left = np.searchsorted(model_t, t, 'right') - 1
                exact = (left >= 0) & (model_t[np.maximum(left, 0)] == t)
                right = np.minimum(left + 1, model_t.size - 1)
                inside = (left >= 0) & (right > left) & \
                    (model_t[right] - model_t[np.maximum(left, 0)] <= self.max_gap_ns)
                ok = exact | inside
                a, b = np.maximum(left[ok], 0), right[ok]
                span = (model_t[b] - model_t[a]).astype(float)
                w = np.where(span > 0, (t[ok] - model_t[a]) / np.where(span > 0, span, 1.0),
                             0.0)[:, None]
                predicted = self._model_s[a] * (1 - w) + self._model_s[b] * w
                self._t = np.concatenate([self._t, t[ok]])
                self._r = np.vstack([self._r, values[ok] - predicted])
                self._m = np.vstack([self._m, values[ok]])
                self.matched += int(ok.sum())
                self.unmatched += int((~ok).sum())
            waiting = ~ready
            # Samples waiting for the model longer than the window: the model is not running.
            stale = waiting & (stamps < stamps[-1] - self.window_ns)
            self.unmatched += int(stale.sum())
            self._pending = [p for p, keep in zip(self._pending, waiting & ~stale) if keep]
        if self._t.size:
            keep = self._t >= self._t[-1] - self.window_ns
            self._t, self._r, self._m = self._t[keep], self._r[keep], self._m[keep]
        # The model is kept from the output before the oldest sample still to match, and for
        # the window (a late measured sample may still fall there).
        if self._model_t.size:
            horizon = self._model_t[-1] - self.window_ns
            if self._pending:
                horizon = min(horizon, self._pending[0][0])
            first = max(int(np.searchsorted(self._model_t, horizon, 'right')) - 1, 0)
            self._model_t, self._model_s = self._model_t[first:], self._model_s[first:]

    def summary(self):
        """The :data:`Residual` of the window, or None before a sample is matched."""
        if not self._t.size:
            return None
        residual_rms, measured_rms = self._r.std(axis=0), self._m.std(axis=0)
        with np.errstate(divide='ignore', invalid='ignore'):
            ratio = np.where(measured_rms > 0, residual_rms / measured_rms, np.nan)
        return Residual(int(self._t.size), (self._t[-1] - self._t[0]) * 1e-9, residual_rms,
                        self._r.mean(axis=0), measured_rms, self._m.mean(axis=0), ratio)


class SteadyRun:
    """The newest run of measured strain at one gangway length, up to ``window_s`` long.

    The rule of :func:`g25_dynamics.calibration.steady_runs` (what ``g25 calibrate``
    identifies on), applied as the samples come: a sample whose length differs by more than
    ``tolerance_m`` from the run's first, or that comes more than ``max_step_s`` after the
    previous one, starts a new run. The length is the commanded telescope length (m); the
    window's is the median of its samples' to 0.01 m, as ``steady_runs`` gives it.
    """

    def __init__(self, window_s=300.0, tolerance_m=calibration.LENGTH_TOLERANCE_M,
                 max_step_s=calibration.MAX_STEP_S):
        self.window_ns = int(round(window_s * 1e9))
        self.tolerance_m = float(tolerance_m)
        self.max_step_ns = int(round(max_step_s * 1e9))
        self.length_m = None
        """The run's length (its first sample's, m), None before a sample."""
        self._t, self._x, self._z, self._length = [], [], [], []
        self.first_ns = None
        """Stamp of the run's first sample (before any trimming to the window)."""

    def add(self, stamp_ns, strain_x, strain_z, length_m):
        """One sample (stamps increase, as the input rule admits them)."""
        if (self.length_m is None or abs(length_m - self.length_m) > self.tolerance_m
                or stamp_ns - self._t[-1] > self.max_step_ns):
            self.length_m, self.first_ns = float(length_m), stamp_ns
            self._t, self._x, self._z, self._length = [], [], [], []
        self._t.append(stamp_ns)
        self._x.append(strain_x)
        self._z.append(strain_z)
        self._length.append(length_m)
        quarter = len(self._t) // 4
        if len(self._t) > 4096 and self._t[-1] - self._t[quarter] > self.window_ns:
            for series in (self._t, self._x, self._z, self._length):
                del series[:quarter]

    @property
    def duration_s(self):
        """Stamp time the run has stood so far (s), also before the window's start."""
        return 0.0 if not self._t else (self._t[-1] - self.first_ns) * 1e-9

    @property
    def last_ns(self):
        return self._t[-1] if self._t else None

    def window(self):
        """(stamps ns (n,), strain (n, 2) x and z, length (m)) of the run's last
        ``window_s`` (None for the length of an empty run)."""
        if not self._t:
            return np.zeros(0, np.int64), np.zeros((0, 2)), None
        t = np.array(self._t, np.int64)
        keep = t >= t[-1] - self.window_ns
        length = round(float(np.median(np.array(self._length)[keep])), 2)
        return t[keep], np.column_stack([self._x, self._z])[keep], length


TrackedMode = namedtuple('TrackedMode', ['start_ns', 'end_ns', 'length_m', 'f_hz', 'f_std_hz',
                                         'zeta', 'model_f_hz', 'drift', 'note'])
"""One identification of the first vertical mode: the record's first and last stamps (ns),
the length it stood at (m), the identified frequency (Hz) with its standard error (NaN where
the segments did not give one) and damping ratio, the model's first vertical frequency at
that length (Hz), the relative drift f / f_model - 1 and a note (why nothing was found; ''
when found). ``f_hz``, ``f_std_hz``, ``zeta`` and ``drift`` are None when nothing was."""


def first_vertical_mode(identified, model_hz):
    """The identified first vertical mode: of the modes of the vertical plane (a list of
    :data:`calibration.Identified`) below the geometric mean of the model's first two
    vertical frequencies ``model_hz`` (Hz), the best determined (smallest relative standard
    error; one without a standard error last); None if there is none.

    Not the nearest to the model's (``calibration.match_modes``): a tracker is there to see
    the frequency leave the model's, and of a mode split into two close poles by a short
    record the nearest is the one less far gone; nor only within 15 % of it: a lost
    stiffness that lowers the mode by more must still be seen."""
    below = math.sqrt(model_hz[0] * model_hz[1])
    found = [m for m in identified if m.plane == 'vertical' and m.f_hz < below]
    if not found:
        return None
    return min(found, key=lambda m: m.f_std_hz / m.f_hz if np.isfinite(m.f_std_hz)
               and m.f_std_hz > 0 else math.inf)


def track_first_mode(params, stamps_ns, strain, length_m, min_s=120.0):
    """Identify the first vertical mode of measured strain (n, 2: x, z) recorded at
    ``stamps_ns`` while the gangway stood at ``length_m`` (m), from its z (vertical)
    component as ``g25 calibrate`` does (:func:`calibration.identify_bins`: unit variance,
    decimated to 40 Hz, SSI-cov to order 40, 8 segments) but with 1.5 s of block rows and
    a high-pass at 0.3 Hz: a few periods of the first vertical mode (1 to 1.6 Hz), not of
    the torsion modes near 0.4 Hz that calibration also wants; on the minutes a tracker has,
    longer blocks found the mode less often and further off (VALIDATION §8.1). Compares it
    with the model of ``params`` at that length; returns a :data:`TrackedMode`. Seconds of
    CPU for minutes of record: run it beside the node, not in its callbacks."""
    stamps_ns = np.asarray(stamps_ns)
    model = calibration.model_frequencies_hz(params, length_m, 'vertical', 2)
    span = (int(stamps_ns[0]), int(stamps_ns[-1])) if stamps_ns.size else (0, 0)
    identified, notes = calibration.identify_bins(
        stamps_ns, {'vertical': np.asarray(strain)[:, 1]},
        np.full(stamps_ns.size, float(length_m)), min_s=min_s, highpass_hz=0.3, block_s=1.5)
    mode = first_vertical_mode(identified, model)
    if mode is None:
        note = '; '.join(notes) or (f'no vertical mode below {math.sqrt(model[0] * model[1]):.3g}'
                                    ' Hz identified')
        return TrackedMode(*span, float(length_m), None, None, None, float(model[0]), None, note)
    return TrackedMode(*span, float(length_m), float(mode.f_hz), float(mode.f_std_hz),
                       float(mode.zeta), float(model[0]), float(mode.f_hz / model[0] - 1), '')


class DriftAlarm:
    """The warning of a lowered first mode: raised when the tracked drift falls below
    -``threshold`` (a loose pin or a crack lowers the stiffness and with it the frequency),
    cleared when it comes back above -``clear_fraction`` x ``threshold``: the hysteresis
    keeps an estimate scattering about the threshold (0.3 to 1 % of f from a few minutes of
    record) from raising and clearing it in turn. A rise in frequency is no damage and
    raises nothing."""

    def __init__(self, threshold=0.05, clear_fraction=0.8):
        if not 0 < clear_fraction <= 1:
            raise ValueError(f'clear_fraction must be in (0, 1], got {clear_fraction}')
        self.threshold = float(threshold)
        self.clear_fraction = float(clear_fraction)
        self.active = False

    def update(self, drift):
        """Take a tracked drift (relative, None when nothing was identified: the state
        stays as it was, no evidence either way); return whether the warning is raised."""
        if drift is not None:
            if drift < -self.threshold:
                self.active = True
            elif drift > -self.clear_fraction * self.threshold:
                self.active = False
        return self.active
