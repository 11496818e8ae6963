"""The stepped FE beam model (g25_dynamics.beam) against closed-form and independent solutions."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from g25_dynamics import beam, elements
from g25_io.params_file import load_params

CONFIG = Path(__file__).resolve().parent.parent / 'config'
PARAMS = load_params(CONFIG / 'g25.yaml')
LITERAL = load_params(CONFIG / 'g25_literal.yaml')
DEFAULT_ELEMENTS = PARAMS.mesh.elements
LENGTHS = (16.0, 20.5, 25.0)

# Clamped-free Euler-Bernoulli beam: roots of 1 + cos(βL) cosh(βL) = 0.
CANTILEVER_BETA_L = np.array([1.87510, 4.69409, 7.85476, 10.99554, 14.13717])
# A uniform beam of roughly the gangway's size (the values only set the scale).
LENGTH, MASS_PER_LENGTH, EI = 25.0, 170.0, 2.5e8


def block(model, part):
    """K and M of the bending (part 0) or torsion (part 1) dofs of a horizontal model."""
    dofs = np.unique(model.element_dofs[:, 4 * part:4 * part + 4])
    dofs = dofs[dofs >= 0]
    return model.K[np.ix_(dofs, dofs)], model.M[np.ix_(dofs, dofs)]


def eigenfrequencies(stiffness, mass, n=5):
    return np.sqrt(scipy.linalg.eigh(stiffness, mass, eigvals_only=True)[:n])


def without_offset(mesh):
    return dataclasses.replace(mesh, mass_offset_per_length=np.zeros_like(mesh.segment, float))


def test_uniform_cantilever_matches_the_clamped_free_roots():
    # The horizontal model is clamped (v = θ = 0); with e = 0 its bending block is the
    # plain cantilever, without the conditioning cost of a huge k_r in the vertical model.
    mesh = beam.uniform_mesh(LENGTH, DEFAULT_ELEMENTS, MASS_PER_LENGTH, EI)
    omega = eigenfrequencies(*block(beam.horizontal_model(mesh), 0))
    exact = CANTILEVER_BETA_L**2 / LENGTH**2 * math.sqrt(EI / MASS_PER_LENGTH)
    assert np.max(np.abs(omega / exact - 1)) < 1e-3   # measured 3.4e-5 (mode 5)


def spring_beam_roots(kappa, n):
    """Roots λ = βL of a beam with w(0) = 0, EI w''(0) = k_r w'(0), free tip; κ = k_r L / EI.

    w = A cosh βy + B sinh βy + C cos βy + D sin βy; the four conditions as a 4x4 matrix,
    the two tip rows divided by cosh λ to keep the determinant well scaled.
    """
    def det(lam):
        ch, sh, c, s = np.cosh(lam), np.sinh(lam), np.cos(lam), np.sin(lam)
        return np.linalg.det(np.array([
            [1.0, 0.0, 1.0, 0.0],                     # w(0) = 0
            [lam, -kappa, -lam, -kappa],              # (EI/L²)λ²(A - C) = k_r(λ/L)(B + D)
            [1.0, sh / ch, -c / ch, -s / ch],         # w''(L) = 0
            [sh / ch, 1.0, s / ch, -c / ch]]))        # w'''(L) = 0
    grid = np.linspace(0.05, 5.0 * n, 200 * n)
    values = np.array([det(x) for x in grid])
    brackets = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))[:n]
    return np.array([scipy.optimize.brentq(det, grid[i], grid[i + 1], xtol=1e-14)
                     for i in brackets])


@pytest.mark.parametrize('kappa', [0.5, 4.0, 40.0])   # the gangway's k_r L / EI is about 4
def test_rotational_base_spring_matches_the_frequency_equation(kappa):
    roots = spring_beam_roots(kappa, 5)
    assert roots.size == 5
    exact = roots**2 / LENGTH**2 * math.sqrt(EI / MASS_PER_LENGTH)
    mesh = beam.uniform_mesh(LENGTH, DEFAULT_ELEMENTS, MASS_PER_LENGTH, EI)
    omega, _ = beam.natural_frequencies(beam.vertical_model(mesh, kappa * EI / LENGTH), 5)
    assert np.max(np.abs(omega / exact - 1)) < 1e-4   # measured 3.2e-5 (mode 5)


@pytest.mark.parametrize('k_r', [4.1e7, 1e10])
def test_uniform_tip_load_deflection(k_r):
    load = 300.0 * 9.81
    mesh = beam.uniform_mesh(LENGTH, DEFAULT_ELEMENTS, MASS_PER_LENGTH, EI)
    vertical = beam.vertical_model(mesh, k_r)
    tip = beam.static_deflection(vertical, beam.tip_load(vertical, load))[vertical.tip]
    assert tip == pytest.approx(load * LENGTH**3 / (3 * EI) + load * LENGTH**2 / k_r, rel=1e-9)
    horizontal = beam.horizontal_model(mesh)
    tip = beam.static_deflection(horizontal, beam.tip_load(horizontal, load))[horizontal.tip]
    assert tip == pytest.approx(load * LENGTH**3 / (3 * EI), rel=1e-9)


@pytest.mark.parametrize('length', LENGTHS)
def test_stepped_tip_load_deflection_matches_the_unit_load_integral(length):
    # δ = P ∫ (L - y)² / EI(y) dy + P L² / k_r, piecewise over main boom, overlap and T-boom.
    load = 300.0 * 9.81
    main, tee, e = PARAMS.main_boom, PARAMS.t_boom, PARAMS.material.youngs_modulus_pa
    ends = [0.0, length - tee.length_m, main.length_m, length]
    rigidities = [e * main.second_moment_vertical_m4,
                  e * (main.second_moment_vertical_m4 + tee.second_moment_vertical_m4),
                  e * tee.second_moment_vertical_m4]
    k_r = PARAMS.base.rotational_stiffness_n_m_rad
    exact = load * length**2 / k_r + sum(
        load * ((length - a)**3 - (length - b)**3) / (3 * ei)
        for a, b, ei in zip(ends[:-1], ends[1:], rigidities))
    vertical, _ = beam.gangway_models(PARAMS, length)
    tip = beam.static_deflection(vertical, beam.tip_load(vertical, load))[vertical.tip]
    assert tip == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize('length', LENGTHS)
def test_stepped_model_is_mesh_converged_at_the_default_mesh(length):
    coarse = beam.gangway_models(PARAMS, length)
    fine = beam.gangway_models(PARAMS, length, 2 * DEFAULT_ELEMENTS)
    for a, b in zip(coarse, fine):
        omega_a, _ = beam.natural_frequencies(a, 5)
        omega_b, _ = beam.natural_frequencies(b, 5)
        assert np.max(np.abs(omega_a / omega_b - 1)) < 5e-3   # measured 2.6e-5


@pytest.mark.parametrize('params', [PARAMS, LITERAL], ids=['default', 'literal'])
@pytest.mark.parametrize('length', LENGTHS)
def test_matrices_are_symmetric_positive_definite_after_the_bcs(params, length):
    for model in beam.gangway_models(params, length):
        for matrix in (model.M, model.K):
            np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=1e-14 * np.abs(matrix).max())
            np.linalg.cholesky(matrix)   # raises LinAlgError unless positive definite


def chain(element_stiffness, rigidity, mass_per_length, lengths, fixed):
    """K and M of a chain of Hermite elements (2 dofs a node), the first ``fixed`` dofs removed."""
    size = 2 * lengths.size + 2
    K, M = np.zeros((size, size)), np.zeros((size, size))
    for e, le in enumerate(lengths):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += element_stiffness(rigidity[e], le)
        M[2 * e:2 * e + 4, 2 * e:2 * e + 4] += elements.bending_mass(mass_per_length[e], le)
    return K[fixed:, fixed:], M[fixed:, fixed:]


def test_coupled_element_without_offset_is_bending_plus_torsion():
    # The gangway at 25 m with e = 0 and the thesis's continuous B: its coupled frequencies
    # must be the union of a bending-only (v, θ clamped) and a torsion-only (β clamped) FE
    # model assembled here.
    mesh = without_offset(beam.stepped_mesh(PARAMS, 25.0))
    coupled, _ = beam.natural_frequencies(beam.horizontal_model(mesh, False), 12)
    le = mesh.element_lengths
    bending = chain(elements.bending_stiffness, mesh.flexural_rigidity_lateral,
                    mesh.mass_per_length, le, 2)
    torsion = chain(elements.torsion_stiffness, mesh.torsional_rigidity,
                    mesh.torsional_inertia_per_length, le, 1)
    union = np.sort(np.concatenate([eigenfrequencies(*bending, 12),
                                    eigenfrequencies(*torsion, 12)]))[:12]
    # measured 8.6e-8 through natural_frequencies' subset solver, 4e-10 with the full
    # spectrum: the rounding of K, M is amplified by their spread of eigenvalues.
    np.testing.assert_allclose(coupled, union, rtol=1e-6)


def test_coupled_uniform_beam_without_offset_matches_both_closed_forms():
    gj, inertia = 1.0e6, 400.0    # torsion modes fall between the bending ones
    mesh = beam.uniform_mesh(LENGTH, DEFAULT_ELEMENTS, MASS_PER_LENGTH, EI, gj, inertia)
    omega, _ = beam.natural_frequencies(beam.horizontal_model(mesh), 8)
    bending = CANTILEVER_BETA_L**2 / LENGTH**2 * math.sqrt(EI / MASS_PER_LENGTH)
    torsion = (2 * np.arange(1, 9) - 1) * math.pi / (2 * LENGTH) * math.sqrt(gj / inertia)
    exact = np.sort(np.concatenate([bending, torsion]))[:8]
    assert np.max(np.abs(omega / exact - 1)) < 1e-3   # measured 4.4e-6


def stepped_shaft_torsion(params, length, n):
    """Exact clamped-free torsion frequencies of the three-segment shaft (rad/s).

    Each uniform segment carries [β, T = GJ β'] by the transfer matrix of β'' + k² β = 0,
    k = ω sqrt(I_s / GJ); β(0) = 0 and T(L) = 0.
    """
    main, tee, shear = params.main_boom, params.t_boom, params.material.shear_modulus_pa
    sections = [(shear * main.torsion_constant_m4, main.torsional_inertia_per_length),
                (shear * (main.torsion_constant_m4 + tee.torsion_constant_m4),
                 main.torsional_inertia_per_length + tee.torsional_inertia_per_length),
                (shear * tee.torsion_constant_m4, tee.torsional_inertia_per_length)]
    parts = beam.segment_lengths(params, length)

    def tip_torque(omega):
        state = np.array([0.0, 1.0])
        for part, (gj, inertia) in zip(parts, sections):
            k = omega * math.sqrt(inertia / gj)
            state = np.array([[math.cos(k * part), math.sin(k * part) / (gj * k)],
                              [-gj * k * math.sin(k * part), math.cos(k * part)]]) @ state
        return state[1]

    grid = np.linspace(0.05, 60.0, 6000)
    values = np.array([tip_torque(w) for w in grid])
    brackets = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))[:n]
    return np.array([scipy.optimize.brentq(tip_torque, grid[i], grid[i + 1], xtol=1e-13)
                     for i in brackets])


def torsion_errors(length, n_elements, release):
    """Relative errors of the first five torsion frequencies (e = 0) and the largest element."""
    mesh = without_offset(beam.stepped_mesh(PARAMS, length, n_elements))
    omega = eigenfrequencies(*block(beam.horizontal_model(mesh, release), 1))
    return np.abs(omega / stepped_shaft_torsion(PARAMS, length, 5) - 1), mesh.element_lengths.max()


@pytest.mark.parametrize('length', LENGTHS)
def test_torsion_converges_at_the_section_steps_only_with_the_released_rate(length):
    # Observed order p = ln(err_coarse / err_fine) / ln(h_coarse / h_fine), modes 3 to 5
    # (modes 1, 2 of the released form reach rounding on the fine mesh).
    orders = {}
    for release in (True, False):
        coarse, h_coarse = torsion_errors(length, 12, release)
        fine, h_fine = torsion_errors(length, 48, release)
        orders[release] = np.log(coarse[2:] / fine[2:]) / np.log(h_coarse / h_fine)
        default, _ = torsion_errors(length, DEFAULT_ELEMENTS, release)
        if release:
            assert default.max() < 1e-6     # measured 1.7e-7
        else:
            assert default.max() > 1e-4     # measured 3.7e-4 to 1.7e-3: the forced B costs
    assert orders[True].min() > 4.5         # measured 5.1 to 6.0 (cubic twist: h^6)
    assert orders[False].max() < 1.5        # measured 0.7 to 1.0: the step pins it to O(h)


def test_torsion_dominated_modes_of_the_coupled_gangway_converge_with_the_released_rate():
    # Default gangway (e = 0.3 m), 25 m: modes with over 90 % of their kinetic energy in
    # twist, against a four times finer released mesh. The full-spectrum solver keeps the
    # fine reference's rounding (about 1e-9 here) well below the errors compared.
    def torsion_modes(n, release):
        model = beam.gangway_models(PARAMS, 25.0, n, release_torsion_rate=release)[1]
        eigenvalues, shapes = scipy.linalg.eigh(model.K, model.M)
        omega, shapes = np.sqrt(eigenvalues[:5]), shapes[:, :5]
        dofs = np.unique(model.element_dofs[:, 4:])
        dofs = dofs[dofs >= 0]
        share = np.einsum('ik,ij,jk->k', shapes[dofs], model.M[np.ix_(dofs, dofs)],
                          shapes[dofs])
        return omega[share > 0.9]
    reference = torsion_modes(4 * DEFAULT_ELEMENTS, True)
    assert reference.size == 4
    released = np.abs(torsion_modes(DEFAULT_ELEMENTS, True) / reference - 1)
    forced = np.abs(torsion_modes(DEFAULT_ELEMENTS, False) / reference - 1)
    assert released.max() < 1e-6      # measured 1.4e-7
    assert forced.min() > 1e-4        # measured 6.7e-4 to 9.0e-4


def test_nodal_values_expand_free_vectors_with_zeros_at_fixed_dofs():
    vertical, horizontal = beam.gangway_models(PARAMS, 20.5)
    omega, shapes = beam.natural_frequencies(horizontal, 3)
    nodal = beam.nodal_values(horizontal, shapes)
    n_nodes = horizontal.mesh.nodes.size
    assert set(nodal) == {'v', 'theta', 'beta', 'B'}
    assert all(values.shape == (n_nodes, 3) for values in nodal.values())
    assert np.all(nodal['v'][0] == 0) and np.all(nodal['theta'][0] == 0)
    assert np.all(nodal['beta'][0] == 0)
    np.testing.assert_array_equal(nodal['beta'][-1], shapes[horizontal.tip_twist])
    x = beam.static_deflection(vertical, beam.tip_load(vertical, 1.0))
    nodal = beam.nodal_values(vertical, x)
    assert nodal['w'][0] == 0 and nodal['w'][-1] == x[vertical.tip]
    np.testing.assert_array_equal(nodal['w'][1:], x[vertical.deflection_dofs()[1:]])
