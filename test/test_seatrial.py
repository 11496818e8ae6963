"""Synthetic sea trials: spectra, deck kinematics, procedure, IMU stamps."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, signal

from g25_dynamics.inputs import joint_ranges
from g25_io import seatrial as st
from g25_io.params_file import load_params

PARAMS = load_params()
G = PARAMS.loads.gravity_m_s2


def test_jonswap_integrates_to_hs():
    omega = np.linspace(0.05, 20.0, 200001)
    m0 = integrate.trapezoid(st.jonswap(omega, 1.5, 7.0), omega)
    assert 4.0 * math.sqrt(m0) == pytest.approx(1.5, rel=0.01)


def _deck_heave(sea, vessel, t, seed):
    omega, amplitude, phase = st.wave_harmonics(sea, np.random.default_rng(seed))
    coeff = st.vessel_raos(omega, sea.heading_deg, vessel, G) * amplitude * np.exp(1j * phase)
    x, _, _ = st.harmonic_sum(t, omega, coeff)
    return x[0] + vessel.hinge_m[1] * x[1], omega, amplitude


def test_wave_record_has_requested_hs_and_peak():
    sea = st.SeaState(hs_m=2.5, tp_s=7.0)
    t = np.arange(0.0, 3600.0, 0.1)
    omega, amplitude, phase = st.wave_harmonics(sea, np.random.default_rng(4))
    eta = st.harmonic_sum(t, omega, (amplitude * np.exp(1j * phase))[None, :])[0][0]
    assert 4.0 * eta.std() == pytest.approx(2.5, rel=0.03)
    f, p = signal.welch(eta, fs=10.0, nperseg=4096)
    assert 1.0 / f[np.argmax(p)] == pytest.approx(7.0, rel=0.1)


def test_deck_heave_hs_matches_response_spectrum_and_peak():
    sea, vessel = st.SeaState(hs_m=1.5, tp_s=7.0), st.Vessel()
    t = np.arange(0.0, 3600.0, 0.1)
    z, _, _ = _deck_heave(sea, vessel, t, seed=5)
    w = np.linspace(0.2, 6.0, 50001)
    rao = st.vessel_raos(w, sea.heading_deg, vessel, G)
    response = st.jonswap(w, 1.5, 7.0) * np.abs(rao[0] + vessel.hinge_m[1] * rao[1]) ** 2
    assert 4.0 * z.std() == pytest.approx(4.0 * math.sqrt(integrate.trapezoid(response, w)),
                                          rel=0.04)
    f, p = signal.welch(z, fs=10.0, nperseg=4096)
    assert 1.0 / f[np.argmax(p)] == pytest.approx(2 * np.pi / w[np.argmax(response)], rel=0.15)


def test_uncompensated_hinge_heave_resembles_thesis_measurement():
    # thesis 4.3.1: Hs 2.5 m, Tp 7 s -> heave peaks of about 1 m at about 0.2 Hz
    t = np.arange(0.0, 1800.0, 0.1)
    z, _, _ = _deck_heave(st.SeaState(2.5, 7.0), st.Vessel(), t, seed=6)
    peaks = np.abs(z[:17000].reshape(-1, 1000)).max(axis=1)
    assert 0.7 < peaks.mean() < 1.3
    f, p = signal.welch(z, fs=10.0, nperseg=4096)
    assert 0.1 < f[np.argmax(p)] < 0.25


def test_at_rest_accelerometer_reads_plus_g():
    n = 10
    zero = (np.zeros(n),) * 3
    accel, gyro, quat = st.rigid_body_imu(np.zeros(n), zero, zero, (0.0, 10.0, 8.0), G)
    np.testing.assert_allclose(accel, np.tile([0.0, 0.0, G], (n, 1)))
    np.testing.assert_allclose(gyro, 0.0)
    np.testing.assert_allclose(quat, np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))


def test_static_roll_tilts_gravity_and_quaternion():
    phi = np.full(1, 0.1)
    zero = (np.zeros(1),) * 3
    accel, _, quat = st.rigid_body_imu(np.zeros(1), (phi, np.zeros(1), np.zeros(1)), zero,
                                       (0.0, 0.0, 0.0), G)
    np.testing.assert_allclose(accel[0], [0.0, G * math.sin(0.1), G * math.cos(0.1)])
    np.testing.assert_allclose(quat[0], [math.sin(0.05), 0.0, 0.0, math.cos(0.05)])


def test_imu_kinematics_match_finite_differences():
    # the specific force at the hinge equals R^T (d2p/dt2 + g e_z) of the hinge position p
    spec = st.TrialSpec(duration_s=130.0, sea=st.SeaState(2.5, 7.0), compensation=None)
    t = np.arange(20.0, 40.0, 0.001)
    rng = np.random.default_rng(1)
    omega, amplitude, phase = st.wave_harmonics(spec.sea, rng)
    coeff = st.vessel_raos(omega, 135.0, spec.vessel, G) * amplitude * np.exp(1j * phase)
    x, xd, xdd = st.harmonic_sum(t, omega, coeff)
    accel, gyro, quat = st.rigid_body_imu(xdd[0], (x[1], xd[1], xdd[1]), (x[2], xd[2], xdd[2]),
                                          spec.vessel.hinge_m, G)
    r = np.asarray(spec.vessel.hinge_m)
    c1, s1, c2, s2 = np.cos(x[1]), np.sin(x[1]), np.cos(x[2]), np.sin(x[2])
    rot = np.array([[c2, s2 * s1, s2 * c1], [np.zeros_like(c1), c1, -s1],
                    [-s2, c2 * s1, c2 * c1]]).transpose(2, 0, 1)   # Ry(pitch) Rx(roll)
    p = rot @ r + np.stack([0 * x[0], 0 * x[0], x[0]], axis=1)
    a_world = np.gradient(np.gradient(p, t, axis=0), t, axis=0) + [0.0, 0.0, G]
    f = np.einsum('nji,nj->ni', rot, a_world)
    np.testing.assert_allclose(accel[5:-5], f[5:-5], atol=2e-4)


@pytest.mark.slow
def test_compensated_motion_is_small_with_occasional_pulses():
    t = np.arange(0.0, 1800.0, 0.005)
    rng = np.random.default_rng(2)
    sea, vessel = st.SeaState(1.5, 7.0), st.Vessel()
    comp = st.Compensation()
    accel, gyro, _ = st.deck_imu(t, sea, vessel, rng, comp, gravity=G)
    free, free_gyro, _ = st.deck_imu(t, sea, vessel, np.random.default_rng(2), gravity=G)
    assert np.abs(gyro).std() < 0.05 * np.abs(free_gyro).std()
    kicks = np.abs(accel[:, 2] - G) > 0.3
    starts = np.flatnonzero(kicks[1:] & ~kicks[:-1])
    assert 3 <= starts.size <= 60     # a pulse every few minutes, none most of the time
    assert kicks.mean() < 0.02


def test_hexapod_pulse_returns_the_velocity_it_gave():
    t = np.arange(0.0, 3.0, 0.001)
    z = np.where(t > 1.0, 1.0, 0.0)
    a = st.hexapod_pulses(t, z, np.full_like(t, 0.4), st.Compensation(workspace_m=0.5))
    v = integrate.cumulative_trapezoid(a, t, initial=0.0)
    assert v.max() == pytest.approx(0.4, rel=0.01)
    assert abs(v[-1]) < 1e-3
    assert np.flatnonzero(a)[[0, -1]] * 0.001 == pytest.approx([1.0, 1.5], abs=0.003)


def test_procedure_order_rate_limits_and_ranges():
    steps = st.transfer_procedure(300.0, PARAMS)
    assert [s.name for s in steps] == ['unstow', 'luff', 'slew', 'extend', 'connected',
                                       'retract', 'slew back', 'stow']
    assert all(a.t1 < b.t0 for a, b in zip(steps, steps[1:]))
    t = np.arange(0.0, 300.0, 0.05)
    stow = st.stow_pose(PARAMS)
    position, velocity = st.sample_joints(t, steps, stow)
    limits = np.asarray(st.rate_limits(PARAMS))
    assert (np.abs(velocity) <= limits).all()
    assert (np.abs(np.diff(position, axis=0)) / 0.05 <= limits * 1.0001).all()
    for j, (lo, hi) in enumerate(joint_ranges(PARAMS).values()):
        assert lo <= position[:, j].min() and position[:, j].max() <= hi
    np.testing.assert_allclose(position[0], stow)
    np.testing.assert_allclose(position[-1], stow, atol=1e-12)
    moving = np.abs(velocity) > 1e-9
    for step in steps:
        inside = (t > step.t0 + 1e-9) & (t < step.t1 - 1e-9)  # a step may end on a sample
        expected = [step.joint == j for j in range(3)]
        assert (moving[inside] == expected).all(), step.name
    connected = (t > steps[4].t0) & (t < steps[4].t1)
    landing = st.Landing()
    np.testing.assert_allclose(position[connected] - [landing.luff, landing.slew,
                                                      landing.telescope], 0.0, atol=1e-12)


def test_procedure_refuses_a_too_short_duration():
    with pytest.raises(ValueError, match='too short'):
        st.transfer_procedure(60.0, PARAMS)


def test_procedure_refuses_a_landing_outside_the_joint_ranges():
    with pytest.raises(ValueError, match='landing telescope = 26.0 is outside'):
        st.transfer_procedure(300.0, PARAMS, st.Landing(telescope=26.0))


def test_trial_takes_gravity_and_the_stowed_length_from_the_parameters():
    spec = st.TrialSpec(duration_s=125.0, seed=9, compensation=st.Compensation(residual=0.0))
    params = dataclasses.replace(
        PARAMS, loads=dataclasses.replace(PARAMS.loads, gravity_m_s2=9.7),
        extension=dataclasses.replace(PARAMS.extension, retracted_length_m=16.5))
    for p in (PARAMS, params):
        trial = st.sample_trial(spec, p)
        still = trial['imu_t'] < 1.0   # before any hexapod pulse
        assert trial['linear_acceleration'][still, 2].mean() == pytest.approx(
            p.loads.gravity_m_s2, abs=0.01)
        assert trial['position'][0, 2] == p.extension.retracted_length_m


def test_imu_stamps_increase_with_jitter():
    t = st.imu_stamps(60.0, 200.0, 0.0005, np.random.default_rng(0))
    assert t.size == 12000
    dt = np.diff(t)
    assert (dt > 0.0).all()
    assert 0.0003 < (t - np.arange(t.size) / 200.0).std() < 0.0007


def test_wind_mean_and_turbulence():
    t = np.arange(0.0, 3600.0, 0.1)
    w = st.sample_wind(t, 20.0, 90.0, np.random.default_rng(3))
    assert np.abs(w[:, 0]).max() < 1e-9 and (w[:, 2] == 0.0).all()
    assert w[:, 1].mean() == pytest.approx(20.0, abs=1.0)
    f = np.geomspace(1.0 / 3600.0, 5.0, 100001)
    sigma = math.sqrt(integrate.trapezoid(st.froya(f, 20.0), f))
    assert w[:, 1].std() == pytest.approx(sigma, rel=0.25)
    assert 0.08 < sigma / 20.0 < 0.2      # offshore turbulence intensity


def test_trial_is_deterministic_per_seed():
    spec = st.TrialSpec(duration_s=125.0, seed=9)
    a, b = st.sample_trial(spec), st.sample_trial(spec)
    np.testing.assert_array_equal(a['linear_acceleration'], b['linear_acceleration'])
    c = st.sample_trial(st.TrialSpec(duration_s=125.0, seed=10))
    assert not np.array_equal(a['linear_acceleration'], c['linear_acceleration'])
    np.testing.assert_allclose(np.linalg.norm(a['orientation'], axis=1), 1.0)
