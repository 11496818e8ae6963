"""The warm-up bound of ``g25 fleet`` (VALIDATION §9): a contiguous pair of bags, each replayed
as its own task after a warm-up of W seconds of the bag before it, against ``g25 replay`` of
the pair as one stream.

For each preset of ``g25 make-bag`` and seed, a trial of ``--duration`` seconds is written as
a recorder splitting it does (``seatrial.write_split_trial``, two bags), and for each W the
largest relative difference of the gangway's damage, residue damage and remaining life and
of the base stress x and z over the second bag (against their peaks) is printed, as a
Markdown table; then the same on the step grid of the warm-up's own first sample
(``step_phase_ns`` None), which shows what the grid is worth. Usage: ``python scripts/warmup_bound.py [--duration S]
[--seeds N]``
"""
import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from g25_dynamics.simulator import Response, SimulatorConfig
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import fleet, replay, seatrial
from g25_io.params_file import default_params_path, load_params
from g25_monitor.commands.make_bag import PRESETS

WARMUPS_S = (10.0, 30.0, 60.0, 120.0, 240.0)
OWN_GRID_WARMUP_S = 60.0


def stress_errors(task, params, record):
    """Largest |difference| of the base stress x and z over the task's bag from the one
    stream's (a `replay.ReplayRecord`), each over its peak there."""
    mine = fleet.simulate_bag(task, params)
    start = np.searchsorted(record.stamp_ns, mine.stamp_ns[0])
    ours = Response.of(replay.stamp_seconds(mine.stamp_ns), mine.outputs)
    errors = []
    for name in ('base_stress_x_pa', 'base_stress_z_pa'):
        theirs = record.outputs[name][start:start + mine.stamp_ns.size]
        errors.append(float(np.max(np.abs(ours[name] - theirs)) / np.max(np.abs(theirs))))
    return errors


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=600.0,
                        help='trial length (s), split in two bags at its middle')
    parser.add_argument('--seeds', type=int, default=2, help='seeds per preset')
    args = parser.parse_args()
    params, curve = load_params(), parse_sn_curve('B1')
    initial = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for preset, spec in PRESETS.items():
            for seed in range(args.seeds):
                folder = Path(tmp) / f'{preset}-{seed}'
                spec = dataclasses.replace(spec, duration_s=args.duration, seed=seed)
                _, paths = seatrial.write_split_trial(folder, spec, args.duration / 2)
                record, whole = replay.timed_replay(paths, params, SimulatorConfig(), curve,
                                                    initial, progress=False)
                gangway = fleet.Gangway(preset, tuple(paths), default_params_path(), 'B1', {})
                scans = [fleet.scan_bag(p, {}) for p in paths]
                for grid, warmups in (('record', WARMUPS_S), ('own', (OWN_GRID_WARMUP_S,))):
                    for warmup in warmups:
                        tasks = fleet.plan(gangway, scans, warmup)
                        if grid == 'own':
                            tasks = [dataclasses.replace(t, step_phase_ns=None) for t in tasks]
                        results = [fleet.replay_bag(task) for task in tasks]
                        mine = fleet.summary(fleet.merge(gangway, results), results)
                        errors = [abs(mine[k] / whole[k] - 1) for k in
                                  ('damage', 'residue_damage', 'remaining_life_years')]
                        key = (grid, warmup)
                        rows[key] = np.maximum(rows.get(key, 0.0), errors + stress_errors(
                            tasks[1], params, record))
                print(f'{preset} seed {seed}: damage {whole["damage"]:.4g}', flush=True)
    print(f'\nlargest relative differences over {len(PRESETS) * args.seeds} contiguous pairs '
          f'of {args.duration / 2:g} s bags\n')
    print('| step grid | W (s) | damage | residue damage | remaining life | base stress x '
          '| base stress z |')
    print('|---|---|---|---|---|---|---|')
    for (grid, warmup), errors in rows.items():
        name = "the record's" if grid == 'record' else "the warm-up's first sample"
        print(f'| {name} | {warmup:g} | ' + ' | '.join(f'{e:.1e}' for e in errors) + ' |')


if __name__ == '__main__':
    main()
