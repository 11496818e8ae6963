"""Operational modal analysis (``g25_dynamics.identification``, SSI-cov) against the exact
modes of a known system: a three-storey shear frame (unit masses, springs 400 N/m, modal
damping 1, 1.5 and 2 %) driven by white noise at every mass, its displacements sampled at
100 Hz with 5 % sensor noise, simulated by the exact discretisation of its state-space model
(``scipy.signal.cont2discrete``, zero-order hold, ``dlsim``): whatever the input's spectrum,
the sampled system's poles are exactly exp(lambda dt) of the continuous ones, so the
eigenvalues of the continuous model are the truth."""
import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from g25_dynamics import identification

DT = 0.01
ZETA = np.array([0.01, 0.015, 0.02])


def shear_frame():
    """(continuous A, B, mode shapes) of the frame; forces at the three masses."""
    K = 400.0 * np.array([[2, -1, 0], [-1, 2, -1], [0, -1, 1.0]])
    omega2, phi = scipy.linalg.eigh(K)
    C = phi @ np.diag(2 * ZETA * np.sqrt(omega2)) @ phi.T
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-K, -C]])
    return A, np.vstack([np.zeros((3, 3)), np.eye(3)]), phi


def exact_modes(A):
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    return np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam)


def response(A, B, seconds, seed, noise=0.05):
    rng = np.random.default_rng(seed)
    sampled = scipy.signal.cont2discrete((A, B, np.hstack([np.eye(3), np.zeros((3, 3))]),
                                          np.zeros((3, 3))), DT)
    _, y, _ = scipy.signal.dlsim(sampled, rng.standard_normal((int(seconds / DT), 3)))
    return y + noise * y.std(axis=0) * rng.standard_normal(y.shape)


@pytest.mark.parametrize('seed', [1, 4])
def test_ssi_finds_the_exact_modes_of_a_known_system(seed):
    A, B, phi = shear_frame()
    f0, zeta0 = exact_modes(A)
    modes = identification.identify_modes(response(A, B, 1200.0, seed), DT, block_rows=100,
                                          max_order=30, f_range=(0.2, 20.0))
    assert len(modes) == 3  # no spurious mode kept
    f = np.array([m.f_hz for m in modes])
    zeta = np.array([m.zeta for m in modes])
    assert np.all(np.abs(f - f0) <= 5e-3 * f0)  # measured: at most 0.18 % over 8 seeds
    assert np.all(np.abs(f - f0) <= 4 * np.array([m.f_std_hz for m in modes]))
    assert np.all(np.abs(zeta - zeta0) <= 0.25 * zeta0)  # measured: at most 21 %
    for mode, shape in zip(modes, phi.T):
        assert identification.modal_assurance(mode.shape, shape) > 0.999


def test_noise_alone_has_no_modes():
    y = np.random.default_rng(5).standard_normal((120_000, 3))
    assert identification.identify_modes(y, DT, block_rows=100, max_order=30,
                                         f_range=(0.2, 20.0)) == []


def test_correlations_and_the_toeplitz_layout():
    """R_i of a known sequence by hand, and T[r, c] = R_(p + r - c)."""
    y = np.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, -2.0]])
    R = identification.output_correlations(y, 2)
    assert np.allclose(R[0], np.diag([0.5, 2.0]))
    assert np.allclose(R[1], np.array([[0.0, -2.0], [4.0, 0.0]]) / 3)  # y1 y0ᵀ + y2 y1ᵀ + y3 y2ᵀ
    T = identification.block_toeplitz(np.arange(5)[:, None, None] * np.ones((5, 2, 2)), 2)
    assert np.allclose(T[:2, :2], 2) and np.allclose(T[:2, 2:], 1)
    assert np.allclose(T[2:, :2], 3) and np.allclose(T[2:, 2:], 2)
