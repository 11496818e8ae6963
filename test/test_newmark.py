"""Newmark-β (g25_dynamics.newmark) against solve_ivp RK45 and against energy conservation.

The systems are the gangway's own: the vertical FE model at full extension (thesis 4.1,
eq. 4.7, 4.8, k_r at the hinge) or its lowest modes with Kelvin-Voigt damping C = η K (eq.
4.17). The step is the simulator's default, 2.5 ms.
"""
import numpy as np
import pytest

from g25_dynamics import beam, kernel, reduction, transitions
from g25_dynamics.newmark import Newmark, integrate_rk45, newmark_constants
from g25_dynamics.simulator import SimulatorConfig
from g25_io.params_file import load_params

PARAMS = load_params()
DT = SimulatorConfig().time_step_s
LENGTH = PARAMS.extension.extended_length_m
VERTICAL, HORIZONTAL = beam.gangway_models(PARAMS, LENGTH)
ETA = PARAMS.damping.kelvin_voigt_eta_s


def modal_system(n_modes):
    """Lowest modes of the vertical plane: M = I, K = Ω², C = η Ω², tip row, inertial load."""
    omega, shapes = beam.natural_frequencies(VERTICAL, n_modes)
    inertial = shapes.T @ reduction.load_shapes(VERTICAL)[:, 0]   # Φᵀ M r (eq. 4.23)
    K = np.diag(omega ** 2)
    return np.eye(n_modes), ETA * K, K, shapes[VERTICAL.tip], inertial, omega, shapes


def newmark_vs_rk45(M, C, K, force, x0, v0, tip_row, duration=20.0):
    t = np.arange(0.0, duration + DT / 2, DT)
    forces = np.array([force(tk) for tk in t])
    tip_newmark = Newmark(M, C, K, DT).integrate(x0, v0, forces) @ tip_row
    tip_rk45 = integrate_rk45(M, C, K, force, x0, v0, t) @ tip_row
    return np.max(np.abs(tip_newmark - tip_rk45)) / np.max(np.abs(tip_rk45))


def test_transition_map_equals_the_step():
    """z_{n+1} = A z_n + B F_{n+1} reproduces step() (same factorization, App. B.4 steps 3-5)."""
    rng = np.random.default_rng(1)
    C = beam.damping_matrix(VERTICAL.K, ETA)
    for beta, gamma in ((0.25, 0.5), (0.3025, 0.6)):
        integrator = Newmark(VERTICAL.M, C, VERTICAL.K, DT, beta, gamma)
        A, B = integrator.transition()
        n = VERTICAL.size
        x, v, a = (rng.standard_normal(n) * 1e-3 for _ in range(3))
        force = rng.standard_normal(n) * 100.0
        stepped = np.concatenate(integrator.step(x, v, a, force))
        mapped = A @ np.concatenate([x, v, a]) + B @ force
        assert np.allclose(mapped, stepped, rtol=1e-9, atol=1e-12 * np.abs(stepped).max())


def test_the_kernel_step_equals_the_transition_map():
    """The simulator's step (``kernel._newmark_step``: the displacement rows of the map, the
    velocity and acceleration from Newmark's own relations) equals z' = A z + B s, also with
    the rigid rotation of a torque drive coupled through the mass matrix, and loads beyond
    ``n_loads`` left out."""
    rng = np.random.default_rng(2)
    C = beam.damping_matrix(VERTICAL.K, ETA)
    n = VERTICAL.size
    M = VERTICAL.M.copy()
    M[0, 1:] = M[1:, 0] = rng.standard_normal(n - 1) * 1e-3 * M[0, 0]  # a coupled coordinate
    for beta, gamma in ((0.25, 0.5), (0.3025, 0.6)):
        A, B = Newmark(M, C, VERTICAL.K, DT, beta, gamma).transition()
        B = B @ rng.standard_normal((n, 4))
        z = np.concatenate([rng.standard_normal(n) * s for s in (1e-3, 1e-2, 1e-1)])
        loads = rng.standard_normal(4) * 100.0
        constants = tuple(newmark_constants(DT, beta, gamma)[[0, 2, 3, 6, 7]])
        stepped = z.copy()
        kernel._newmark_step(A, B, stepped, loads, 3, constants, np.empty(n), False)
        mapped = A @ z + B[:, :3] @ loads[:3]
        assert np.allclose(stepped, mapped, rtol=1e-9, atol=1e-9 * np.abs(mapped).max())
        assert not transitions.decoupled(A)


def test_the_kernel_step_of_decoupled_modes_equals_the_transition_map():
    """Classical modes (M = I, C and K diagonal: a plane at rest at a fixed length): the
    transition's displacement rows couple each mode with itself only, and the kernel's step
    that takes just those three entries per row equals z' = A z + B s."""
    rng = np.random.default_rng(3)
    n = 6
    omega = 2 * np.pi * np.linspace(1.0, 25.0, n)
    A, B = Newmark(np.eye(n), np.diag(ETA * omega**2), np.diag(omega**2), DT).transition()
    assert transitions.decoupled(A)
    B = B @ rng.standard_normal((n, 4))
    z = np.concatenate([rng.standard_normal(n) * s for s in (1e-3, 1e-2, 1e-1)])
    loads = rng.standard_normal(4) * 100.0
    stepped = z.copy()
    kernel._newmark_step(A, B, stepped, loads, 4, tuple(newmark_constants(DT)[[0, 2, 3, 6, 7]]),
                         np.empty(n), True)
    mapped = A @ z + B @ loads
    assert np.allclose(stepped, mapped, rtol=1e-12, atol=1e-12 * np.abs(mapped).max())


def test_newmark_matches_rk45_under_base_excitation():
    """Thesis sinusoid (1 m at 0.2 Hz, eq. 4.23) on the 4 lowest vertical modes, 20 s."""
    M, C, K, tip, inertial, _, _ = modal_system(4)
    omega_b = 2 * np.pi * 0.2

    def force(t):  # -Φᵀ M r B̈ with B = sin(Ω t)
        return inertial * omega_b ** 2 * np.sin(omega_b * t)

    error = newmark_vs_rk45(M, C, K, force, np.zeros(4), np.zeros(4), tip)
    assert error < 1e-3, error   # measured 5.2e-5


def test_newmark_matches_rk45_after_a_released_tip_load():
    """Free decay from the static deflection under 1 kN at the tip (drift-away, App. C), 20 s."""
    M, C, K, tip, _, omega, shapes = modal_system(4)
    x0 = shapes.T @ beam.tip_load(VERTICAL, -1000.0) / omega ** 2
    error = newmark_vs_rk45(M, C, K, lambda t: np.zeros(4), x0, np.zeros(4), tip)
    assert error < 1e-3, error   # measured 2.5e-4: the period error (ω Δt)² / 12 of mode 1


def energy_history(model, beta, gamma, steps=10_000):
    """½ẋᵀMẋ + ½xᵀKx over an undamped free vibration of the full FE model."""
    integrator = Newmark(model.M, np.zeros_like(model.K), model.K, DT, beta, gamma)
    # Start from the static shape of a tip load plus a velocity in the second mode: a mix
    # of all modes, the stiff ones (ω Δt up to ~1e2) included.
    _, shapes = beam.natural_frequencies(model, 2)
    x = beam.static_deflection(model, beam.tip_load(model, -5000.0))
    v = 0.05 * shapes[:, 1] / abs(shapes[model.tip, 1])
    a = integrator.initial_acceleration(x, v, np.zeros(model.size))
    zero = np.zeros(model.size)
    energy = np.empty(steps + 1)
    energy[0] = 0.5 * v @ model.M @ v + 0.5 * x @ model.K @ x
    for k in range(steps):
        x, v, a = integrator.step(x, v, a, zero)
        energy[k + 1] = 0.5 * v @ model.M @ v + 0.5 * x @ model.K @ x
    return energy


@pytest.mark.parametrize('model', [VERTICAL, HORIZONTAL], ids=['vertical', 'horizontal'])
def test_average_acceleration_conserves_energy(model):
    """β = 1/4, γ = 1/2 is energy-conserving for an undamped linear system: 10,000 steps."""
    energy = energy_history(model, 0.25, 0.5)
    drift = np.max(np.abs(energy / energy[0] - 1.0))
    assert drift < 1e-6, drift   # measured ~1e-13 (round-off)


def test_energy_check_sees_numerical_dissipation():
    """The same measure detects the numerical damping of γ > 1/2 (the check can fail)."""
    energy = energy_history(VERTICAL, 0.3025, 0.6, steps=2000)
    assert energy[-1] / energy[0] < 1 - 1e-3
