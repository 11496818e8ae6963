"""``g25 simulate CASE``: one load case or manoeuvre of the thesis through the Simulator.

Prints the case, its duration, the largest tip deflection and base stress and the Miner
damage of the governing chord hot spot (residue closed as half cycles, as the thesis
counts a finite record), with its closed cycles' and its residue's parts.
``operational-cycle`` is thesis chapter 5: luff -20 to 0 deg,
slew 0 to 90 deg and back, luff 0 to -20 deg at full extension, each counted on its own,
life = 1 / ΣD, for two damping values, beside a real transfer with dead weight and the
extension and retraction included; the steps run with both drive models (``drive_models``),
the contract's fields and ``damage_per_operational_cycle`` with the monitor's
(``--luff-drive``, ``--slew-drive``: kinematic by default, as in config/monitor.yaml). With
``--out DIR`` the time series goes to ``DIR/timeseries.csv`` and plots to ``DIR/*.png``.
"""
from dataclasses import replace
import math
from pathlib import Path
import sys

import numpy as np

from g25_dynamics import cases
from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io.params_file import load_params
from g25_monitor.commands.arguments import parse_length

CSV_COLUMNS = ('time_s', 'tip_x_m', 'tip_z_m', 'tip_torsion_rad', 'base_stress_x_pa',
               'base_stress_z_pa')
_SERIES_KEYS = ('time_s', 'tip_deflection_x_m', 'tip_deflection_z_m', 'tip_torsion_rad',
                'base_stress_x_pa', 'base_stress_z_pa')
DAMAGE_KEYS = ('damage', 'closed_damage', 'residue_damage')
"""The damage fields of a record: damage = closed_damage + residue_damage."""
THESIS_DAMAGE_PER_CYCLE = 1.0e-6
"""Thesis Table 5.2: about 1e-6 per operational cycle, about 1e6 cycles of life."""


def add_parser(subparsers):
    p = subparsers.add_parser('simulate', help='run a thesis load case through the simulator',
                              description=__doc__.splitlines()[0])
    p.add_argument('case', choices=cases.CASES, metavar='CASE',
                   help='one of: ' + ', '.join(cases.CASES))
    p.add_argument('--length', metavar='L',
                   help='total gangway length in m (default: fully extended)')
    p.add_argument('--out', metavar='DIR', help='write timeseries.csv and PNG plots here')
    p.add_argument('--sn-curve', default='B1', metavar='CURVE', help='S-N curve (default B1)')
    p.add_argument('--no-dead-weight', action='store_true',
                   help='leave gravity out, as the thesis does (stresses are then dynamic only)')
    for joint in ('luff', 'slew'):
        p.add_argument(f'--{joint}-drive', choices=cases.DRIVE_MODELS, default='kinematic',
                       help=f'operational-cycle: the {joint} drive of the monitor (its '
                       f'{joint}_drive parameter), whose damage the contract\'s fields report '
                       '(default kinematic)')
    p.set_defaults(func=run)
    return p


def damage_parts(series, curve):
    """``damage``, ``closed_damage`` and ``residue_damage`` of a finite record's governing
    hot spot (the one with the most damage once the residue is closed as half cycles), so
    that damage = closed_damage + residue_damage."""
    acc = MinerAccumulator(curve)
    acc.push(series['time_s'], series['base_stress_x_pa'], series['base_stress_z_pa'])
    closed, residue = acc.damage, acc.residue_damage
    spot = int(np.argmax(closed + residue))
    return dict(zip(DAMAGE_KEYS, (float(closed[spot] + residue[spot]), float(closed[spot]),
                                  float(residue[spot]))))


def summary(name, series, damage):
    """The contract's summary object of one simulated record; ``damage`` as
    :func:`damage_parts` gives it."""
    def peak(key):
        return float(np.max(np.abs(series[key])))
    return {'case': name, 'duration_s': float(series['time_s'][-1]),
            'max_abs_tip_deflection_m': {'x': peak('tip_deflection_x_m'),
                                         'z': peak('tip_deflection_z_m')},
            'max_abs_base_stress_pa': {'x': peak('base_stress_x_pa'),
                                       'z': peak('base_stress_z_pa')},
            **damage}


def concatenate(records):
    """Join records end to end on one time axis."""
    out, offset = {key: [] for key in _SERIES_KEYS}, 0.0
    for record in records:
        for key in _SERIES_KEYS[1:]:
            out[key].append(record[key])
        out['time_s'].append(record['time_s'] + offset)
        offset += record['time_s'][-1]
    return {key: np.concatenate(value) for key, value in out.items()}


def operational_cycle(params, length, config, curve, drives=None):
    """Thesis chapter 5 (Table 5.2, 5.5) and the real transfer, as one result dict.

    ``drives`` ({'luff': model, 'slew': model}, default kinematic) are the monitor's drive
    models: the contract's fields report the steps run with them; ``drive_models`` holds the
    steps with each model for both joints.
    """
    drives = drives or {'luff': 'kinematic', 'slew': 'kinematic'}

    def thesis_steps(p, models):
        thesis_config = replace(config, dead_weight=False)
        records, steps = [], []
        by_model = {model: cases.operational_cycle_steps(p, length, model)
                    for model in set(models.values())}
        for k, step in enumerate(by_model[models['luff']]):
            joint = 'luff' if step.name.startswith('luff') else 'slew'
            step = by_model[models[joint]][k]
            record = cases.run_scenario(p, step, thesis_config)
            records.append(record)
            steps.append({'step': step.name, **damage_parts(record, curve)})
        return records, steps

    def model_summary(steps):
        total = sum(step['damage'] for step in steps)
        return {'steps': steps, 'damage': total, 'life_cycles': _life(total)}

    models = {model: model_summary(thesis_steps(params, {'luff': model, 'slew': model})[1])
              for model in cases.DRIVE_MODELS if drives != {'luff': model, 'slew': model}}
    records, steps = thesis_steps(params, drives)
    total = sum(step['damage'] for step in steps)
    if drives['luff'] == drives['slew']:
        models[drives['luff']] = model_summary(steps)
    eta = params.damping.kelvin_voigt_eta_s
    doubled = replace(params, damping=replace(params.damping, kelvin_voigt_eta_s=2 * eta))
    total_doubled = sum(step['damage'] for step in thesis_steps(doubled, drives)[1])
    transfer = cases.run_scenario(params, cases.real_transfer(params), config)
    transfer_damage = damage_parts(transfer, curve)
    series = concatenate(records)
    result = summary('operational-cycle', series,
                     {key: sum(step[key] for step in steps) for key in DAMAGE_KEYS})
    result.update({
        'steps': steps,
        'drives': dict(drives),
        'damage_per_operational_cycle': total,
        'drive_models': {model: models[model] for model in cases.DRIVE_MODELS},
        'life_cycles': _life(total),
        'life_cycles_by_eta': {f'{eta:g}': _life(total), f'{2 * eta:g}': _life(total_doubled)},
        'real_transfer': {**transfer_damage, 'life_cycles': _life(transfer_damage['damage']),
                          'duration_s': float(transfer['time_s'][-1])},
        'thesis': {'damage': THESIS_DAMAGE_PER_CYCLE, 'life_cycles': 1 / THESIS_DAMAGE_PER_CYCLE},
    })
    return result, series


def _life(damage):
    return 1.0 / damage if damage > 0 else math.inf


def write_outputs(directory, name, series):
    """``timeseries.csv`` (the contract's header) and a PNG of deflections and stresses."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    table = np.column_stack([series[key] for key in _SERIES_KEYS])
    np.savetxt(directory / 'timeseries.csv', table, delimiter=',', header=','.join(CSV_COLUMNS),
               comments='', fmt='%.9g')
    t = series['time_s']
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    axes[0].plot(t, series['tip_deflection_z_m'], label='z (vertical)')
    axes[0].plot(t, series['tip_deflection_x_m'], label='x (lateral)')
    axes[0].set_ylabel('tip deflection [m]')
    axes[1].plot(t, series['tip_torsion_rad'])
    axes[1].set_ylabel('tip torsion [rad]')
    axes[2].plot(t, series['base_stress_z_pa'] / 1e6, label='z (vertical bending)')
    axes[2].plot(t, series['base_stress_x_pa'] / 1e6, label='x (lateral bending)')
    axes[2].set_ylabel('base stress [MPa]')
    axes[2].set_xlabel('time [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    axes[2].legend()
    fig.suptitle(f'g25 simulate {name}')
    fig.tight_layout()
    fig.savefig(directory / f'{name}.png', dpi=100)
    plt.close(fig)


def run(args):
    params = load_params(args.params)
    for warning in params.stress_omissions():
        print(f'g25 simulate: warning: {warning}', file=sys.stderr)
    length = None if args.length is None else parse_length(args.length, params)
    config = SimulatorConfig(dead_weight=not args.no_dead_weight)
    curve = parse_sn_curve(args.sn_curve)
    if args.case == 'operational-cycle':
        result, series = operational_cycle(params, length, config, curve,
                                           {'luff': args.luff_drive, 'slew': args.slew_drive})
    else:
        series = cases.run_scenario(params, cases.scenario(args.case, params, length), config)
        result = summary(args.case, series, damage_parts(series, curve))
    if args.out:
        write_outputs(args.out, args.case, series)
    return result
