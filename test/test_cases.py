"""The load cases (g25_dynamics.cases) against independent truths: the dead-weight moment
against a hand integral of the booms' masses, the torque drive's rigid-body motion against
scipy's solve_ivp of I θ̈ = T - M_dw(θ), rest-to-rest moves ending on their targets, the free
decay's first period against the FE eigenvalue, the telescoping cases' initial deflection
against the FE static dead-weight deflection."""
import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate

from g25_dynamics import beam, cases
from g25_dynamics.simulator import Simulator, SimulatorConfig
from g25_io.params_file import load_params

PARAMS = load_params()
G = PARAMS.loads.gravity_m_s2
DEG20 = math.radians(20.0)
RIGID = dataclasses.replace(
    PARAMS, material=dataclasses.replace(
        PARAMS.material, youngs_modulus_pa=PARAMS.material.youngs_modulus_pa * 1e4,
        shear_modulus_pa=PARAMS.material.shear_modulus_pa * 1e4),
    base=dataclasses.replace(PARAMS.base, rotational_stiffness_n_m_rad=PARAMS.base.
                             rotational_stiffness_n_m_rad * 1e4))


def hand_moment(params, length, luff):
    """g cos φ ∫ ρA y dy of the three segments (thesis eq. 3.1), integrated by hand."""
    m, t = params.main_boom, params.t_boom
    start = length - t.length_m
    segments = ((0.0, start, m.mass_per_length),
                (start, m.length_m, m.mass_per_length + t.mass_per_length),
                (m.length_m, length, t.mass_per_length))
    return G * math.cos(luff) * sum(rho_a * (b * b - a * a) / 2 for a, b, rho_a in segments)


@pytest.mark.parametrize('length', [16.0, 25.0])
@pytest.mark.parametrize('luff', [0.0, -DEG20])
def test_dead_weight_moment_is_the_hand_integral_of_the_booms_masses(length, luff):
    truth = hand_moment(PARAMS, length, luff)
    fe = beam.dead_weight_moment(beam.stepped_mesh(PARAMS, length), G * math.cos(luff))
    assert fe == pytest.approx(truth, rel=1e-12)                  # 384.39 kN m at 25 m, 0 deg
    assert cases.holding_torque(PARAMS, 'vertical', length, luff) == pytest.approx(truth,
                                                                                    rel=1e-12)
    sim = Simulator(PARAMS, SimulatorConfig(), {'luff': luff, 'telescope': length})
    assert sim.holding_efforts(np.array([luff, 0.0, length]), sim.state.deck) == \
        pytest.approx([truth, 0.0], rel=1e-12)
    # The kinematic luff drive accelerates by the torque beyond that moment.
    inertia = cases.rigid_inertia(PARAMS, 'vertical', length)
    assert sim.state.drives[5, 0] == pytest.approx(
        (PARAMS.joints.luff_torque_n_m - truth) / inertia, rel=1e-12)


def test_thesis_luff_torque_is_the_cylinders_less_a_dead_weight_moment():
    # Thesis 4.4.1: 477 kN m less the dead weight's moment. This model's masses give 384 kN m
    # at 25 m (the thesis's 435 kN m implies 42 kN m), so 93 kN m accelerate the luff.
    move = cases.torque_move(PARAMS, 'vertical', 25.0, -DEG20, DEG20)
    assert PARAMS.joints.luff_torque_n_m == 477e3
    assert move.torque == pytest.approx(477e3 - hand_moment(PARAMS, 25.0, 0.0), rel=1e-12)
    assert move.torque == pytest.approx(92.61e3, rel=1e-4)


@pytest.mark.parametrize('joint', ['luff', 'slew'])
def test_torque_drive_moves_as_solve_ivp_of_the_rigid_body(joint):
    """The torque-driven luff (from -20 deg) and slew of a near-rigid gangway, under the
    case's drive torque, against I θ̈ = T(t) - M_dw(θ) integrated by RK45 (rtol 1e-10), T(t)
    the continuous profile (excess plus the holding torque on the rigid path)."""
    case = cases.scenario(joint, RIGID)
    out = cases.run_scenario(RIGID, case, SimulatorConfig())
    plane = 'vertical' if joint == 'luff' else 'horizontal'
    angle0, travel = (-DEG20, DEG20) if joint == 'luff' else (0.0, math.pi / 2)
    move = cases.torque_move(RIGID, plane, 25.0, angle0, travel)
    inertia = cases.rigid_inertia(RIGID, plane, 25.0)

    def weight(theta):   # gravity's moment at a level deck, from the hand integral
        return hand_moment(RIGID, 25.0, theta) if joint == 'luff' else 0.0

    def torque(t):
        return float(move.excess_torque(t)) + weight(angle0 + float(move.angle(t)))

    def rhs(t, y):
        return [y[1], (torque(t) - weight(y[0])) / inertia]

    t = out['time_s']
    switches = [0.0, move.accel_time, move.stop_time, move.stop_time + move.accel_time, t[-1]]
    ivp = np.concatenate([[angle0]] + [
        scipy.integrate.solve_ivp(rhs, (a, b), y, rtol=1e-10, atol=1e-12, dense_output=True)
        .sol(t[(t > a) & (t <= b)])[0] for a, b, y in _segments(rhs, switches, angle0)])
    error = np.abs(out[f'{joint}_rad'] - ivp)
    # Newmark takes each step's load at its end: the motion lags by half a step, ω Δt / 2
    # while coasting (luff 4.8e-5, slew 2.18e-4 rad); at rest the lag is gone. Measured: max
    # luff 4.8e-5 rad, slew 2.197e-4 rad; at the end 1.4e-7 rad.
    assert error.max() < 1.05 * move.rate * SimulatorConfig().time_step_s / 2, error.max()
    assert error[-1] < 1e-5, error[-1]


def _segments(rhs, switches, angle0):
    """(a, b, y(a)) of each piece between the torque's switching times, integrated in turn."""
    y = [angle0, 0.0]
    for a, b in zip(switches[:-1], switches[1:]):
        yield a, b, y
        y = scipy.integrate.solve_ivp(rhs, (a, b), y, rtol=1e-10, atol=1e-12).y[:, -1]


def test_rest_to_rest_moves_end_on_their_targets_and_the_luff_stays_below_yield():
    """Item 4b: the pulses integrated exactly (each sample interval gets the torque's exact
    mean), so the luff ends on 0 deg and the slew on 90 deg; the luff's total stress stays
    below S355's yield (455 MPa with 435 kN m put in as excess before)."""
    luff = cases.run_scenario(PARAMS, cases.scenario('luff', PARAMS))
    slew = cases.run_scenario(PARAMS, cases.scenario('slew', PARAMS))
    late = luff['time_s'] >= 15.0
    # Measured: luff 0.0036 deg at 20 s; slew's rest angle (its mean over the last 5 s, the
    # drive ringing ±0.09 deg with the first lateral mode) 90.0026 deg.
    assert abs(math.degrees(luff['luff_rad'][-1])) < 0.01
    assert abs(math.degrees(slew['slew_rad'][late].mean()) - 90.0) < 0.01
    assert np.abs(luff['base_stress_z_pa']).max() < 355e6      # measured 250.9 MPa


def test_free_decay_is_released_exactly_at_t_0():
    """Item 4a: the first period of the tip (minimum to minimum) on the literal parameters
    against the first mode's damped period 2π/ω_d of the FE model: within 1e-3 (+0.20 % when
    the release lagged)."""
    params = load_params('config/g25_literal.yaml')
    out = cases.run_scenario(params, cases.scenario('free-decay', params),
                             SimulatorConfig(dead_weight=False))
    t, z = out['time_s'], out['tip_deflection_z_m']
    vertical, _ = beam.gangway_models(params, 25.0)
    omega, _ = beam.natural_frequencies(vertical, 1)
    zeta = params.damping.kelvin_voigt_eta_s * omega[0] / 2        # C = η K: ζ = η ω / 2
    exact = 2 * math.pi / (omega[0] * math.sqrt(1 - zeta**2))      # damped, 0.653194 s
    assert t[0] == 0.0 and z[0] < 0 and z[0] == z.min()             # released from the sag
    i = np.argmax(z[:200]) + np.argmin(z[np.argmax(z[:200]):400])
    a, b, c = z[i - 1:i + 2]
    first = t[i] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])
    # Measured 0.653253 s, +9.0e-5: Newmark's period error (ω Δt)²/12 = 4.8e-5 and the
    # higher modes in the tip's first minimum.
    assert abs(first / exact - 1) < 1e-3


@pytest.mark.parametrize('case, start, end', [('telescope-extend', 16.0, 25.0),
                                               ('telescope-retract', 25.0, 16.0)])
def test_telescoping_rings_from_the_static_deflection_of_its_start(case, start, end):
    """Item 4d (thesis Fig. 4.21, 4.22): without dead weight the case starts from the FE
    static dead-weight deflection of its start length at U_t = 1 m/s and rings as it
    telescopes, the period growing while it extends and shrinking while it retracts."""
    out = cases.run_scenario(PARAMS, cases.scenario(case, PARAMS),
                             SimulatorConfig(dead_weight=False))
    vertical, _ = beam.gangway_models(PARAMS, start)
    sag = beam.static_deflection(vertical, beam.dead_weight_load(vertical, G))[vertical.tip]
    t, z, length = out['time_s'], out['tip_deflection_z_m'], out['telescope_m']
    assert z[0] == pytest.approx(sag, rel=1e-9)                    # measured 4e-16
    assert length[1] - length[0] == pytest.approx(math.copysign(0.005, end - start), rel=1e-9)
    down = np.flatnonzero((z[:-1] > 0) & (z[1:] <= 0))     # downward zero crossings
    periods, at = np.diff(t[down]), length[down[1:]]
    early, late = periods[np.abs(at - start) < 3].mean(), periods[np.abs(at - end) < 3].mean()
    # Measured (within 3 m of each end): extending 0.67 to 1.04 s, retracting 0.96 to 0.62 s.
    assert (late > 1.2 * early) if end > start else (late < early / 1.2), (early, late)
