"""The gangway parameter loader (g25_dynamics.params, g25_io.params_file): shipped files and
every refusal."""
import copy
from pathlib import Path

import pytest
import yaml

from g25_dynamics.params import ParameterError, params_from_dict
from g25_io.params_file import default_params_path, load_params

CONFIG = Path(__file__).resolve().parent.parent / 'config'
RAW = yaml.safe_load((CONFIG / 'g25.yaml').read_text())


def edited(path, value):
    """A copy of config/g25.yaml with the dotted key set to ``value`` (or deleted if None)."""
    data = copy.deepcopy(RAW)
    *parents, key = path.split('.')
    node = data
    for name in parents:
        node = node[name]
    if value is None:
        del node[key]
    else:
        node[key] = value
    return data


def test_shipped_files_load_and_the_default_is_the_bundled_one():
    assert default_params_path() == CONFIG / 'g25.yaml'
    default, literal = load_params(), load_params(CONFIG / 'g25_literal.yaml')
    assert default == load_params(CONFIG / 'g25.yaml')
    # The two sets differ exactly as documented: second moments exchanged, k_r as printed.
    for boom in ('main_boom', 't_boom'):
        d, lit = getattr(default, boom), getattr(literal, boom)
        assert d.second_moment_vertical_m4 == lit.second_moment_lateral_m4
        assert d.second_moment_lateral_m4 == lit.second_moment_vertical_m4
    assert literal.base.rotational_stiffness_n_m_rad == pytest.approx(2 * 2.07e8)
    assert default.base.rotational_stiffness_n_m_rad == pytest.approx(4.1e7)


@pytest.mark.parametrize('key', ['main_boom.mass_kg', 'base.rotational_stiffness_n_m_rad',
                                 'mesh', 'damping.kelvin_voigt_eta_s'])
def test_missing_key_is_named(key):
    with pytest.raises(ParameterError, match=f'missing key {key}$'):
        params_from_dict(edited(key, None), 'g25.yaml')


@pytest.mark.parametrize('key', ['t_boom.colour', 'rotational_stiffness', 'wind.gust_factor'])
def test_unknown_key_is_named(key):
    with pytest.raises(ParameterError, match=f'unknown key {key}$'):
        params_from_dict(edited(key, 1.0), 'g25.yaml')


@pytest.mark.parametrize('key', [
    'base.rotational_stiffness_n_m_rad', 'material.youngs_modulus_pa',
    'material.shear_modulus_pa', 'main_boom.second_moment_vertical_m4',
    't_boom.torsion_constant_m4', 'main_boom.mass_kg', 't_boom.mass_kg',
    't_boom.torsional_inertia_kg_m2'])
@pytest.mark.parametrize('value', [0.0, -1.0])
def test_non_positive_stiffness_or_mass_is_named(key, value):
    with pytest.raises(ParameterError, match=f'{key} must be positive'):
        params_from_dict(edited(key, value), 'g25.yaml')


@pytest.mark.parametrize('key, value', [('main_boom.mass_kg', 'heavy'),
                                        ('base.rotational_stiffness_n_m_rad', float('nan')),
                                        ('mesh.elements', 30.5)])
def test_non_numbers_are_named(key, value):
    with pytest.raises(ParameterError, match=key):
        params_from_dict(edited(key, value), 'g25.yaml')


@pytest.mark.parametrize('key, value, named', [
    ('extension.retracted_length_m', 25.0, 'extension.retracted_length_m'),
    ('extension.extended_length_m', 26.5, 'extension.extended_length_m'),
    ('extension.retracted_length_m', 13.0, 'extension.retracted_length_m'),
    ('main_boom.length_m', 10.0, 'extension.extended_length_m'),
])
def test_inconsistent_lengths_are_named(key, value, named):
    # retracted >= extended; extended >= L_M + L_T (no overlap); retracted <= L_T.
    with pytest.raises(ParameterError, match=named):
        params_from_dict(edited(key, value), 'g25.yaml')


def test_file_errors_name_the_file(tmp_path):
    broken = tmp_path / 'broken.yaml'
    broken.write_text('main_boom: [\n')
    with pytest.raises(ParameterError, match=f'{broken}: not valid YAML'):
        load_params(broken)
    with pytest.raises(ParameterError, match='absent.yaml: cannot read'):
        load_params(tmp_path / 'absent.yaml')
    partial = tmp_path / 'partial.yaml'
    partial.write_text(yaml.safe_dump(edited('loads', None)))
    with pytest.raises(ParameterError, match=f'{partial}: missing key loads'):
        load_params(partial)


def test_length_outside_the_extension_range_is_refused():
    params = load_params()
    assert params.check_length(20.5) == 20.5
    for bad in (15.9, 25.1, -1.0, float('nan')):
        with pytest.raises(ValueError, match='length'):
            params.check_length(bad)


def test_the_drive_bandwidth_may_be_left_out_and_is_bounded():
    assert params_from_dict(edited('joints.drive_bandwidth_hz', None)).joints.drive_bandwidth_hz \
        == 1.0
    with pytest.raises(ParameterError, match='joints.drive_bandwidth_hz must be at most 10 Hz'):
        params_from_dict(edited('joints.drive_bandwidth_hz', 12.0), 'g25.yaml')
    with pytest.raises(ParameterError, match='joints.drive_bandwidth_hz must be positive'):
        params_from_dict(edited('joints.drive_bandwidth_hz', 0.0), 'g25.yaml')


def test_the_overlap_section_may_be_left_out_and_then_is_rigid():
    from g25_dynamics.params import RIGID_OVERLAP
    assert params_from_dict(edited('overlap', None)).overlap == RIGID_OVERLAP
    assert load_params().overlap == RIGID_OVERLAP


@pytest.mark.parametrize('key', ['vertical_stiffness_n_m', 'lateral_stiffness_n_m',
                                 'torsional_stiffness_n_m_rad'])
@pytest.mark.parametrize('value', [0.0, -1.0, float('-inf'), float('nan')])
def test_an_interface_that_does_not_hold_the_t_boom_is_named(key, value):
    with pytest.raises(ParameterError, match=f'overlap.{key}'):
        params_from_dict(edited(f'overlap.{key}', value), 'g25.yaml')


def test_interface_values_finite_rigid_or_momentless():
    params = params_from_dict(edited('overlap.vertical_rotational_stiffness_n_m_rad', 0.0))
    assert params.overlap.vertical_rotational_stiffness_n_m_rad == 0.0
    params = params_from_dict(edited('overlap.lateral_stiffness_n_m', 5e7))
    assert params.overlap.lateral_stiffness_n_m == 5e7 and not params.overlap.rigid
    with pytest.raises(ParameterError, match='overlap.lateral_rotational_stiffness_n_m_rad'):
        params_from_dict(edited('overlap.lateral_rotational_stiffness_n_m_rad', -1.0))
    with pytest.raises(ParameterError, match='missing key overlap.torsional_stiffness_n_m_rad'):
        params_from_dict(edited('overlap.torsional_stiffness_n_m_rad', None))
    with pytest.raises(ParameterError, match='base.rotational_stiffness_n_m_rad must be finite'):
        params_from_dict(edited('base.rotational_stiffness_n_m_rad', float('inf')), 'g25.yaml')
