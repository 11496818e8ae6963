"""Offline replay of recorded bags through the stream rule, the Simulator and the
MinerAccumulator, as the nodes run them.

Each bag's input messages become input rows in stamp order (:func:`input_rows`) that go
through :class:`g25_dynamics.stream.GangwayStream`, the rule the simulator node applies to
each message as it arrives, in compiled chunks; bags follow each other in time order as one
stream. The base stress is then
counted one second of stamp time at a time (rainflow does not depend on how its input is
chunked), so the damage is the fatigue node's.
"""
from dataclasses import dataclass
import math
import time

import numpy as np
from tqdm import tqdm

from g25_dynamics import envelope, inputs, kernel
from g25_dynamics.simulator import Response
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator, gaps
from g25_io import bags, contract

DAMAGE_PERIOD_NS = 1_000_000_000
"""Stamp time between damage and remaining-life records (ns), as the fatigue node publishes."""
CHUNK_ROWS = 50_000
"""Input rows per push: the progress bar's step."""
MAX_REFUSAL_LINES = 5
"""Warning lines per bag, input and reason (and per bag for deck gaps); the rest is counted
in one more line."""
MAX_GAP_S = 5.0
"""A longer interval between deck samples (s) ends a record and is not covered (the
simulator node's ``max_gap_s`` default)."""


@dataclass
class ReplayRecord:
    """What a replay computed: outputs at every accepted deck stamp, damage once a second."""

    stamp_ns: np.ndarray
    outputs: Response
    damage_stamp_ns: np.ndarray
    damage: np.ndarray
    remaining_life_years: np.ndarray
    accumulator: MinerAccumulator
    bag: bags.BagData
    records: int


def stamp_seconds(stamp_ns):
    """Header stamps (ns) as float seconds, ``sec + nanosec * 1e-9`` as rclpy gives them."""
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
    return (stamp_ns // 1_000_000_000).astype(float) + (stamp_ns % 1_000_000_000) * 1e-9


def input_rows(data):
    """Every input message of one bag as the stream rule's rows, in stamp order.

    Returns (kinds, stamps_ns, rows, preset codes, message index within its topic, log
    time ns: the clock of the stamp_future check). The
    topics are merged by stamp (at equal stamps joint commands, then wind, then deck
    samples), each kept in its log-time order: a message stamped before an earlier-logged one
    of its topic stays where it was logged (keyed by the latest stamp before it), so the rule
    refuses it as the node would. Stamp order is what the rule gives live for any arrival in
    which no joint command or wind sample comes after a later-stamped deck sample; a log's
    own receipt times (coarse on sim time, another subscriber's) do not order the inputs.
    """
    parts = []
    if data.imu is not None:
        imu = data.imu
        rows = inputs.deck_rows(imu.linear_acceleration, imu.angular_velocity,
                                imu.orientation, imu.angular_velocity_given)
        parts.append((imu, kernel.DECK, rows, np.zeros(rows.shape[0], np.int64)))
    if data.joints is not None:
        j = data.joints
        rows = np.zeros((j.stamp_ns.size, kernel.ROW))
        rows[:, 0:9] = np.hstack([j.position, j.velocity, j.effort])
        rows[:, kernel.JOINT_GIVEN] = j.given @ (1 << np.arange(9))
        parts.append((j, kernel.JOINTS, rows, j.refusal))
    if data.wind is not None:
        rows = np.zeros((data.wind.stamp_ns.size, kernel.ROW))
        rows[:, 0:3] = data.wind.velocity
        parts.append((data.wind, kernel.WIND, rows, np.zeros(rows.shape[0], np.int64)))
    kinds = np.concatenate([np.full(p[0].stamp_ns.size, p[1]) for p in parts])
    stamps = np.concatenate([p[0].stamp_ns for p in parts])
    key = np.concatenate([np.maximum.accumulate(p[0].stamp_ns) for p in parts])
    priority = np.select([kinds == kernel.JOINTS, kinds == kernel.WIND], [0, 1], 2)
    order = np.lexsort((np.arange(kinds.size), priority, key))
    return (kinds[order], stamps[order], np.concatenate([p[2] for p in parts])[order],
            np.concatenate([p[3] for p in parts])[order],
            np.concatenate([np.arange(p[0].stamp_ns.size) for p in parts])[order],
            np.concatenate([p[0].log_time_ns for p in parts])[order])


def refusal_warnings(where, kinds, stamps_ns, rows, codes, columns, index,
                     names=inputs.INPUT_NAMES):
    """Warning lines of the refused rows of one bag: the first few per input and reason;
    ``names`` the topic each input kind is named by (`bags.BagData.topic`)."""
    lines = []
    for kind in np.unique(kinds[codes != 0]):
        for code in np.unique(codes[(codes != 0) & (kinds == kind)]):
            mine = np.flatnonzero((kinds == kind) & (codes == code))
            reason = inputs.REASONS[code - 1]
            for i in mine[:MAX_REFUSAL_LINES]:
                why = ('its names or counts' if code in (inputs.UNKNOWN_JOINT, inputs.MALFORMED)
                       else inputs.refusal(kind, rows[i], code, columns[i], stamps_ns[i]))
                lines.append(f'{where}: topic {names[kind]}: message {index[i]} '
                             f'refused ({reason}): {why}')
            if mine.size > MAX_REFUSAL_LINES:
                lines.append(f'{where}: topic {names[kind]}: '
                             f'{mine.size - MAX_REFUSAL_LINES} more messages refused '
                             f'({reason})')
    return lines


def gap_warnings(stamp_ns, parts, first_deck_ns, max_gap_s):
    """One warning line per gap between the applied deck samples (the coverage rule,
    :func:`g25_fatigue.miner.gaps`): the bag, the stamp of the sample before the gap and its
    length; at most `MAX_REFUSAL_LINES` per bag, then a count.

    Parameters
    ----------
    stamp_ns : int (n,) stamps of the applied deck samples (increasing), of every bag.
    parts : the `bags.BagData` of the bags, in stream order.
    first_deck_ns : int per part, its first accepted deck stamp, None if it has none.
    max_gap_s : the gap rule's limit (s).
    """
    gap, _ = gaps(stamp_seconds(stamp_ns), max_gap_s)
    ends = np.flatnonzero(gap)
    having = [k for k, first in enumerate(first_deck_ns) if first is not None]
    # A sample belongs to the bag whose first accepted deck stamp is the last at or before it.
    owner = np.asarray(having)[np.searchsorted([first_deck_ns[k] for k in having],
                                               stamp_ns, side='right') - 1]
    lengths_s = np.diff(stamp_ns, prepend=stamp_ns[:1]) * 1e-9
    lines = []
    for k in np.unique(owner[ends - 1]).tolist():
        where, topic = parts[k].paths[0], parts[k].topic(contract.DECK_IMU.name)
        mine = ends[owner[ends - 1] == k]
        for i in mine[:MAX_REFUSAL_LINES].tolist():
            onto = ('' if owner[i] == k
                    else f' to the first sample of {parts[owner[i]].paths[0]}')
            lines.append(f'{where}: topic {topic}: gap of {lengths_s[i]:.3f} s after the '
                         f'sample stamped {stamp_ns[i - 1]} ns{onto} (longer than max_gap_s '
                         f'{max_gap_s:g} s): not covered, the dynamics restart after it')
        if mine.size > MAX_REFUSAL_LINES:
            rest = mine[MAX_REFUSAL_LINES:]
            lines.append(f'{where}: topic {topic}: {rest.size} more gaps longer than '
                         f'{max_gap_s:g} s ({lengths_s[rest].sum():.3f} s in all)')
    return lines


def push_rows(stream, kinds, stamp_ns, rows, preset, log_ns):
    """Input rows (:func:`input_rows`) through ``stream`` in chunks of `CHUNK_ROWS`; yields
    each chunk's (lo, hi, `g25_dynamics.stream.PushResult`)."""
    for lo in range(0, kinds.size, CHUNK_ROWS):
        hi = min(lo + CHUNK_ROWS, kinds.size)
        yield lo, hi, stream.push(kinds[lo:hi], stamp_ns[lo:hi], rows[lo:hi], preset[lo:hi],
                                  log_ns[lo:hi])


def warm_up(stream, parts, seconds):
    """The inputs of the last ``seconds`` of stamp time of the bags ``parts`` (before the
    last stamp of any) through ``stream``, their outputs discarded.

    The stream then carries into the next bag what one stream through all of them would:
    the commands, wind and efforts in force, the last stamps the admission checks, and the
    dynamic state, up to what the record started in the warm-up has not yet damped out (no
    record crosses a gap longer than ``max_gap_s``, so after one nothing is left over).
    """
    inputs_of = [input_rows(part) for part in parts]
    end_ns = max(int(np.max(rows[1])) for rows in inputs_of)
    cut_ns = end_ns - int(round(seconds * 1e9))
    for kinds, stamp_ns, rows, preset, _, log_ns in inputs_of:
        # Rows are in the order of their topics' latest stamps: the kept ones are a suffix.
        keep = np.maximum.accumulate(stamp_ns) >= cut_ns
        for _ in push_rows(stream, kinds[keep], stamp_ns[keep], rows[keep], preset[keep],
                           log_ns[keep]):
            pass


def simulate(paths, params, config, initial_joints, progress=True, max_gap_s=MAX_GAP_S,
             remap=None, stream=None):
    """Bags in time order through the stream rule and the Simulator, as one stream.

    Returns (the merged `bags.BagData` with its warnings, the parts of each bag, the stamps
    (ns) of the outputs, the outputs (n, 9), the deck rows they came from, the records run).
    Raises ValueError naming the bags when no deck sample is usable. Inputs the stream rule
    refuses are left out, each counted in the warnings, as the node refuses them, and so is
    every deck gap longer than ``max_gap_s`` (:func:`gap_warnings`). ``remap``: a contract
    topic read from another recorded name (:func:`g25_io.bags.read_bags`).
    ``stream``: a `GangwayStream` to continue (one a :func:`warm_up` has run: ``g25 fleet``,
    a bag per task), default a new one of ``params``, ``config``, ``initial_joints`` and
    ``max_gap_s``; the records run count its records.
    """
    data, parts = bags.read_bags(paths, remap)
    if stream is None:
        stream = GangwayStream(params, config, initial_joints, max_gap_s=max_gap_s)
    unposed_before = stream.unposed
    stamps, outputs, deck_ns, deck_rows, first_deck_ns = [], [], [], [], []
    total = sum(sum(p.messages.values()) for p in parts)
    with tqdm(total=total, unit='msg', desc='replay', disable=not progress,
              leave=False) as bar:
        for part in parts:
            kinds, stamp_ns, rows, preset, index, log_ns = input_rows(part)
            codes, columns, before = [], [], len(deck_ns)
            for lo, hi, result in push_rows(stream, kinds, stamp_ns, rows, preset, log_ns):
                codes.append(result.codes)
                columns.append(result.columns)
                deck = (kinds[lo:hi] == kernel.DECK) & (result.codes == 0)
                deck_ns.append(stamp_ns[lo:hi][deck])
                deck_rows.append(rows[lo:hi][deck])
                stamps.append(result.stamp_ns)
                outputs.append(result.outputs)
                bar.update(hi - lo)
            accepted = np.concatenate([np.zeros(0, np.int64)] + deck_ns[before:])
            first_deck_ns.append(int(accepted[0]) if accepted.size else None)
            data.warnings += refusal_warnings(
                part.paths[0], kinds, stamp_ns, rows, np.concatenate(codes),
                np.concatenate(columns), index,
                {kind: part.topic(name) for kind, name in inputs.INPUT_NAMES.items()})
        rest = stream.flush()  # what a reorder window still holds at the end
        stamps.append(rest.stamp_ns)
        outputs.append(rest.outputs)
    stamps = np.concatenate(stamps)
    if not stamps.size:
        raise ValueError(f'{", ".join(map(str, paths))}: no usable deck/imu samples'
                         + ''.join(f'; {w}' for w in data.warnings))
    data.warnings += gap_warnings(stamps, parts, first_deck_ns, max_gap_s)
    if stream.unposed > unposed_before:
        data.warnings.append(f'topic deck/imu: {stream.unposed - unposed_before} samples '
                             'stamped before the first joint command not applied (no pose '
                             'known), their time not covered')
    # Accepted deck stamps increase, and the applied ones are among them.
    applied = np.searchsorted(np.concatenate(deck_ns), stamps)
    return (data, parts, stamps, np.concatenate(outputs), np.concatenate(deck_rows)[applied],
            stream.records)


def replay(paths, params, config, curve, initial_joints, hysteresis_pa=0.0, progress=True,
           max_gap_s=MAX_GAP_S, remap=None):
    """Replay bags in time order as one stream (:func:`simulate`), then count the base stress
    as the fatigue node does; returns a :class:`ReplayRecord`."""
    data, _, stamps, outputs, deck_rows, records = simulate(
        paths, params, config, initial_joints, progress, max_gap_s, remap)
    data.warnings += envelope_warnings(stamps, deck_rows, outputs, params)
    series = Response.of(stamp_seconds(stamps), outputs)
    acc = MinerAccumulator(curve, hysteresis_pa, max_gap_s)
    damage_t, damage, life = count_damage(acc, stamps, series)
    return ReplayRecord(stamps, series, damage_t, damage, life, acc, data, records)


def envelope_warnings(stamp_ns, deck_rows, outputs, params):
    """One warning line per envelope check that some samples fail (g25_dynamics.envelope),
    with the count and the first stamp; the tip deflection against the shortest length."""
    flags = np.hstack([envelope.inputs_outside(deck_rows, params.loads.gravity_m_s2),
                       envelope.outputs_outside(outputs, params.extension.retracted_length_m)])
    lines = []
    for check, column in zip(envelope.INPUT_CHECKS + envelope.OUTPUT_CHECKS, flags.T):
        if column.any():
            lines.append(f'outside the model\'s envelope: {column.sum()} deck samples with '
                         f'{check} beyond its limit (first at stamp '
                         f'{stamp_ns[np.argmax(column)]} ns); results there are not the '
                         "gangway's")
    return lines


def count_damage(acc, stamp_ns, outputs):
    """Feed the base stress to ``acc`` one second of stamp time at a time.

    Returns the stamps (ns) of the ends of the chunks and the damage and remaining life after
    each, as the fatigue node publishes them.
    """
    stamps = stamp_seconds(stamp_ns)
    edges = np.flatnonzero(np.diff((stamp_ns - stamp_ns[0]) // DAMAGE_PERIOD_NS)) + 1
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
        **fatigue_summary(record.accumulator),
        'realtime_factor': duration / wall_s if wall_s > 0 else math.inf,
    }


def fatigue_summary(accumulator):
    """The fatigue figures of the JSON summaries (``g25 replay``, ``g25 fleet``): damage of
    the governing hot spot (closed cycles), its open residue as half cycles, the remaining
    life at the rate over the covered time, and the coverage (s)."""
    return {
        'damage': accumulator.governing_damage,
        'residue_damage': float(accumulator.residue_damage[accumulator.governing_hot_spot]),
        'remaining_life_years': accumulator.remaining_life_years,
        'coverage': {'covered_s': accumulator.covered_s, 'gap_s': accumulator.gap_s},
    }


def timed_replay(paths, params, config, curve, initial_joints, hysteresis_pa=0.0,
                 progress=True, remap=None):
    """:func:`replay` and its :func:`summary`, the wall time measured around both."""
    start = time.perf_counter()
    record = replay(paths, params, config, curve, initial_joints, hysteresis_pa, progress,
                    remap=remap)
    return record, summary(record, paths, time.perf_counter() - start)
