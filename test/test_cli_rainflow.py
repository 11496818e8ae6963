"""``g25 rainflow`` as docs/INTERFACE.md gives it."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from g25_fatigue.sn_curve import parse_sn_curve
from g25_monitor.cli import main

REPO = Path(__file__).resolve().parent.parent
ASTM = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
ASTM_CYCLES = [[3, -0.5, 0.5], [4, -1, 0.5], [4, 1, 1], [8, 1, 0.5], [9, 0.5, 0.5],
               [8, 0, 0.5], [6, 1, 0.5]]
# By hand (ASTM E1049 5.4.4): 3 and 4 close as halves holding the start point, 4 as a full
# cycle, 8 (-3 to 5) as a half when -4 comes; the residue 5, -4, 4, -2 is left: 9, 8, 6.
ASTM_RESIDUE_RANGES = [9, 8, 6]


def test_contract_output_on_a_csv_in_a_subprocess(tmp_path):
    csv = tmp_path / 'stress.csv'
    csv.write_text('\n'.join(f'{v * 1e7:g}' for v in ASTM) + '\n')
    done = subprocess.run([sys.executable, '-m', 'g25_monitor.cli', 'rainflow', str(csv),
                           '--json'], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert set(result) == {'cycles', 'damage', 'residue_damage'}
    assert result['cycles'] == [[r * 1e7, m * 1e7, n] for r, m, n in ASTM_CYCLES]
    cycles = np.array(result['cycles'])
    assert result['damage'] == parse_sn_curve('B1').damage(cycles[:, 0], cycles[:, 2])
    # 30 ... 90 MPa, all below the B1 knee (106.97 MPa): m = 5, log a = 17.146.
    s_residue = 10.0 * np.array(ASTM_RESIDUE_RANGES)
    assert result['residue_damage'] == pytest.approx(
        np.sum(0.5 * s_residue ** 5) / 10 ** 17.146, rel=1e-12)
    s_closed = 10.0 * np.array([3, 4, 4, 8])
    n_closed = np.array([0.5, 0.5, 1, 0.5])
    assert result['damage'] - result['residue_damage'] == pytest.approx(
        np.sum(n_closed * s_closed ** 5) / 10 ** 17.146, rel=1e-12)


def test_column_and_curve_and_npy(tmp_path, capsys):
    csv = tmp_path / 'series.csv'
    csv.write_text(''.join(f'{i * 0.1},{v * 2e7}\n' for i, v in enumerate(ASTM)))
    assert main(['rainflow', str(csv), '--column', '1', '--sn-curve', 'm=4,log_a=15.117',
                 '--json']) == 0
    from_csv = json.loads(capsys.readouterr().out)
    npy = tmp_path / 'series.npy'
    np.save(npy, np.array(ASTM, dtype=float) * 2e7)
    assert main(['rainflow', str(npy), '--sn-curve', 'm=4,log_a=15.117', '--json']) == 0
    assert json.loads(capsys.readouterr().out) == from_csv
    s = np.array([3, 4, 4, 8, 9, 8, 6]) * 20.0   # MPa
    n = np.array([0.5, 0.5, 1, 0.5, 0.5, 0.5, 0.5])
    assert from_csv['damage'] == pytest.approx(np.sum(n * s ** 4) / 10 ** 15.117, rel=1e-12)
    s_residue = 20.0 * np.array(ASTM_RESIDUE_RANGES)
    assert from_csv['residue_damage'] == pytest.approx(
        np.sum(0.5 * s_residue ** 4) / 10 ** 15.117, rel=1e-12)


@pytest.mark.parametrize('content, expected', [
    ('', 'empty'),
    ('\n\n', 'empty'),
    ('1e6\n2e6\nabc\n3e6\n', 'line 3: not a number'),
    ('1e6\nnan\n', 'line 2: nan is not a finite stress'),
    ('1e6\n-inf\n', 'line 2: -inf is not a finite stress'),
])
def test_bad_csv_gives_a_one_line_error_naming_the_line(tmp_path, capsys, content, expected):
    csv = tmp_path / 'bad.csv'
    csv.write_text(content)
    assert main(['rainflow', str(csv), '--json']) != 0
    captured = capsys.readouterr()
    assert captured.out == ''
    assert captured.err.count('\n') == 1 and expected in captured.err and str(csv) in captured.err


@pytest.mark.parametrize('args, expected', [
    (['--column', '2'], 'line 1: no column 2'),
    (['--column', 'x'], '--column must be a whole number'),
    (['--sn-curve', 'B9'], "S-N curve 'B9'"),
])
def test_bad_options_give_a_one_line_error(tmp_path, capsys, args, expected):
    csv = tmp_path / 'ok.csv'
    csv.write_text('1,2\n3,4\n')
    assert main(['rainflow', str(csv), *args, '--json']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and expected in err


def test_nan_in_npy_names_the_row(tmp_path, capsys):
    npy = tmp_path / 'bad.npy'
    np.save(npy, np.array([1.0, 2.0, np.nan]))
    assert main(['rainflow', str(npy), '--json']) == 2
    assert 'line 3' in capsys.readouterr().err
