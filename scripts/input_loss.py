"""Which lost input made a live monitor's damage differ from the replay of the same bag.

The bundled ``compensated_transfer`` bag through the stream rule as recorded, then without
the messages a live simulator node lost of it (``scripts/data/live_input_loss.npz``: the
message indices per topic missing from its own MCAP log, two-gangway session on a loaded
machine, docs/OPERATIONS.md §6): deck samples only, commands only, wind only, all of them;
then the lost commands put back by interpolating their received neighbours (what the
monitor cannot know live, the bound of any prediction). Per run: peak |σx| and |σz| at the
base (MPa), B1 damage of the governing hot spot closed and with the open residue, and the
ratio of the latter to the recorded run's.

Usage: python scripts/input_loss.py [--bag bags/compensated_transfer] [--losses FILE]
"""
import argparse
from pathlib import Path

import numpy as np

from g25_dynamics import kernel
from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import bags, replay
from g25_io.params_file import load_params

HERE = Path(__file__).parent
TOPIC_KINDS = {'deck_imu': kernel.DECK, 'joint_commands': kernel.JOINTS, 'wind': kernel.WIND}


def damage(kinds, stamp_ns, rows, params, initial):
    """Peak |σx|, |σz| at the base (MPa), the governing B1 damage and damage with residue."""
    stream = GangwayStream(params, SimulatorConfig(), initial)
    result = stream.push(kinds, stamp_ns, rows)
    rest = stream.flush()
    stamps = np.concatenate([result.stamp_ns, rest.stamp_ns])
    outputs = np.concatenate([result.outputs, rest.outputs])
    accumulator = MinerAccumulator(parse_sn_curve('B1'), 0.0, 5.0)
    replay.count_damage(accumulator, stamps, Response.of(replay.stamp_seconds(stamps), outputs))
    peak = np.abs(outputs).max(axis=0) / 1e6
    closed = accumulator.governing_damage
    residue = accumulator.residue_damage[accumulator.governing_hot_spot]
    return peak[3], peak[6], closed, closed + residue


def interpolated(kinds, stamp_ns, rows, lost):
    """``rows`` with the joint positions of the ``lost`` command rows linearly interpolated
    from the received ones, at their stamps."""
    rows = rows.copy()
    commands = kinds == kernel.JOINTS
    kept = commands & ~lost
    for j in range(3):
        rows[commands & lost, j] = np.interp(stamp_ns[commands & lost], stamp_ns[kept],
                                             rows[kept, j])
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bag', default=str(HERE.parent / 'bags' / 'compensated_transfer'))
    parser.add_argument('--losses', default=str(HERE / 'data' / 'live_input_loss.npz'))
    args = parser.parse_args()
    params = load_params()
    initial = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    kinds, stamp_ns, rows, _, index, _ = replay.input_rows(bags.read_bag(args.bag))
    losses = np.load(args.losses)
    lost = {name: (kinds == kind) & np.isin(index, losses[name])
            for name, kind in TOPIC_KINDS.items()}
    every = lost['deck_imu'] | lost['joint_commands'] | lost['wind']
    runs = [('as recorded', np.zeros(kinds.size, bool), rows),
            (f'deck samples lost ({lost["deck_imu"].sum()})', lost['deck_imu'], rows),
            (f'commands lost ({lost["joint_commands"].sum()})', lost['joint_commands'], rows),
            (f'wind lost ({lost["wind"].sum()})', lost['wind'], rows),
            ('all of them lost (the node\'s own log)', every, rows),
            ('commands lost, put back by interpolation', np.zeros(kinds.size, bool),
             interpolated(kinds, stamp_ns, rows, lost['joint_commands']))]
    print(f'{"run":42s} {"|sx| MPa":>9s} {"|sz| MPa":>9s} {"D closed":>10s} '
          f'{"D + residue":>11s} {"ratio":>7s}')
    recorded = None
    for name, dropped, run_rows in runs:
        keep = ~dropped
        sx, sz, closed, total = damage(kinds[keep], stamp_ns[keep], run_rows[keep], params,
                                       initial)
        recorded = recorded or total
        print(f'{name:42s} {sx:9.2f} {sz:9.2f} {closed:10.3e} {total:11.3e} '
              f'{total / recorded:7.3g}')


if __name__ == '__main__':
    main()
