"""Rainflow counting (g25_fatigue.rainflow) against ASTM E1049-85, the `rainflow` package, itself."""
import json

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
import rainflow as rainflow_package

from g25_fatigue.rainflow import StreamingRainflow, rainflow_cycles, reduce_reversals
from g25_fatigue.sn_curve import parse_sn_curve

ASTM_EXAMPLE = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
# Thesis Table D.1 (ASTM E1049-85 fig. 6): (from, to, count) of each counted range.
TABLE_D1 = [(-2, 1, 0.5), (1, -3, 0.5), (-1, 3, 1.0), (-3, 5, 0.5), (5, -4, 0.5), (-4, 4, 0.5),
            (4, -2, 0.5)]

# Small integers make plateaus, equal neighbours and repeated extremes likely.
signals = st.lists(st.integers(-6, 6), max_size=80).map(lambda v: np.array(v, dtype=float))
float_signals = st.lists(st.floats(-1e8, 1e8, allow_nan=False), max_size=80).map(np.array)
# Stresses to the mPa: the `rainflow` package finds reversals by the sign of a product of
# successive differences, which underflows to 0 for differences below ~1e-154.
mpa_signals = float_signals.map(lambda s: np.round(s, 3))


def streamed(signal, cuts, hysteresis_pa=0.0):
    """Cycles of ``signal`` pushed in the pieces ``cuts`` makes, then closed."""
    counter = StreamingRainflow(hysteresis_pa)
    pieces = np.split(signal, sorted(c % (signal.size + 1) for c in cuts))
    return np.concatenate([counter.push(p) for p in pieces] + [counter.close()])


def package_cycles(signal):
    """The `rainflow` package's cycles as [range, mean, count] rows."""
    return np.array([c[:3] for c in rainflow_package.extract_cycles(signal.tolist())],
                    dtype=float).reshape(-1, 3)


def test_astm_example_of_thesis_table_d1():
    cycles = rainflow_cycles(ASTM_EXAMPLE)
    expected = [[abs(b - a), (a + b) / 2, n] for a, b, n in TABLE_D1]
    assert sorted(cycles.tolist()) == sorted(expected)
    ranges = {}
    for r, _, n in cycles:
        ranges[r] = ranges.get(r, 0) + n
    assert ranges == {3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5}  # ASTM E1049 Table 4


@settings(max_examples=300, deadline=None)
@given(signals, st.lists(st.integers(0, 100), max_size=12))
def test_streaming_equals_batch_whatever_the_chunking(signal, cuts):
    np.testing.assert_array_equal(streamed(signal, cuts), rainflow_cycles(signal))


@settings(max_examples=200, deadline=None)
@given(float_signals, st.lists(st.integers(0, 100), max_size=12), st.floats(0, 5e7))
def test_streaming_equals_batch_with_a_hysteresis_gate(signal, cuts, gate):
    np.testing.assert_array_equal(streamed(signal, cuts, gate), rainflow_cycles(signal, gate))


@settings(max_examples=500, deadline=None)
@given(st.one_of(signals, mpa_signals).filter(lambda s: s.size >= 3 and np.ptp(s) > 0))
def test_cycles_and_damage_equal_the_rainflow_package(signal):
    # The package drops the last point of a 2-sample signal and gives a constant signal a
    # zero-range half cycle; apart from those (filtered out here) the conventions agree.
    ours, theirs = rainflow_cycles(signal), package_cycles(signal)
    np.testing.assert_array_equal(ours, theirs)
    curve = parse_sn_curve('B1', stress_concentration_factor=1e6)  # small signals matter
    assert curve.damage(ours[:, 0], ours[:, 2]) == curve.damage(theirs[:, 0], theirs[:, 2])


def test_where_the_rainflow_package_differs():
    assert rainflow_cycles([0.0, 1.0]).tolist() == [[1.0, 0.5, 0.5]]
    assert package_cycles(np.array([0.0, 1.0])).size == 0
    assert rainflow_cycles([2.0, 2.0, 2.0]).size == 0
    assert package_cycles(np.array([2.0, 2.0, 2.0])).tolist() == [[0.0, 2.0, 0.5]]
    tiny = np.array([0.0, 1e-200, 0.0])
    assert rainflow_cycles(tiny)[:, 2].tolist() == [0.5, 0.5]
    assert package_cycles(tiny).tolist() == [[0.0, 0.0, 0.5]]  # its reversal test underflows


def test_turning_point_pending_at_a_chunk_end_and_plateaus():
    counter = StreamingRainflow()
    assert counter.push([0.0, 5.0]).size == 0          # 5 is not yet known to be a peak
    assert counter.residue.tolist() == [0.0, 5.0]
    assert counter.push([5.0, 5.0]).size == 0           # plateau: still pending
    assert counter.push([7.0]).size == 0                # it was not: 7 replaces it
    assert counter.residue.tolist() == [0.0, 7.0]
    counter.push([1.0, 1.0, 6.0, 6.0])
    assert counter.residue.tolist() == [0.0, 7.0, 1.0, 6.0]
    assert counter.push([-1.0]).size == 0               # confirms 6; -1 is pending
    closed = counter.push([8.0])                        # confirms -1: X = 7 >= Y = 5
    assert closed.tolist() == [[5.0, 3.5, 1.0], [7.0, 3.5, 0.5]]
    assert counter.residue.tolist() == [7.0, -1.0, 8.0]


def test_hysteresis_gate_drops_small_reversals():
    noisy = [0.0, 3.0, 2.5, 6.0, 5.6, 10.0, 9.5, 9.8, 4.0, 4.3, 0.0]
    assert rainflow_cycles(noisy, hysteresis_pa=1.0).tolist() == \
        rainflow_cycles([0.0, 10.0, 0.0]).tolist()
    assert len(rainflow_cycles(noisy)) > 2
    with pytest.raises(ValueError, match='hysteresis'):
        StreamingRainflow(-1.0)


def test_residue_is_carried_on_and_closed_as_half_cycles():
    counter = StreamingRainflow()
    counter.push(ASTM_EXAMPLE)
    before = json.dumps(counter.state())
    pending = counter.residue_cycles()
    assert json.dumps(counter.state()) == before        # looking does not close it
    np.testing.assert_array_equal(pending, counter.close())
    assert pending[:, 2].tolist() == [0.5] * len(pending)
    assert counter.residue.size == 0                     # closed: ready for a new signal


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_non_finite_sample_is_refused_without_change_of_state(bad):
    counter = StreamingRainflow()
    counter.push([0.0, 3.0, 1.0])
    before = json.dumps(counter.state())
    with pytest.raises(ValueError, match=r'sample 2 is not finite'):
        counter.push([2.0, 4.0, bad, 5.0])
    assert json.dumps(counter.state()) == before
    rest = np.concatenate([counter.push([2.0, 4.0, 5.0]), counter.close()])
    np.testing.assert_array_equal(rest, rainflow_cycles([0.0, 3.0, 1.0, 2.0, 4.0, 5.0]))


def test_two_dimensional_samples_are_refused():
    with pytest.raises(ValueError, match='one-dimensional'):
        StreamingRainflow().push(np.zeros((2, 2)))


@settings(max_examples=100, deadline=None)
@given(float_signals, st.integers(0, 80), st.floats(0, 1e7))
def test_state_restores_mid_stream(signal, cut, gate):
    cut = min(cut, signal.size)
    first = StreamingRainflow(gate)
    head = first.push(signal[:cut])
    restored = StreamingRainflow.from_state(json.loads(json.dumps(first.state())))
    tail = np.concatenate([restored.push(signal[cut:]), restored.close()])
    np.testing.assert_array_equal(np.concatenate([head, tail]), rainflow_cycles(signal, gate))


def test_long_monotone_runs_grow_the_stack():
    # A diverging then converging signal keeps every turning point on the stack.
    signal = np.array([(-1) ** i * i for i in range(500)] + [(-1) ** i * (500 - i)
                                                            for i in range(500)], dtype=float)
    np.testing.assert_array_equal(streamed(signal, [7, 300, 301, 999]),
                                  package_cycles(signal))


def counted_in_pieces(signal, cuts):
    """(cycles, counter) of ``signal`` cut at ``cuts``, each piece reduced alone and its
    points pushed in order (what a fleet merge does)."""
    counter, cycles = StreamingRainflow(), []
    for piece in np.split(signal, sorted(c % (signal.size + 1) for c in cuts)):
        closed, points = reduce_reversals(piece)
        cycles += [closed, counter.push(points)]
    return np.concatenate(cycles), counter


@settings(max_examples=500, deadline=None)
@given(st.one_of(signals, float_signals), st.lists(st.integers(0, 100), max_size=12))
def test_pieces_reduced_alone_count_as_the_whole_stream(signal, cuts):
    whole = StreamingRainflow()
    closed = whole.push(signal)
    cycles, counter = counted_in_pieces(signal, cuts)
    # The same cycles (in another order) and the very same residue and detector state.
    assert sorted(map(tuple, cycles.tolist())) == sorted(map(tuple, closed.tolist()))
    assert counter.state() == whole.state()


def test_reduced_piece_is_its_enclosed_cycles_and_a_short_residue():
    cycles, points = reduce_reversals([0, 5, 1, 4, 2, 6, -3])
    assert cycles.tolist() == [[2.0, 3.0, 1.0], [4.0, 3.0, 1.0]] and points.tolist() == [0, 6, -3]
    # The pending last extreme closes nothing: (4, 2) waits for the signal to move back.
    assert reduce_reversals([0, 5, 1, 4, 2, 6])[1].tolist() == [0, 5, 1, 4, 2, 6]
    signal = np.random.default_rng(3).standard_normal(100_000)
    cycles, points = reduce_reversals(signal)
    assert points.size < 60 and cycles.shape[0] > 30_000
    assert reduce_reversals([])[1].size == 0 and reduce_reversals([2.0, 2.0])[1].tolist() == [2.0]
    with pytest.raises(ValueError, match='sample 1 is not finite'):
        reduce_reversals([0.0, np.nan])
