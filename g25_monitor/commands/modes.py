"""``g25 modes``: natural frequencies and mode shapes of the gangway at any extension.

``--length L`` gives the lowest modes of both planes at total length L (m); ``--sweep`` gives
them against extension from the retracted to the extended length; ``--plot DIR`` writes the
mode shapes (and, with ``--sweep``, the frequency curves) as PNGs.
"""
import math
from pathlib import Path

import numpy as np

from g25_dynamics import beam
from g25_io.params_file import load_params
from g25_monitor.commands.arguments import parse_length

SWEEP_STEP_M = 0.5
PLANES = ('vertical', 'horizontal')


def add_parser(subparsers):
    p = subparsers.add_parser('modes', help='natural frequencies and mode shapes',
                              description=__doc__.splitlines()[0])
    # Numbers are parsed in run() so that bad values give the one-line error of the CLI.
    p.add_argument('--length', metavar='L', help='total gangway length in m, hinge to tip')
    p.add_argument('--modes', metavar='N', default='5', help='modes per plane (default 5)')
    p.add_argument('--elements', metavar='N',
                   help='beam elements (default: mesh.elements of the parameter file)')
    p.add_argument('--sweep', action='store_true',
                   help=f'frequencies against extension, every {SWEEP_STEP_M} m')
    p.add_argument('--plot', metavar='DIR', help='write mode-shape PNGs to DIR')
    p.set_defaults(func=run, format_text=format_text)
    return p


def _whole_number(text, option, minimum):
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f'{option} must be a whole number, got {text!r}') from None
    if not value.is_integer() or value < minimum:
        raise ValueError(f'{option} must be a whole number of at least {minimum}, got {text!r}')
    return int(value)


def plane_modes(params, length, n_modes, n_elements=None):
    """Both plane models at ``length`` (m) and their lowest ``n_modes`` modes.

    Returns ``{plane: (model, omega_rad_s, shapes)}`` with mass-normalized shape columns.
    """
    models = beam.gangway_models(params, length, n_elements)
    return {plane: (model, *beam.natural_frequencies(model, n_modes))
            for plane, model in zip(PLANES, models)}


def _frequencies(omega):
    return {'omega_rad_s': [float(w) for w in omega],
            'f_hz': [float(w / (2 * math.pi)) for w in omega]}


def sweep_lengths(params):
    """Lengths (m) from retracted to extended, about every SWEEP_STEP_M, both ends included."""
    lo, hi = params.extension.retracted_length_m, params.extension.extended_length_m
    return np.linspace(lo, hi, math.ceil((hi - lo) / SWEEP_STEP_M - 1e-9) + 1)


def run(args):
    params = load_params(args.params)
    n_modes = _whole_number(args.modes, '--modes', 1)
    n_elements = None if args.elements is None else _whole_number(args.elements, '--elements', 6)
    if args.length is None and not args.sweep:
        raise ValueError('give --length L, --sweep or both')
    result = {}
    plots = []
    if args.length is not None:
        length = parse_length(args.length, params)
        modes = plane_modes(params, length, n_modes, n_elements)
        result['length_m'] = length
        result.update({plane: _frequencies(omega) for plane, (_, omega, _) in modes.items()})
        if args.plot:
            plots += plot_mode_shapes(modes, length, Path(args.plot))
    if args.sweep:
        lengths = sweep_lengths(params)
        table = {plane: [] for plane in PLANES}
        for length in lengths:
            for plane, (_, omega, _) in plane_modes(params, length, n_modes, n_elements).items():
                table[plane].append(omega)
        result['sweep'] = {'length_m': [float(x) for x in lengths]}
        for plane, rows in table.items():
            omega = np.array(rows)
            result['sweep'][plane] = {'omega_rad_s': omega.tolist(),
                                      'f_hz': (omega / (2 * math.pi)).tolist()}
        if args.plot:
            plots.append(plot_sweep(result['sweep'], Path(args.plot)))
    if plots:
        result['plots'] = [str(p) for p in plots]
    return result


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _orientation(values):
    """Sign per mode (column) that makes the value of largest magnitude positive."""
    peak = values[np.argmax(np.abs(values), axis=0), np.arange(values.shape[1])]
    return np.where(peak < 0, -1.0, 1.0)


def plot_mode_shapes(modes, length, out_dir):
    """Write the vertical w(y) and horizontal v(y), β(y) mode shapes as PNGs; return paths."""
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for plane, (model, omega, shapes) in modes.items():
        y = model.mesh.nodes
        nodal = beam.nodal_values(model, shapes)
        if plane == 'vertical':
            w = nodal['w'] * _orientation(nodal['w'])
            panels = [('w / max|w|', w / np.abs(w).max(axis=0))]
        else:
            sign = _orientation(np.vstack([nodal['v'], nodal['beta']]))
            panels = [('v, mass-normalized (m/√kg)', nodal['v'] * sign),
                      ('β, mass-normalized (rad/√kg)', nodal['beta'] * sign)]
        fig, axes = plt.subplots(len(panels), 1, figsize=(8, 3.2 * len(panels)), sharex=True,
                                 squeeze=False)
        for ax, (label, values) in zip(axes[:, 0], panels):
            for k in range(values.shape[1]):
                ax.plot(y, values[:, k], label=f'mode {k + 1}: {omega[k]:.2f} rad/s')
            ax.axhline(0.0, color='0.6', lw=0.8)
            for step in y[model.mesh.step_nodes]:
                ax.axvline(step, color='0.8', ls='--', lw=0.8)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend(fontsize='small')
        axes[0, 0].set_title(f'{plane} mode shapes at L = {length:g} m '
                             '(dashed: overlap ends)')
        axes[-1, 0].set_xlabel('y from the hinge (m)')
        path = out_dir / f'modes_{plane}_L{length:g}m.png'
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def plot_sweep(sweep, out_dir):
    """Write the natural frequencies against extension as a PNG; return its path."""
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharex=True)
    for ax, plane in zip(axes, PLANES):
        omega = np.array(sweep[plane]['omega_rad_s'])
        for k in range(omega.shape[1]):
            ax.plot(sweep['length_m'], omega[:, k], marker='.', label=f'mode {k + 1}')
        ax.set_yscale('log')
        ax.set_title(f'{plane} plane')
        ax.set_xlabel('total length L (m)')
        ax.grid(True, which='both', alpha=0.3)
    axes[0].set_ylabel('natural frequency ω (rad/s)')
    axes[0].legend(fontsize='small')
    path = out_dir / 'modes_sweep.png'
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _table(header, rows):
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    lines = ['  '.join(h.rjust(w) for h, w in zip(header, widths)),
             '  '.join('-' * w for w in widths)]
    lines += ['  '.join(c.rjust(w) for c, w in zip(r, widths)) for r in rows]
    return '\n'.join(lines)


def format_text(result):
    """The result as readable tables (the text output of ``g25 modes``)."""
    blocks = []
    if 'length_m' in result:
        omega_v = result['vertical']['omega_rad_s']
        omega_h = result['horizontal']['omega_rad_s']
        rows = [[str(k + 1), f'{wv:.3f}', f'{wv / (2 * math.pi):.3f}',
                 f'{wh:.3f}', f'{wh / (2 * math.pi):.3f}']
                for k, (wv, wh) in enumerate(zip(omega_v, omega_h))]
        blocks.append(f'Natural frequencies at L = {result["length_m"]:g} m\n' + _table(
            ['mode', 'vertical rad/s', 'Hz', 'horizontal rad/s', 'Hz'], rows))
    if 'sweep' in result:
        sweep = result['sweep']
        n = len(sweep['vertical']['omega_rad_s'][0])
        header = ['L (m)'] + [f'v{k + 1}' for k in range(n)] + [f'h{k + 1}' for k in range(n)]
        rows = [[f'{length:.2f}'] + [f'{w:.2f}' for w in wv] + [f'{w:.2f}' for w in wh]
                for length, wv, wh in zip(sweep['length_m'], sweep['vertical']['omega_rad_s'],
                                          sweep['horizontal']['omega_rad_s'])]
        blocks.append('Natural frequencies (rad/s) against extension: '
                      'v = vertical plane, h = horizontal plane\n' + _table(header, rows))
    if 'plots' in result:
        blocks.append('Plots:\n' + '\n'.join(f'  {p}' for p in result['plots']))
    return '\n\n'.join(blocks)
