"""``g25 make-bag``: write a synthetic sea-trial rosbag2 bag (MCAP or sqlite3).

Presets: ``compensated`` (Hs 1.5 m, Tp 7 s, waves at 135 deg, hinge midships port side:
thesis A.2; active motion compensation), ``uncompensated`` (Hs 2.5 m, Tp 7 s: the sea
state of the thesis's measured non-compensated heave, 4.3.1), ``high-wind`` (compensated
at Hs 1.5 m with a 20 m/s mean wind, the G25's functional limit, thesis 4.3.2). Options
override the preset. The bag holds ``/deck/imu`` (200 Hz), ``/gangway/joint_commands``
(20 Hz, one transfer procedure) and ``/wind`` (10 Hz); the same arguments give the same bag.
With ``--truth FILE`` it also holds ``/g25/measured/base_strain``: what strain gauges at the
boom foot of the gangway of that parameter file would have recorded (``g25_io.measured``).
"""
import dataclasses
import math
from pathlib import Path

from g25_dynamics.simulator import SimulatorConfig
from g25_io import measured, seatrial
from g25_io.params_file import load_params

PRESETS = {
    'compensated': seatrial.TrialSpec(sea=seatrial.SeaState(1.5, 7.0, heading_deg=135.0)),
    'uncompensated': seatrial.TrialSpec(sea=seatrial.SeaState(2.5, 7.0, heading_deg=135.0),
                                        compensation=None),
    'high-wind': seatrial.TrialSpec(sea=seatrial.SeaState(1.5, 7.0, heading_deg=135.0),
                                    wind_speed=20.0),
}


def add_parser(subparsers):
    p = subparsers.add_parser('make-bag', help='write a synthetic sea-trial bag',
                              description=__doc__.splitlines()[0])
    p.add_argument('out', metavar='OUT', help='bag folder to create (must not exist)')
    p.add_argument('--preset', choices=sorted(PRESETS), default='compensated')
    p.add_argument('--hs', type=float, metavar='M', help='significant wave height (m)')
    p.add_argument('--tp', type=float, metavar='S', help='spectral peak period (s)')
    p.add_argument('--heading', type=float, metavar='DEG',
                   help='wave heading relative to the vessel (deg, 180 = head seas)')
    p.add_argument('--wind-speed', type=float, metavar='M_S', help='mean wind speed (m/s)')
    p.add_argument('--duration', type=float, metavar='S', help='record length (s)')
    p.add_argument('--seed', type=int, help='seed of the random streams')
    p.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--truth', metavar='FILE',
                   help='parameter file of the gangway whose measured base strain the bag '
                        'also holds (the model under test keeps its own)')
    p.set_defaults(func=run)
    return p


def trial_spec(args):
    """The `seatrial.TrialSpec` of a preset with the given overrides; ValueError if invalid."""
    spec = PRESETS[args.preset]
    sea = dataclasses.replace(spec.sea, **{k: v for k, v in (
        ('hs_m', args.hs), ('tp_s', args.tp), ('heading_deg', args.heading)) if v is not None})
    spec = dataclasses.replace(spec, sea=sea, **{k: v for k, v in (
        ('wind_speed', args.wind_speed), ('duration_s', args.duration), ('seed', args.seed))
        if v is not None})
    for name, value in (('--hs', sea.hs_m), ('--tp', sea.tp_s),
                        ('--wind-speed', spec.wind_speed), ('--duration', spec.duration_s)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'{name} must be a positive number, got {value}')
    if not math.isfinite(sea.heading_deg):
        raise ValueError(f'--heading must be a finite number, got {sea.heading_deg}')
    return spec


def run(args):
    spec = trial_spec(args)
    out = Path(args.out)
    if out.exists():
        raise ValueError(f'{out}: already exists')
    if args.truth is None:
        trial = seatrial.write_trial(out, spec, args.storage)
    else:
        trial = measured.write_truth_trial(out, spec, load_params(args.truth), SimulatorConfig(),
                                           args.storage)
    result = {
        'bag': str(out), 'storage': args.storage, 'preset': args.preset,
        'duration_s': spec.duration_s, 'seed': spec.seed,
        'hs_m': spec.sea.hs_m, 'tp_s': spec.sea.tp_s, 'heading_deg': spec.sea.heading_deg,
        'compensated': spec.compensation is not None, 'wind_speed_m_s': spec.wind_speed,
        'messages': {'deck/imu': int(trial['imu_t'].size),
                     'gangway/joint_commands': int(trial['joints_t'].size),
                     'wind': int(trial['wind_t'].size)},
        'procedure': [[s.name, round(s.t0, 3), round(s.t1, 3)] for s in trial['steps']],
    }
    if args.truth is not None:
        result['messages']['g25/measured/base_strain'] = int(trial['base_strain'][0].size)
        result['messages']['g25/measured/tip_imu'] = int(trial['tip_imu'][0].size)
        result['truth'] = args.truth
    return result
