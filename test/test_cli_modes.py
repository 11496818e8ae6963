"""``g25 modes`` as the contract gives it, run as a user runs it (a subprocess)."""
import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from g25_dynamics import beam
from g25_io.params_file import load_params
from g25_monitor import cli

ROOT = Path(__file__).resolve().parent.parent


def g25(*args):
    return subprocess.run([sys.executable, '-m', 'g25_monitor.cli', 'modes', *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)


def test_json_output_follows_the_contract():
    run = g25('--length', '25', '--json')
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)      # one JSON object and nothing else
    assert list(out) == ['length_m', 'vertical', 'horizontal']
    assert out['length_m'] == 25.0
    vertical, horizontal = beam.gangway_models(load_params(ROOT / 'config' / 'g25.yaml'), 25.0)
    for plane, model in (('vertical', vertical), ('horizontal', horizontal)):
        assert list(out[plane]) == ['omega_rad_s', 'f_hz']
        omega = np.array(out[plane]['omega_rad_s'])
        assert omega.size >= 5 and np.all(np.diff(omega) > 0)
        np.testing.assert_allclose(out[plane]['f_hz'], omega / (2 * math.pi), rtol=1e-12)
        np.testing.assert_allclose(omega, beam.natural_frequencies(model, omega.size)[0],
                                   rtol=1e-9)


def test_params_modes_and_elements_options():
    run = g25('--length', '20.5', '--params', 'config/g25_literal.yaml', '--modes', '7',
              '--elements', '40', '--json')
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    vertical, _ = beam.gangway_models(load_params(ROOT / 'config' / 'g25_literal.yaml'),
                                      20.5, 40)
    np.testing.assert_allclose(out['vertical']['omega_rad_s'],
                               beam.natural_frequencies(vertical, 7)[0], rtol=1e-9)
    assert len(out['horizontal']['omega_rad_s']) == 7


@pytest.mark.parametrize('value', ['30', '-1', 'nan'])
def test_bad_length_gives_one_line_naming_it(value):
    run = g25('--length', value, '--json')
    assert run.returncode != 0 and run.stdout == ''
    assert run.stderr.count('\n') == 1 and '--length' in run.stderr and value in run.stderr


@pytest.mark.parametrize('args, named', [
    (['--length', 'ten'], '--length'),
    (['--length', 'inf'], '--length'),
    (['--length', '25', '--modes', '0'], '--modes'),
    (['--length', '25', '--elements', '2.5'], '--elements'),
    ([], '--length'),
])
def test_bad_options_give_one_line_naming_them(args, named, capsys):
    # In-process (the start-up of a subprocess each would dominate this file's run time).
    assert cli.main(['modes', *args, '--json']) == 2
    out, err = capsys.readouterr()
    assert out == '' and err.count('\n') == 1 and named in err


def test_broken_params_file_gives_one_line_naming_the_file_and_key(tmp_path):
    broken = tmp_path / 'broken.yaml'
    broken.write_text((ROOT / 'config' / 'g25.yaml').read_text().replace(
        'rotational_stiffness_n_m_rad: 4.1e+7', 'rotational_stiffness_n_m_rad: -4.1e+7'))
    for path, named in ((broken, 'base.rotational_stiffness_n_m_rad'),
                        (tmp_path / 'absent.yaml', 'absent.yaml')):
        run = g25('--length', '25', '--params', str(path), '--json')
        assert run.returncode != 0 and run.stdout == ''
        assert run.stderr.count('\n') == 1 and named in run.stderr and str(path) in run.stderr


def test_sweep_and_plots(tmp_path):
    run = g25('--sweep', '--length', '25', '--plot', str(tmp_path / 'plots'), '--json')
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    sweep = out['sweep']
    lengths = np.array(sweep['length_m'])
    assert lengths[0] == 16.0 and lengths[-1] == 25.0 and np.allclose(np.diff(lengths), 0.5)
    for plane in ('vertical', 'horizontal'):
        table = np.array(sweep[plane]['omega_rad_s'])
        assert table.shape == (lengths.size, 5)
        assert np.all(np.diff(table, axis=1) > 0)
        np.testing.assert_allclose(table[-1], out[plane]['omega_rad_s'], rtol=1e-12)
    # The extended gangway is the most flexible: ω1 falls with extension in both planes.
    assert np.all(np.diff(np.array(sweep['vertical']['omega_rad_s'])[:, 0]) < 0)
    assert np.all(np.diff(np.array(sweep['horizontal']['omega_rad_s'])[:, 0]) < 0)
    names = sorted(Path(p).name for p in out['plots'])
    assert names == ['modes_horizontal_L25m.png', 'modes_sweep.png', 'modes_vertical_L25m.png']
    for p in out['plots']:
        assert Path(p).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_sweep_alone_prints_a_table():
    run = g25('--sweep')
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.split()[:2] == ['L', '(m)'])
    rows = [line.split() for line in lines[header + 2:] if line.strip()]
    assert len(rows) == 19 and rows[0][0] == '16.00' and rows[-1][0] == '25.00'
    assert all(len(row) == 11 for row in rows)     # L, five vertical, five horizontal
    assert 'length_m' not in run.stdout
