#!/usr/bin/env python3
"""Benchmark of sweeps: cells per minute on 1 and 2 LocalCluster workers, overhead per cell.

Runs the same N paper_sim cells (seeds 0 .. N-1, ``--duration`` s each) three ways:

1. serially in this process with the offline runner (``offline.run`` + ``write_results``):
   the ceiling, no Dask;
2. a LocalCluster of 1 worker; 3. a LocalCluster of 2 workers, both through
   :func:`absmc_bringup.sweep_run.run_dask` into a fresh results directory, as the sweep
   tool runs them.

The workers import the runner before the clock starts (a sweep pays that once per worker);
the cluster start-up is printed on its own. The overhead per cell is (1-worker time -
serial time) / serial time; the speed-up is 2-worker cells/min over 1-worker cells/min.
On a machine shared with other work the figures are pessimistic: say so with them.

Usage::

    python scripts/bench_sweep.py [--cells 6] [--duration 10]
"""

import argparse
from datetime import datetime, timezone
import io
import os
from pathlib import Path
import sys
import tempfile
import time

_SRC = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src'
for _package in sorted(_SRC.glob('*/')):
    if str(_package) not in sys.path:
        sys.path.insert(0, str(_package))

from absmc_bringup import sweep_run  # noqa: E402
from absmc_bringup.offline import run, write_results  # noqa: E402
from absmc_bringup.sweep_spec import expand, scenario_from_sections  # noqa: E402


def _warm():
    import absmc_bringup.offline  # noqa: F401
    return os.getpid()


def serial(cells, root):
    started = time.perf_counter()
    for cell in cells:
        scenario = scenario_from_sections(cell.scenario.path, cell.sections)
        write_results(run(scenario), scenario, Path(root) / cell.hash)
    return time.perf_counter() - started


def on_cluster(cells, root, workers):
    started = time.perf_counter()
    cluster, client = sweep_run.start_local_cluster(workers)
    try:
        client.wait_for_workers(workers)
        client.run(_warm)
        startup = time.perf_counter() - started
        store = sweep_run.CellStore(root)
        progress = sweep_run.Progress(len(cells), 0, io.StringIO())
        started = time.perf_counter()
        results = sweep_run.run_dask(cells, store, progress, client)
        elapsed = time.perf_counter() - started
    finally:
        client.close()
        cluster.close()
    bad = [r for r in results.values() if r['status'] != sweep_run.STATUS_OK]
    if bad:
        raise SystemExit(f'bench_sweep: {len(bad)} cells failed: {bad[0]["error"]}')
    running = sum(r['elapsed_s'] for r in results.values())
    return startup, elapsed, running


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--cells', type=int, default=6, help='cells per measurement')
    parser.add_argument('--duration', type=float, default=10.0, help='simulated s per cell')
    args = parser.parse_args(argv)
    spec = {'scenario': 'paper_sim', 'seeds': args.cells,
            'set': {'arm_sim.duration': args.duration,
                    'experiment.evaluation_start': min(5.0, args.duration / 4)}}
    cells, _ = expand(spec, 'bench_sweep.yaml')
    load = os.getloadavg()
    print(f'bench_sweep: {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {os.cpu_count()} '
          f'cores, load average {load[0]:.1f} at start; {len(cells)} paper_sim cells of '
          f'{args.duration:g} s')
    with tempfile.TemporaryDirectory(prefix='bench-sweep-') as root:
        _warm()
        ceiling = serial(cells, Path(root) / 'serial')
        figures = {}
        for workers in (1, 2):
            figures[workers] = on_cluster(cells, Path(root) / f'w{workers}', workers)
        again = serial(cells, Path(root) / 'serial-again')
    n = len(cells)
    print(f'serial offline runner (ceiling of 1 core): {ceiling / n:.2f} s per cell, '
          f'{60 * n / ceiling:.1f} cells/min (again at the end: {again / n:.2f} s per cell)')
    for workers, (startup, elapsed, running) in figures.items():
        print(f'LocalCluster, {workers} worker(s): {60 * n / elapsed:.1f} cells/min '
              f'({elapsed / n:.2f} s per cell; cluster start-up {startup:.1f} s, once; the '
              f'runs themselves {running / n:.2f} s per cell on the workers)')
    wall, running = figures[1][1], figures[1][2]
    reference = min(ceiling, again)
    print(f'overhead per cell, 1 worker against the faster serial pass: '
          f'{100 * (wall - reference) / reference:+.1f} %; scheduling and transfer alone '
          f'(1-worker wall time less the runs on the worker): '
          f'{100 * (wall - running) / running:+.1f} % ({(wall - running) / n * 1000:.0f} ms '
          f'per cell); 2 workers / 1 worker: {figures[1][1] / figures[2][1]:.2f}x')
    print(f'load average at end: {os.getloadavg()[0]:.1f} (other work on the machine makes '
          'every figure pessimistic)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
