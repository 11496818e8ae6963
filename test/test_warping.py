"""Warping torsion (Vlasov) of the horizontal model against closed forms and exact solutions.

The torsion equation with warping is EΓ β'''' - GJ β'' - I_s ω² β = 0. Its exact solutions
here are independent of the FE code: the fork-ended bar's ω_n² = (EΓ k⁴ + GJ k²)/I_s,
k = nπ/L, and the frequency equations of the other end conditions, built from the state
[β, β', bimoment EΓ β'', torque GJ β' - EΓ β'''] and solved with brentq.
"""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import yaml

from g25_dynamics import beam, elements, reduction
from g25_dynamics.params import Overlap, ParameterError, params_from_dict
from g25_io.params_file import load_params

CONFIG = Path(__file__).resolve().parent.parent / 'config'
PARAMS = load_params(CONFIG / 'g25.yaml')
# A uniform bar of the gangway's torsional scale: GJ and I_s of the main boom and the warping
# rigidity of its four-chord estimate, λ = sqrt(EΓ / GJ) = 12.4 m (docs/VALIDATION.md §1.6).
LENGTH, GJ, INERTIA, EGAMMA = 25.0, 1.042e6, 797.5, 1.613e8
# Four-chord warping constants of the booms (m^6), Γ = I_vert b² (§1.6).
GAMMA_MAIN, GAMMA_TEE = 7.68e-4, 2.935e-4


def torsion_block(model):
    """K and M of the twist dofs [β, B] of a horizontal model."""
    dofs = np.unique(model.element_dofs[:, 4:])
    dofs = dofs[dofs >= 0]
    return model.K[np.ix_(dofs, dofs)], model.M[np.ix_(dofs, dofs)], dofs


def fe_torsion(model, n=5, drop=()):
    """Lowest torsion frequencies (rad/s) of the twist block, full-spectrum solver; ``drop``
    free indices (of the model) fixed in addition."""
    K, M, dofs = torsion_block(model)
    keep = ~np.isin(dofs, list(drop))
    values = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(values[:n])


def uniform(n_elements, warping=EGAMMA):
    return beam.uniform_mesh(LENGTH, n_elements, 170.0, 2.5e8, GJ, INERTIA,
                             warping_rigidity=warping)


def state_transfer(gj, inertia, egamma, length, omega):
    """Transfer matrices (one per entry of ``omega``, rad/s) of the state
    [β, β', EΓ β'', GJ β' - EΓ β'''] over a uniform segment.

    d/dy [β, β', β'', β'''] = A [...] with β'''' = (GJ β'' + I_s ω² β) / EΓ.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    a = np.zeros((omega.size, 4, 4))
    a[:, 0, 1] = a[:, 1, 2] = a[:, 2, 3] = 1.0
    a[:, 3, 0] = inertia * omega**2 / egamma
    a[:, 3, 2] = gj / egamma
    physical = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, egamma, 0], [0, gj, 0, -egamma]])
    return physical @ scipy.linalg.expm(a * length) @ np.linalg.inv(physical)


def exact_warping_torsion(sections, root, n, omega_max):
    """Frequencies (rad/s) of a chain of uniform segments ``[(GJ, I_s, EΓ, length)]``.

    ``root`` 'restrained' (β = β' = 0), 'fork' (β = EΓ β'' = 0) or 'free' (bimoment and
    torque zero); the tip is free; at the joints all four state entries are continuous.
    """
    unknown = {'restrained': [2, 3], 'fork': [1, 3], 'free': [0, 1]}[root]

    def tip_determinant(omega):
        chain = np.eye(4)
        for section in sections:
            chain = state_transfer(*section, omega) @ chain
        sub = chain[:, [2, 3]][:, :, unknown]
        return np.linalg.det(sub / np.abs(sub).max(axis=(1, 2), keepdims=True))

    grid = np.linspace(omega_max * 1e-3, omega_max, 4000)
    values = tip_determinant(grid)
    brackets = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))[:n]
    return np.array([scipy.optimize.brentq(lambda w: tip_determinant(w)[0], grid[i],
                                           grid[i + 1], xtol=1e-13) for i in brackets])


def with_warping(params, gamma_main, gamma_tee):
    return dataclasses.replace(
        params, main_boom=dataclasses.replace(params.main_boom, warping_constant_m6=gamma_main),
        t_boom=dataclasses.replace(params.t_boom, warping_constant_m6=gamma_tee))


def test_fork_ended_bar_matches_the_closed_form():
    # β = 0 at both ends, warping free (B free): β = sin(nπy/L) exactly.
    model = beam.horizontal_model(uniform(30), warping_restrained=False)
    k = np.arange(1, 6) * math.pi / LENGTH
    exact = np.sqrt((EGAMMA * k**4 + GJ * k**2) / INERTIA)
    omega = fe_torsion(model, drop=[model.tip_twist])
    assert np.max(np.abs(omega / exact - 1)) < 2e-4   # measured 5.1e-5 (mode 5; 60 el.: 3.2e-6)


@pytest.mark.parametrize('root', ['restrained', 'fork'])
def test_cantilever_with_warping_matches_the_frequency_equation(root):
    exact = exact_warping_torsion([(GJ, INERTIA, EGAMMA, LENGTH)], root, 5, 200.0)
    model = beam.horizontal_model(uniform(30), warping_restrained=root == 'restrained')
    errors = np.abs(fe_torsion(model) / exact - 1)
    assert errors.max() < 1e-4   # measured 3.4e-5 restrained, 2.7e-5 fork (mode 5)
    coarse = np.abs(fe_torsion(beam.horizontal_model(
        uniform(12), warping_restrained=root == 'restrained')) / exact - 1)
    assert np.min(np.log(coarse[2:] / errors[2:]) / np.log(30 / 12)) > 3.5   # measured 3.9-4.0


def test_saint_venant_limit():
    # Γ = 0 is the Saint-Venant model exactly (no warping term enters the matrices) ...
    np.testing.assert_array_equal(elements.coupled_stiffness(2.5e8, GJ, 1.3, 0.0),
                                  elements.coupled_stiffness(2.5e8, GJ, 1.3))
    saint_venant = (2 * np.arange(1, 6) - 1) * math.pi / (2 * LENGTH) * math.sqrt(GJ / INERTIA)
    sv_model = beam.horizontal_model(uniform(30, 0.0))
    assert np.max(np.abs(fe_torsion(sv_model) / saint_venant - 1)) < 1e-6   # measured 1.6e-7
    # ... and as Γ -> 0 the restrained cantilever tends to it, the gap about λ/L (the
    # boundary layer of length λ = sqrt(EΓ/GJ) at the hinge); the FE follows while h < λ.
    for lam, gap_measured in ((4.0, 0.208), (2.0, 0.0938), (1.0, 0.0436)):
        exact = exact_warping_torsion([(GJ, INERTIA, GJ * lam**2, LENGTH)], 'restrained', 1, 5.0)
        fe = fe_torsion(beam.horizontal_model(uniform(30, GJ * lam**2)), 1)
        assert abs(fe[0] / exact[0] - 1) < 5e-5      # measured 2.7e-7, 1.8e-6, 1.3e-5 (h = 0.83 m)
        assert exact[0] / saint_venant[0] - 1 == pytest.approx(gap_measured, rel=0.05)


@pytest.mark.parametrize('length', [16.0, 20.5, 25.0])
@pytest.mark.parametrize('root', ['restrained', 'fork'])
def test_stepped_gangway_with_warping_matches_the_segment_chain(length, root):
    # The four-chord Γ of both booms, e = 0: the exact chain of the three segments with β, β',
    # bimoment and torque continuous at the steps (the summed-section idealization); the FE
    # shares B across the steps since both booms warp.
    params = with_warping(PARAMS, GAMMA_MAIN, GAMMA_TEE)
    e, g = params.material.youngs_modulus_pa, params.material.shear_modulus_pa
    m, t = params.main_boom, params.t_boom
    sections = [(g * j, i, e * w) for j, i, w in (
        (m.torsion_constant_m4, m.torsional_inertia_per_length, m.warping_constant_m6),
        (m.torsion_constant_m4 + t.torsion_constant_m4,
         m.torsional_inertia_per_length + t.torsional_inertia_per_length,
         m.warping_constant_m6 + t.warping_constant_m6),
        (t.torsion_constant_m4, t.torsional_inertia_per_length, t.warping_constant_m6))]
    chain = [s + (part,) for s, part in zip(sections, beam.segment_lengths(params, length))]
    exact = exact_warping_torsion(chain, root, 5, 400.0)
    mesh = dataclasses.replace(beam.stepped_mesh(params, length),
                               mass_offset_per_length=np.zeros(params.mesh.elements, float))
    model = beam.horizontal_model(mesh, warping_restrained=root == 'restrained')
    assert np.max(np.abs(fe_torsion(model) / exact - 1)) < 1e-4   # measured 2.7e-5 to 3.6e-5


@pytest.mark.parametrize('length', [16.0, 20.5, 25.0])
def test_two_beam_overlap_warps_each_boom_with_its_own_constant(length):
    # Soft wheels leave the T-boom a free body: the two-beam overlap is then two uniform bars,
    # each with its own EΓ (not the sum), the main boom restrained at the hinge, both free to
    # warp at the wheels, and B one unknown at the wheel node inside each (B' jumps, not B).
    # e = 0; exact: the main boom's restrained-free and the T-boom's free-free frequency
    # equations, whose union the FE torsion block must give after the T-boom's rigid twist.
    params = dataclasses.replace(with_warping(PARAMS, GAMMA_MAIN, GAMMA_TEE),
                                 overlap=Overlap(10.0, 10.0, 0.0, 0.0, 10.0))
    mesh = beam.stepped_mesh(params, length)
    mesh = dataclasses.replace(mesh, mass_offset_per_length=np.zeros(mesh.owner.size))
    e, g = params.material.youngs_modulus_pa, params.material.shear_modulus_pa
    m, t = params.main_boom, params.t_boom
    exact = np.sort(np.concatenate([exact_warping_torsion(
        [(g * b.torsion_constant_m4, b.torsional_inertia_per_length, e * b.warping_constant_m6,
          b.length_m)], root, 5, 400.0) for b, root in ((m, 'restrained'), (t, 'free'))]))[:5]
    omega = fe_torsion(beam.horizontal_model(mesh), 6)
    assert omega[0] < 0.1                                     # measured 0.049 rad/s
    # The wheel springs' coupling (error as k) dominates: B released at the wheel nodes would
    # be 14 to 57 % low, EΓ summed in the overlap up to 58 % high.
    assert np.max(np.abs(omega[1:] / exact - 1)) < 1e-4       # measured 2.1e-5 to 5.1e-5


def test_warping_constant_must_not_be_negative():
    raw = yaml.safe_load((CONFIG / 'g25.yaml').read_text())
    assert params_from_dict(raw).t_boom.warping_constant_m6 == 0.0
    raw['t_boom']['warping_constant_m6'] = -1e-6
    with pytest.raises(ParameterError, match='t_boom.warping_constant_m6 must not be negative'):
        params_from_dict(raw, 'g25.yaml')


def test_the_length_grid_carries_the_warping_model():
    # The simulator's planes come from beam.gangway_models: with Γ > 0 the hinge B is fixed,
    # each step node has one B, and the field transfer between meshes keeps that map (onto
    # its own mesh it is the identity).
    params = with_warping(PARAMS, GAMMA_MAIN, GAMMA_TEE)
    _, plain = beam.gangway_models(PARAMS, 20.5)
    _, model = beam.gangway_models(params, 20.5)
    assert model.size == plain.size - 1 - plain.mesh.step_nodes.size
    np.testing.assert_array_equal(reduction.field_transfer(model, model), np.eye(model.size))


def test_a_warping_constant_says_the_base_stress_leaves_out_its_normal_stress(tmp_path):
    # The node logs these lines as WARN at start, g25 simulate and g25 replay as warnings.
    assert PARAMS.stress_omissions() == []
    raw = yaml.safe_load((CONFIG / 'g25.yaml').read_text())
    raw['main_boom']['warping_constant_m6'] = GAMMA_MAIN
    path = tmp_path / 'warping.yaml'
    path.write_text(yaml.safe_dump(raw))
    (line,) = load_params(path).stress_omissions()
    assert line.startswith('main_boom.warping_constant_m6 = ') and 'understated' in line
