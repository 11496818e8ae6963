"""Replay speed: the real-time factor of ``g25 replay`` on a one-hour bag, split into its parts.

Generates a one-hour compensated sea trial (200 Hz deck motion, 20 Hz joint commands, 10 Hz
wind) in a temporary directory (MCAP, zstd chunks), warms up (length grid, compiled loop),
then in the same run times

- the whole pipeline, :func:`g25_io.replay.timed_replay` (what ``g25 replay`` runs,
  without ``--out``), best of ``--repeat``;
- its parts, each alone on the same bag, best of ``--repeat``:
  bag decoding (``bags.read_bags``, itself split into the MCAP record walk and the decode
  per topic), simulation (the input rows through the stream rule and the kernel) and
  counting (``MinerAccumulator`` fed one second of stamp time at a time, as the replay does);
  and, within the simulation, the Newmark transitions a Simulator factorizes on the first
  use of each configuration (timed by wrapping ``PlaneSystem.add_transition``).

Each is printed as a multiple of real time (bag duration / wall time), as a share of the
whole, and against a reference run on the same bag in the same process: decoding against
rosbags' ``deserialize_cdr`` of every message (``bench/bag_decode.py``), the simulation
against the bound of a modal simulator of this size (``bench/reference.py``), the counting
against fatpack's batch rainflow count of each hot spot's whole series with Miner's sum on the
same curve (a peer library; it leaves the residue out and gives no running damage). Usage: ``python bench/replay.py [--duration S] [--repeat N] [--profile]``
"""
import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

import fatpack
import numpy as np

from g25_dynamics import transitions
from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator, hot_spot_stresses
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import bags, replay, seatrial
from g25_io.params_file import load_params
from bag_decode import rosbags_decode
from reference import modal_filter_bank_rate

TARGET, FLOOR = 1000.0, 200.0
"""Issue 6: at least 200x real time for the whole pipeline, target 1000x."""


def best(func, repeat):
    """(result of the last call, best wall time over ``repeat`` calls)."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return result, min(times)


class Transitions:
    """Time and count of the Newmark transitions a Simulator factorizes on first use of a
    configuration (length-grid point, telescope speed level, wind level): a wrapper around
    ``PlaneSystem.add_transition`` while it is installed."""

    def __init__(self):
        self.seconds, self.count, self.original = 0.0, 0, transitions.PlaneSystem.add_transition

    def __enter__(self):
        original = self.original

        def timed(plane, *args):
            start = time.perf_counter()
            original(plane, *args)
            self.seconds += time.perf_counter() - start
            self.count += 1
        transitions.PlaneSystem.add_transition = timed
        return self

    def __exit__(self, *exc):
        transitions.PlaneSystem.add_transition = self.original


def fatpack_damage(curve, series):
    """The counting's reference: fatpack's rainflow cycles of each hot spot's whole stress
    series (Pa) and Miner's sum on ``curve``; the governing damage."""
    damage = []
    for stress in hot_spot_stresses(series['base_stress_x_pa'], series['base_stress_z_pa']):
        cycles, _ = fatpack.find_rainflow_cycles(fatpack.find_reversals(stress)[0])
        ranges = np.abs(cycles[:, 1] - cycles[:, 0])
        damage.append(curve.damage(ranges, np.ones_like(ranges)))
    return max(damage)


def simulate(params, config, initial, parts):
    """The replay's simulation part alone: the input rows of each bag through the stream rule
    (a GangwayStream), in the replay's chunks; returns the deck stamps (ns) and outputs."""
    stream = GangwayStream(params, config, initial)
    stamps, outputs = [], []
    for part in parts:
        kinds, stamp_ns, rows, preset, _, log_ns = replay.input_rows(part)
        for lo in range(0, kinds.size, replay.CHUNK_ROWS):
            hi = lo + replay.CHUNK_ROWS
            result = stream.push(kinds[lo:hi], stamp_ns[lo:hi], rows[lo:hi], preset[lo:hi],
                                 log_ns[lo:hi])
            stamps.append(result.stamp_ns)
            outputs.append(result.outputs)
    return np.concatenate(stamps), np.concatenate(outputs)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='bag length (s)')
    parser.add_argument('--repeat', type=int, default=3, help='timed runs of each part')
    parser.add_argument('--profile', action='store_true',
                        help='also print the top functions of one whole replay (cProfile)')
    args = parser.parse_args()
    params, config, curve = load_params(), SimulatorConfig(), parse_sn_curve('B1')
    initial = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    spec = seatrial.TrialSpec(duration_s=args.duration, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'trial'
        start = time.perf_counter()
        seatrial.write_trial(bag, spec, 'mcap')
        made = time.perf_counter() - start
        size = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
        start = time.perf_counter()
        replay.replay([bag], params, config, curve, initial, progress=False)  # warm-up
        warm = time.perf_counter() - start

        (record, result), whole = best(lambda: replay.timed_replay(
            [bag], params, config, curve, initial, progress=False), args.repeat)
        duration = result['duration_s']
        raw, t_walk = best(lambda: bags._load_raw(bag), args.repeat)
        (_, parts), t_read = best(lambda: bags.read_bags([bag]), args.repeat)
        decode = {}
        for topic, (msgtype, _, decoder) in bags._INPUTS.items():
            raws, times = raw.data['/' + topic], raw.times['/' + topic]
            _, decode[topic] = best(lambda: decoder(topic, raws, times, []), args.repeat)
        (stamp_ns, outputs), t_sim = best(lambda: simulate(params, config, initial, parts),
                                          args.repeat)
        with Transitions() as filed:
            simulate(params, config, initial, parts)
        series = Response.of(replay.stamp_seconds(stamp_ns), outputs)

        def count():
            acc = MinerAccumulator(curve)
            replay.count_damage(acc, stamp_ns, series)
            return acc
        acc, t_count = best(count, args.repeat)
        assert acc.governing_damage == record.accumulator.governing_damage

        reference_damage, t_fatpack = best(lambda: fatpack_damage(curve, series), args.repeat)
        _, t_rosbags = best(lambda: rosbags_decode(bag), 1)
        bound = modal_filter_bank_rate(duration)
        n = sum(result['messages'].values())
        print(f'bag: {duration:.0f} s of a compensated sea trial, MCAP {size:.1f} MB, {n:,} '
              f'messages ({", ".join(f"{k} {v:,}" for k, v in result["messages"].items())}); '
              f'generated in {made:.1f} s; warm-up replay (length grid, compiled loop) '
              f'{warm:.1f} s')
        print(f'damage {result["damage"]:.6g}; best of {args.repeat} runs each\n')
        rows = [('whole pipeline (timed_replay)', whole),
                ('  bag decoding (bags.read_bags)', t_read),
                ('    MCAP record walk', t_walk)]
        rows += [(f'    decode {topic}', t) for topic, t in decode.items()]
        rows += [('  simulation (input rows + stream rule + kernel)', t_sim),
                 (f'    of which {filed.count} Newmark transitions (first use)',
                  filed.seconds),
                 ('  counting (MinerAccumulator, 1 s chunks)', t_count),
                 ('  rest (refusal warnings, outputs, summary)',
                  max(whole - t_read - t_sim - t_count, 0.0))]
        reference = {rows[1][0]: duration / t_rosbags, rows[0][0]: bound,
                     '  simulation (input rows + stream rule + kernel)': bound,
                     '  counting (MinerAccumulator, 1 s chunks)': duration / t_fatpack}
        print(f'references: rosbags decode {duration / t_rosbags:.0f}x real time; '
              f'20 modal filters (the bound) {bound:.0f}x; fatpack batch count of the 4 hot '
              f'spots {duration / t_fatpack:.0f}x (D = {reference_damage:.6g} without the '
              f'residue)\n')
        print(f'{"part":46s} {"wall s":>8s} {"x real time":>12s} {"share":>7s} {"x ref":>7s}')
        for name, t in rows:
            rate = duration / t if t else float('inf')
            ratio = f'{rate / reference[name]:7.3f}' if name in reference else ''
            print(f'{name:46s} {t:8.3f} {rate:12.0f} {t / whole:7.1%} {ratio}')
        factor = duration / whole
        verdict = ('meets the target' if factor >= TARGET else
                   'meets the floor, below the target' if factor >= FLOOR else 'BELOW THE FLOOR')
        print(f'\nwhole pipeline: {factor:.0f}x real time ({verdict}: floor {FLOOR:.0f}x, '
              f'target {TARGET:.0f}x); the reported realtime_factor '
              f'{result["realtime_factor"]:.0f}x')
        if args.profile:
            profile = cProfile.Profile()
            profile.enable()
            replay.replay([bag], params, config, curve, initial, progress=False)
            profile.disable()
            pstats.Stats(profile).sort_stats('tottime').print_stats(15)


if __name__ == '__main__':
    main()
