"""The simulator node's inference of deck samples lost on the way (``SampleGaps``), against
stamps whose lost samples are known: a 200 Hz IMU with the sampling-time jitter of
``g25_io.seatrial`` (Gaussian, 10 % of the period, clipped at 40 %)."""
import numpy as np
import pytest

from g25_monitor.nodes.sample_gaps import SampleGaps

PERIOD_NS = 5_000_000


def jittered(n, jitter, seed):
    rng = np.random.default_rng(seed)
    grid = 1_717_243_200_000_000_000 + np.arange(n, dtype=np.int64) * PERIOD_NS
    return grid + (np.clip(rng.normal(0.0, jitter, n), -0.4, 0.4) * PERIOD_NS).astype(np.int64)


def count(stamps, record_starts=()):
    gaps = SampleGaps()
    for i, stamp in enumerate(stamps.tolist()):
        gaps.add(stamp, i == 0 or i in record_starts)
    return gaps.dropped


@pytest.mark.parametrize('seed', range(3))
def test_jitter_alone_loses_nothing_and_every_lost_sample_is_counted(seed):
    stamps = jittered(24_000, 0.1, seed)
    # The interval rule (k periods: k - 1 lost) takes jitter for losses here.
    intervals = np.diff(stamps) / PERIOD_NS
    assert np.sum(np.maximum(np.round(intervals) - 1, 0)) > 0
    assert count(stamps) == 0
    rng = np.random.default_rng(100 + seed)
    lost = rng.choice(np.arange(30, stamps.size - 1), 600, replace=False)
    lost = np.concatenate([lost, np.arange(5000, 5040)])  # and a run of 40 at once
    kept = np.delete(stamps, np.unique(lost))
    assert count(kept) == np.unique(lost).size


def test_a_record_start_is_not_a_loss():
    stamps = jittered(4_000, 0.1, 7)
    stamps[2000:] += 7_000_000_000  # a 7 s gap: the stream rule's, not lost samples
    assert count(stamps, record_starts={2000}) == 0
    # Two in a row among the first 20 of the new record (a 3-period interval: unmistakable;
    # one alone there is not told from jitter), and three after those.
    lost = np.delete(stamps, [2005, 2006, 2030, 2031, 2040])
    assert count(lost, record_starts={2000}) == 5
