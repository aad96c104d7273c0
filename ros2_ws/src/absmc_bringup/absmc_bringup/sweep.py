"""Sweeps: many offline runs (scenarios, controllers, seeds, parameters) on Dask.

Usage::

    ros2 run absmc_bringup sweep SPEC.yaml --out DIR [--workers N | --scheduler tcp://H:P]

The spec (:mod:`absmc_bringup.sweep_spec`) is expanded into cells and every cell is
validated, cores built, before any runs. Each cell is one run of the ROS-free offline
runner (:mod:`absmc_bringup.sweep_run`); its results go to ``DIR/cells/<hash>/``
(cell.json, metrics.json, trace.npz). A rerun skips the cells already done, so an
interrupted sweep resumes. At the end (also after a Ctrl-C, over the cells done so far):

- ``DIR/results.csv``: one row per cell: cell, status, scenario, controller, seed,
  elapsed_s, error, ``param:<key>`` per swept key, one column per scalar metric;
- ``DIR/summary.csv`` and ``summary.md``: per configuration (cells alike but for the seed)
  and metric, n, mean, std and the 95 % t-interval of the mean
  (:mod:`absmc_analysis.sweep_stats`).

By default the cells run on a LocalCluster with one single-threaded worker process per
core (``--workers N``, ``--workers 0`` runs them in this process, without Dask);
``--scheduler`` uses a running ``dask scheduler`` and its ``dask worker`` processes, which
need this workspace (``source scripts/env.sh``) but no scenario files. A Ctrl-C closes a
LocalCluster (its workers stop); a remote scheduler's workers are not ours to stop: the
cells not started are cancelled, a running one finishes there and its result is dropped.

``--search`` runs the spec's gain search instead (:mod:`absmc_bringup.sweep_search`).

Exit codes: 0 every cell ran and is valid; 1 a cell failed or is not valid (its error is in
results.csv and cells/<hash>/cell.json); 2 a bad spec or argument, before any cell runs;
130 interrupted (finished cells are kept).
"""

import argparse
import io
import json
import os
import signal
import sys
import time

from absmc_analysis import sweep_stats
from absmc_bringup import sweep_run
from absmc_bringup.sweep_spec import expand, read_spec
from absmc_common.cli import interrupted
from absmc_common.errors import AbsmcError

PROG = 'sweep'
EXIT_CELLS_FAILED = 1
# Metrics the printed summary shows (summary.md has every one).
HEADLINE_METRICS = ('rms_error', 'max_error', 'tv_u_per_s', 'ee_rms_error_m',
                    'ee_max_error_m')


def _value_text(value):
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def results_rows(cells, store):
    """One row per cell of the sweep, from what DIR/cells holds; (rows, columns)."""
    keys = []
    for cell in cells:
        keys += [k for k in cell.overrides if k not in keys]
    rows, metric_names = [], []
    for cell in cells:
        record = store.record(cell)
        row = {'cell': cell.hash, 'scenario': cell.scenario.name,
               'controller': cell.controller, 'seed': cell.seed,
               'status': 'missing' if record is None else record['status'],
               'elapsed_s': None if record is None else record.get('elapsed_s'),
               'error': None if record is None else record.get('error')}
        for key in keys:
            row[sweep_stats.PARAM_PREFIX + key] = _value_text(cell.overrides.get(key))
        metrics_path = store.directory(cell) / 'metrics.json'
        if record is not None and metrics_path.is_file():
            with open(metrics_path, encoding='utf-8') as stream:
                metrics = sweep_stats.metric_columns(json.load(stream))
            metric_names += [m for m in metrics if m not in metric_names]
            row.update(metrics)
        rows.append(row)
    columns = (list(sweep_stats.BASE_COLUMNS) + [sweep_stats.PARAM_PREFIX + k for k in keys]
               + metric_names)
    return rows, columns


def write_tables(cells, store):
    """results.csv, summary.csv and summary.md of DIR; return the summary's Markdown."""
    rows, columns = results_rows(cells, store)
    root = store.root
    sweep_stats.write_rows(root / 'results.csv', rows, columns)
    rows, columns, metrics = sweep_stats.read_table(root / 'results.csv')
    summary = sweep_stats.summary(rows, columns, metrics)
    parameters = sweep_stats.parameter_columns(columns)
    summary_columns = (['scenario', 'controller'] + parameters
                       + ['metric', 'n', 'excluded', 'mean', 'std', 'low', 'high'])
    sweep_stats.write_rows(root / 'summary.csv', summary, summary_columns)
    failed = [r for r in rows if r['status'] != sweep_stats.STATUS_OK]
    text = ['# Sweep summary', '', f'{len(rows)} cells, {len(failed)} not ok; mean, sample '
            'standard deviation and 95 % Student-t interval of the mean over the seeds.', '',
            sweep_stats.summary_markdown(summary, parameters), '']
    if failed:
        text += ['## Cells not ok', '', '| cell | status | controller | seed | error |',
                 '|---|---|---|---|---|']
        text += [f'| {r["cell"]} | {r["status"]} | {r["controller"]} | {r["seed"]} | '
                 f'{(r["error"] or "").replace("|", "/")} |' for r in failed]
        text.append('')
    (root / 'summary.md').write_text('\n'.join(text), encoding='utf-8')
    return sweep_stats.summary_markdown(summary, parameters, HEADLINE_METRICS)


def default_workers():
    """One worker per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def execute(cells, store, workers=None, scheduler=None, stream=None):
    """Run the cells not yet done; return (ran, failed, skipped) counts.

    Raises KeyboardInterrupt after the cluster is closed (LocalCluster workers stopped).
    """
    stream = stream or sys.stderr
    store.clean_staging()
    todo = [cell for cell in cells if not store.is_done(cell)]
    skipped = len(cells) - len(todo)
    print(f'{PROG}: {len(cells)} cells, {skipped} already done in {store.root}, '
          f'{len(todo)} to run', file=stream)
    progress = sweep_run.Progress(len(cells), skipped, stream)
    if not todo:
        return 0, 0, skipped
    if scheduler is None and workers == 0:
        print(f'{PROG}: running in this process (--workers 0)', file=stream)
        results = sweep_run.run_serial(todo, store, progress)
    else:
        cluster = None
        if scheduler is None:
            cluster, client = sweep_run.start_local_cluster(workers)
            where = f'a LocalCluster of {workers} workers ({cluster.scheduler_address})'
        else:
            client = sweep_run.connect(scheduler)
            count = len(client.scheduler_info().get('workers', {}))
            where = f'{scheduler} ({count} workers now' + (
                '; the cells wait for one)' if count == 0 else ')')
        try:
            print(f'{PROG}: running on {where}', file=stream)
            link = sweep_run.dashboard(client)
            print(f'{PROG}: dashboard: {link}' if link else
                  f'{PROG}: no dashboard (the scheduler serves one when bokeh is installed)',
                  file=stream)
            results = sweep_run.run_dask(todo, store, progress, client)
        except KeyboardInterrupt:
            # a second Ctrl-C must not cut the cluster's shutdown short
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            raise
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    progress.show(final=True)
    failed = sum(r['status'] != sweep_run.STATUS_OK for r in results.values())
    return len(results), failed, skipped


def main(argv=None):
    parser = argparse.ArgumentParser(prog=PROG, description='Run a sweep of offline runs '
                                     '(scenarios, controllers, seeds, parameters) on Dask.')
    parser.add_argument('spec', help='sweep spec (YAML)')
    parser.add_argument('--out', required=True, help='results directory (reused: resumes)')
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, metavar='N',
                       help='LocalCluster worker processes (default: one per core; 0: run '
                       'in this process)')
    where.add_argument('--scheduler', metavar='tcp://HOST:PORT',
                       help='a running dask scheduler with its workers')
    parser.add_argument('--search', action='store_true',
                        help="run the spec's gain search (absmc_bringup.sweep_search)")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 0:
        parser.error(f'--workers {args.workers}: expected 0 or more')
    workers = default_workers() if args.workers is None else args.workers
    store = sweep_run.CellStore(args.out)
    started = time.monotonic()
    if args.search:
        return _main_search(args, store, workers)
    try:
        spec = read_spec(args.spec)
        if 'search' in spec:
            raise AbsmcError(f'sweep spec {args.spec!r} has a search section; run it with '
                             '--search')
        cells, builds = expand(spec, args.spec)
        print(f'{PROG}: {args.spec}: {len(cells)} cells valid ({builds} core builds) in '
              f'{time.monotonic() - started:.1f} s', file=sys.stderr)
        store.root.mkdir(parents=True, exist_ok=True)
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    except OSError as error:
        print(f'{PROG}: error: cannot create {args.out!r}: {error.strerror}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return interrupted(PROG)
    try:
        ran, failed, skipped = execute(cells, store, workers, args.scheduler)
    except KeyboardInterrupt:
        code = interrupted(PROG)
        _finish(cells, store, interrupted_run=True)
        return code
    except OSError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    except Exception as error:  # noqa: B902 - a scheduler that cannot be reached, say
        print(f'{PROG}: error: {type(error).__name__}: {error}', file=sys.stderr)
        return 2
    code = _finish(cells, store)
    print(f'{PROG}: ran {ran} cells ({failed} not ok), skipped {skipped} done before, in '
          f'{time.monotonic() - started:.1f} s', file=sys.stderr)
    return code


def _main_search(args, store, workers):
    """``--search``: the spec's gain search, its trials' cells run as a sweep's."""
    from absmc_bringup import sweep_search
    try:
        spec = read_spec(args.spec)
        sweep_search.check(spec, args.spec)
        store.root.mkdir(parents=True, exist_ok=True)
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    except OSError as error:
        print(f'{PROG}: error: cannot create {args.out!r}: {error.strerror}', file=sys.stderr)
        return 2
    cluster = client = None
    try:
        if args.scheduler is not None:
            client = sweep_run.connect(args.scheduler)
        elif workers > 0:
            cluster, client = sweep_run.start_local_cluster(workers)

        def run_cells(cells):
            progress = sweep_run.Progress(len(cells), 0, io.StringIO())   # trials are printed
            if client is None:
                sweep_run.run_serial(cells, store, progress)
            else:
                sweep_run.run_dask(cells, store, progress, client)

        best, rows = sweep_search.run_search(spec, args.spec, store, run_cells, sys.stderr)
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        return interrupted(PROG)
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    print(f'{PROG}: wrote {store.root / "search.csv"} ({len(rows)} trials)', file=sys.stderr)
    if best is None:
        print(f'{PROG}: error: no trial completed', file=sys.stderr)
        return EXIT_CELLS_FAILED
    print(f'best trial {best["trial"]}: cost {best["cost"]:.6g} at '
          + ', '.join(f'{k}={best[k]:.6g}' for k in best if k not in (
              'trial', 'state', 'cost', 'cells')))
    return 0


def _finish(cells, store, interrupted_run=False):
    """Write the tables; return 0 when every cell is ok, else EXIT_CELLS_FAILED."""
    table = write_tables(cells, store)
    if not interrupted_run:
        print(table)
    print(f'{PROG}: wrote {store.root / "results.csv"}, {store.root / "summary.csv"} and '
          f'{store.root / "summary.md"}', file=sys.stderr)
    bad = [c for c in cells if (store.record(c) or {}).get('status') != sweep_run.STATUS_OK]
    if bad and not interrupted_run:
        print(f'{PROG}: error: {len(bad)} of {len(cells)} cells not ok (see summary.md)',
              file=sys.stderr)
    return EXIT_CELLS_FAILED if bad else 0


if __name__ == '__main__':
    sys.exit(main())
