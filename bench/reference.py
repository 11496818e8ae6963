"""The speed bound of a modal simulator of this size, as a baseline the benches run in process.

A bank of 20 second-order modal filters (``scipy.signal.lfilter``, the modes of both planes
as independent single-degree-of-freedom oscillators) driven by one input at 200 Hz: the
least work a modal simulator of the gangway does per sample, with none of its coupling,
drives, loads or outputs. Its real-time factor bounds what the simulator can reach.
"""
import time

import numpy as np
import scipy.signal

RATE_HZ = 200.0


def modal_filter_bank_rate(seconds=3600.0, modes=20, damping=0.02, seed=0):
    """Simulated seconds per wall second (best of three) of ``modes`` discretized oscillators
    (1 to 20 Hz, ``damping`` of critical) filtering ``seconds`` of 200 Hz noise."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=int(seconds * RATE_HZ))
    filters = []
    for f in np.linspace(1.0, 20.0, modes):
        w = 2 * np.pi * f
        filters.append(scipy.signal.cont2discrete(
            ([1.0], [1.0, 2 * damping * w, w * w]), 1 / RATE_HZ, method='bilinear')[:2])
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        for b, a in filters:
            scipy.signal.lfilter(np.ravel(b), a, u)
        best = min(best, time.perf_counter() - start)
    return seconds / best


if __name__ == '__main__':
    print(f'modal filter bank (20 modes, 200 Hz): {modal_filter_bank_rate():.0f}x real time')
