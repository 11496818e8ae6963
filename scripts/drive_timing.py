"""How much the base stresses and the damage hang on when the joint commands take effect.

The first 60 s of a 121 s sea trial (seed 5: stowed, luff out at 5 s, slew out at 33 s) through the
stream rule as recorded, then with the commands' timing disturbed by what a network does:
deck samples lost in bursts, commands lost (in those bursts, or in dense runs as a node at
the edge of its machine lost them live), command stamps jittered or late by one step.
Per run: peak |σx| and |σz| at the base, B1 damage of the governing hot spot, and its ratio
to the recorded run; then how far the kinematic drives go beyond their acceleration limits
(docs/VALIDATION.md §7.2).

Usage: python scripts/drive_timing.py [--seed 5] [--until 60] [--bandwidth HZ]
(until at most 121 s; the bandwidth of the drives' servo, default the parameter file's)
"""
import argparse
import dataclasses

import numpy as np

from g25_dynamics import inputs, kernel
from g25_dynamics.joints import JOINT_NAMES
from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import replay, seatrial
from g25_io.params_file import load_params

START = {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}
TRIAL_S = 121.0
"""The shortest sea trial with a whole transfer procedure (s)."""
BURST = 20
"""Deck samples lost in each burst, one burst in every 1,000 samples after the first 1,000."""


def trial_events(trial, until, deck_kept, command_stamps):
    """(stamp s, order, kind, row) of the trial before ``until`` (s), in stamp order."""
    deck = [(t, 2, kernel.DECK, inputs.deck_row(trial['linear_acceleration'][i],
                                                trial['angular_velocity'][i],
                                                trial['orientation'][i]))
            for i, t in enumerate(trial['imu_t']) if t < until and deck_kept[i]]
    joints = [(t, 0, kernel.JOINTS, inputs.joint_command_row(dict(zip(JOINT_NAMES, p))))
              for t, p in zip(command_stamps, trial['position']) if 0.0 <= t < until]
    return sorted(deck + joints, key=lambda e: (e[0], e[1]))


def damage(events, params, config):
    """Peak |σx|, |σz| at the base (MPa) and the governing B1 damage of the stream's outputs."""
    stream = GangwayStream(params, config, START)
    result = stream.push([e[2] for e in events], [int(round(e[0] * 1e9)) for e in events],
                         [e[3] for e in events])
    accumulator = MinerAccumulator(parse_sn_curve('B1'), 0.0, 5.0)
    replay.count_damage(accumulator, result.stamp_ns,
                        Response.of(replay.stamp_seconds(result.stamp_ns), result.outputs))
    peak = np.abs(result.outputs).max(axis=0) / 1e6
    return peak[3], peak[6], accumulator.governing_damage


def beyond_limits(events, params, config):
    """Per drive: deck samples whose last step's acceleration exceeds the drive's limit, the
    samples, the largest |acceleration| and the largest limit (rad/s^2, m/s^2)."""
    stream = GangwayStream(params, config, START)
    rows = []
    for t, _, kind, row in events:
        stream.push([kind], [int(round(t * 1e9))], [row])
        if kind == kernel.DECK and stream.simulator is not None:
            drives = stream.simulator.state.drives
            rows.append((drives[kernel.ACCELERATION].copy(),
                         drives[kernel.MAX_ACCELERATION].copy()))
    acceleration, limit = (np.array(r) for r in zip(*rows))
    # The limit is formed after the step: 1 % of slack for its change within one step.
    over = np.abs(acceleration) > 1.01 * limit
    return over.sum(axis=0), len(rows), np.abs(acceleration).max(axis=0), limit.max(axis=0)


def timing_runs(seed, until, time_step_s):
    """(name, events) of the trial as recorded and with its command timing disturbed."""
    trial = seatrial.sample_trial(seatrial.TrialSpec(duration_s=TRIAL_S, seed=seed))
    index = np.arange(trial['imu_t'].size)
    whole = np.ones(index.size, bool)
    bursts = ~((index % 1000 < BURST) & (index >= 1000))
    kept_t = trial['imu_t'][bursts]
    at = np.searchsorted(kept_t, trial['joints_t']).clip(1, kept_t.size - 1)
    in_gap = kept_t[at] - kept_t[at - 1] > 0.05
    stamps = trial['joints_t']
    rng, lost_rng = np.random.default_rng(seed), np.random.default_rng([seed, 1])
    lost = np.zeros(stamps.size, bool)
    k = 20
    while k < stamps.size:  # runs of 1 to 7 lost, 1 to 40 received between them
        run = lost_rng.integers(1, 8)
        lost[k:k + run] = True
        k += run + lost_rng.integers(1, 41)
    runs = [
        ('as recorded', whole, stamps),
        (f'{BURST} of every 1,000 deck samples lost', bursts, stamps),
        ('the commands of those gaps lost, deck whole', whole, np.where(in_gap, -1.0, stamps)),
        (f'commands one step ({time_step_s * 1e3:g} ms) later', whole, stamps + time_step_s),
        ('command stamps jittered 0.5 ms rms', whole, stamps + rng.normal(0, 5e-4, stamps.size)),
        ('command stamps jittered 2 ms rms', whole, stamps + rng.normal(0, 2e-3, stamps.size)),
        (f'{lost.mean():.0%} of commands lost in runs of 1 to 7', whole,
         np.where(lost, -1.0, stamps)),
    ]
    return [(name, trial_events(trial, until, kept, command_stamps))
            for name, kept, command_stamps in runs]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seed', type=int, default=5)
    parser.add_argument('--until', type=float, default=60.0)
    parser.add_argument('--bandwidth', type=float, help='drive servo bandwidth (Hz)')
    args = parser.parse_args()
    params, config = load_params(), SimulatorConfig()
    if args.bandwidth:
        params = dataclasses.replace(params, joints=dataclasses.replace(
            params.joints, drive_bandwidth_hz=args.bandwidth))
    runs = timing_runs(args.seed, args.until, config.time_step_s)
    print(f'{"run":46s} {"|sx| MPa":>9s} {"|sz| MPa":>9s} {"D":>10s} {"D / recorded":>12s}')
    recorded = None
    for name, events in runs:
        sx, sz, d = damage(events, params, config)
        recorded = recorded or d
        print(f'{name:46s} {sx:9.2f} {sz:9.2f} {d:10.3e} {d / recorded:12.3g}')
    over, samples, peak, limit = beyond_limits(runs[0][1], params, config)
    for j, name in enumerate(JOINT_NAMES):
        print(f'{name}: acceleration beyond its limit at {over[j]} of {samples} deck samples, '
              f'peak {peak[j]:.2f} against a limit of at most {limit[j]:.2f}')


if __name__ == '__main__':
    main()
