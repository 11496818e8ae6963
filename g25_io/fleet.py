"""Fleet replay (``g25 fleet``): every bag of every gangway of a manifest, one task per bag,
merged per gangway in time order into the figures of ``g25 replay`` of its bags.

The tasks here are pure functions of their arguments (files read, nothing written), so a
scheduler may run them anywhere, twice, or again after a worker died:

* :func:`scan_bag`: a bag's content digest and where it falls in time;
* :func:`replay_bag`: a bag through the stream rule and the simulator, after a warm-up on the
  last `WARMUP_S` of the bags before it (:func:`g25_io.replay.warm_up`), and its base stress
  counted alone (:class:`g25_fatigue.miner.SeriesCounts`).

:func:`plan` orders a gangway's bags as ``g25 replay`` does (by first log time) and names
each one's warm-up; :func:`merge` merges the counts in that order
(:meth:`g25_fatigue.miner.MinerAccumulator.merge`: exact, the rainflow residue carried from
bag to bag). Contiguous bags (a recorder splitting one recording) differ from the one
stream of ``g25 replay`` only by what the warm-up has not damped out (docs/VALIDATION.md
§9); bags apart by more than ``max_gap_s`` start a new record in both, and agree exactly.
A bag that fails is left out: its time counts as ``g25 replay`` of the others counts it, a
gap (not covered) where longer than ``max_gap_s``.
"""
import dataclasses
from dataclasses import dataclass
import glob
import hashlib
import json
import os
from pathlib import Path
import re

import numpy as np
import yaml

from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator, SeriesCounts
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import bags, contract, replay
from g25_io.params_file import load_params

WARMUP_S = 60.0
"""Stamp time of the bags before a bag simulated ahead of it (s): eleven time constants
1/(zeta omega) of the first vertical mode (1.0 Hz, zeta 2.8 %: 5.6 s), 1.6 of the first
lateral one (0.40 Hz, zeta 1.1 %: 36 s), which bounds what is left (VALIDATION §9)."""
STEP_NS = int(round(SimulatorConfig().time_step_s * 1e9))
"""The simulator's internal step (ns): a record's clock runs on a grid of it from its start."""
CACHE_VERSION = 1
"""Of the per-bag results kept in ``DIR/bags``: a change of what a task computes changes it."""
_ID = re.compile(r'[A-Za-z0-9][A-Za-z0-9._-]*')

_MANIFEST_KEYS = ('id', 'bags', 'params', 'sn_curve', 'remap')


@dataclass(frozen=True)
class Gangway:
    """One gangway of a manifest: its ``id``, bag paths (globs expanded), parameter file,
    S-N curve name and remap ``{contract topic: recorded topic}``."""

    id: str
    bags: tuple
    params: Path
    sn_curve: str
    remap: dict


def read_manifest(path, default_params, default_curve='B1'):
    """The gangways of a fleet manifest (YAML, paths relative to its folder).

    ``gangways: [{id: ID, bags: [PATH or GLOB, ...], params: FILE, sn_curve: CURVE,
    remap: {FROM: TO}}, ...]``, ``id`` and ``bags`` required; ``params`` defaults to
    ``default_params``, ``sn_curve`` to ``default_curve``.

    Raises
    ------
    ValueError
        Naming the file and the field at fault: not YAML, a missing or unknown key, an id
        that is not a folder name or comes twice, a bag pattern that matches nothing, a bad
        S-N curve, parameter file or remap.
    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        line = f' at line {mark.line + 1}' if mark is not None else ''
        raise ValueError(f'{path}: not valid YAML{line}') from None
    entries = document.get('gangways') if isinstance(document, dict) else None
    if not isinstance(entries, list) or not entries:
        raise ValueError(f'{path}: gangways: expected a list of {{id, bags, ...}}')
    root, gangways, seen = path.parent, [], set()
    for i, entry in enumerate(entries):
        where = f'{path}: gangways[{i}]'
        if not isinstance(entry, dict):
            raise ValueError(f'{where}: expected a mapping with id and bags')
        unknown = sorted(set(entry) - set(_MANIFEST_KEYS), key=str)
        if unknown:
            raise ValueError(f'{where}: unknown key {unknown[0]!r} '
                             f'(keys: {", ".join(_MANIFEST_KEYS)})')
        for key in ('id', 'bags'):
            if key not in entry:
                raise ValueError(f'{where}: {key} is required')
        gangway_id = entry['id']
        if not isinstance(gangway_id, str) or not _ID.fullmatch(gangway_id):
            raise ValueError(f'{where}.id: {gangway_id!r} is not a folder name (letters, '
                             'digits, ".", "_", "-")')
        if gangway_id in seen:
            raise ValueError(f'{where}.id: {gangway_id!r} comes twice')
        seen.add(gangway_id)
        patterns = entry['bags']
        if not isinstance(patterns, list) or not patterns \
                or not all(isinstance(p, str) for p in patterns):
            raise ValueError(f'{where}.bags: expected a list of paths or globs')
        found = []
        for pattern in patterns:
            matches = sorted(glob.glob(str(root / pattern)))
            if not matches:
                raise ValueError(f'{where}.bags: {pattern!r} matches nothing in {root}')
            found += [Path(m) for m in matches if Path(m) not in found]
        params = root / entry['params'] if 'params' in entry else Path(default_params)
        try:
            load_params(params)
        except ValueError as exc:
            raise ValueError(f'{where}.params: {exc}') from None
        curve = entry.get('sn_curve', default_curve)
        try:
            parse_sn_curve(str(curve))
        except ValueError as exc:
            raise ValueError(f'{where}.sn_curve: {exc}') from None
        remap = entry.get('remap') or {}
        try:
            if not isinstance(remap, dict):
                raise ValueError('expected a mapping {FROM: TO}')
            remap = bags.check_remap(remap)
        except ValueError as exc:
            raise ValueError(f'{where}.remap: {exc}') from None
        gangways.append(Gangway(gangway_id, tuple(found), params, str(curve), remap))
    return gangways


def bag_files(path):
    """The files a bag is made of: the file, or every file under the folder, sorted."""
    path = Path(path)
    if path.is_dir():
        return sorted(p for p in path.rglob('*') if p.is_file())
    return [path]


def content_digest(path):
    """sha256 (hex) of a bag's files, their names within it and their bytes: the same bag
    copied or renamed has the same digest."""
    digest = hashlib.sha256()
    path = Path(path)
    for file in bag_files(path):
        digest.update(str(file.relative_to(path) if file != path else '').encode() + b'\0')
        with open(file, 'rb') as stream:
            for block in iter(lambda: stream.read(1 << 20), b''):
                digest.update(block)
    return digest.hexdigest()


def file_digest(path):
    """sha256 (hex) of one file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def scan_bag(path, remap):
    """A task: where a bag falls in time, and its content digest.

    Returns
    -------
    dict: ``bag`` (the path), ``sha256`` (:func:`content_digest`), ``first`` ((earliest log
    time, earliest stamp) (ns), the order of ``g25 replay``), ``last_ns`` (its latest input
    stamp, ns); and of its deck stamps that increase (the others the stream rule refuses),
    ``deck`` (the first and the last, ns), ``record_start_ns`` (the last one after a gap
    longer than ``max_gap_s``, where the stream starts a record; None) and ``posed_ns``
    (the first one at or after the first joint command, where a first record starts); the
    deck entries None without deck samples.

    Raises
    ------
    ValueError, OSError
        As :func:`g25_io.bags.read_bag`: not a bag, nothing usable.
    """
    data = bags.read_bag(path, remap, topics={t.name for t in contract.INPUTS})
    series = [s for s in (data.imu, data.joints, data.wind) if s is not None]
    scan = {'bag': str(path), 'sha256': content_digest(path),
            'first': list(bags.first_arrival(data)),
            'last_ns': max(int(s.stamp_ns.max()) for s in series),
            'deck': None, 'record_start_ns': None, 'posed_ns': None}
    if data.imu is not None:
        stamps = data.imu.stamp_ns
        deck = stamps[np.concatenate([[True], stamps[1:] > np.maximum.accumulate(stamps)[:-1]])]
        starts = deck[1:][np.diff(deck) > round(replay.MAX_GAP_S * 1e9)]
        posed = deck if data.joints is None else deck[deck >= data.joints.stamp_ns.min()]
        scan.update(deck=[int(deck[0]), int(deck[-1])],
                    record_start_ns=int(starts[-1]) if starts.size else None,
                    posed_ns=int(posed[0]) if posed.size else None)
    return scan


def running_record_start(ordered, k):
    """Where the record running at the end of bag ``k - 1`` of ``ordered`` (scans in time
    order) started, as the stream rule starts records on their deck stamps: the last start
    after a deck gap longer than ``max_gap_s`` before it, else the first record's. None if
    no bag before has deck samples. The rule's refusals aside (a task reports the truth,
    :func:`step_origins`)."""
    with_deck = [s for s in ordered[:k] if s['deck'] is not None]
    for j in range(len(with_deck) - 1, -1, -1):
        scan = with_deck[j]
        if scan['record_start_ns'] is not None:
            return scan['record_start_ns']
        if j == 0:
            return scan['posed_ns']
        if scan['deck'][0] - with_deck[j - 1]['deck'][1] > round(replay.MAX_GAP_S * 1e9):
            return scan['deck'][0]
    return None


@dataclass(frozen=True)
class BagTask:
    """What :func:`replay_bag` replays: a bag and its content digest, the bags of its warm-up
    (in time order) and theirs, the step grid of the warm-up's record (its origin modulo
    `STEP_NS`, int ns, or None: at its first sample; ``GangwayStream.step_origin_ns``) and the
    options that change the result."""

    bag: str
    sha256: str
    warmup: tuple
    warmup_sha256: tuple
    warmup_s: float
    step_phase_ns: object
    params: str
    params_sha256: str
    sn_curve: str
    remap: tuple

    @property
    def key(self):
        """The result's name in a cache: a digest of the contents and options, not of any
        path (a bag moved or renamed is still done)."""
        inputs = {'version': CACHE_VERSION, 'bag': self.sha256, 'warmup': self.warmup_sha256,
                  'warmup_s': self.warmup_s, 'step_phase_ns': self.step_phase_ns,
                  'params': self.params_sha256,
                  'sn_curve': parse_sn_curve(self.sn_curve).to_dict(), 'remap': self.remap,
                  'max_gap_s': replay.MAX_GAP_S}
        return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()


def plan(gangway, scans, warmup_s=WARMUP_S):
    """The tasks of one gangway's bags, in the order ``g25 replay`` of them takes.

    Parameters
    ----------
    gangway : Gangway
    scans : list of :func:`scan_bag` results of its usable bags.
    warmup_s : stamp time (s) before a bag's predecessor ends that its warm-up replays: the
        bags before it that end within it (at least the one just before).

    Returns
    -------
    list of BagTask, in time order; the step grid of each warm-up that of the record
    :func:`running_record_start` finds.
    """
    ordered = sorted(scans, key=lambda s: tuple(s['first']))
    params_sha256 = file_digest(gangway.params)
    tasks = []
    for i, scan in enumerate(ordered):
        before = []
        for j in range(i - 1, -1, -1):
            if j < i - 1 and ordered[j]['last_ns'] < ordered[i - 1]['last_ns'] - warmup_s * 1e9:
                break
            before.insert(0, ordered[j])
        start = running_record_start(ordered, i)
        tasks.append(BagTask(scan['bag'], scan['sha256'], tuple(s['bag'] for s in before),
                             tuple(s['sha256'] for s in before), float(warmup_s),
                             None if start is None else start % STEP_NS, str(gangway.params),
                             params_sha256, gangway.sn_curve,
                             tuple(sorted(gangway.remap.items()))))
    return tasks


def step_origins(tasks, results):
    """The tasks to run again, on the step grid they should have had: a bag that continues
    the record of its warm-up on another grid than the one that record has in one stream.

    A task reports the start of the last record it started at one of its bag's own samples
    (``record_origin_ns``); a record that crosses into the next bag keeps its grid. So the
    grid in force at each bag's end follows from the reports alone, and one more run of the
    tasks returned puts every bag on its grid (the records a task starts do not depend on
    the grid it assumed).

    Parameters
    ----------
    tasks : list of BagTask of one gangway, in time order.
    results : the :func:`replay_bag` result of each (None for a bag that failed).

    Returns
    -------
    list of (index, BagTask) to run again.
    """
    again, phase = [], None
    for k, (task, result) in enumerate(zip(tasks, results)):
        if result is None:
            continue
        if result['continues'] and phase is not None and task.step_phase_ns != phase:
            again.append((k, dataclasses.replace(task, step_phase_ns=phase)))
        if result['record_origin_ns'] is not None:
            phase = result['record_origin_ns'] % STEP_NS
    return again


@dataclass
class BagReplay:
    """What :func:`simulate_bag` computed: the bag's `BagData` with its warnings, the stamps
    (ns) of its outputs, the outputs (n, 9) and the deck rows they came from, whether its
    first sample continues the warm-up's record, and the clock origin (ns) of the last
    record started at one of its own samples (None)."""

    data: bags.BagData
    stamp_ns: np.ndarray
    outputs: np.ndarray
    deck_rows: np.ndarray
    continues: bool
    record_origin_ns: int


def simulate_bag(task, params):
    """One bag through the stream rule and the simulator after its warm-up
    (:func:`g25_io.replay.warm_up`), on the step grid of the task; returns a `BagReplay`.

    Raises
    ------
    ValueError, OSError
        As ``g25 replay`` of the bag: nothing usable.
    """
    # Before the first joint command the gangway is held extended, as g25 replay holds it.
    initial = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    remap = dict(task.remap)
    stream = GangwayStream(params, SimulatorConfig(), initial, max_gap_s=replay.MAX_GAP_S,
                           step_origin_ns=task.step_phase_ns)
    if task.warmup:
        replay.warm_up(stream, bags.read_bags([Path(p) for p in task.warmup], remap)[1],
                       task.warmup_s)
    warm_end_ns, records = (stream.applied_ns if stream.started else None), stream.records
    data, _, stamps, outputs, deck_rows, _ = replay.simulate(
        [Path(task.bag)], params, stream.config, initial, progress=False, remap=remap,
        stream=stream)
    return BagReplay(data, stamps, outputs, deck_rows,
                     warm_end_ns is not None and int(stamps[0]) - warm_end_ns
                     <= stream.max_gap_ns,
                     stream.origin_ns if stream.records > records else None)


def replay_bag(task):
    """A task: replay one bag after its warm-up (:func:`simulate_bag`) and count its base
    stress alone.

    Returns
    -------
    dict (JSON-able): ``key`` (:attr:`BagTask.key`), ``bag``, ``start_ns`` and ``end_ns`` (its
    first and last applied deck stamps), ``deck_samples`` (applied), ``continues`` and
    ``record_origin_ns`` (`BagReplay`), ``counts`` (:meth:`SeriesCounts.to_dict`) and
    ``warnings`` (the lines ``g25 replay`` gives for it).

    Raises
    ------
    ValueError, OSError
        As ``g25 replay`` of the bag: nothing usable.
    """
    params = load_params(task.params)
    done = simulate_bag(task, params)
    stamps = done.stamp_ns
    series = Response.of(replay.stamp_seconds(stamps), done.outputs)
    counts = SeriesCounts.of(parse_sn_curve(task.sn_curve), series.stamp_s,
                             series['base_stress_x_pa'], series['base_stress_z_pa'],
                             replay.MAX_GAP_S)
    return {'key': task.key, 'bag': task.bag, 'start_ns': int(stamps[0]),
            'end_ns': int(stamps[-1]), 'deck_samples': int(stamps.size),
            'continues': done.continues, 'record_origin_ns': done.record_origin_ns,
            'counts': counts.to_dict(),
            'warnings': done.data.warnings + replay.envelope_warnings(
                stamps, done.deck_rows, done.outputs, params)}


@dataclass
class Merged:
    """A gangway's bags merged: the accumulator after all of them, per bag (in time order)
    the damage it added at the governing hot spot, and a warning per gap between bags."""

    accumulator: MinerAccumulator
    damage: list
    warnings: list


def merge(gangway, results):
    """Merge a gangway's :func:`replay_bag` results, given in time order, into one
    :class:`~g25_fatigue.miner.MinerAccumulator`, as ``g25 replay`` of the bags counts.

    Returns
    -------
    Merged
    """
    accumulator = MinerAccumulator(parse_sn_curve(gangway.sn_curve), 0.0, replay.MAX_GAP_S)
    after, warnings = [accumulator.damage], []
    for k, result in enumerate(results):
        gaps_before = accumulator.gap_count
        accumulator.merge(SeriesCounts(**result['counts']))
        after.append(accumulator.damage)
        if k and accumulator.gap_count > gaps_before + result['counts']['gap_count']:
            length = (result['start_ns'] - results[k - 1]['end_ns']) * 1e-9
            warnings.append(f'{results[k - 1]["bag"]}: gap of {length:.3f} s to the first '
                            f'sample of {result["bag"]} (longer than max_gap_s '
                            f'{replay.MAX_GAP_S:g} s): not covered')
    governing = accumulator.governing_hot_spot
    damage = np.diff(np.array(after)[:, governing]).tolist()
    return Merged(accumulator, damage, warnings)


def summary(merged, results):
    """A gangway's figures in the JSON of ``g25 fleet`` (those of ``g25 replay``)."""
    duration = (results[-1]['end_ns'] - results[0]['start_ns']) * 1e-9 if results else 0.0
    return {'bags': len(results), 'duration_s': duration,
            **replay.fatigue_summary(merged.accumulator)}


class ResultCache:
    """Finished bags' results in ``DIR/bags/KEY.json`` (:attr:`BagTask.key`): a rerun into the
    same folder takes them instead of replaying. Written whole or not at all (a temporary
    file renamed), so a run killed midway leaves only complete results."""

    def __init__(self, directory):
        self.directory = Path(directory) / 'bags'

    def get(self, key):
        """The result stored under ``key``, None if there is none (or it is unreadable)."""
        try:
            result = json.loads((self.directory / f'{key}.json').read_text())
        except (OSError, ValueError):
            return None
        return result if result.get('key') == key else None

    def put(self, result):
        self.directory.mkdir(parents=True, exist_ok=True)
        path = self.directory / f'{result["key"]}.json'
        temporary = path.with_name(path.name + f'.{os.getpid()}.tmp')
        temporary.write_text(json.dumps(result, allow_nan=False))
        os.replace(temporary, path)

