"""``g25 replay BAG [BAG ...]``: recorded bags through the Simulator and MinerAccumulator.

BAG is a rosbag2 folder (MCAP or sqlite3 storage), a bare .mcap file or a ROS 1 .bag file.
Several bags continue one accumulator, in time order. ``--remap FROM:=TO`` reads the contract
topic FROM from the recorded topic TO. A tqdm progress bar goes to stderr, and a line per
problem found in the bags (a refused message, a truncated file); the exit status is non-zero
only when nothing is usable. With ``--out DIR``: ``DIR/bag`` (rosbag2, MCAP) with every input
and output topic, and ``DIR/report.png``.
"""
from pathlib import Path
import sys

import numpy as np

from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.miner import HOT_SPOTS, hot_spot_stresses
from g25_fatigue.rainflow import rainflow_cycles
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import bags, contract
from g25_io.cdr import encode_stamped
from g25_io.mcap import TYPESTORE, BagLog
from g25_io.params_file import load_params
from g25_io.replay import timed_replay
from g25_monitor.commands.arguments import add_remap, parse_remap


def add_parser(subparsers):
    p = subparsers.add_parser('replay', help='replay recorded bags offline',
                              description=__doc__.splitlines()[0])
    p.add_argument('bags', nargs='+', metavar='BAG',
                   help='rosbag2 folder, .mcap file or ROS 1 .bag file')
    add_remap(p)
    p.add_argument('--out', metavar='DIR', help='write DIR/bag (MCAP) and DIR/report.png')
    p.add_argument('--sn-curve', default='B1', metavar='CURVE', help='S-N curve (default B1)')
    p.add_argument('--initial-telescope', type=float, metavar='L',
                   help='length held before the first joint command (m; default extended)')
    p.add_argument('--no-progress', action='store_true', help='no progress bar on stderr')
    p.set_defaults(func=run, format_text=format_text)
    return p


def format_text(result):
    """The summary for a reader: what was replayed, peaks, damage and remaining life."""
    counts = result['messages']
    tip, stress = result['max_abs_tip_deflection_m'], result['max_abs_base_stress_pa']
    names = result['bag'] if isinstance(result['bag'], str) else ', '.join(result['bag'])
    return '\n'.join([
        f'replayed {names}: {result["duration_s"]:.1f} s of operation '
        f'({counts.get("deck/imu", 0)} deck samples, '
        f'{counts.get("gangway/joint_commands", 0)} joint commands, '
        f'{counts.get("wind", 0)} wind) at {result["realtime_factor"]:.0f}x real time',
        f'max tip deflection   x {tip["x"]:.4f} m, z {tip["z"]:.4f} m',
        f'max base stress      x {stress["x"] / 1e6:.2f} MPa, z {stress["z"] / 1e6:.2f} MPa',
        f'Miner damage D       {result["damage"]:.4g} (governing chord hot spot)',
        f'remaining life       {result["remaining_life_years"]:.4g} years at the rate observed',
    ])


def run(args):
    remap = parse_remap(args.remap)
    params = load_params(args.params)
    curve = parse_sn_curve(args.sn_curve)
    initial = {'luff': 0.0, 'slew': 0.0,
               'telescope': params.extension.extended_length_m if args.initial_telescope is None
               else args.initial_telescope}
    paths = [Path(p) for p in args.bags]
    record, result = timed_replay(paths, params, SimulatorConfig(), curve, initial,
                                  progress=not args.no_progress, remap=remap)
    for warning in params.stress_omissions() + record.bag.warnings:
        print(f'g25 replay: warning: {warning}', file=sys.stderr)
    if args.out:
        write_outputs(Path(args.out), paths, record)
    return result


def write_outputs(directory, paths, record):
    """The output bag (inputs as recorded, outputs stamped with their inputs) and the report."""
    directory.mkdir(parents=True, exist_ok=True)
    # The inputs and measured response as read, of the bags used, on the contract's names
    # (a remapped topic under its contract name; a message of another type is left out, as
    # the replay left it out), so that the bag replays without a remap.
    messages = [(stamp, topic, raw) for topic, stamp, raw
                in bags.contract_raw(record.bag.paths, record.bag.remap)]
    out, stamp_ns = record.outputs, record.stamp_ns
    for topic, x, z in ((contract.TIP_DEFLECTION, 'tip_deflection_x_m', 'tip_deflection_z_m'),
                        (contract.BASE_STRESS, 'base_stress_x_pa', 'base_stress_z_pa')):
        vectors = np.column_stack([out[x], np.zeros(stamp_ns.size), out[z]])
        raws = encode_stamped(stamp_ns, vectors, contract.BASE_FRAME)
        messages += zip(stamp_ns.tolist(), [topic.name] * stamp_ns.size, raws)
    for topic, values in ((contract.DAMAGE, record.damage),
                          (contract.REMAINING_LIFE, record.remaining_life_years)):
        raws = [TYPESTORE.serialize_cdr(TYPESTORE.types['std_msgs/msg/Float64'](
            data=float(v)), 'std_msgs/msg/Float64') for v in values]
        messages += zip(record.damage_stamp_ns.tolist(), [topic.name] * values.size, raws)
    messages.sort(key=lambda m: m[0])
    names = {m[1] for m in messages}
    log = BagLog(directory / 'bag', [('/' + t.name.lstrip('/'), t.type, t.qos)
                                     for t in contract.ALL if t.name in names],
                 max_file_bytes=2**62, max_file_duration_s=1e12, chunk_bytes=1 << 20,
                 flush_period_s=1e9)
    for stamp, topic, raw in messages:
        log.write('/' + topic.lstrip('/'), raw, stamp)
    log.close()
    write_report(directory / 'report.png', record)


def write_report(path, record):
    """PNG: tip deflection, base stress, rainflow histogram of the governing hot spot, damage."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = record.outputs
    t = (record.stamp_ns - record.stamp_ns[0]) * 1e-9
    acc = record.accumulator
    corner = hot_spot_stresses(out['base_stress_x_pa'], out['base_stress_z_pa'])
    cycles = rainflow_cycles(corner[acc.governing_hot_spot])
    fig, axes = plt.subplots(4, 1, figsize=(9, 11))
    axes[0].plot(t, out['tip_deflection_z_m'], lw=0.6, label='z (vertical)')
    axes[0].plot(t, out['tip_deflection_x_m'], lw=0.6, label='x (lateral)')
    axes[0].set(ylabel='tip deflection [m]', xlabel='time [s]')
    axes[1].plot(t, out['base_stress_z_pa'] / 1e6, lw=0.6, label='z (vertical bending)')
    axes[1].plot(t, out['base_stress_x_pa'] / 1e6, lw=0.6, label='x (lateral bending)')
    axes[1].set(ylabel='base stress [MPa]', xlabel='time [s]')
    if cycles.size:
        axes[2].hist(cycles[:, 0] / 1e6, bins=50, weights=cycles[:, 2], log=True)
    axes[2].set(xlabel=f'stress range at hot spot {HOT_SPOTS[acc.governing_hot_spot]} [MPa]',
                ylabel='cycles')
    axes[3].plot((record.damage_stamp_ns - record.stamp_ns[0]) * 1e-9, record.damage)
    axes[3].set(xlabel='time [s]', ylabel='Miner damage D')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    axes[1].legend()
    fig.suptitle(', '.join(Path(p).name for p in record.bag.paths))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
