"""Online Miner damage at the chord hot spots (g25_fatigue.miner)."""
import json
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from g25_fatigue.miner import (HOT_SPOTS, SECONDS_PER_YEAR, MinerAccumulator, SeriesCounts,
                               hot_spot_stresses)
from g25_fatigue.rainflow import rainflow_cycles
from g25_fatigue.sn_curve import parse_sn_curve

CURVE = parse_sn_curve('D')


def random_history(seed, n=400, dt=0.05):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    return t, 60e6 * rng.standard_normal(n), 40e6 * rng.standard_normal(n)


def fed(accumulator, history, cuts):
    """Push ``history`` in the pieces ``cuts`` makes; return the damage after each push."""
    t, sx, sz = history
    cuts = sorted(c % (t.size + 1) for c in cuts)
    seen = []
    for piece in zip(np.split(t, cuts), np.split(sx, cuts), np.split(sz, cuts)):
        accumulator.push(*piece)
        seen.append(accumulator.damage)
    return seen


def test_hot_spots_are_the_four_chord_corners():
    corners = hot_spot_stresses(np.array([1.0, 2.0]), np.array([10.0, 20.0]))
    assert HOT_SPOTS == ('+x+z', '+x-z', '-x+z', '-x-z')
    assert corners.tolist() == [[11.0, 22.0], [-9.0, -18.0], [9.0, 18.0], [-11.0, -22.0]]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 500), max_size=10))
def test_damage_per_hot_spot_is_that_of_the_batch_count(seed, cuts):
    history = random_history(seed)
    accumulator = MinerAccumulator(CURVE)
    fed(accumulator, history, cuts)
    corners = hot_spot_stresses(history[1], history[2])
    for i, corner in enumerate(corners):
        cycles = rainflow_cycles(corner)
        whole = CURVE.damage(cycles[:, 0], cycles[:, 2])
        closed = accumulator.damage[i]
        assert closed + accumulator.residue_damage[i] == pytest.approx(whole, rel=1e-12)
    assert accumulator.governing_damage == accumulator.damage.max()
    assert accumulator.damage[accumulator.governing_hot_spot] == accumulator.governing_damage


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 500), max_size=15))
def test_damage_never_decreases(seed, cuts):
    seen = fed(MinerAccumulator(CURVE), random_history(seed), cuts)
    assert all(np.all(b >= a) for a, b in zip(seen, seen[1:]))


def test_constant_amplitude_cycles_give_n_s_to_the_m_over_a():
    # sigma_x alone, 2n ranges S = 120 MPa: every corner sees n cycles of S. With X = Y each
    # new turning point closes half a cycle with the start point (ASTM 5.4.4 (c)); the last
    # sample is still pending, so n - 1 are closed and the last range is in the residue.
    n, s = 1000, 120e6
    sx = np.append(np.tile([-s / 2, s / 2], n), -s / 2)
    accumulator = MinerAccumulator(CURVE)
    accumulator.push(np.arange(sx.size) * 0.1, sx, np.zeros_like(sx))
    per_cycle = (s / 1e6) ** 3 / 10 ** 12.164   # D in air, S above the knee: m = 3
    np.testing.assert_allclose(accumulator.damage, (n - 1) * per_cycle, rtol=1e-12)
    np.testing.assert_allclose(accumulator.damage + accumulator.residue_damage, n * per_cycle,
                               rtol=1e-12)
    np.testing.assert_array_equal(accumulator.cycles, n - 1)


def test_remaining_life_and_cycles():
    accumulator = MinerAccumulator(CURVE)
    assert accumulator.remaining_life_years == math.inf
    accumulator.push([0.0, 5.0], [1e6, 1e6], [0.0, 0.0])     # no cycle yet
    assert accumulator.remaining_life_years == math.inf
    sx = np.tile([-60e6, 60e6], 50)
    t = 10.0 + np.arange(sx.size) * 2.0
    accumulator.push(t, sx, np.zeros_like(sx))
    d = accumulator.governing_damage
    assert d > 0 and accumulator.elapsed_s == t[-1]
    rate = d / t[-1]
    assert accumulator.damage_rate_per_s == rate
    assert accumulator.remaining_life_years == (1 - d) / rate / SECONDS_PER_YEAR
    assert accumulator.remaining_cycles(1e-6) == (1 - d) / 1e-6
    with pytest.raises(ValueError, match='damage per cycle'):
        accumulator.remaining_cycles(0.0)


def _bad_pushes():
    t, sx, sz = np.array([1.0, 2.0, 3.0]), np.array([1e6, 2e6, 3e6]), np.zeros(3)
    yield 'sigma_x_pa\\[1\\] is not finite', (t, np.array([1e6, np.nan, 0.0]), sz)
    yield 'sigma_z_pa\\[2\\] is not finite', (t, sx, np.array([0.0, 0.0, np.inf]))
    yield 'time_s\\[0\\] is not finite', (np.array([-np.inf, 2.0, 3.0]), sx, sz)
    yield 'time goes backwards at time_s\\[2\\]', (np.array([1.0, 3.0, 2.0]), sx, sz)
    yield 'time goes backwards at time_s\\[0\\]', (np.array([0.5, 2.0, 3.0]), sx, sz)
    yield 'differ in length', (t, sx[:2], sz)
    yield 'overflows', (t, np.full(3, 1e308), np.full(3, 1e308))


@pytest.mark.parametrize('message, arrays', list(_bad_pushes()))
def test_bad_samples_are_refused_with_no_change_of_state(message, arrays):
    accumulator = MinerAccumulator(CURVE)
    accumulator.push([0.0, 0.5, 1.0], [0.0, 80e6, -80e6], [0.0, 10e6, 0.0])
    before = json.dumps(accumulator.state())
    with pytest.raises(ValueError, match=message):
        accumulator.push(*arrays)
    assert json.dumps(accumulator.state()) == before


def test_state_restores_mid_stream_exactly():
    t, sx, sz = random_history(7)
    whole = MinerAccumulator(CURVE, hysteresis_pa=1e6)
    whole.push(t, sx, sz)
    first = MinerAccumulator(CURVE, hysteresis_pa=1e6)
    first.push(t[:123], sx[:123], sz[:123])
    restored = MinerAccumulator.from_state(json.loads(json.dumps(first.state())))
    restored.push(t[123:], sx[123:], sz[123:])
    assert restored.hysteresis_pa == 1e6
    np.testing.assert_allclose(restored.damage, whole.damage, rtol=1e-12)
    assert restored.samples == whole.samples and restored.elapsed_s == whole.elapsed_s
    np.testing.assert_array_equal(restored.cycles, whole.cycles)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 3000), max_size=8),
       st.lists(st.integers(0, 2999), max_size=4))
def test_pieces_counted_apart_merge_into_the_whole_stream(seed, cuts, gaps_at):
    t, sx, sz = random_history(seed, n=3000)
    for i in gaps_at:  # deck gaps (7 s > max_gap_s), maybe at a seam
        t[i:] += 7.0
    whole = MinerAccumulator(CURVE)
    fed(whole, (t, sx, sz), [c + 50 for c in range(0, 3000, 50)])
    merged = MinerAccumulator(CURVE)
    for piece in np.split(np.arange(t.size), sorted(cuts)):
        counts = SeriesCounts.of(CURVE, t[piece], sx[piece], sz[piece])
        merged.merge(SeriesCounts(**json.loads(json.dumps(counts.to_dict()))))
    a, b = whole.state(), merged.state()
    np.testing.assert_allclose(b['damage'], a['damage'], rtol=1e-12)
    np.testing.assert_allclose(b['cycles'], a['cycles'], rtol=1e-12)
    assert b['rainflow'] == a['rainflow'] and b['gaps'] == a['gaps']
    assert (b['samples'], b['start_time_s'], b['last_time_s'], b['gap_count']) == \
        (a['samples'], a['start_time_s'], a['last_time_s'], a['gap_count'])
    assert math.isclose(merged.gap_s, whole.gap_s, rel_tol=1e-12, abs_tol=1e-12)
    assert math.isclose(merged.remaining_life_years, whole.remaining_life_years, rel_tol=1e-12)
    np.testing.assert_allclose(merged.residue_damage, whole.residue_damage, rtol=1e-12)


def test_merge_refuses_counts_it_cannot_continue():
    t, sx, sz = random_history(1)
    counts = SeriesCounts.of(CURVE, t, sx, sz)
    acc = MinerAccumulator(CURVE)
    acc.merge(counts)
    with pytest.raises(ValueError, match='time goes backwards'):
        acc.merge(counts)
    with pytest.raises(ValueError, match='S-N curve'):
        MinerAccumulator(parse_sn_curve('B1')).merge(counts)
    with pytest.raises(ValueError, match='hysteresis'):
        MinerAccumulator(CURVE, hysteresis_pa=1e6).merge(counts)
    assert acc.samples == t.size
