"""Input samples lost on the way, inferred from the stamps (DDS drops a sample when a
queue is full: a best-effort deck sample, or any sample of a node that falls behind its
inputs): the simulator node counts its deck input's, the fatigue node its base stress's."""
import collections

import numpy as np


def nominal_period(intervals_ns):
    """The period (ns) of stamp intervals that are each about a whole number of periods,
    more than one where samples were lost. Not their median: in a burst that overran the
    queue most intervals are several periods (their median was 10 periods in one of 5,000
    deck samples), but a low quantile falls on single periods; the median of each interval
    over its number of periods is then the period (twice: against jitter)."""
    intervals = np.sort(np.asarray(intervals_ns, dtype=float))
    period = intervals[(intervals.size - 1) // 10]
    middle = (intervals.size - 1) // 2
    for _ in range(2):
        ratios = intervals / np.maximum(np.rint(intervals / period), 1.0)
        period = np.partition(ratios, middle)[middle]
    return period


def young_grid_indices(stamps_ns):
    """Grid indices (from 0) of the first stamps of a record: each interval is its number of
    :func:`nominal_period` (refined by a least-squares fit of the stamps to the indices). On
    an exact grid (the intervals within 2 % of whole periods) every step skipped is a lost
    sample; where the stamps jitter, one lost sample is not told from jitter among so few,
    and only an interval of more than 2.5 periods counts, as the whole periods it spans."""
    t = (np.asarray(stamps_ns, np.int64) - stamps_ns[0]).astype(float)
    if t.size < 3:  # one interval alone: its number of periods is unknown yet
        return np.arange(t.size)
    intervals = np.diff(t)
    period = nominal_period(intervals)
    for _ in range(2):
        ratios = intervals / period
        steps = np.maximum(np.rint(ratios), 1.0)
        if np.median(np.abs(ratios - steps)) > 0.02:  # jitter
            steps = np.where(ratios > 2.5, steps, 1.0)
        indices = np.concatenate([[0.0], np.cumsum(steps)])
        period = np.polyfit(indices, t, 1)[0]
    return indices.astype(np.int64)


class SampleGaps:
    """Samples of one input lost on the way (DDS drops a sample when a queue is full),
    inferred from the stamps of one record.

    An IMU (and the simulator, one output per deck sample) samples on its own clock's grid and its stamps jitter about it. The grid period
    is the span of the last ``window`` samples over the grid steps between them (jitter
    enters only through the two ends); the grid point of the last sample is the mean, over
    the last ``phase_samples``, of their stamps moved along the grid to it, so that its own
    jitter is averaged out. A new sample's grid index is the grid point nearest its stamp,
    and every index skipped is a sample lost. Single intervals would not do: two samples
    jittered 0.3 of a period apart make an interval of 1.6 periods, a lost sample by the
    interval rule (about 2 in 10,000 intervals at the 10 % jitter of a MEMS IMU). While a
    record has fewer than ``first`` samples, the indices of all of them are found again
    from their stamps with each new one (:func:`young_grid_indices`): a burst that overruns
    the queue as a record starts (the period then unknown, the intervals mostly several
    periods) is counted too.
    """

    def __init__(self, window=200, first=20, phase_samples=8):
        self.first, self.phase_samples = first, phase_samples
        self.dropped = 0
        self._before_record = 0
        """Samples lost before the current record."""
        self.samples = collections.deque(maxlen=window)
        """(stamp ns, grid index) of the last samples of the record, oldest first."""

    def add(self, stamp_ns, new_record):
        """Count the sample stamped ``stamp_ns`` (int ns); ``new_record``: it begins one
        (the intervals across a record start are gaps, which the stream rule counts)."""
        if new_record:
            self.samples.clear()
            self._before_record = self.dropped
            index = 0
        elif len(self.samples) < self.first:  # a young record: every index again
            stamps = np.array([stamp for stamp, _ in self.samples] + [stamp_ns], np.int64)
            indices = young_grid_indices(stamps)
            self.samples.clear()
            self.samples.extend(zip(stamps.tolist(), indices.tolist()))
            self.dropped = self._before_record + int(indices[-1]) - (stamps.size - 1)
            return
        else:
            steps = self._steps(stamp_ns)
            index = self.samples[-1][1] + steps
            self.dropped += steps - 1
        self.samples.append((stamp_ns, index))

    def _steps(self, stamp_ns):
        """Grid steps from the last sample to one stamped ``stamp_ns``, at least 1."""
        (first_stamp, first_index), (last_stamp, last_index) = self.samples[0], self.samples[-1]
        if last_index == first_index:
            return 1
        period = (last_stamp - first_stamp) / (last_index - first_index)
        recent = [self.samples[-k] for k in range(1, self.phase_samples + 1)]
        phase = sum((stamp - last_stamp) - (index - last_index) * period
                    for stamp, index in recent) / len(recent)
        return max(1, round((stamp_ns - last_stamp - phase) / period))
