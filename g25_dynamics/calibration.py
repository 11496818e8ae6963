"""Model updating: gangway parameters fitted to modes identified across lengths.

The identified modes (:func:`g25_dynamics.identification.identify_modes`, one set per bin of
gangway length and per plane) are matched to the finite-element model's modes of the same
plane at the bin's length, and the parameters named are fitted by weighted least squares:

- the stiffness-like parameters (any dotted key but the damping) to the frequencies,
  minimising sum ((f_model - f) / f_std)^2 over every matched mode (``scipy.optimize.
  least_squares`` in the logarithm of each parameter, so that it stays positive);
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

from g25_dynamics import beam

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


def match_modes(params, identified, count=12):
    """The index of the model mode nearest in frequency to each identified mode, among the
    lowest ``count`` of its plane at its length (with the parameters before the fit)."""
    table = _model_table(params, identified, count)
    return [int(np.argmin(np.abs(table[m.length_m, m.plane] - m.f_hz))) for m in identified]


def _linear_std(jacobian, residual, free):
    """Standard deviations of a weighted least-squares fit from its Jacobian (weighted)."""
    cov = np.linalg.pinv(jacobian.T @ jacobian)
    chi2 = float(residual @ residual) / free if free > 0 else 1.0
    return np.sqrt(np.diag(cov) * max(chi2, 1.0))


def fit_parameters(params, identified, names, count=12):
    """Fit the parameters ``names`` (dotted keys) to ``identified`` (a list of
    :data:`Identified`); returns a :data:`Fit`. Modes without a standard error are left out
    of the frequency fit (and of the damping fit where their zeta_std is missing)."""
    index = match_modes(params, identified, count)
    used = [i for i, m in enumerate(identified) if np.isfinite(m.f_std_hz) and m.f_std_hz > 0]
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
        start = np.array([value(params, n) for n in stiffness])

        def residual(log_scale):
            trial = with_values(params, dict(zip(stiffness, start * np.exp(log_scale))))
            return (modelled(trial) - f_id) / f_std
        result = scipy.optimize.least_squares(residual, np.zeros(len(stiffness)),
                                              x_scale=0.1, diff_step=1e-4)
        scale_std = _linear_std(result.jac, result.fun, len(used) - len(stiffness))
        fitted = with_values(params, dict(zip(stiffness, start * np.exp(result.x))))
        for n, v0, x, s in zip(stiffness, start, result.x, scale_std):
            values[n], std[n] = float(v0 * np.exp(x)), float(v0 * np.exp(x) * s)
    if ETA in names:
        damped = [i for i, m in enumerate(identified)
                  if np.isfinite(m.zeta_std) and m.zeta_std > 0]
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
