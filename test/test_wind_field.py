"""A wind field along the boom in the Simulator (kernel rows with per-point wind factors)."""
from dataclasses import replace

import numpy as np
import pytest

from g25_dynamics import cases, inputs, kernel
from g25_dynamics.simulator import Simulator, SimulatorConfig
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io.params_file import load_params
from g25_monitor.commands.simulate import damage_parts

PARAMS = load_params()
QUADRATIC = SimulatorConfig(wind_drag='quadratic')


def test_field_at_interpolates_linearly():
    field = np.concatenate([[1.0], np.linspace(0.5, 1.5, kernel.WIND_POINTS) ** 2])
    points = np.linspace(0.0, 25.0, kernel.WIND_POINTS)
    y = np.array([0.0, 1.3, 12.5, 24.9, 25.0])
    np.testing.assert_allclose(kernel.field_at(field, y, points[1]),
                               np.interp(y, points, field[1:]), rtol=1e-14)
    assert kernel.field_mean(field, 16.0, points[1]) == pytest.approx(np.mean(field[1:6]))


def _run(config, field, seconds=5.0, speed=20.0):
    sim = Simulator(PARAMS, config, wind=(speed, 0.0, 0.0))
    t = np.arange(1, int(seconds * 200) + 1) / 200.0
    wind = inputs.wind_row((speed, 0.0, 0.0)) if field is None else \
        inputs.wind_field_row((speed, 0.0, 0.0), field)
    kinds = np.concatenate([[kernel.WIND], np.full(t.size, kernel.DECK)])
    rows = np.vstack([wind, inputs.deck_rows(np.tile([0.0, 0.0, 9.81], (t.size, 1)))])
    return sim.advance_stream(np.concatenate([[0.0], t]), kinds, rows)


def test_a_uniform_field_is_the_uniform_wind():
    """Factors of one: the uniform wind's response (the interpolation's rounding only)."""
    np.testing.assert_allclose(_run(QUADRATIC, np.ones(kernel.WIND_POINTS)),
                               _run(QUADRATIC, None), rtol=1e-9, atol=1e-6)


def test_field_is_refused_when_not_finite_or_too_strong():
    sim = Simulator(PARAMS, QUADRATIC)
    bad = np.ones(kernel.WIND_POINTS)
    bad[3] = np.nan
    with pytest.raises(inputs.Refusal, match='not_finite|field factor 3'):
        sim.set_wind((10.0, 0.0, 0.0), bad)
    with pytest.raises(inputs.Refusal):
        sim.set_wind((50.0, 0.0, 0.0), np.full(kernel.WIND_POINTS, 2.5))


def test_stronger_wind_at_the_tip_bends_the_boom_more():
    """A steady field rising to the tip: more tip deflection than its mean applied uniformly
    (the drag's lever grows along the boom)."""
    field = np.linspace(0.6, 1.4, kernel.WIND_POINTS)
    rising = _run(QUADRATIC, field, seconds=20.0)[-1]
    uniform = _run(QUADRATIC, np.full(kernel.WIND_POINTS, np.mean(field)), seconds=20.0)[-1]
    assert abs(rising[0]) > 1.1 * abs(uniform[0])


def test_spread_wind_is_the_same_whatever_the_split():
    """Live (row by row) equals the replay (all rows at once): the spreader's state follows
    the rows (10 s of rows, twice the latency)."""
    config = replace(QUADRATIC, wind_spread=True, wind_spread_seed=3, wind_spread_latency_s=5.0)
    rng = np.random.default_rng(0)
    t = np.arange(1, 2001) / 200.0
    stamps, kinds, rows = [], [], []
    for k, tk in enumerate(t):
        if k % 20 == 0:   # 10 Hz wind
            stamps.append(tk)
            kinds.append(kernel.WIND)
            rows.append(inputs.wind_row((15.0 + rng.normal(), 2.0, 0.0)))
        stamps.append(tk)
        kinds.append(kernel.DECK)
        rows.append(inputs.deck_row([0.0, 0.0, 9.81]))
    stamps, kinds, rows = np.array(stamps), np.array(kinds), np.array(rows)
    whole = Simulator(PARAMS, config).advance_stream(stamps, kinds, rows)
    sim = Simulator(PARAMS, config)
    parts = np.vstack([sim.advance_stream(stamps[i:i + 7], kinds[i:i + 7], rows[i:i + 7])
                       for i in range(0, stamps.size, 7)])
    np.testing.assert_array_equal(whole, parts)
    plain = Simulator(PARAMS, QUADRATIC).advance_stream(stamps, kinds, rows)
    assert not np.allclose(whole[:, 3], plain[:, 3])


def test_turbulent_case_is_stationary_about_the_steady_wind():
    """Half a minute of the wind-turbulent case: the base stress varies about the steady wind's."""
    pose = {'luff': 0.0, 'slew': 0.0, 'telescope': 25.0}
    turbulent = cases.run_scenario(PARAMS, cases.turbulent_wind(PARAMS, pose, duration=30.0))
    steady = cases.run_scenario(PARAMS, cases.Scenario(
        'steady', 30.0, pose, config={'wind_drag': 'quadratic'},
        wind=lambda t: np.tile((20.0, 0.0, 0.0), (np.size(t), 1)),
        initial_wind=(20.0, 0.0, 0.0)))
    sigma = turbulent['base_stress_x_pa']
    assert np.std(steady['base_stress_x_pa']) < 1e-3 * np.std(sigma)
    assert abs(np.mean(sigma) - steady['base_stress_x_pa'][-1]) < 0.5 * np.std(sigma)


@pytest.mark.slow
def test_spread_hinge_wind_loads_the_boom_as_the_field_does():
    """``wind-turbulent`` (seed 12, 600 s) with its hinge point's series as the measured wind,
    spread, against the generated field itself: σx std, tip twist std and the B1 damage
    within the scatter between seeds (docs/VALIDATION.md §6.3: over 10 seeds the spread's
    ratio to the field's ran 0.93 to 1.11, 0.77 to 1.33 and 0.57 to 2.4, 0.93, 0.86 and 0.57
    for seed 12; the causal filters gave 0.88, 0.53 and 0.34)."""
    pose = {'luff': 0.0, 'slew': 0.0, 'telescope': 25.0}
    field = cases.turbulent_wind(PARAMS, pose)
    curve = parse_sn_curve('B1')
    runs = [cases.run_scenario(PARAMS, case) for case in (field, cases.measured_at_hinge(field))]
    generated, spread = ({'sigma': np.std(r['base_stress_x_pa']),
                          'twist': np.std(r['tip_torsion_rad']),
                          'damage': damage_parts(r, curve)['damage']} for r in runs)
    assert 0.85 < spread['sigma'] / generated['sigma'] < 1.15
    assert 0.7 < spread['twist'] / generated['twist'] < 1.4
    assert 0.4 < spread['damage'] / generated['damage'] < 2.5
