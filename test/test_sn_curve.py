"""DNV-RP-C203 (2016) S-N curves and Basquin curves (g25_fatigue.sn_curve)."""
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from g25_fatigue.sn_curve import (DETAIL_CLASSES, ENVIRONMENTS, PA_PER_MPA,
                                  REFERENCE_THICKNESS_M, SNCurve, curve_from_dict, dnv_curve,
                                  parse_sn_curve)

# Fatigue limit at 1e7 cycles printed in DNV-RP-C203 (2016) Table 2-1 (MPa), to 0.01 MPa.
TABLE_2_1_LIMIT_MPA = {
    'B1': 106.97, 'B2': 93.59, 'C': 73.10, 'C1': 65.50, 'C2': 58.48, 'D': 52.63, 'E': 46.78,
    'F': 41.52, 'F1': 36.84, 'F3': 32.75, 'G': 29.24, 'W1': 26.32, 'W2': 23.39, 'W3': 21.05,
}
LOG_A_ROUNDING = 0.0005  # the tables print log a to 3 decimals


# A second public transcription of DNV-RP-C203 Tables 2-1, 2-2 and 2-4, typed in here by hand.
# m1, log a1, m2, log a2, knee N and fatigue limit at 1e7 cycles (MPa): the fatpack project
# (github.com/Gunnstein/fatpack, "examples/Defining DNVGL RP-C203 endurance curves with
# fatpack.ipynb", edition April 2016). Thickness exponent k and t_ref = 25 mm: the sncurves
# module (github.com/iamlikeme/sncurves, sncurves.py, DNVGL-RP-C0005 2014-06, the earlier
# number of RP-C203), which prints the same m, log a and knee as fatpack for every class.
# class: (m1, log a1, m2, log a2, knee N, fatigue limit at 1e7 MPa, k)
TRANSCRIPTION_AIR = {  # Table 2-1
    'B1': (4, 15.117, 5, 17.146, 1e7, 106.97, 0.00),
    'B2': (4, 14.885, 5, 16.856, 1e7, 93.59, 0.00),
    'C': (3, 12.592, 5, 16.320, 1e7, 73.10, 0.05),
    'C1': (3, 12.449, 5, 16.081, 1e7, 65.50, 0.10),
    'C2': (3, 12.301, 5, 15.835, 1e7, 58.48, 0.15),
    'D': (3, 12.164, 5, 15.606, 1e7, 52.63, 0.20),
    'E': (3, 12.010, 5, 15.350, 1e7, 46.78, 0.20),
    'F': (3, 11.855, 5, 15.091, 1e7, 41.52, 0.25),
    'F1': (3, 11.699, 5, 14.832, 1e7, 36.84, 0.25),
    'F3': (3, 11.546, 5, 14.576, 1e7, 32.75, 0.25),
    'G': (3, 11.398, 5, 14.330, 1e7, 29.24, 0.25),
    'W1': (3, 11.261, 5, 14.101, 1e7, 26.32, 0.25),
    'W2': (3, 11.107, 5, 13.845, 1e7, 23.39, 0.25),
    'W3': (3, 10.970, 5, 13.617, 1e7, 21.05, 0.25),
}
TRANSCRIPTION_SEAWATER_CP = {  # Table 2-2
    'B1': (4, 14.917, 5, 17.146, 1e6, 106.97, 0.00),
    'B2': (4, 14.685, 5, 16.856, 1e6, 93.59, 0.00),
    'C': (3, 12.192, 5, 16.320, 1e6, 73.10, 0.05),
    'C1': (3, 12.049, 5, 16.081, 1e6, 65.50, 0.10),
    'C2': (3, 11.901, 5, 15.835, 1e6, 58.48, 0.15),
    'D': (3, 11.764, 5, 15.606, 1e6, 52.63, 0.20),
    'E': (3, 11.610, 5, 15.350, 1e6, 46.78, 0.20),
    'F': (3, 11.455, 5, 15.091, 1e6, 41.52, 0.25),
    'F1': (3, 11.299, 5, 14.832, 1e6, 36.84, 0.25),
    'F3': (3, 11.146, 5, 14.576, 1e6, 32.75, 0.25),
    'G': (3, 10.998, 5, 14.330, 1e6, 29.24, 0.25),
    'W1': (3, 10.861, 5, 14.101, 1e6, 26.32, 0.25),
    'W2': (3, 10.707, 5, 13.845, 1e6, 23.39, 0.25),
    'W3': (3, 10.570, 5, 13.617, 1e6, 21.05, 0.25),
}
# class: (m, log a, k); one slope, no knee and no fatigue limit
TRANSCRIPTION_FREE_CORROSION = {  # Table 2-4
    'B1': (3, 12.436, 0.00), 'B2': (3, 12.262, 0.00), 'C': (3, 12.115, 0.15),
    'C1': (3, 11.972, 0.15), 'C2': (3, 11.824, 0.15), 'D': (3, 11.687, 0.20),
    'E': (3, 11.533, 0.20), 'F': (3, 11.378, 0.25), 'F1': (3, 11.222, 0.25),
    'F3': (3, 11.068, 0.25), 'G': (3, 10.921, 0.25), 'W1': (3, 10.784, 0.25),
    'W2': (3, 10.630, 0.25), 'W3': (3, 10.493, 0.25),
}
TRANSCRIPTION_T_REF_M = 0.025
BILINEAR_TRANSCRIPTIONS = {'air': TRANSCRIPTION_AIR, 'seawater-cp': TRANSCRIPTION_SEAWATER_CP}


def test_the_transcription_covers_every_class_of_every_table():
    tables = (TRANSCRIPTION_AIR, TRANSCRIPTION_SEAWATER_CP, TRANSCRIPTION_FREE_CORROSION)
    assert all(tuple(t) == DETAIL_CLASSES for t in tables)


@pytest.mark.parametrize('environment', ['air', 'seawater-cp'])
@pytest.mark.parametrize('detail_class', DETAIL_CLASSES)
def test_bilinear_tables_equal_the_second_transcription(detail_class, environment):
    m1, log_a1, m2, log_a2, knee, limit_mpa, k = \
        BILINEAR_TRANSCRIPTIONS[environment][detail_class]
    c = dnv_curve(detail_class, environment)
    assert (c.m1, c.log_a1, c.m2, c.log_a2, c.knee_cycles, c.thickness_exponent) == \
        (m1, log_a1, m2, log_a2, knee, k)
    assert REFERENCE_THICKNESS_M == TRANSCRIPTION_T_REF_M
    # The printed limit is rounded to 0.01 MPa and was computed from log a before its
    # rounding to 3 decimals, which moves log S by up to 0.0005 / m of the segment at 1e7.
    m_at_1e7 = m1 if knee == 1e7 else m2
    tolerance = LOG_A_ROUNDING / m_at_1e7 + math.log10(1 + 0.005 / limit_mpa)
    s_1e7 = c.stress_range_at(1e7) / PA_PER_MPA
    assert abs(math.log10(s_1e7) - math.log10(limit_mpa)) <= tolerance


@pytest.mark.parametrize('detail_class', DETAIL_CLASSES)
def test_free_corrosion_table_equals_the_second_transcription(detail_class):
    m, log_a, k = TRANSCRIPTION_FREE_CORROSION[detail_class]
    c = dnv_curve(detail_class, 'free-corrosion')
    assert (c.m1, c.log_a1, c.m2, c.log_a2, c.knee_cycles, c.thickness_exponent) == \
        (m, log_a, None, None, None, k)


# Endurance N computed by the sncurves project from its table (tests/benchmark-sncurve-
# 2014.06.csv of github.com/iamlikeme/sncurves, printed to 0.1 cycle), typed in here:
# (class, environment, t mm, S MPa): N. t = 10 mm is below t_ref (no correction), t = 35 mm
# applies (t / t_ref)^k, so the rows check the thickness exponents of all three tables.
SNCURVES_BENCHMARK_N = {
    ('B1', 'air', 10, 20): 43737103830.4, ('B1', 'air', 10, 170): 1567488.3,
    ('B1', 'free-corrosion', 10, 170): 555460.6, ('B1', 'seawater-cp', 10, 20): 43737103830.4,
    ('B1', 'seawater-cp', 10, 170): 989018.3,
    ('C', 'air', 10, 170): 795523.9, ('C', 'free-corrosion', 10, 170): 265248.7,
    ('C', 'seawater-cp', 10, 170): 316703.8,
    ('B1', 'air', 35, 170): 1567488.3, ('B1', 'free-corrosion', 35, 170): 555460.6,
    ('B2', 'air', 35, 20): 22431071602.2, ('B2', 'air', 35, 170): 918764.7,
    ('B2', 'free-corrosion', 35, 170): 372094.5, ('B2', 'seawater-cp', 35, 170): 579701.4,
    ('C', 'air', 35, 20): 6002304349.8, ('C', 'air', 35, 170): 756369.5,
    ('C', 'free-corrosion', 35, 170): 227979.4, ('C', 'seawater-cp', 35, 20): 6002304349.8,
    ('C', 'seawater-cp', 35, 170): 301116.1,
    ('C1', 'air', 35, 20): 3182628912.8, ('C1', 'air', 35, 170): 517386.2,
    ('C1', 'free-corrosion', 35, 170): 164019.6, ('C1', 'seawater-cp', 35, 170): 205975.1,
    ('C2', 'air', 35, 20): 1660557792.3, ('C2', 'air', 35, 170): 349861.1,
    ('C2', 'free-corrosion', 35, 170): 116652.9, ('C2', 'seawater-cp', 35, 170): 139282.2,
    ('D', 'air', 35, 20): 900994180.7, ('D', 'air', 35, 170): 242647.8,
    ('D', 'free-corrosion', 35, 170): 80905.2, ('D', 'seawater-cp', 35, 170): 96599.8,
    ('E', 'air', 35, 20): 499714539.9, ('E', 'air', 35, 170): 170206.6,
    ('E', 'free-corrosion', 35, 170): 56751.4, ('E', 'seawater-cp', 35, 170): 67760.5,
    ('F', 'air', 35, 20): 253040465.1, ('F', 'air', 35, 170): 113255.0,
    ('F', 'free-corrosion', 35, 170): 37762.2, ('F', 'seawater-cp', 35, 170): 45087.6,
    ('F1', 'air', 35, 20): 139376635.7, ('F1', 'air', 35, 170): 79078.3,
    ('F1', 'free-corrosion', 35, 170): 26366.8, ('F1', 'seawater-cp', 35, 170): 31481.6,
    ('F3', 'air', 35, 20): 77301865.9, ('F3', 'air', 35, 170): 55597.7,
    ('F3', 'free-corrosion', 35, 170): 18495.1, ('F3', 'seawater-cp', 35, 170): 22133.9,
    ('G', 'air', 35, 20): 43872257.0, ('G', 'air', 35, 170): 39541.9,
    ('G', 'free-corrosion', 35, 170): 13184.3, ('G', 'seawater-cp', 35, 170): 15741.9,
    ('W1', 'air', 35, 20): 25893453.5, ('W1', 'air', 35, 170): 28844.1,
    ('W1', 'free-corrosion', 35, 170): 9617.4, ('W1', 'seawater-cp', 35, 170): 11483.0,
    ('W2', 'air', 35, 20): 14361175.1, ('W2', 'air', 35, 170): 20232.9,
    ('W2', 'free-corrosion', 35, 170): 6746.2, ('W2', 'seawater-cp', 35, 170): 8054.8,
    ('W3', 'air', 35, 15): 35800052.2, ('W3', 'air', 35, 170): 14759.0,
    ('W3', 'free-corrosion', 35, 170): 4921.0, ('W3', 'seawater-cp', 35, 20): 8495520.2,
    ('W3', 'seawater-cp', 35, 170): 5875.7,
}


@pytest.mark.parametrize('key', SNCURVES_BENCHMARK_N)
def test_endurance_with_thickness_equals_the_sncurves_benchmark(key):
    detail_class, environment, t_mm, s_mpa = key
    c = dnv_curve(detail_class, environment, thickness_m=t_mm / 1000)
    n = c.cycles_to_failure([s_mpa * PA_PER_MPA])[0]
    assert abs(n - SNCURVES_BENCHMARK_N[key]) <= 0.05 + 1e-9 * n  # printed to 0.1 cycle


@pytest.mark.parametrize('detail_class', DETAIL_CLASSES)
def test_fatigue_limit_at_1e7_cycles_in_air_matches_table_2_1(detail_class):
    curve = dnv_curve(detail_class)
    limit_mpa = curve.stress_range_at(1e7) / PA_PER_MPA
    printed = TABLE_2_1_LIMIT_MPA[detail_class]
    # The printed limit is rounded to 0.01 MPa and comes from log a before its rounding to
    # 3 decimals, which moves log S by up to 0.0005 / m.
    tolerance = LOG_A_ROUNDING / curve.m1 + math.log10(1 + 0.005 / printed)
    assert abs(math.log10(limit_mpa) - math.log10(printed)) <= tolerance


@pytest.mark.parametrize('environment', ['air', 'seawater-cp'])
@pytest.mark.parametrize('detail_class', DETAIL_CLASSES)
def test_each_bilinear_curve_is_continuous_at_its_knee(detail_class, environment):
    c = dnv_curve(detail_class, environment)
    log_n = math.log10(c.knee_cycles)
    log_s1 = (c.log_a1 - log_n) / c.m1
    log_s2 = (c.log_a2 - log_n) / c.m2
    # Both segments reach the knee at the same stress to the tables' 3-decimal rounding.
    assert abs(log_s1 - log_s2) <= LOG_A_ROUNDING / c.m1 + LOG_A_ROUNDING / c.m2
    s_knee = 10.0 ** log_s1 * PA_PER_MPA
    assert c.cycles_to_failure([s_knee * (1 + 1e-12)])[0] <= c.knee_cycles
    assert c.cycles_to_failure([s_knee * (1 - 1e-12)])[0] == pytest.approx(c.knee_cycles,
                                                                           rel=2e-3)


def test_knees_where_the_standard_puts_them():
    assert dnv_curve('D').knee_cycles == 1e7
    assert dnv_curve('D', 'seawater-cp').knee_cycles == 1e6
    assert dnv_curve('D', 'free-corrosion').m2 is None


@pytest.mark.parametrize('detail_class', DETAIL_CLASSES)
def test_seawater_tables_are_the_air_curves_shifted_as_rp_c203_says(detail_class):
    # A transcription check of Tables 2-2 and 2-4 against Table 2-1: for m = 3 the first
    # slope in seawater with CP is a factor 2.5 on life below air (0.398 on log a, printed
    # 0.400) and free corrosion a factor 3 (0.477); the second CP slope equals air's.
    air, cp, free = (dnv_curve(detail_class, e) for e in ENVIRONMENTS)
    assert cp.log_a2 == air.log_a2 and cp.m1 == air.m1 and free.m1 == 3.0
    if air.m1 == 3.0:
        assert air.log_a1 - cp.log_a1 == pytest.approx(0.400, abs=1e-9)
        assert air.log_a1 - free.log_a1 == pytest.approx(math.log10(3), abs=1e-3)


@settings(max_examples=200, deadline=None)
@given(st.floats(1e5, 1e9), st.integers(1, 10**6), st.sampled_from(DETAIL_CLASSES),
       st.sampled_from(ENVIRONMENTS))
def test_n_cycles_of_range_s_give_n_s_to_the_m_over_a_exactly(s_pa, n, detail_class, env):
    curve = dnv_curve(detail_class, env)
    s = s_pa / PA_PER_MPA
    first = curve.knee_cycles is None or s >= curve.stress_range_at(curve.knee_cycles) / 1e6
    m, log_a = (curve.m1, curve.log_a1) if first else (curve.m2, curve.log_a2)
    assert curve.damage(np.array([s_pa]), np.array([float(n)])) == n * s ** m / 10.0 ** log_a


def test_thesis_table_5_1_curve_is_the_first_b1_slope():
    thesis = parse_sn_curve('m=4,log_a=15.117')
    b1 = parse_sn_curve('B1')
    s = np.array([150e6, 300e6])  # above the knee (106.97 MPa): first slope
    np.testing.assert_array_equal(thesis.cycles_to_failure(s), b1.cycles_to_failure(s))
    low = np.array([50e6])        # below it the standard's m = 5 gives a longer life
    assert b1.cycles_to_failure(low)[0] > thesis.cycles_to_failure(low)[0]


def test_thickness_correction_above_t_ref_only():
    reference = dnv_curve('D')
    thick = dnv_curve('D', thickness_m=0.050)
    thin = dnv_curve('D', thickness_m=0.010)
    s = np.array([80e6])
    assert thick.cycles_to_failure(s)[0] == pytest.approx(
        reference.cycles_to_failure(s * 2.0 ** 0.20)[0], rel=1e-12)
    assert thin.cycles_to_failure(s)[0] == reference.cycles_to_failure(s)[0]
    assert dnv_curve('B1', thickness_m=0.1).stress_factor == 1.0  # k = 0 for B1


def test_stress_concentration_and_design_fatigue_factor():
    s, n = np.array([90e6, 40e6]), np.array([1.0, 0.5])
    base = dnv_curve('F')
    scf = dnv_curve('F', stress_concentration_factor=1.5)
    dff = dnv_curve('F', design_fatigue_factor=3.0)
    assert scf.damage(s, n) == pytest.approx(base.damage(1.5 * s, n), rel=1e-12)
    assert dff.damage(s, n) == 3.0 * base.damage(s, n)


def test_damage_is_the_miner_sum_of_inverse_endurance():
    curve = dnv_curve('C1', 'seawater-cp')
    s = np.array([20e6, 60e6, 83e6, 150e6, 300e6])
    n = np.array([1.0, 0.5, 1.0, 2.0, 0.5])
    assert curve.damage(s, n) == pytest.approx(np.sum(n / curve.cycles_to_failure(s)),
                                               rel=1e-12)
    assert curve.damage(np.array([0.0]), np.array([1.0])) == 0.0


@pytest.mark.parametrize('name, expected', [
    ('B1', ('B1:air', 4.0, 15.117, 5.0, 17.146, 1e7)),
    ('B1:air', ('B1:air', 4.0, 15.117, 5.0, 17.146, 1e7)),
    ('W3:seawater-cp', ('W3:seawater-cp', 3.0, 10.570, 5.0, 13.617, 1e6)),
    ('F:free-corrosion', ('F:free-corrosion', 3.0, 11.378, None, None, None)),
    ('m=4,log_a=15.117', ('m=4,log_a=15.117', 4.0, 15.117, None, None, None)),
    (' m=3 , log_a=12.164 ', ('m=3,log_a=12.164', 3.0, 12.164, None, None, None)),
])
def test_curve_names_of_the_contract(name, expected):
    c = parse_sn_curve(name)
    assert (c.name, c.m1, c.log_a1, c.m2, c.log_a2, c.knee_cycles) == expected


def test_two_slope_basquin_curve_knees_where_its_lines_meet():
    c = parse_sn_curve('m1=3,log_a1=12.164,m2=5,log_a2=15.606')
    s_knee_mpa = 10 ** ((15.606 - 12.164) / 2)
    assert c.knee_cycles == pytest.approx(10 ** 12.164 / s_knee_mpa ** 3, rel=1e-12)
    below, above = c.cycles_to_failure(np.array([s_knee_mpa * 1e6 * (1 - 1e-9),
                                                 s_knee_mpa * 1e6 * (1 + 1e-9)]))
    assert below == pytest.approx(above, rel=1e-7)


@pytest.mark.parametrize('name', ['B7', 'b1', 'D:sea', 'm=4', 'm=4,log_a=x', 'm=4,log_a=15,k=1',
                                  'm1=3,log_a1=12,m2=3,log_a2=12', 'm=-4,log_a=15', ''])
def test_bad_curve_names_are_refused_naming_them(name):
    with pytest.raises(ValueError) as info:
        parse_sn_curve(name)
    assert f'S-N curve {name!r}' in str(info.value)


def test_curve_round_trips_through_a_dict():
    c = dnv_curve('E', 'seawater-cp', thickness_m=0.04, stress_concentration_factor=1.2,
                  design_fatigue_factor=2.0)
    assert curve_from_dict(c.to_dict()) == c


def test_inconsistent_parameters_are_refused():
    with pytest.raises(ValueError, match='together'):
        SNCurve('x', 3.0, 12.0, m2=5.0)
    with pytest.raises(ValueError, match='finite'):
        SNCurve('x', 3.0, math.nan)
