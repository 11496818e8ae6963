"""Online Palmgren-Miner damage at the four chord hot spots of a section.

The hot spots are the chord corners of the section, where the two bending stresses add:
sigma_c = +/- sigma_x +/- sigma_z (thesis eq. 5.1 in each bending plane; x lateral, z
vertical). Each hot spot has its own streaming rainflow counter (ASTM E1049-85 5.4.4) and its
damage D = sum(n_i / N_i) (thesis eq. 5.4) on the chosen S-N curve; the governing hot spot is
the one with the most damage. Damage counts closed cycles only; the open residue is reported
apart (:attr:`MinerAccumulator.residue_damage`) and carried on.

Coverage: the stamp time from the first to the last sample is either covered or a gap. A gap
is an interval between consecutive samples longer than ``max_gap_s`` (the samples stopped),
or the interval from the last sample of a restored state to the first sample pushed after it
(the process was down, and samples after its last checkpoint were lost). Nothing was counted
in a gap, so it is not calm either: the damage rate, and with it the remaining life, is taken
over the covered time only.

Counting in pieces: :class:`SeriesCounts` holds what a piece of the series (a bag) adds,
computed alone (on another core, another day); :meth:`MinerAccumulator.merge` of the pieces
in time order gives the accumulator that pushing the whole series gives, residue and
coverage included (the rainflow residue carried from piece to piece,
:func:`g25_fatigue.rainflow.reduce_reversals`).
"""
from dataclasses import dataclass
import math

import numpy as np

from g25_fatigue.rainflow import StreamingRainflow, reduce_reversals
from g25_fatigue.sn_curve import curve_from_dict

HOT_SPOTS = ('+x+z', '+x-z', '-x+z', '-x-z')
"""Chord corners, named by the signs of sigma_x and sigma_z in sigma_c."""
_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
SECONDS_PER_YEAR = 365.25 * 86400.0
"""Julian year (s), the year of the remaining life."""
GAPS_KEPT = 100
"""Most recent gaps kept by their stamps (all are in ``gap_s`` and ``gap_count``): an
always-on node with a flaky input must not grow its state file without bound."""


def hot_spot_stresses(sigma_x_pa, sigma_z_pa):
    """Chord-corner stresses sigma_c = +/- sigma_x +/- sigma_z (Pa), one row per hot spot.

    Parameters
    ----------
    sigma_x_pa, sigma_z_pa : ndarray, shape (n,)
        Outer-fibre bending stresses from lateral (x) and vertical (z) bending (Pa).

    Returns
    -------
    ndarray, shape (4, n)
        Rows in the order of :data:`HOT_SPOTS`.
    """
    return _SIGNS[:, :1] * sigma_x_pa + _SIGNS[:, 1:] * sigma_z_pa


def gaps(time_s, max_gap_s, last_time_s=None):
    """The coverage rule: which intervals between samples are gaps.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Sample times (s), non-decreasing.
    max_gap_s : float
        A longer interval (s) is a gap.
    last_time_s : float or None
        Time of the sample before the first (s); None: no interval before the first.

    Returns
    -------
    gap : bool ndarray, shape (n,)
        Whether the interval ending at each sample is a gap.
    intervals : ndarray, shape (n,)
        The intervals ending at each sample (s); 0 for the first without ``last_time_s``.
    """
    previous = time_s[:1] if last_time_s is None else np.array([last_time_s])
    intervals = np.diff(np.concatenate([previous, time_s]))
    return intervals > max_gap_s, intervals


def _as_series(name, values):
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f'{name} must be one-dimensional, got shape {array.shape}')
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ValueError(f'{name}[{bad[0]}] is not finite ({array[bad[0]]})')
    return array


def _checked_series(time_s, sigma_x_pa, sigma_z_pa):
    """(t, sigma_x, sigma_z) as float arrays, checked: finite (:func:`_as_series`), of one
    length, time not going backwards; else ValueError naming the array and index."""
    t = _as_series('time_s', time_s)
    sigma_x = _as_series('sigma_x_pa', sigma_x_pa)
    sigma_z = _as_series('sigma_z_pa', sigma_z_pa)
    if not t.size == sigma_x.size == sigma_z.size:
        raise ValueError(f'time_s, sigma_x_pa and sigma_z_pa differ in length '
                         f'({t.size}, {sigma_x.size}, {sigma_z.size})')
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        raise ValueError(f'time goes backwards at time_s[{back[0] + 1}] '
                         f'({t[back[0] + 1]} s after {t[back[0]]} s)')
    return t, sigma_x, sigma_z


@dataclass
class SeriesCounts:
    """What a piece of a base-stress series adds to a :class:`MinerAccumulator`, to be merged
    (:meth:`MinerAccumulator.merge`) with the pieces before and after it.

    Attributes
    ----------
    curve : dict
        The S-N curve the damage is on (``SNCurve.to_dict()``).
    max_gap_s : float
        The gap rule's limit (s).
    samples : int
        Samples in the piece.
    start_time_s, last_time_s : float or None
        Times of its first and last sample (s); None without samples.
    gap_s, gap_count : float, int
        Stamp time (s) and number of the gaps inside the piece (:func:`gaps`).
    gaps : list of [from_s, to_s]
        Its last :data:`GAPS_KEPT` gaps.
    damage, cycles : list of float
        Per hot spot, the damage and cycles of the full cycles the piece closes wherever it
        stands (:func:`~g25_fatigue.rainflow.reduce_reversals`).
    points : list of list of float
        Per hot spot, the turning points left (Pa), which the merge counts after the residue
        of the pieces before.
    """

    curve: dict
    max_gap_s: float
    samples: int
    start_time_s: float
    last_time_s: float
    gap_s: float
    gap_count: int
    gaps: list
    damage: list
    cycles: list
    points: list

    @classmethod
    def of(cls, curve, time_s, sigma_x_pa, sigma_z_pa, max_gap_s=5.0):
        """Count one piece of a series, as :meth:`MinerAccumulator.push` takes it (gate 0).

        Parameters
        ----------
        curve : g25_fatigue.sn_curve.SNCurve
        time_s : array_like, shape (n,)
            Sample times (s), non-decreasing.
        sigma_x_pa, sigma_z_pa : array_like, shape (n,)
            Base-section bending stresses (Pa).
        max_gap_s : float
            A longer interval between samples (s) is a gap.

        Raises
        ------
        ValueError
            As :meth:`MinerAccumulator.push`.
        """
        t, sigma_x, sigma_z = _checked_series(time_s, sigma_x_pa, sigma_z_pa)
        with np.errstate(over='ignore'):
            corners = hot_spot_stresses(sigma_x, sigma_z)
        if not np.all(np.isfinite(corners)):
            raise ValueError('sigma_x_pa + sigma_z_pa overflows')
        gap, intervals = gaps(t, max_gap_s)
        damage, cycles, points = [], [], []
        for corner in corners:
            closed, left = reduce_reversals(corner)
            damage.append(float(curve.damage(closed[:, 0], closed[:, 2])))
            cycles.append(float(closed[:, 2].sum()))
            points.append(left.tolist())
        ends = np.flatnonzero(gap)[-GAPS_KEPT:]
        return cls(curve.to_dict(), float(max_gap_s), int(t.size),
                   float(t[0]) if t.size else None, float(t[-1]) if t.size else None,
                   float(intervals[gap].sum()), int(gap.sum()),
                   [[float(t[i] - intervals[i]), float(t[i])] for i in ends],
                   damage, cycles, points)

    def to_dict(self):
        """JSON-able values; ``SeriesCounts(**d)`` inverts (floats by ``repr``, exactly)."""
        return dict(self.__dict__)


class MinerAccumulator:
    """Damage, cycles and remaining life at the four chord hot spots, fed in chunks.

    Parameters
    ----------
    curve : g25_fatigue.sn_curve.SNCurve
        S-N curve with its SCF, thickness correction and DFF.
    hysteresis_pa : float
        Rainflow reversal gate (Pa), see :class:`~g25_fatigue.rainflow.StreamingRainflow`.
    max_gap_s : float
        A longer interval between samples (s) is a gap, not covered time (the simulator's
        ``max_gap_s``: a longer one also ends its record).
    """

    def __init__(self, curve, hysteresis_pa=0.0, max_gap_s=5.0):
        if not max_gap_s > 0:
            raise ValueError(f'max_gap_s must be > 0 s, got {max_gap_s}')
        self.curve = curve
        self.max_gap_s = float(max_gap_s)
        self._counters = [StreamingRainflow(hysteresis_pa) for _ in HOT_SPOTS]
        self._damage = np.zeros(len(HOT_SPOTS))
        self._cycles = np.zeros(len(HOT_SPOTS))
        self.samples = 0
        """Samples accumulated so far."""
        self.start_time_s = None
        """Time of the first sample (s), None before any."""
        self.last_time_s = None
        """Time of the last sample (s), None before any."""
        self.gap_s = 0.0
        """Stamp time in gaps (s), see the module docstring."""
        self.gap_count = 0
        self.gaps = []
        """The last :data:`GAPS_KEPT` gaps as ``[from_s, to_s]``."""
        self._resumed = False
        """Restored from a state: the interval to the next sample is a gap (downtime)."""

    @property
    def hysteresis_pa(self):
        """Rainflow reversal gate (Pa)."""
        return self._counters[0].hysteresis_pa

    def push(self, time_s, sigma_x_pa, sigma_z_pa):
        """Accumulate a chunk of samples.

        Parameters
        ----------
        time_s : array_like, shape (n,)
            Sample times (s), non-decreasing, not before the last sample already pushed.
        sigma_x_pa, sigma_z_pa : array_like, shape (n,)
            Base-section bending stresses (Pa): x from lateral, z from vertical bending.

        Raises
        ------
        ValueError
            On a NaN or infinite value, arrays of different lengths or time going backwards;
            the message names the array and index, and the accumulator is left unchanged.
        """
        t, sigma_x, sigma_z = _checked_series(time_s, sigma_x_pa, sigma_z_pa)
        if t.size == 0:
            return
        if self.last_time_s is not None and t[0] < self.last_time_s:
            raise ValueError(f'time goes backwards at time_s[0] ({t[0]} s after the last '
                             f'sample at {self.last_time_s} s)')
        with np.errstate(over='ignore'):
            corners = hot_spot_stresses(sigma_x, sigma_z)
        if not np.all(np.isfinite(corners)):
            raise ValueError('sigma_x_pa + sigma_z_pa overflows')
        gap, intervals = gaps(t, self.max_gap_s, self.last_time_s)
        gap[0] |= self._resumed
        for index in np.flatnonzero(gap):
            self.gaps.append([float(t[index] - intervals[index]), float(t[index])])
        del self.gaps[:-GAPS_KEPT]
        self.gap_s += float(intervals[gap].sum())
        self.gap_count += int(gap.sum())
        self._resumed = False
        for i, counter in enumerate(self._counters):
            cycles = counter.push(corners[i])
            self._damage[i] += self.curve.damage(cycles[:, 0], cycles[:, 2])
            self._cycles[i] += cycles[:, 2].sum()
        self.samples += t.size
        if self.start_time_s is None:
            self.start_time_s = float(t[0])
        self.last_time_s = float(t[-1])

    def merge(self, counts):
        """Add a piece of the series counted apart (:class:`SeriesCounts`), the one after the
        samples already accumulated: the result is that of pushing its samples.

        The interval from the last sample to the piece's first is a gap when longer than
        ``max_gap_s`` (or after a restore), as in :meth:`push`; the piece's turning points
        are counted on this accumulator's rainflow residue.

        Raises
        ------
        ValueError
            If the piece is on another S-N curve or gap limit, this accumulator has a
            hysteresis gate (the pieces are reduced at gate 0), or the piece starts before
            the last sample; the accumulator is left unchanged.
        """
        if counts.curve != self.curve.to_dict() or counts.max_gap_s != self.max_gap_s:
            raise ValueError(f'counts on S-N curve {counts.curve} and max_gap_s '
                             f'{counts.max_gap_s} s merged into an accumulator on '
                             f'{self.curve.to_dict()} and {self.max_gap_s} s')
        if self.hysteresis_pa != 0.0:
            raise ValueError('counts reduced at gate 0 merged into an accumulator with a '
                             f'hysteresis gate of {self.hysteresis_pa} Pa')
        if not counts.samples:
            return
        first = counts.start_time_s
        if self.last_time_s is not None and first < self.last_time_s:
            raise ValueError(f'time goes backwards: counts from {first} s merged after the '
                             f'last sample at {self.last_time_s} s')
        gap, intervals = gaps(np.array([first]), self.max_gap_s, self.last_time_s)
        if gap[0] or self._resumed:
            self.gaps.append([float(first - intervals[0]), float(first)])
            self.gap_s += float(intervals[0])
            self.gap_count += 1
        self.gaps.extend([list(g) for g in counts.gaps])
        del self.gaps[:-GAPS_KEPT]
        self.gap_s += counts.gap_s
        self.gap_count += counts.gap_count
        self._resumed = False
        for i, counter in enumerate(self._counters):
            cycles = counter.push(counts.points[i])
            self._damage[i] += counts.damage[i] + self.curve.damage(cycles[:, 0], cycles[:, 2])
            self._cycles[i] += counts.cycles[i] + cycles[:, 2].sum()
        self.samples += counts.samples
        if self.start_time_s is None:
            self.start_time_s = float(first)
        self.last_time_s = float(counts.last_time_s)

    @property
    def damage(self):
        """Miner damage per hot spot (closed cycles), in the order of :data:`HOT_SPOTS`."""
        return self._damage.copy()

    @property
    def cycles(self):
        """Counted cycles per hot spot (a half cycle counts 0.5)."""
        return self._cycles.copy()

    @property
    def governing_hot_spot(self):
        """Index into :data:`HOT_SPOTS` of the hot spot with the most damage."""
        return int(np.argmax(self._damage))

    @property
    def governing_damage(self):
        """Damage D of the governing hot spot (dimensionless)."""
        return float(self._damage.max())

    @property
    def residue_damage(self):
        """Damage per hot spot that closing the open residue now as half cycles would add."""
        return np.array([self.curve.damage(c[:, 0], c[:, 2])
                         for c in (counter.residue_cycles() for counter in self._counters)])

    @property
    def elapsed_s(self):
        """Time from the first to the last sample (s)."""
        if self.start_time_s is None:
            return 0.0
        return self.last_time_s - self.start_time_s

    @property
    def covered_s(self):
        """Stamp time covered by samples (s): elapsed time less the gaps."""
        return max(self.elapsed_s - self.gap_s, 0.0)

    @property
    def damage_rate_per_s(self):
        """Governing damage over covered time (1/s); 0 before any time is covered."""
        covered = self.covered_s
        return self.governing_damage / covered if covered > 0 else 0.0

    @property
    def life_exhausted(self):
        """Whether the governing damage has reached the design limit D = 1."""
        return self.governing_damage >= 1.0

    @property
    def remaining_life_years(self):
        """(1 - D) / rate in years at the rate over the covered time; +inf while the rate is
        0 (no damage yet), 0 once D >= 1 (never negative)."""
        if self.life_exhausted:
            return 0.0
        rate = self.damage_rate_per_s
        if rate == 0.0:
            return math.inf
        return (1.0 - self.governing_damage) / rate / SECONDS_PER_YEAR

    def remaining_cycles(self, damage_per_cycle):
        """Remaining operational cycles (1 - D) / d when one cycle does damage d (thesis eq. 5.7).

        Raises
        ------
        ValueError
            If ``damage_per_cycle`` is not finite and positive.
        """
        d = float(damage_per_cycle)
        if not (math.isfinite(d) and d > 0):
            raise ValueError(f'damage per cycle must be finite and > 0, got {damage_per_cycle}')
        return max(1.0 - self.governing_damage, 0.0) / d

    def state(self):
        """The whole state as JSON-able values; :meth:`from_state` inverts it exactly."""
        return {
            'curve': self.curve.to_dict(),
            'hot_spots': list(HOT_SPOTS),
            'damage': self._damage.tolist(),
            'cycles': self._cycles.tolist(),
            'samples': self.samples,
            'start_time_s': self.start_time_s,
            'last_time_s': self.last_time_s,
            'gap_s': self.gap_s,
            'gap_count': self.gap_count,
            'gaps': [list(g) for g in self.gaps],
            'rainflow': [counter.state() for counter in self._counters],
        }

    @classmethod
    def from_state(cls, state, max_gap_s=5.0):
        """Rebuild an accumulator from :meth:`state` output; the interval to the next sample
        pushed is a gap (the time the process was down). A state without coverage fields (an
        older file) is taken as having no gaps.

        Raises
        ------
        ValueError, KeyError, TypeError
            If the state is malformed.
        """
        accumulator = cls(curve_from_dict(state['curve']), state['rainflow'][0]['hysteresis_pa'],
                          max_gap_s)
        damage = np.asarray(state['damage'], dtype=np.float64)
        cycles = np.asarray(state['cycles'], dtype=np.float64)
        if list(state['hot_spots']) != list(HOT_SPOTS) or damage.shape != (len(HOT_SPOTS),) \
                or cycles.shape != damage.shape or len(state['rainflow']) != len(HOT_SPOTS) \
                or not np.all(np.isfinite(damage) & (damage >= 0)):
            raise ValueError('malformed accumulator state')
        accumulator._damage = damage
        accumulator._cycles = cycles
        accumulator._counters = [StreamingRainflow.from_state(s) for s in state['rainflow']]
        accumulator.samples = int(state['samples'])
        times = (state['start_time_s'], state['last_time_s'])
        if (times[0] is None) != (times[1] is None) \
                or (times[0] is None) != (accumulator.samples == 0):
            raise ValueError('malformed accumulator state')
        if times[0] is not None:
            accumulator.start_time_s, accumulator.last_time_s = float(times[0]), float(times[1])
        accumulator.gap_s = float(state.get('gap_s', 0.0))
        accumulator.gap_count = int(state.get('gap_count', 0))
        accumulator.gaps = [[float(a), float(b)] for a, b in state.get('gaps', [])]
        if not (math.isfinite(accumulator.gap_s) and accumulator.gap_s >= 0.0) \
                or accumulator.gap_count < len(accumulator.gaps):
            raise ValueError('malformed accumulator state (coverage)')
        accumulator._resumed = accumulator.samples > 0
        return accumulator
