"""Running a sweep's cells: one offline run each, serially or on Dask (ROS-free).

:func:`run_cell` is what a worker executes: it rebuilds the cell's scenario from the
scenario sections it is sent (a remote worker needs no scenario file), runs it with
:func:`absmc_bringup.offline.run`, writes ``metrics.json`` and ``trace.npz`` with
:func:`absmc_bringup.offline.write_results` into a temporary directory and returns their
bytes, so the client writes them into ``DIR/cells/<hash>/`` whatever machine ran the cell.
A run that raises is returned as a failure with its one-line reason, not raised.

:class:`CellStore` is the results directory: a cell is done when ``cells/<hash>/cell.json``
says so for the same digest and its metrics.json is there; a cell's directory is written
under a temporary name and renamed, so an interrupted sweep leaves no half-written cell.
"""

import json
import math
import os
from pathlib import Path
import shutil
import socket
import sys
import tempfile
import time
import traceback
import warnings

STATUS_OK = 'ok'
STATUS_INVALID = 'invalid'
STATUS_FAILED = 'failed'
RESULT_FILES = ('metrics.json', 'trace.npz')


def cell_payload(cell):
    """What a worker needs to run a cell: plain data, no scenario file."""
    return {'digest': cell.digest, 'path': str(cell.scenario.path),
            'sections': cell.sections}


def run_cell(payload):
    """Run one cell (on a worker); return its result as plain data.

    Returns
    -------
    dict
        ``digest, status`` (ok, invalid: the run's validity is false, failed: it raised),
        ``error`` (one line or None), ``files`` (name -> bytes, none for a failure),
        ``elapsed_s``, ``host``, ``pid``, ``rclpy_loaded`` (whether the worker process had
        imported rclpy by the end of the run: it must not have).
    """
    result = {'digest': payload['digest'], 'status': STATUS_FAILED, 'error': None,
              'files': {}, 'host': socket.gethostname(), 'pid': os.getpid()}
    try:
        # imported here: the client's process needs none of it to schedule
        from absmc_bringup.offline import run, write_results
        from absmc_bringup.sweep_spec import scenario_from_sections
        from absmc_common.errors import AbsmcError
        started = time.perf_counter()   # the run, not the worker's first imports
        try:
            scenario = scenario_from_sections(payload['path'], payload['sections'])
            with warnings.catch_warnings():
                # a diverging run's overflow warnings: its failure is recorded instead
                warnings.simplefilter('ignore', RuntimeWarning)
                trace = run(scenario)
            with tempfile.TemporaryDirectory(prefix='absmc-cell-') as directory:
                document = write_results(trace, scenario, directory)
                for name in RESULT_FILES:
                    result['files'][name] = (Path(directory) / name).read_bytes()
            validity = document.get('validity') or {'ok': True, 'reasons': []}
            if validity['ok']:
                result['status'] = STATUS_OK
            else:
                result['status'] = STATUS_INVALID
                result['error'] = 'the run is not valid: ' + '; '.join(validity['reasons'])
        except AbsmcError as error:
            result['error'] = str(error)
        finally:
            result['elapsed_s'] = time.perf_counter() - started
    except Exception as error:  # noqa: B902 - any failure of a cell is its result
        last = traceback.extract_tb(error.__traceback__)[-1]
        result['error'] = (f'{type(error).__name__}: {error} '
                           f'({Path(last.filename).name}:{last.lineno})')
    result['rclpy_loaded'] = 'rclpy' in sys.modules
    return result


def cell_record(cell, result):
    """The cell.json document of a cell and its result."""
    return {'hash': cell.hash, 'digest': cell.digest, 'index': cell.index,
            'scenario': cell.scenario.name, 'scenario_path': str(cell.scenario.path),
            'controller': cell.controller, 'seed': cell.seed, 'overrides': cell.overrides,
            'status': result['status'], 'error': result['error'],
            'elapsed_s': result.get('elapsed_s'), 'host': result.get('host'),
            'pid': result.get('pid'), 'rclpy_loaded': result.get('rclpy_loaded'),
            'parameters': cell.parameters}


class CellStore:
    """``DIR/cells/<hash>/``: cell.json, metrics.json and trace.npz of each cell."""

    def __init__(self, out_dir):
        self.root = Path(out_dir)
        self.cells = self.root / 'cells'

    def directory(self, cell):
        return self.cells / cell.hash

    def record(self, cell):
        """The cell.json of a cell, or None when absent or not this cell's."""
        try:
            with open(self.directory(cell) / 'cell.json', encoding='utf-8') as stream:
                record = json.load(stream)
        except (OSError, ValueError):
            return None
        return record if isinstance(record, dict) and record.get('digest') == cell.digest \
            else None

    def is_done(self, cell):
        """Whether the cell has run (ok or not valid) with its results in place."""
        record = self.record(cell)
        return (record is not None and record.get('status') in (STATUS_OK, STATUS_INVALID)
                and (self.directory(cell) / 'metrics.json').is_file())

    def write(self, cell, result):
        """Write a cell's results, replacing any earlier attempt, all or nothing."""
        self.cells.mkdir(parents=True, exist_ok=True)
        target = self.directory(cell)
        staging = Path(tempfile.mkdtemp(prefix=f'.{cell.hash}-', dir=self.cells))
        try:
            for name, data in result['files'].items():
                (staging / name).write_bytes(data)
            with open(staging / 'cell.json', 'w', encoding='utf-8') as stream:
                json.dump(cell_record(cell, result), stream, indent=2)
                stream.write('\n')
            if target.exists():
                shutil.rmtree(target)
            os.replace(staging, target)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise

    def clean_staging(self):
        """Remove what an interrupted write left (``cells/.<hash>-*``)."""
        if self.cells.is_dir():
            for path in self.cells.glob('.*-*'):
                shutil.rmtree(path, ignore_errors=True)


class Progress:
    """Cells done, failed and the time left, on one line of stderr.

    On a terminal the line is rewritten in place; otherwise a line is printed at most every
    ``interval`` s and at the end.
    """

    def __init__(self, total, skipped, stream=None, interval=10.0):
        self.total = total
        self.done = skipped
        self.failed = 0
        self.ran = 0
        self.started = time.monotonic()
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.interval = interval
        self.last = -math.inf
        self.printed = None

    def update(self, failed=False):
        self.done += 1
        self.ran += 1
        self.failed += bool(failed)
        self.show()

    def line(self):
        left = self.total - self.done
        elapsed = time.monotonic() - self.started
        eta = '?' if self.ran == 0 else _duration(elapsed / self.ran * left)
        return (f'sweep: {self.done}/{self.total} cells done, {self.failed} failed, '
                f'{left} left, ETA {eta}')

    def show(self, final=False):
        now = time.monotonic()
        if self.tty:
            end = '\n' if final else ''
            print('\r' + self.line() + '\033[K', end=end, file=self.stream, flush=True)
        elif (final or now - self.last >= self.interval) and self.line() != self.printed:
            self.printed = self.line()
            print(self.printed, file=self.stream, flush=True)
            self.last = now


def _duration(seconds):
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f'{seconds // 3600}h{seconds % 3600 // 60:02d}m'
    if seconds >= 60:
        return f'{seconds // 60}m{seconds % 60:02d}s'
    return f'{seconds}s'


def run_serial(cells, store, progress):
    """Run cells one after another in this process; return {hash: result}."""
    results = {}
    for cell in cells:
        result = run_cell(cell_payload(cell))
        store.write(cell, result)
        results[cell.hash] = result
        progress.update(result['status'] == STATUS_FAILED)
    return results


def start_local_cluster(workers):
    """A LocalCluster of ``workers`` single-threaded processes on 127.0.0.1, and its Client.

    The worker processes start with SIGINT ignored: a terminal's Ctrl-C reaches the whole
    process group, and only the client should act on it (it closes the cluster, which
    stops them).
    """
    import logging
    import signal

    from dask.distributed import Client, LocalCluster
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host='127.0.0.1', scheduler_port=0,
                               dashboard_address=':0',
                               silence_logs=logging.ERROR)
        try:
            client = Client(cluster)
        except BaseException:
            cluster.close()
            raise
    finally:
        signal.signal(signal.SIGINT, previous)
    return cluster, client


def connect(scheduler, timeout=10.0):
    """A Client of a running ``dask scheduler`` (tcp://HOST:PORT)."""
    from dask.distributed import Client
    return Client(scheduler, timeout=timeout)


def dashboard(client):
    """The dashboard's address, or None when the scheduler serves none (without bokeh it
    serves only a page that asks for it)."""
    import importlib.util
    if importlib.util.find_spec('bokeh') is None:
        return None
    try:
        services = client.scheduler_info().get('services', {})
    except Exception:  # noqa: B902 - an address is a nicety, never a failure
        return None
    return client.dashboard_link if 'dashboard' in services else None


def run_dask(cells, store, progress, client):
    """Run cells on the client's workers; return {hash: result}.

    Results are written as they arrive. A cell whose task itself failed (its worker died,
    say) is a failure with the exception's text. On KeyboardInterrupt the cells not yet
    finished are cancelled and the interrupt is raised again.
    """
    from dask.distributed import as_completed
    by_key = {}
    futures = []
    for cell in cells:
        future = client.submit(run_cell, cell_payload(cell), key=f'absmc-cell-{cell.digest}',
                               pure=False)
        by_key[future.key] = cell
        futures.append(future)
    results = {}
    try:
        for future in as_completed(futures):
            cell = by_key[future.key]
            try:
                result = future.result()
            except Exception as error:  # noqa: B902 - the task's failure is the cell's
                result = {'digest': cell.digest, 'status': STATUS_FAILED, 'files': {},
                          'error': f'task failed: {type(error).__name__}: {error}'}
            store.write(cell, result)
            results[cell.hash] = result
            progress.update(result['status'] == STATUS_FAILED)
    except BaseException:
        client.cancel([f for f in futures if not f.done()], force=True)
        raise
    return results
