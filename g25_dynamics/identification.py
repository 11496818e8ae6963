"""Operational modal analysis: natural frequencies, damping ratios and mode shapes of a
structure from its measured response alone, by covariance-driven stochastic subspace
identification (SSI-cov: Peeters and De Roeck, *Reference-based stochastic subspace
identification for output-only modal analysis*, MSSP 13 (1999); Brincker and Ventura,
*Introduction to Operational Modal Analysis* (2015), ch. 9).

The response ``y`` (N samples x m channels, one step ``dt`` apart) of a structure driven by
broad-band loads (the deck's motion, the wind) is taken as the output of a stochastic
state-space model x' = A x + w, y = C x + v. Its output correlations R_i = E[y_(k+i) y_k^T]
factor as R_i = C A^(i-1) G; stacked in a block Toeplitz matrix they give the observability
matrix O = [C; C A; ...] by a truncated SVD, and A by shifting O one block. The eigenvalues
mu of A give the poles lambda = ln(mu) / dt, hence f = |lambda| / 2 pi and zeta =
-Re(lambda) / |lambda|, and C times A's eigenvectors the mode shapes at the channels.

Physical modes are told from the spurious poles of noise by a stabilisation diagram: a pole
that recurs over successive model orders with the same frequency, damping and shape is kept.
The uncertainty of each estimate comes from splitting the record into segments (batch means):
the spread of the segments' estimates over the square root of their number.
"""
from collections import namedtuple

import numpy as np
import scipy.linalg

Pole = namedtuple('Pole', ['order', 'f_hz', 'zeta', 'shape'])
"""A pole of the model of one order: frequency (Hz), damping ratio, mode shape (m,) complex,
scaled to a unit largest component."""

Mode = namedtuple('Mode', ['f_hz', 'zeta', 'shape', 'f_std_hz', 'zeta_std', 'orders'])
"""An identified mode: frequency (Hz) and damping ratio from the whole record, their standard
errors from the segments (NaN where fewer than two segments found it), the mode shape at the
channels (real, unit largest component) and the number of model orders it was stable over."""


def output_correlations(y, lags):
    """Unbiased output correlations R_i = 1/(N-i) sum_k y_(k+i) y_k^T, i = 0..lags.

    ``y`` (N, m), its mean removed here; returns (lags + 1, m, m).
    """
    y = np.asarray(y, dtype=float)
    y = y - y.mean(axis=0)
    n = y.shape[0]
    return np.array([y[i:].T @ y[:n - i] / (n - i) for i in range(lags + 1)])


def block_toeplitz(correlations, block_rows):
    """The block Toeplitz matrix T (p m, p m) of SSI-cov, T[r, c] = R_(p + r - c) (blocks,
    r, c = 0..p-1, p = ``block_rows``): lags 1 to 2p - 1 of ``correlations``."""
    p = block_rows
    m = correlations.shape[1]
    lags = p + np.arange(p)[:, None] - np.arange(p)[None, :]
    # One gather of (p, p, m, m) blocks laid out as (p m, p m): np.block of p^2 small arrays
    # is a Python walk, 16 of 18 s of a 180 s record at 200 Hz.
    return correlations[lags].transpose(0, 2, 1, 3).reshape(p * m, p * m)


def ssi_poles(y, dt, block_rows, orders):
    """Poles of the SSI-cov models of ``orders`` (even model orders, each at most
    ``block_rows`` times the channels) of the response ``y`` (N, m) sampled every ``dt`` s;
    a list of :data:`Pole` of positive frequency, each order's in increasing frequency."""
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    m = y.shape[1]
    T = block_toeplitz(output_correlations(y, 2 * block_rows), block_rows)
    U, s, _ = np.linalg.svd(T)
    poles = []
    for order in orders:
        O = U[:, :order] * np.sqrt(s[:order])
        A = np.linalg.lstsq(O[:-m], O[m:], rcond=None)[0]
        mu, psi = scipy.linalg.eig(A)
        lam = np.log(mu.astype(complex)) / dt
        shapes = O[:m] @ psi
        keep = (lam.imag > 0) & np.isfinite(lam)
        for j in np.flatnonzero(keep)[np.argsort(np.abs(lam[keep]))]:
            shape = shapes[:, j] / shapes[np.argmax(np.abs(shapes[:, j])), j]
            poles.append(Pole(order, abs(lam[j]) / (2 * np.pi), -lam[j].real / abs(lam[j]),
                              shape))
    return poles


def modal_assurance(a, b):
    """MAC of two mode shapes: |a^H b|^2 / (a^H a b^H b), 1 for the same shape."""
    return abs(np.vdot(a, b))**2 / (np.vdot(a, a).real * np.vdot(b, b).real)


def stable_modes(poles, f_tolerance=0.01, zeta_tolerance=0.05, mac_min=0.98, min_orders=4,
                 f_range=(0.0, np.inf), zeta_range=(0.0, 0.2)):
    """The modes of a stabilisation diagram: poles that recur from order to order within
    ``f_tolerance`` (relative frequency), ``zeta_tolerance`` (absolute damping ratio) and a
    MAC of at least ``mac_min``, on at least ``min_orders`` orders, with frequency in
    ``f_range`` (Hz) and damping in ``zeta_range``. Each is the median of its chain's poles;
    returns a list of :data:`Mode` (no standard errors yet) in increasing frequency."""
    by_order = {}
    for pole in poles:
        if f_range[0] <= pole.f_hz <= f_range[1] and zeta_range[0] < pole.zeta < zeta_range[1]:
            by_order.setdefault(pole.order, []).append(pole)
    chains = []  # each a list of poles, one per order, continued from the previous order
    for order in sorted(by_order):
        taken = set()
        for chain in chains:
            last = chain[-1]
            matches = [(abs(p.f_hz - last.f_hz), i) for i, p in enumerate(by_order[order])
                       if i not in taken and abs(p.f_hz - last.f_hz) <= f_tolerance * last.f_hz
                       and abs(p.zeta - last.zeta) <= zeta_tolerance
                       and modal_assurance(p.shape, last.shape) >= mac_min]
            if matches:
                i = min(matches)[1]
                taken.add(i)
                chain.append(by_order[order][i])
        chains += [[p] for i, p in enumerate(by_order[order]) if i not in taken]
    modes = []
    for chain in chains:
        if len(chain) < min_orders:
            continue
        f = np.array([p.f_hz for p in chain])
        middle = chain[int(np.argsort(f)[len(f) // 2])]
        shape = middle.shape.real * np.sign(middle.shape.real[np.argmax(np.abs(middle.shape))])
        modes.append(Mode(float(np.median(f)), float(np.median([p.zeta for p in chain])),
                          shape / np.max(np.abs(shape)), np.nan, np.nan, len(chain)))
    # A mode found by two chains (a gap in its stability) is kept once: the longer chain.
    modes.sort(key=lambda m: -m.orders)
    distinct = []
    for mode in modes:
        if all(abs(mode.f_hz - d.f_hz) > f_tolerance * d.f_hz for d in distinct):
            distinct.append(mode)
    return sorted(distinct, key=lambda m: m.f_hz)


def identify_modes(y, dt, block_rows, max_order, segments=8, **stability):
    """Modes of the response ``y`` (N, m) every ``dt`` (s): SSI-cov with ``block_rows`` block
    rows at model orders 2, 4, ..., ``max_order``, the stable poles of the whole record
    (:func:`stable_modes`, keywords ``stability``), and each mode's standard errors from
    ``segments`` equal parts of the record identified alike (the spread of the parts'
    estimates of that mode over sqrt(segments)); a mode that fewer than half of the parts
    reproduce is taken for noise and left out. ``block_rows`` dt should span a few periods
    of the lowest mode, and the record some hundreds of them.
    Returns a list of :data:`Mode` in increasing frequency."""
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    orders = range(2, max_order + 1, 2)
    modes = stable_modes(ssi_poles(y, dt, block_rows, orders), **stability)
    parts = [stable_modes(ssi_poles(part, dt, block_rows, orders), **stability)
             for part in np.array_split(y, segments)] if segments > 1 else []
    tolerance = 2 * stability.get('f_tolerance', 0.01)
    result = []
    for mode in modes:
        found = [min(part, key=lambda p: abs(p.f_hz - mode.f_hz)) for part in parts if part]
        found = [p for p in found if abs(p.f_hz - mode.f_hz) <= tolerance * mode.f_hz
                 and modal_assurance(p.shape, mode.shape) >= 0.9]
        if parts and 2 * len(found) < len(parts):
            continue  # not reproduced by most parts of the record: noise, not a mode
        if len(found) >= 2:
            scale = np.sqrt(len(parts))
            mode = mode._replace(f_std_hz=float(np.std([p.f_hz for p in found], ddof=1) / scale),
                                 zeta_std=float(np.std([p.zeta for p in found], ddof=1) / scale))
        result.append(mode)
    return result
