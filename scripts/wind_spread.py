"""``wind-turbulent`` with the hinge point's series as the measured wind, spread over the boom.

For each seed: the generated field (the case), the hinge point's series of that field fed as
a measured wind and spread (``SimulatorConfig.wind_spread``, sensor at the hinge), and the
same series applied uniformly; B1 damage of the governing hot spot in the record, σx std
and max |σx| at the base, tip twist std (docs/VALIDATION.md §6.3).

Usage: python scripts/wind_spread.py [--seeds 12 13 14 15] [--duration 600] [--uniform]
"""
import argparse

import numpy as np

from g25_dynamics import cases
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io.params_file import load_params
from g25_monitor.commands.simulate import damage_parts

POSE = {'luff': 0.0, 'slew': 0.0, 'telescope': 25.0}


def statistics(params, case):
    series = cases.run_scenario(params, case)
    sigma = series['base_stress_x_pa']
    return {'damage': damage_parts(series, parse_sn_curve('B1'))['damage'],
            'sigma_x_std_mpa': np.std(sigma) / 1e6,
            'max_abs_sigma_x_mpa': np.max(np.abs(sigma)) / 1e6,
            'twist_std_mrad': np.std(series['tip_torsion_rad']) * 1e3}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[12, 13, 14, 15])
    parser.add_argument('--duration', type=float, default=cases.TURBULENT_DURATION_S)
    parser.add_argument('--uniform', action='store_true', help='also the uniform wind')
    args = parser.parse_args()
    params = load_params()
    for seed in args.seeds:
        field = cases.turbulent_wind(params, POSE, duration=args.duration, seed=seed)
        runs = [field, cases.measured_at_hinge(field)] + \
            ([cases.measured_at_hinge(field, spread=False)] if args.uniform else [])
        for case in runs:
            s = statistics(params, case)
            print(f"seed {seed} {case.name:24s} damage {s['damage']:.3e}  σx std "
                  f"{s['sigma_x_std_mpa']:.2f} MPa  max |σx| {s['max_abs_sigma_x_mpa']:.1f} MPa  "
                  f"twist std {s['twist_std_mrad']:.2f} mrad", flush=True)


if __name__ == '__main__':
    main()
