"""Rainflow cycle counting, ASTM E1049-85 (reapproved 2017) section 5.4.4, batch and streaming.

Turning points are found on the fly: the first sample is one, a sample is a reversal when the
signal moves back from it (by more than the optional hysteresis gate), a run of equal samples
counts once, and the last sample is one when the signal is closed. Each turning point goes
onto the stack of ASTM 5.4.4 (thesis appendix D): with X the range of the last two points and
Y the range of the two before, X >= Y closes Y as one cycle, or as half a cycle when Y
contains the starting point. What remains, the residue, closes as half cycles at the end of
the signal (ASTM 5.4.4 step 6, thesis Table D.1), or is carried on indefinitely for
long-term monitoring.

Cycles are rows of ``[range, mean, count]`` in the units of the signal (Pa), count 1.0 for a
full cycle and 0.5 for a half cycle, in the order they close. This is the convention of the
``rainflow`` package's ``extract_cycles``; it differs only where that package drops the last
point of a two-sample signal and counts a zero-range half cycle for a constant signal.
"""
import numba
import numpy as np

_CANDIDATE, _DIRECTION, _STARTED = 0, 1, 2
"""Slots of the turning-point detector's state vector."""


@numba.njit(cache=True, inline='always')
def _add_turning_point(value, stack, n, out, k):
    """Push one turning point onto the ASTM 5.4.4 stack; close what it closes into ``out``."""
    stack[n] = value
    n += 1
    while n >= 3:
        x = abs(stack[n - 1] - stack[n - 2])
        y = abs(stack[n - 2] - stack[n - 3])
        if x < y:
            break
        if n == 3:  # Y contains the starting point: half a cycle, discard its first point
            out[k, 0] = y
            out[k, 1] = 0.5 * (stack[0] + stack[1])
            out[k, 2] = 0.5
            stack[0] = stack[1]
            stack[1] = stack[2]
            n = 2
        else:  # a full cycle: discard the peak and the valley of Y
            out[k, 0] = y
            out[k, 1] = 0.5 * (stack[n - 3] + stack[n - 2])
            out[k, 2] = 1.0
            stack[n - 3] = stack[n - 1]
            n -= 2
        k += 1
    return n, k


@numba.njit(cache=True)
def _count(samples, stack, n, detector, gate):
    """Count the cycles the new samples close; mutates ``stack`` and ``detector``.

    Returns (new stack height, closed cycles, index of the first non-finite sample or -1).
    Nothing is changed when a sample is not finite. ``stack`` must hold n + samples.size.
    """
    for i in range(samples.size):
        if not np.isfinite(samples[i]):
            return n, np.empty((0, 3)), i
    out = np.empty((n + samples.size, 3))
    k = 0
    candidate = detector[_CANDIDATE]
    direction = detector[_DIRECTION]
    start = 0
    if detector[_STARTED] == 0.0 and samples.size > 0:
        n, k = _add_turning_point(samples[0], stack, n, out, k)
        candidate = samples[0]
        detector[_STARTED] = 1.0
        start = 1
    for i in range(start, samples.size):
        x = samples[i]
        if direction == 0.0:
            if x - candidate > gate:
                direction = 1.0
                candidate = x
            elif candidate - x > gate:
                direction = -1.0
                candidate = x
        elif (x - candidate) * direction > 0.0:
            candidate = x
        elif (candidate - x) * direction > gate:
            n, k = _add_turning_point(candidate, stack, n, out, k)
            direction = -direction
            candidate = x
    detector[_CANDIDATE] = candidate
    detector[_DIRECTION] = direction
    return n, out[:k], -1


@numba.njit(cache=True)
def _closing_cycles(stack, n, detector):
    """Cycles that ending the signal now would give: the last point, then the residue halves.

    Works on a copy; the caller's state is unchanged.
    """
    work = np.empty(n + 1)
    work[:n] = stack[:n]
    out = np.empty((2 * n + 2, 3))
    k = 0
    if detector[_DIRECTION] != 0.0:
        n, k = _add_turning_point(detector[_CANDIDATE], work, n, out, k)
    for i in range(n - 1):
        out[k, 0] = abs(work[i] - work[i + 1])
        out[k, 1] = 0.5 * (work[i] + work[i + 1])
        out[k, 2] = 0.5
        k += 1
    return out[:k]


@numba.njit(cache=True, inline='always')
def _add_reduced_point(value, points, n, out, k):
    """Append one turning point; take out, as full cycles into ``out``, the pairs it and the
    points before strictly enclose (the four-point rule)."""
    points[n] = value
    n += 1
    while n >= 4:
        inner = abs(points[n - 3] - points[n - 2])
        if not (inner < abs(points[n - 4] - points[n - 3])
                and inner < abs(points[n - 2] - points[n - 1])):
            break
        out[k, 0] = inner
        out[k, 1] = 0.5 * (points[n - 3] + points[n - 2])
        out[k, 2] = 1.0
        k += 1
        points[n - 3] = points[n - 1]
        n -= 2
    return n, k


@numba.njit(cache=True)
def _reduce(samples):
    """:func:`reduce_reversals` of finite samples: (cycles (k, 3), points left)."""
    points = np.empty(samples.size)
    out = np.empty((samples.size // 2 + 1, 3))
    if samples.size == 0:
        return out[:0], points[:0]
    n, k = _add_reduced_point(samples[0], points, 0, out, 0)
    # The turning-point detector of _count with gate 0.
    candidate = samples[0]
    direction = 0.0
    for i in range(1, samples.size):
        x = samples[i]
        if direction == 0.0:
            if x != candidate:
                direction = 1.0 if x > candidate else -1.0
                candidate = x
        elif (x - candidate) * direction > 0.0:
            candidate = x
        elif (candidate - x) * direction > 0.0:
            n, k = _add_reduced_point(candidate, points, n, out, k)
            direction = -direction
            candidate = x
    if direction != 0.0:
        # The last extreme, pending: the stream pushes it only once the signal moves back,
        # so the pairs it encloses close after the piece.
        points[n] = candidate
        n += 1
    return out[:k], points[:n]


def reduce_reversals(samples):
    """A piece of a signal as the cycles it closes wherever it stands, and what is left.

    The turning points of ``samples`` (the first sample, every reversal, the pending last
    extreme; gate 0) lose every pair (b, c) of consecutive points that their neighbours a
    and d strictly enclose, ``|b - c| < |a - b|`` and ``|b - c| < |c - d|`` (the four-point
    rule), as a full cycle, until none is left. Whatever signal comes before and after the
    piece, ASTM E1049 5.4.4 closes each such pair as that same full cycle, and counting the
    points left in the piece's place gives exactly the other cycles and the same residue:
    when d arrives, b and c are the top of the stack above at least one point no closer than
    a (the rule never discards a point it encloses), so X > Y closes them whole and what
    stays is what pushing d in their place gives. The first point is never taken out and
    the pending last extreme closes nothing (the stream pushes it only once the signal moves
    back, after the piece): the first may be no turning point of the whole signal, but then
    the true one lies farther out and encloses the pair all the more. So a long signal counts in
    independent pieces: ``StreamingRainflow().push`` of each piece's points in order, plus
    the pieces' cycles, equals the stream of the whole (`g25_fatigue.miner.SeriesCounts`).

    Parameters
    ----------
    samples : array_like
        Stress samples (Pa), one-dimensional, finite.

    Returns
    -------
    cycles : ndarray, shape (k, 3)
        The full cycles taken out, rows ``[range_pa, mean_pa, 1.0]``.
    points : ndarray, shape (m,)
        The points left (Pa), in signal order: a converging-diverging residue, typically a
        few dozen points however long the piece.

    Raises
    ------
    ValueError
        If a sample is NaN or infinite, naming its index.

    Examples
    --------
    >>> cycles, points = reduce_reversals([0, 5, 1, 4, 2, 6, -3])
    >>> cycles[:, 0].tolist(), points.tolist()
    ([2.0, 4.0], [0.0, 6.0, -3.0])
    """
    samples = np.asarray(samples, dtype=np.float64)
    if samples.ndim != 1:
        raise ValueError(f'samples must be one-dimensional, got shape {samples.shape}')
    bad = np.flatnonzero(~np.isfinite(samples))
    if bad.size:
        raise ValueError(f'sample {bad[0]} is not finite ({samples[bad[0]]})')
    return _reduce(samples)


class StreamingRainflow:
    """ASTM E1049-85 5.4.4 rainflow counting of a signal fed in chunks of any size.

    ``push`` returns exactly the cycles that counting the whole signal at once closes by
    then, whatever the chunking; ``close`` returns the rest (ASTM step 6).

    Parameters
    ----------
    hysteresis_pa : float
        Gate (Pa): a reversal is accepted only once the signal has moved back from it by more
        than this; smaller excursions are dropped as sensor noise. The first move must also
        exceed it, measured from the first sample. 0 (default) keeps every reversal.
    """

    def __init__(self, hysteresis_pa=0.0):
        hysteresis_pa = float(hysteresis_pa)
        if not (np.isfinite(hysteresis_pa) and hysteresis_pa >= 0.0):
            raise ValueError(f'hysteresis gate must be finite and >= 0 Pa, got {hysteresis_pa}')
        self.hysteresis_pa = hysteresis_pa
        self._reset()

    def _reset(self):
        self._stack = np.empty(64)
        self._height = 0
        self._detector = np.zeros(3)

    def push(self, samples):
        """Feed the next samples (Pa); return the cycles they close as an (n, 3) array.

        Raises
        ------
        ValueError
            If a sample is NaN or infinite, naming its index in ``samples``; the counter's
            state is then unchanged.
        """
        samples = np.asarray(samples, dtype=np.float64)
        if samples.ndim != 1:
            raise ValueError(f'samples must be one-dimensional, got shape {samples.shape}')
        needed = self._height + samples.size + 1
        if needed > self._stack.size:
            grown = np.empty(2 * needed)
            grown[:self._height] = self._stack[:self._height]
            self._stack = grown
        height, cycles, bad = _count(samples, self._stack, self._height, self._detector,
                                     self.hysteresis_pa)
        if bad >= 0:
            raise ValueError(f'sample {bad} is not finite ({samples[bad]})')
        self._height = height
        return cycles

    def residue_cycles(self):
        """The half cycles (and any cycles the last sample closes) if the signal ended now.

        The state is unchanged: use this to report the open residue while carrying it on.
        """
        return _closing_cycles(self._stack, self._height, self._detector)

    def close(self):
        """End the signal: return the cycles it still holds (ASTM 5.4.4 step 6).

        The last sample is taken as a turning point and the residue is counted as half
        cycles; the counter is then empty, ready for a new signal.
        """
        cycles = self.residue_cycles()
        self._reset()
        return cycles

    @property
    def residue(self):
        """Turning points not yet closed (Pa): the stack, then the pending last extreme."""
        points = self._stack[:self._height].copy()
        if self._detector[_DIRECTION] != 0.0:
            points = np.append(points, self._detector[_CANDIDATE])
        return points

    def state(self):
        """The counter's whole state as plain JSON-able values; :meth:`from_state` inverts."""
        return {
            'hysteresis_pa': self.hysteresis_pa,
            'stack': self._stack[:self._height].tolist(),
            'candidate': float(self._detector[_CANDIDATE]),
            'direction': int(self._detector[_DIRECTION]),
            'started': bool(self._detector[_STARTED]),
        }

    @classmethod
    def from_state(cls, state):
        """Rebuild a counter from :meth:`state` output.

        Raises
        ------
        ValueError
            If the state is malformed (non-finite values, a direction other than -1, 0, 1).
        """
        counter = cls(state['hysteresis_pa'])
        stack = np.asarray(state['stack'], dtype=np.float64)
        candidate = float(state['candidate'])
        direction = int(state['direction'])
        if stack.ndim != 1 or not np.all(np.isfinite(stack)) or not np.isfinite(candidate) \
                or direction not in (-1, 0, 1):
            raise ValueError('malformed rainflow state')
        counter._stack = np.empty(max(64, 2 * stack.size))
        counter._stack[:stack.size] = stack
        counter._height = stack.size
        counter._detector[:] = (candidate, direction, float(bool(state['started'])))
        return counter


def rainflow_cycles(signal, hysteresis_pa=0.0):
    """Rainflow cycles of a whole signal, residue counted as half cycles (ASTM E1049 5.4.4).

    Parameters
    ----------
    signal : array_like
        Stress samples (Pa), one-dimensional, finite.
    hysteresis_pa : float
        Reversal gate (Pa), as :class:`StreamingRainflow`.

    Returns
    -------
    ndarray, shape (n, 3)
        Rows ``[range_pa, mean_pa, count]`` in the order the cycles close.

    Examples
    --------
    The ASTM E1049 example of thesis Table D.1:

    >>> rainflow_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2])[:, [0, 2]].tolist()
    [[3.0, 0.5], [4.0, 0.5], [4.0, 1.0], [8.0, 0.5], [9.0, 0.5], [8.0, 0.5], [6.0, 0.5]]
    """
    counter = StreamingRainflow(hysteresis_pa)
    closed = counter.push(signal)
    return np.concatenate((closed, counter.close()))
