"""``g25 fleet MANIFEST``: every bag of every gangway of a manifest replayed on a Dask cluster.

A local cluster of ``--workers`` processes (default one per core), or the scheduler at
``--scheduler ADDRESS``, whose workers must see the bags at the manifest's paths. Each bag is
one task (``g25_io.fleet``); per gangway the figures of ``g25 replay`` of its bags in time
order. A bag that fails is listed, with its error, and left out. With ``--out DIR``:
``DIR/fleet.parquet`` (a row per bag), ``DIR/ID/state.json`` (the fatigue state of gangway
ID, which ``fatigue_node`` resumes), ``DIR/report.html`` and ``DIR/bags`` (each finished
bag's result, by content: a rerun into DIR replays only what is not there).
"""
from contextlib import contextmanager
import base64
import html
import io
import logging
import math
import os
from pathlib import Path
import sys
import time

import numpy as np
from tqdm import tqdm

from g25_fatigue.state import save_state
from g25_io import fleet, replay
from g25_io.params_file import load_params

PARQUET_COLUMNS = ('gangway', 'bag', 'start_s', 'end_s', 'duration_s', 'deck_samples',
                   'damage', 'error')
"""Columns of ``DIR/fleet.parquet``, one row per bag (docs/INTERFACE.md §9)."""


def add_parser(subparsers):
    p = subparsers.add_parser('fleet', help='replay the bags of a fleet on a Dask cluster',
                              description=__doc__.splitlines()[0])
    p.add_argument('manifest', metavar='MANIFEST', help='fleet manifest (YAML)')
    p.add_argument('--scheduler', metavar='ADDRESS',
                   help='address of a running Dask scheduler (default: a local cluster)')
    p.add_argument('--workers', type=int, metavar='N',
                   help='worker processes of the local cluster (default one per core); with '
                        '--scheduler, wait for N workers')
    p.add_argument('--out', metavar='DIR',
                   help='write DIR/fleet.parquet, DIR/ID/state.json, DIR/report.html, and '
                        'keep finished bags in DIR/bags')
    p.set_defaults(func=run, format_text=format_text)
    return p


def format_text(result):
    """The figures per gangway, then the failed bags."""
    lines = [f'{len(result["gangways"])} gangways on {result["workers"]} workers in '
             f'{result["wall_s"]:.1f} s']
    for name, g in result['gangways'].items():
        cover = g['coverage']
        lines.append(f'{name}: {g["bags"]} bags, {g["duration_s"] / 3600:.2f} h, D '
                     f'{g["damage"]:.4g} (+{g["residue_damage"]:.3g} open), remaining life '
                     f'{g["remaining_life_years"]:.4g} years, covered {cover["covered_s"]:.0f} s, '
                     f'gaps {cover["gap_s"]:.0f} s')
    lines += [f'failed: {f["bag"]}: {f["error"]}' for f in result['failed']]
    return '\n'.join(lines)


@contextmanager
def dask_client(address, workers):
    """A ``distributed.Client`` of the scheduler at ``address``, else of a new local cluster
    of ``workers`` single-threaded processes (the simulator is one core's work)."""
    from distributed import Client, LocalCluster

    if address:
        with Client(address) as client:
            if workers:
                client.wait_for_workers(workers)
            yield client
        return
    with LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1,
                      processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def guarded(function, *args):
    """``function(*args)`` on a worker: ``(result, None)``, or ``(None, message)`` when the
    bag is bad (ValueError, OSError: an outcome, not a failure of the cluster)."""
    try:
        return function(*args), None
    except (ValueError, OSError) as exc:
        return None, str(exc)


def run_tasks(client, function, arguments, desc):
    """``function`` of each argument (a tuple) on the cluster; yields (index, result, error
    text or None) as each finishes. The tasks are pure: a worker that dies takes its tasks
    to another (the scheduler's work), whose results are the same."""
    from dask.base import tokenize
    from distributed import as_completed

    futures = {client.submit(guarded, function, *args, key=f'{desc}-{tokenize(*args)}'): i
               for i, args in enumerate(arguments)}
    with tqdm(total=len(futures), desc=desc, unit='bag', leave=False,
              disable=not futures or None) as bar:
        for future in as_completed(futures):
            i = futures.pop(future)
            try:
                result, error = future.result()
            except Exception as exc:  # KilledWorker: a bag that killed every worker it met
                result, error = None, f'{type(exc).__name__}: {exc}'
            future.release()
            bar.update()
            yield i, result, error


def run(args):
    if args.workers is not None and args.workers < 1:
        raise ValueError(f'--workers must be at least 1, got {args.workers}')
    gangways = fleet.read_manifest(Path(args.manifest), args.params)
    out = Path(args.out) if args.out else None
    cache = fleet.ResultCache(out) if out else None
    start = time.perf_counter()
    jobs = [(g.id, str(bag), g.remap) for g in gangways for bag in g.bags]
    scans, failed = {}, {}
    with dask_client(args.scheduler, args.workers) as client:
        workers = len(client.scheduler_info()['workers'])
        for i, scan, error in run_tasks(client, fleet.scan_bag,
                                        [job[1:] for job in jobs], 'scan'):
            if error is None:
                scans[jobs[i][:2]] = scan
            else:
                failed[jobs[i][:2]] = error
        plans = {g.id: fleet.plan(g, [scans[(g.id, str(b))] for b in g.bags
                                      if (g.id, str(b)) in scans]) for g in gangways}
        results = {gid: [None] * len(tasks) for gid, tasks in plans.items()}
        taken = replay_all(client, plans, results, cache, failed)
        # Bags whose warm-up ran on another step grid than their record's: once more.
        for gid, tasks in plans.items():
            for k, task in fleet.step_origins(tasks, results[gid]):
                tasks[k], results[gid][k] = task, None
                taken.discard((gid, k))
        taken |= replay_all(client, plans, results, cache, failed)
    if cache is not None and taken:
        print(f'g25 fleet: {len(taken)} of {sum(map(len, plans.values()))} bags already done '
              f'in {out}, not replayed', file=sys.stderr)
    figures, merged = {}, {}
    for g in gangways:
        good = [r for r in results[g.id] if r is not None]
        merged[g.id] = fleet.merge(g, good), good
        figures[g.id] = fleet.summary(merged[g.id][0], good)
        for line in load_params(g.params).stress_omissions():
            print(f'g25 fleet: warning: {g.id}: {line}', file=sys.stderr)
        for line in [w for r in good for w in r['warnings']] + merged[g.id][0].warnings:
            print(f'g25 fleet: warning: {line}', file=sys.stderr)
    failures = [{'bag': bag, 'error': error} for (_, bag), error in failed.items()]
    for f in failures:
        print(f'g25 fleet: warning: {f["bag"]}: left out: {f["error"]}', file=sys.stderr)
    result = {'gangways': figures, 'failed': failures, 'workers': workers,
              'wall_s': time.perf_counter() - start}
    if out is not None:
        write_outputs(out, gangways, merged, failed)
    return result


def replay_all(client, plans, results, cache, failed):
    """Fill the empty places of ``results`` (per gangway, per task of ``plans``) from
    ``cache``, else by replaying on the cluster (and putting the result in the cache); a
    task's error goes into ``failed`` under (gangway, bag). Returns the places (gangway,
    index) filled from the cache."""
    todo, taken = [], set()
    for gid, tasks in plans.items():
        for k, task in enumerate(tasks):
            if results[gid][k] is None:
                cached = cache.get(task.key) if cache is not None else None
                if cached is None:
                    todo.append((gid, k, task))
                else:
                    results[gid][k] = cached
                    taken.add((gid, k))
    for i, result, error in run_tasks(client, fleet.replay_bag,
                                      [(task,) for *_, task in todo], 'replay'):
        gid, k, task = todo[i]
        if error is not None:
            failed[(gid, task.bag)] = error
            continue
        results[gid][k] = result
        if cache is not None:
            cache.put(result)
    return taken


def write_outputs(directory, gangways, merged, failed):
    """``fleet.parquet``, ``ID/state.json`` per gangway and ``report.html`` in ``directory``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = []
    for g in gangways:
        accumulator, good = merged[g.id][0].accumulator, merged[g.id][1]
        (directory / g.id).mkdir(parents=True, exist_ok=True)
        save_state(directory / g.id / 'state.json', accumulator)
        for result, damage in zip(good, merged[g.id][0].damage):
            start_s, end_s = replay.stamp_seconds([result['start_ns'], result['end_ns']])
            rows.append({'gangway': g.id, 'bag': result['bag'], 'start_s': float(start_s),
                         'end_s': float(end_s),
                         'duration_s': (result['end_ns'] - result['start_ns']) * 1e-9,
                         'deck_samples': result['deck_samples'], 'damage': damage,
                         'error': None})
        rows += [dict(dict.fromkeys(PARQUET_COLUMNS), gangway=gid, bag=bag, error=error)
                 for (gid, bag), error in failed.items() if gid == g.id]
    schema = pa.schema([('gangway', pa.string()), ('bag', pa.string()),
                        ('start_s', pa.float64()), ('end_s', pa.float64()),
                        ('duration_s', pa.float64()), ('deck_samples', pa.int64()),
                        ('damage', pa.float64()), ('error', pa.string())])
    pq.write_table(pa.Table.from_pylist(rows, schema=schema), directory / 'fleet.parquet')
    (directory / 'report.html').write_text(report_html(gangways, merged, rows),
                                           encoding='utf-8')


def report_html(gangways, merged, rows):
    """One self-contained page: the figures per gangway, damage against time and the bags'
    coverage (an inline PNG), and the failed bags. No external URL."""
    rows_of = {g.id: [r for r in rows if r['gangway'] == g.id] for g in gangways}
    figure = _report_png(gangways, rows_of)
    table = []
    for g in gangways:
        acc = merged[g.id][0].accumulator
        figures = fleet.summary(*merged[g.id])
        elapsed = acc.elapsed_s
        share = f'{acc.covered_s / elapsed:.1%}' if elapsed > 0 else '-'
        life = figures['remaining_life_years']
        table.append(
            f'<tr><td>{html.escape(g.id)}</td><td>{figures["bags"]}</td>'
            f'<td>{sum(1 for r in rows_of[g.id] if r["error"])}</td>'
            f'<td>{figures["duration_s"] / 3600:.2f}</td><td>{figures["damage"]:.4g}</td>'
            f'<td>{figures["residue_damage"]:.3g}</td>'
            f'<td>{"&infin;" if math.isinf(life) else f"{life:.4g}"}</td>'
            f'<td>{acc.covered_s / 3600:.2f}</td><td>{acc.gap_s / 3600:.2f}</td>'
            f'<td>{share}</td></tr>')
    failed = [f'<tr><td>{html.escape(r["gangway"])}</td><td>{html.escape(r["bag"])}</td>'
              f'<td>{html.escape(r["error"])}</td></tr>' for r in rows if r['error']]
    failed_html = ('<table class="text"><tr><th>gangway</th><th>bag</th><th>error</th></tr>'
                   + ''.join(failed) + '</table>') if failed else '<p>None.</p>'
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>g25 fleet report</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1em; }}
th, td {{ border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }}
th {{ background: #eee; }}
td:first-child, th:first-child, table.text td, table.text th {{ text-align: left; }}
img {{ max-width: 100%; }}
</style></head><body>
<h1>g25 fleet report</h1>
<p>Miner damage D of the governing chord hot spot (closed cycles, DNV-RP-C203 S-N curve of
each gangway), its open rainflow residue as half cycles, the remaining life at the damage rate
over the covered time, and the stamp time covered and in gaps (deck gaps longer than
{replay.MAX_GAP_S:g} s, failed bags among them), per gangway over its bags in time order.</p>
<table><tr><th>gangway</th><th>bags</th><th>failed</th><th>span h</th><th>damage D</th>
<th>residue D</th><th>remaining life years</th><th>covered h</th><th>gaps h</th>
<th>covered</th></tr>
{''.join(table)}
</table>
<h2>Damage and coverage over time</h2>
<img alt="damage against time and the bags of each gangway" src="data:image/png;base64,{figure}">
<h2>Failed bags</h2>
{failed_html}
</body></html>
"""


def _report_png(gangways, rows_of):
    """Base64 PNG: per gangway the damage after each bag against its end time (UTC), and the
    time its bags span."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.dates as mdates
    import matplotlib.pyplot as plt

    def when(seconds):
        return mdates.date2num(np.round(np.asarray(seconds) * 1e9).astype('int64')
                               .astype('datetime64[ns]'))

    fig, (ax_d, ax_c) = plt.subplots(2, 1, figsize=(9, 2.5 + 0.35 * len(gangways) + 3),
                                     sharex=True, height_ratios=[3, 0.4 + 0.35 * len(gangways)])
    for n, g in enumerate(gangways):
        good = [r for r in rows_of[g.id] if r['error'] is None]
        if not good:
            continue
        ax_d.step(when([good[0]['start_s']] + [r['end_s'] for r in good]),
                  np.cumsum([0.0] + [r['damage'] for r in good]), where='post', label=g.id)
        ax_c.broken_barh([(when(r['start_s']), when(r['end_s']) - when(r['start_s']))
                          for r in good], (n - 0.4, 0.8))
    ax_d.set(ylabel='Miner damage D')
    ax_d.grid(True, alpha=0.3)
    if any(ax_d.get_lines()):
        ax_d.legend(loc='upper left')
    ax_c.set(yticks=range(len(gangways)), yticklabels=[g.id for g in gangways],
             xlabel='stamp time (UTC)', ylabel='bags')
    locator = mdates.AutoDateLocator()
    ax_c.xaxis.set_major_locator(locator)
    ax_c.xaxis.set_major_formatter(mdates.ConciseDateFormatter(locator))
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format='png', dpi=80)
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode('ascii')
