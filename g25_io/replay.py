"""Offline replay of recorded bags through the same Simulator and MinerAccumulator as the nodes.

The messages are applied as :class:`g25_monitor.pipeline.SimulatorPipeline` applies them live
(the Simulator is created at the first message's stamp; joint commands and wind go before a
deck sample of the same stamp; every deck sample advances the simulator to its stamp and
gives one output), but in bulk: the whole bag becomes one stream of input rows that
:meth:`Simulator.advance_stream` applies in compiled calls, and the base stress is counted
in chunks of one second of stamp time. Rainflow counting does not depend on how its
input is chunked, so the damage is the fatigue node's.
"""
from dataclasses import dataclass
import math
import time

import numpy as np
from tqdm import tqdm

from g25_dynamics import kernel
from g25_dynamics.simulator import Simulator, output_arrays
from g25_fatigue.miner import MinerAccumulator
from g25_io import bags

DAMAGE_PERIOD_S = 1.0
"""Stamp time between damage and remaining-life records (s), as the fatigue node publishes."""
CHUNK_ROWS = 50_000
"""Input rows per compiled call: the progress bar's step."""


def stamp_seconds(stamp_ns):
    """Header stamps (ns) as float seconds, computed as ``sec + nanosec * 1e-9`` like rclpy."""
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
    return (stamp_ns // 1_000_000_000).astype(float) + (stamp_ns % 1_000_000_000) * 1e-9


@dataclass
class ReplayRecord:
    """What a replay computed: outputs at every deck stamp and damage once a second."""

    stamp_ns: np.ndarray
    outputs: dict
    damage_stamp_ns: np.ndarray
    damage: np.ndarray
    remaining_life_years: np.ndarray
    accumulator: MinerAccumulator
    bag: bags.BagData


_PRIORITY = {kernel.JOINTS: 0, kernel.WIND: 1, kernel.DECK: 2}
"""Order of inputs with the same stamp: joint commands, wind, then the deck sample."""


def input_stream(sim, data):
    """All inputs of a bag as the simulator's input rows, in stamp order.

    Returns (stamp_ns, kinds, rows, topic message index) per row.
    """
    parts = [(data.imu.stamp_ns, kernel.DECK,
              sim.deck_rows(data.imu.linear_acceleration, data.imu.angular_velocity,
                            data.imu.orientation))]
    if data.joints is not None:
        n = data.joints.stamp_ns.size
        joints = np.full((n, kernel.ROW), np.nan)
        joints[:, :3], joints[:, 3:5] = data.joints.position, data.joints.effort[:, :2]
        parts.append((data.joints.stamp_ns, kernel.JOINTS, joints))
    if data.wind is not None:
        n = data.wind.stamp_ns.size
        wind = np.zeros((n, kernel.ROW))
        wind[:, :3] = data.wind.velocity
        parts.append((data.wind.stamp_ns, kernel.WIND, wind))
    stamp_ns = np.concatenate([p[0] for p in parts])
    kinds = np.concatenate([np.full(p[0].size, p[1]) for p in parts])
    rows = np.concatenate([p[2] for p in parts])
    index = np.concatenate([np.arange(p[0].size) for p in parts])
    order = np.lexsort((np.vectorize(_PRIORITY.get)(kinds), stamp_ns))
    return stamp_ns[order], kinds[order], rows[order], index[order]


def replay(paths, params, config, curve, initial_joints, hysteresis_pa=0.0, progress=True):
    """Replay bags in time order as one record; returns a :class:`ReplayRecord`.

    Raises ValueError naming the bag when no deck motion is usable. Inputs the simulator
    refuses (a joint command out of range, say) are left out, each with a line in
    ``record.bag.warnings``, as the node refuses them.
    """
    data = bags.read_bags(paths)
    if data.imu is None:
        raise ValueError(f'{", ".join(map(str, paths))}: no usable deck/imu samples'
                         + ''.join(f'; {w}' for w in data.warnings))
    first_ns = min(getattr(data, a).stamp_ns[0] for a in ('imu', 'joints', 'wind')
                   if getattr(data, a) is not None)
    sim = Simulator(params, config, start_time_s=float(stamp_seconds([first_ns])[0]),
                    initial_joints=initial_joints)
    stamp_ns, kinds, rows, index = input_stream(sim, data)
    stamps = stamp_seconds(stamp_ns)
    keep = np.ones(stamps.size, dtype=bool)
    topic = {kernel.DECK: 'deck/imu', kernel.JOINTS: 'gangway/joint_commands',
             kernel.WIND: 'wind'}
    for row, message in sim.invalid_rows(stamps, kinds, rows):
        if keep[row]:
            data.warnings.append(f'topic {topic[kinds[row]]}: message {index[row]} refused: '
                                 f'{message}')
        keep[row] = False
    stamp_ns, kinds, rows, stamps = stamp_ns[keep], kinds[keep], rows[keep], stamps[keep]
    outputs = np.empty((stamps.size, kernel.OUTPUTS))
    with tqdm(total=stamps.size, unit='msg', desc='replay', disable=not progress,
              leave=False) as bar:
        for lo in range(0, stamps.size, CHUNK_ROWS):
            hi = min(lo + CHUNK_ROWS, stamps.size)
            outputs[lo:hi] = sim.advance_stream(stamps[lo:hi], kinds[lo:hi], rows[lo:hi])
            bar.update(hi - lo)
    deck = kinds == kernel.DECK
    series = output_arrays(stamps[deck], outputs[deck])
    acc = MinerAccumulator(curve, hysteresis_pa)
    damage_t, damage, life = count_damage(acc, stamps[deck], stamp_ns[deck], series)
    return ReplayRecord(stamp_ns[deck], series, damage_t, damage, life, acc, data)


def count_damage(acc, stamps, stamp_ns, outputs):
    """Feed the base stress to ``acc`` one second of stamp time at a time.

    Returns the stamps (ns) of the ends of the chunks and the damage and remaining life after
    each, as the fatigue node publishes them.
    """
    edges = np.flatnonzero(np.diff(np.floor((stamps - stamps[0]) / DAMAGE_PERIOD_S))) + 1
    bounds = np.concatenate([[0], edges, [stamps.size]])
    damage, life = [], []
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        acc.push(stamps[lo:hi], outputs['base_stress_x_pa'][lo:hi],
                 outputs['base_stress_z_pa'][lo:hi])
        damage.append(acc.governing_damage)
        life.append(acc.remaining_life_years)
    return stamp_ns[bounds[1:] - 1], np.array(damage), np.array(life)


def summary(record, paths, wall_s):
    """The contract's JSON summary of a replay."""
    def peak(key):
        return float(np.max(np.abs(record.outputs[key])))
    duration = float((record.stamp_ns[-1] - record.stamp_ns[0]) * 1e-9)
    return {
        'bag': str(paths[0]) if len(paths) == 1 else [str(p) for p in paths],
        'duration_s': duration,
        'messages': dict(record.bag.messages),
        'max_abs_tip_deflection_m': {'x': peak('tip_deflection_x_m'),
                                     'z': peak('tip_deflection_z_m')},
        'max_abs_base_stress_pa': {'x': peak('base_stress_x_pa'), 'z': peak('base_stress_z_pa')},
        'damage': record.accumulator.governing_damage,
        'remaining_life_years': record.accumulator.remaining_life_years,
        'realtime_factor': duration / wall_s if wall_s > 0 else math.inf,
    }


def timed_replay(paths, params, config, curve, initial_joints, hysteresis_pa=0.0,
                 progress=True):
    """:func:`replay` and its :func:`summary`, the wall time measured around both."""
    start = time.perf_counter()
    record = replay(paths, params, config, curve, initial_joints, hysteresis_pa, progress)
    return record, summary(record, paths, time.perf_counter() - start)
