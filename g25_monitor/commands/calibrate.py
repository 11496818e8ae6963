"""``g25 calibrate``: identify the gangway's modes from its measured response and fit parameters.

The bags' ``g25/measured/base_strain`` is split by the lengths the gangway stood at (from its
telescope commands) for at least ``--min-seconds``; each length's modes are identified by
SSI-cov (``g25_dynamics.identification``) and the parameters named by ``--fit`` (dotted keys
of the parameter file; default the base spring and the Kelvin-Voigt coefficient) are fitted
to them (``g25_dynamics.calibration``). ``--out FILE`` writes the whole parameter file with
the fitted values, their provenance in its header; ``--plot DIR`` plots frequency against
length: identified (error bars), the model before and after.
"""
from pathlib import Path

import numpy as np

from g25_dynamics import calibration
from g25_io import bags, contract
from g25_io.params_file import load_params, with_values_text
from g25_monitor.commands.arguments import add_remap, parse_remap

DEFAULT_FIT = ('base.rotational_stiffness_n_m_rad', calibration.ETA)


def add_parser(subparsers):
    p = subparsers.add_parser('calibrate', help='identify modes from measured response, fit '
                              'parameters', description=__doc__.splitlines()[0])
    p.add_argument('bags', nargs='+', metavar='BAG',
                   help='rosbag2 folder, .mcap file or ROS 1 .bag file')
    add_remap(p)
    p.add_argument('--fit', metavar='NAME[,NAME...]', default=','.join(DEFAULT_FIT),
                   help='dotted parameter-file keys to fit (default: %(default)s)')
    p.add_argument('--min-seconds', type=float, default=120.0, metavar='S',
                   help='least time at one length to identify its modes (default 120 s)')
    p.add_argument('--out', metavar='FILE', help='write the fitted parameter file')
    p.add_argument('--plot', metavar='DIR', help='write frequency against length as a PNG')
    p.set_defaults(func=run)
    return p


def measured_response(paths, remap=None):
    """(stamps ns, {plane: channels (n, k)}, telescope length (m) at each stamp) of the bags'
    measured response: the base strain z for the vertical plane; the base strain x and the
    tip IMU's rate about the boom (torsion) for the horizontal one, each where the bag has it,
    on the stamps of the base strain (or of the tip IMU without it)."""
    _, parts = bags.read_bags(paths, remap, topics={contract.JOINT_COMMANDS.name}
                              | {t.name for t in contract.MEASURED})
    stamps, channels, lengths = [], {plane: [] for plane in calibration.PLANES}, []
    for part in parts:
        strain, tip = part.base_strain, part.tip_imu
        if strain is None and tip is None:
            continue
        if part.joints is None or not np.isfinite(part.joints.position[:, 2]).any():
            raise ValueError(f'{part.paths[0]}: no telescope commands on '
                             f'{contract.JOINT_COMMANDS.name}: the lengths are unknown')
        t = (strain if strain is not None else tip).stamp_ns
        given = np.isfinite(part.joints.position[:, 2])
        stamps.append(t)
        lengths.append(np.interp(t, part.joints.stamp_ns[given],
                                 part.joints.position[given, 2]))
        vertical = [] if strain is None else [strain.strain[:, 2]]
        horizontal = [] if strain is None else [strain.strain[:, 0]]
        if tip is not None:
            horizontal.append(np.interp(t, tip.stamp_ns, tip.angular_velocity[:, 1]))
        channels['vertical'].append(vertical)
        channels['horizontal'].append(horizontal)
    if not stamps:
        raise ValueError(f'{", ".join(map(str, paths))}: no '
                         f'{" or ".join(t.name for t in contract.MEASURED)} messages: no '
                         'measured response to identify')
    responses = {}
    for plane, per_bag in channels.items():
        widths = {len(c) for c in per_bag}
        if widths == {0}:
            continue
        if len(widths) > 1:
            raise ValueError(f'{", ".join(map(str, paths))}: the bags measure the {plane} '
                             'response with different sensors; calibrate them apart')
        responses[plane] = np.vstack([np.column_stack(c) for c in per_bag])
    return np.concatenate(stamps), responses, np.concatenate(lengths)


def run(args):
    names = [n for n in args.fit.split(',') if n]
    params = load_params(args.params)
    for name in names:
        try:
            calibration.value(params, name)
        except AttributeError:
            raise ValueError(f'--fit: {name!r} is not a key of the parameter file') from None
    stamps, responses, lengths = measured_response(args.bags, parse_remap(args.remap))
    identified, notes = calibration.identify_bins(stamps, responses, lengths, args.min_seconds)
    if not identified:
        raise ValueError(f'{", ".join(args.bags)}: no mode identified: ' + '; '.join(notes))
    try:
        fit = calibration.fit_parameters(params, identified, names)
    except ValueError as exc:
        raise ValueError('; '.join([f'{", ".join(args.bags)}: {exc}', *notes])) from None
    result = {
        'bags': list(args.bags),
        'identified': [{'length_m': m.length_m, 'plane': m.plane, 'f_hz': m.f_hz,
                        'zeta': m.zeta,
                        'f_std_hz': m.f_std_hz if np.isfinite(m.f_std_hz) else None,
                        'model_mode': fit.mode_index[i]} for i, m in enumerate(identified)],
        'parameters': {n: {'before': calibration.value(params, n), 'after': fit.values[n],
                           'std': fit.std[n]} for n in names},
        'frequency_rms_error_before': fit.rms_error_before_hz,
        'frequency_rms_error_after': fit.rms_error_after_hz,
        'unused_lengths': notes,
    }
    if args.out:
        write_params(Path(args.out), Path(args.params), result)
    if args.plot:
        plot(Path(args.plot), params, fit.params, identified)
    return result


def write_params(path, source, result):
    """The parameter file ``source`` with the fitted values, each with its provenance in its
    comment and the fit's in the header; the rest of the file (comments too) as it was."""
    header = [f'# Fitted by g25 calibrate to the modes identified in {", ".join(result["bags"])}',
              f'# (rms frequency error {result["frequency_rms_error_before"]:.4g} Hz before, '
              f'{result["frequency_rms_error_after"]:.4g} Hz after), from {source}.']
    fitted = {name: p['after'] for name, p in result['parameters'].items()}
    comments = {name: f'[g25 calibrate] {p["before"]:.6g} before, std {p["std"]:.3g}'
                for name, p in result['parameters'].items()}
    path.write_text('\n'.join(header) + '\n'
                    + with_values_text(source.read_text(), fitted, comments))
    load_params(path)  # what was written is a valid parameter file


def plot(directory, before, after, identified):
    """Frequency against length per plane: identified, the model before and after the fit."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    directory.mkdir(parents=True, exist_ok=True)
    p = before.extension
    lengths = np.linspace(p.retracted_length_m, p.extended_length_m, 19)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, plane in zip(axes, calibration.PLANES):
        for params, style, label in ((before, 'k--', 'model before'), (after, 'C0-', 'after')):
            curves = np.array([calibration.model_frequencies_hz(params, L, plane, 4)
                               for L in lengths])
            for k in range(curves.shape[1]):
                ax.plot(lengths, curves[:, k], style, lw=1, label=label if k == 0 else None)
        mine = [m for m in identified if m.plane == plane]
        ax.errorbar([m.length_m for m in mine], [m.f_hz for m in mine],
                    yerr=[2 * np.nan_to_num(m.f_std_hz) for m in mine], fmt='o', color='C3',
                    label='identified (2 std)')
        ax.set(title=plane, xlabel='gangway length (m)', ylim=(0, 8))
        ax.legend()
    axes[0].set_ylabel('frequency (Hz)')
    fig.tight_layout()
    fig.savefig(directory / 'calibration.png', dpi=100)
    plt.close(fig)
