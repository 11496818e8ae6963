"""Model updating: gangway parameters fitted to modes identified across lengths.

The identified modes (:func:`g25_dynamics.identification.identify_modes`, one set per bin of
gangway length and per plane) are matched to the finite-element model's modes of the same
plane at the bin's length, and the parameters named are fitted by weighted least squares:

- the stiffness-like parameters (any dotted key but the damping) to the frequencies,
  minimising sum ((f_model - f) / f_std)^2 over every matched mode (``scipy.optimize.
  least_squares`` in factors of the values before, bounded to stay positive);
- the Kelvin-Voigt coefficient to the damping ratios, which it sets alone: C = eta K gives
  each mode zeta = eta omega / 2 (thesis eq. 4.17), a linear fit of the identified zeta
  against omega / 2 weighted by 1 / zeta_std^2.

Each fitted value's standard deviation is that of the linearised fit, sqrt(diag((J^T W J)^-1))
scaled by the reduced chi-square where that exceeds one (the scatter is then more than the
standard errors say).
"""
from collections import namedtuple
import dataclasses

import numpy as np
import scipy.optimize
import scipy.signal

from g25_dynamics import beam, identification

ETA = 'damping.kelvin_voigt_eta_s'
"""The damping parameter's dotted key: fitted to the damping ratios, not the frequencies."""

PLANES = ('vertical', 'horizontal')

Identified = namedtuple('Identified', ['length_m', 'plane', 'f_hz', 'zeta', 'f_std_hz',
                                       'zeta_std'])
"""An identified mode: the gangway length of its bin (m), its plane (``PLANES``), frequency
(Hz) and damping ratio with their standard errors."""

Fit = namedtuple('Fit', ['params', 'values', 'std', 'mode_index', 'rms_error_before_hz',
                         'rms_error_after_hz'])
"""A fit: the parameters with the fitted values, ``values`` and ``std`` per name, the model
mode each identified mode was matched to (its index in its plane) and the rms frequency error
(Hz) of the matched modes before and after."""


def value(params, name):
    """The value of a dotted key of the parameters, e.g. ``base.rotational_stiffness_n_m_rad``."""
    for part in name.split('.'):
        params = getattr(params, part)
    return params


def with_values(params, values):
    """``params`` with the dotted keys of ``values`` set (the dataclasses are frozen)."""
    for name, new in values.items():
        head, _, rest = name.partition('.')
        params = dataclasses.replace(params, **{
            head: with_values(getattr(params, head), {rest: new}) if rest else float(new)})
    return params


def model_frequencies_hz(params, length_m, plane, count):
    """The lowest ``count`` undamped natural frequencies (Hz) of a plane's model at a length."""
    models = dict(zip(PLANES, beam.gangway_models(params, length_m)))
    omega, _ = beam.natural_frequencies(models[plane], count)
    return omega / (2 * np.pi)


def _model_table(params, identified, count):
    """{(length, plane): frequencies (Hz)} of the model at every bin of ``identified``."""
    return {(m.length_m, m.plane): model_frequencies_hz(params, m.length_m, m.plane, count)
            for m in identified}


def match_modes(params, identified, count=12, tolerance=0.20):
    """The index of the model mode nearest in frequency to each identified mode, among the
    lowest ``count`` of its plane at its length (with the parameters before the fit); None
    where none is within ``tolerance`` (relative) of it, or where another identified mode of
    the same bin is nearer to that model mode."""
    table = _model_table(params, identified, count)
    index, nearest = [], {}
    for i, m in enumerate(identified):
        model = table[m.length_m, m.plane]
        k = int(np.argmin(np.abs(model - m.f_hz)))
        off = abs(model[k] - m.f_hz) / model[k]
        index.append(k if off <= tolerance else None)
        key = (m.length_m, m.plane, k)
        if off <= tolerance and (key not in nearest or off < nearest[key][1]):
            nearest[key] = (i, off)
    keep = {i for i, _ in nearest.values()}
    return [k if i in keep else None for i, k in enumerate(index)]


LENGTH_TOLERANCE_M = 0.05
"""A gangway length within this of a run's first (m) is the same stand (:func:`steady_runs`)."""
MAX_STEP_S = 1.0
"""A sample more than this after the previous one (s) starts a new run (:func:`steady_runs`)."""


def steady_runs(stamps_ns, lengths_m, tolerance_m=LENGTH_TOLERANCE_M, min_s=120.0):
    """The longest run of samples per gangway length at which it stood still: (length (m,
    the run's median, to 0.01 m), sample indices) per run of at least ``min_s`` (s) within
    ``tolerance_m`` of its first length; and one line per shorter run, naming its length
    and duration (too short for identification)."""
    lengths_m = np.asarray(lengths_m, dtype=float)
    t = (np.asarray(stamps_ns) - stamps_ns[0]) * 1e-9
    runs, start = [], 0
    for i in range(1, lengths_m.size + 1):
        if i == lengths_m.size or abs(lengths_m[i] - lengths_m[start]) > tolerance_m \
                or t[i] - t[i - 1] > MAX_STEP_S:
            runs.append(np.arange(start, i))
            start = i
    best = {}
    for run in runs:
        length = round(float(np.median(lengths_m[run])), 2)
        if length not in best or run.size > best[length].size:
            best[length] = run
    usable, short = [], []
    for length, run in sorted(best.items()):
        duration = t[run[-1]] - t[run[0]]
        if duration >= min_s:
            usable.append((length, run))
        elif duration >= 1.0:
            short.append(f'{length:.2f} m: {duration:.0f} s at that length, too short '
                         f'(at least {min_s:.0f} s)')
    return usable, short


def identify_bins(stamps_ns, responses, lengths_m, min_s=120.0, highpass_hz=0.2, max_hz=8.0,
                  block_s=5.0, max_order=40):
    """Modes of measured response per length the gangway stood at for ``min_s`` (s;
    :func:`steady_runs`), per plane from the channels that see it.

    ``responses`` maps a plane (``PLANES``) to its channels (n, k) at ``stamps_ns``: e.g.
    the base strain z for the vertical plane, the base strain x and the tip's torsion rate for
    the horizontal one. Each channel is scaled to unit variance, decimated (zero phase) to
    ``5 max_hz``, high-passed at ``highpass_hz`` (the quasi-static response to waves and
    gravity), then :func:`identification.identify_modes` with ``block_s`` (s) of block rows
    finds the modes between ``1.5 highpass_hz`` and ``max_hz`` (Hz). Returns (list of
    :data:`Identified`, one line per length and plane that gave nothing, and why)."""
    stamps_ns = np.asarray(stamps_ns)
    dt = float(np.median(np.diff(stamps_ns))) * 1e-9
    factor = max(1, int(1 / (dt * 5 * max_hz)))
    b, a = scipy.signal.butter(4, highpass_hz, 'highpass', fs=1 / (dt * factor))
    rows = int(round(block_s / (dt * factor)))
    runs, notes = steady_runs(stamps_ns, lengths_m, min_s=min_s)
    found = []
    for length, run in runs:
        for plane, channels in responses.items():
            y = np.asarray(channels, dtype=float).reshape(len(stamps_ns), -1)[run]
            y = (y - y.mean(axis=0)) / np.where(y.std(axis=0) > 0, y.std(axis=0), 1.0)
            if factor > 1:
                y = scipy.signal.decimate(y, factor, axis=0, zero_phase=True)
            modes = identification.identify_modes(
                scipy.signal.filtfilt(b, a, y, axis=0), dt * factor, rows,
                min(max_order, rows * y.shape[1]), f_range=(1.5 * highpass_hz, max_hz))
            if not modes:
                notes.append(f'{length:.2f} m, {plane}: no stable mode in '
                             f'{run.size * dt:.0f} s (too quiet)')
            found += [Identified(length, plane, m.f_hz, m.zeta, m.f_std_hz, m.zeta_std)
                      for m in modes]
    return found, notes


def _linear_std(jacobian, residual, free):
    """Standard deviations of a weighted least-squares fit from its Jacobian (weighted)."""
    cov = np.linalg.pinv(jacobian.T @ jacobian)
    chi2 = float(residual @ residual) / free if free > 0 else 1.0
    return np.sqrt(np.diag(cov) * max(chi2, 1.0))


def fit_parameters(params, identified, names, count=12, rounds=3):
    """Fit the parameters ``names`` (dotted keys) to ``identified`` (a list of
    :data:`Identified`); returns a :data:`Fit`. Modes without a standard error, or that match
    no model mode (:func:`match_modes`: None in ``Fit.mode_index``), are left out of the
    frequency fit (and of the damping fit where their zeta_std is missing). The modes are
    matched again to the fitted model, and the fit repeated from ``params`` with the new
    matches, until they no longer change (at most ``rounds`` fits): a mode beyond the
    tolerance of the model before the fit may be within that of the model after it."""
    index = match_modes(params, identified, count)
    for _ in range(rounds):
        fit = _fit_matched(params, identified, names, count, index)
        index = match_modes(fit.params, identified, count)
        if index == fit.mode_index:
            break
    return fit


def _listed(identified, used):
    """The modes ``used`` of ``identified`` in words, for a message."""
    return ', '.join(f'{m.plane} {m.f_hz:.3f} Hz at {m.length_m:.2f} m'
                     for m in (identified[i] for i in used)) or 'none'


def _fit_matched(params, identified, names, count, index):
    """:func:`fit_parameters` for the model mode ``index`` of each identified mode."""
    used = [i for i, m in enumerate(identified) if index[i] is not None
            and np.isfinite(m.f_std_hz) and m.f_std_hz > 0]
    f_id = np.array([identified[i].f_hz for i in used])
    f_std = np.array([identified[i].f_std_hz for i in used])

    def modelled(p):
        table = _model_table(p, [identified[i] for i in used], count)
        return np.array([table[identified[i].length_m, identified[i].plane][index[i]]
                         for i in used])

    stiffness = [n for n in names if n != ETA]
    values, std = {}, {}
    before = modelled(params)
    fitted = params
    if stiffness:
        if len(used) <= len(stiffness):
            raise ValueError(f'{len(stiffness)} stiffness parameters to fit need more matched '
                             f'modes than that, {len(used)} matched: {_listed(identified, used)}')
        start = np.array([value(params, n) for n in stiffness])

        def residual(scale):
            trial = with_values(params, dict(zip(stiffness, start * scale)))
            return (modelled(trial) - f_id) / f_std
        # In factors of the values before (steps relative to 1), kept between 1/100 and 100.
        result = scipy.optimize.least_squares(residual, np.ones(len(stiffness)),
                                              bounds=(0.01, 100.0), x_scale=0.1,
                                              diff_step=1e-4)
        sensitivity = np.linalg.norm(result.jac, axis=0)
        for name, norm in zip(stiffness, sensitivity):
            if not norm > 1e-6 * sensitivity.max():
                raise ValueError(f'{name}: none of the matched modes depends on it: '
                                 f'{_listed(identified, used)}')
        scale_std = _linear_std(result.jac, result.fun, len(used) - len(stiffness))
        fitted = with_values(params, dict(zip(stiffness, start * result.x)))
        for n, v0, x, s in zip(stiffness, start, result.x, scale_std):
            values[n], std[n] = float(v0 * x), float(v0 * s)
    if ETA in names:
        damped = [i for i, m in enumerate(identified) if index[i] is not None
                  and np.isfinite(m.zeta_std) and m.zeta_std > 0]
        table = _model_table(fitted, [identified[i] for i in damped], count)
        half_omega = np.array([np.pi * table[identified[i].length_m, identified[i].plane]
                               [index[i]] for i in damped])
        weight = 1 / np.array([identified[i].zeta_std for i in damped])
        zeta = np.array([identified[i].zeta for i in damped])
        A, b = (half_omega * weight)[:, None], zeta * weight
        eta = float(np.linalg.lstsq(A, b, rcond=None)[0][0])
        values[ETA] = eta
        std[ETA] = float(_linear_std(A, A[:, 0] * eta - b, len(damped) - 1)[0])
        fitted = with_values(fitted, {ETA: eta})
    after = modelled(fitted)
    return Fit(fitted, values, std, index, float(np.sqrt(np.mean((before - f_id)**2))),
               float(np.sqrt(np.mean((after - f_id)**2))))
