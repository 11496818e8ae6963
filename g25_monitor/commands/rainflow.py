"""``g25 rainflow``: rainflow cycles (ASTM E1049-85) of a stress history and its Miner damage.

FILE is a CSV with one stress value in Pa per line, or with ``--column N`` the N-th
comma-separated field (from 0) of each line; or a ``.npy`` array (1-D, or 2-D with a column).
Blank lines are skipped. The residue is counted as half cycles; ``residue_damage`` is the
part of the damage that closing it at the end of the file adds.
"""
import math
from pathlib import Path

import numpy as np

from g25_fatigue.rainflow import StreamingRainflow
from g25_fatigue.sn_curve import parse_sn_curve


def add_parser(subparsers):
    p = subparsers.add_parser('rainflow', help='rainflow cycles and Miner damage of a stress file',
                              description=__doc__.splitlines()[0])
    p.add_argument('file', metavar='FILE', help='CSV (one value per line, Pa) or .npy')
    p.add_argument('--sn-curve', default='B1', metavar='CURVE',
                   help='B1..W3[:air|:seawater-cp|:free-corrosion] or m=4,log_a=15.117 '
                        '(default B1, in air)')
    p.add_argument('--column', metavar='N', help='CSV column counted from 0 (default 0)')
    p.set_defaults(func=run, format_text=format_text)
    return p


def _column(text):
    if text is None:
        return None
    if not text.isdigit():
        raise ValueError(f'--column must be a whole number >= 0, got {text!r}')
    return int(text)


def read_csv_stress(path, column=None):
    """Stress values (Pa) of a CSV file, one per line or in ``column`` (from 0).

    Raises
    ------
    ValueError
        On an empty file, a line that is not a number (or lacks the column) or a NaN or
        infinite value; the message names the file and the line (from 1).
    """
    values = []
    with open(path, encoding='utf-8') as stream:
        for number, line in enumerate(stream, start=1):
            if not line.strip():
                continue
            fields = line.split(',')
            index = 0 if column is None else column
            if index >= len(fields):
                raise ValueError(f'{path}: line {number}: no column {index}')
            try:
                value = float(fields[index])
            except ValueError:
                raise ValueError(f'{path}: line {number}: not a number: '
                                 f'{fields[index].strip()!r}') from None
            if not math.isfinite(value):
                raise ValueError(f'{path}: line {number}: {value} is not a finite stress')
            values.append(value)
    if not values:
        raise ValueError(f'{path}: empty: no stress values')
    return np.array(values)


def read_npy_stress(path, column=None):
    """Stress values (Pa) of a ``.npy`` array: 1-D, or ``column`` of a 2-D array.

    Raises
    ------
    ValueError
        On an empty or non-numeric array, a missing column or a NaN or infinite element; the
        message names the file and the element (the row, from 1, as for a CSV line).
    """
    array = np.load(path, allow_pickle=False)
    if array.ndim == 2:
        index = 0 if column is None else column
        if index >= array.shape[1]:
            raise ValueError(f'{path}: no column {index} (the array has {array.shape[1]})')
        array = array[:, index]
    elif array.ndim != 1 or column not in (None, 0):
        raise ValueError(f'{path}: expected a 1-D array (or 2-D with --column), '
                         f'got shape {array.shape}')
    if array.size == 0:
        raise ValueError(f'{path}: empty: no stress values')
    if not np.issubdtype(array.dtype, np.number) or np.iscomplexobj(array):
        raise ValueError(f'{path}: not a real numeric array (dtype {array.dtype})')
    array = array.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ValueError(f'{path}: line {bad[0] + 1}: {array[bad[0]]} is not a finite stress')
    return array


def run(args):
    column = _column(args.column)
    curve = parse_sn_curve(args.sn_curve)
    path = Path(args.file)
    reader = read_npy_stress if path.suffix == '.npy' else read_csv_stress
    counter = StreamingRainflow()
    closed = counter.push(reader(path, column))
    residue = counter.close()
    cycles = np.concatenate((closed, residue))
    return {'cycles': cycles.tolist(), 'damage': curve.damage(cycles[:, 0], cycles[:, 2]),
            'residue_damage': curve.damage(residue[:, 0], residue[:, 2])}


def format_text(result):
    lines = ['range_pa mean_pa count']
    lines += [f'{r:.6g} {m:.6g} {c:g}' for r, m, c in result['cycles']]
    lines.append(f'damage: {result["damage"]:.6g} (residue {result["residue_damage"]:.6g})')
    return '\n'.join(lines)
