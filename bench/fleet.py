"""Fleet speed: ``g25 fleet`` of the same bags on 1 and on 2 workers, against ``g25 replay`` of
them in this process.

Writes a manifest of ``--gangways`` gangways, each a compensated sea trial of ``--bags``
bags of ``--bag-seconds`` (a recorder splitting one recording: contiguous, each bag a task
with a 60 s warm-up) in a temporary directory. Then, in the same run:

- the baseline: ``replay.timed_replay`` of each gangway's bags as one stream, warm (length
  grid and compiled loops ready), the work of one core with no cluster;
- ``g25 fleet --scheduler`` on a local cluster of 1, then 2 single-threaded worker
  processes, each warmed first by one replay (as a long run amortises a worker's start),
  best of ``--repeat``; and once cold, the cluster started by ``g25 fleet --workers N``.

Printed: wall times, the speed-up of 2 workers over 1 (target 1.8), the cost per bag on one
worker against the baseline's (per-bag overhead: the scan, hashing and reading every bag
once more, the warm-up, the task's own reading and Dask), and a projection of the fleet
years from that cost. Usage: ``python bench/fleet.py [--gangways N] [--bags N]
[--bag-seconds S] [--repeat N] [--cluster-cores N]``
"""
import argparse
import contextlib
import io
import json
import tempfile
import time
from pathlib import Path

from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import replay, seatrial
from g25_io.params_file import load_params
from g25_monitor import cli

TARGET_SPEEDUP = 1.8
SECONDS_PER_YEAR = 365.25 * 86400.0


def fleet(argv):
    """``g25 fleet ARGV --json`` in this process: (its JSON, wall time (s))."""
    out = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        assert cli.main(['fleet', *map(str, argv), '--json']) == 0
    return json.loads(out.getvalue()), time.perf_counter() - start


def warm_worker(bag):
    """One replay in a worker: its length grid and compiled loops, as a long run has them."""
    params = load_params()
    replay.replay([bag], params, SimulatorConfig(), parse_sn_curve('B1'),
                  {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m},
                  progress=False)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--gangways', type=int, default=2)
    parser.add_argument('--bags', type=int, default=3, help='bags per gangway')
    parser.add_argument('--bag-seconds', type=float, default=600.0, help='bag length (s)')
    parser.add_argument('--repeat', type=int, default=2, help='timed runs per cluster size')
    parser.add_argument('--cluster-cores', type=int, default=256,
                        help='worker cores of the cluster of the projection')
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    params, curve = load_params(), parse_sn_curve('B1')
    initial = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        lines, gangways = ['gangways:'], {}
        for g in range(args.gangways):
            spec = seatrial.TrialSpec(duration_s=args.bags * args.bag_seconds, seed=g)
            _, gangways[f'G{g}'] = seatrial.write_split_trial(root / f'G{g}', spec,
                                                              args.bag_seconds)
            lines.append(f'  - {{id: G{g}, bags: [G{g}/part_*]}}')
        manifest = root / 'fleet.yaml'
        manifest.write_text('\n'.join(lines) + '\n')
        n = args.gangways * args.bags
        stream_s = n * args.bag_seconds
        replay.replay(gangways['G0'][:1], params, SimulatorConfig(), curve, initial,
                      progress=False)  # this process warm
        start = time.perf_counter()
        expected = {g: replay.timed_replay(paths, params, SimulatorConfig(), curve, initial,
                                           progress=False)[1] for g, paths in gangways.items()}
        baseline = time.perf_counter() - start
        print(f'{args.gangways} gangways x {args.bags} contiguous bags of {args.bag_seconds:g} s '
              f'({stream_s / 3600:.2f} h of operation); g25 replay in this process '
              f'{baseline:.1f} s ({stream_s / baseline:.0f}x real time, '
              f'{baseline / n:.2f} s per bag)\n')
        warm = {}
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                client.run(warm_worker, str(gangways['G0'][0]))
                times = []
                for _ in range(args.repeat):
                    result, wall = fleet([manifest, '--scheduler', cluster.scheduler_address])
                    times.append(wall)
                warm[workers] = min(times)
            for g, figures in result['gangways'].items():
                error = abs(figures['damage'] / expected[g]['damage'] - 1)
                print(f'  {workers} worker(s), {g}: damage {figures["damage"]:.6g}, '
                      f'{error:.1e} from g25 replay')
            _, cold = fleet([manifest, '--workers', workers])
            print(f'{workers} worker(s): warm {warm[workers]:.1f} s (best of {args.repeat}), '
                  f'cold (g25 fleet --workers {workers}, cluster start included) {cold:.1f} s')
        speedup = warm[1] / warm[2]
        per_bag = warm[1] / n
        verdict = 'meets' if speedup >= TARGET_SPEEDUP else 'BELOW'
        print(f'\nspeed-up on 2 workers {speedup:.2f} ({verdict} the target {TARGET_SPEEDUP}); '
              f'per bag on 1 worker {per_bag:.2f} s against {baseline / n:.2f} s in g25 replay: '
              f'overhead {per_bag - baseline / n:.2f} s per bag '
              f'({per_bag / (baseline / n) - 1:+.0%})')
        bags_per_year = SECONDS_PER_YEAR / args.bag_seconds
        core_hours = 100 * bags_per_year * per_bag / 3600
        print(f'projection, 100 gangways x 1 year ({100 * bags_per_year:,.0f} bags of '
              f'{args.bag_seconds:g} s) at {per_bag:.2f} core-s per bag: {core_hours:,.0f} '
              f'core-hours; on {args.cluster_cores} worker cores at the efficiency measured on '
              f'2 ({speedup / 2:.0%}): {core_hours / args.cluster_cores / (speedup / 2):.1f} h')

if __name__ == '__main__':
    main()
