"""Sweeps on real Dask: LocalCluster and a remote scheduler equal the serial runs bit for bit,
resume, Ctrl-C, a bad spec refused before any cell runs, a failing cell recorded.

Every cell is paper_sim shortened to 2 s (window from 0.5 s); clusters have 2 workers. The
processes a test starts carry a marker in their environment, so /proc shows whether any of
them (a worker, a nanny, a scheduler) is left behind. The tests that start clusters are
marked slow (a minute each on a loaded 2-core machine): full tier only.
"""

import csv
import json
import os
from pathlib import Path
import shutil
import signal
import socket
import subprocess
import sys
import time
import uuid

import numpy as np
import pytest

from absmc_analysis import compare, sweep_stats
from absmc_bringup import offline, sweep
from absmc_bringup.sweep_spec import expand, read_spec
from absmc_experiment.scenario import find_scenario

MARKER = 'ABSMC_SWEEP_TEST'
CONTROLLERS = ('absmc', 'pid_rc')
SEEDS = (1, 2, 3)


def short_paper_sim(directory):
    """paper_sim with a 2 s run and its window from 0.5 s, as paper_sim.yaml in directory."""
    text = find_scenario('paper_sim').read_text()
    for old, new in (('duration: 20.0', 'duration: 2.0'),
                     ('evaluation_start: 5.0', 'evaluation_start: 0.5')):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = Path(directory) / 'paper_sim.yaml'
    path.write_text(text)
    return path


def write_spec(directory, body, name='spec.yaml'):
    path = Path(directory) / name
    path.write_text(body)
    return path


SPEC = """scenario: paper_sim.yaml
controllers: [absmc, pid_rc]
seeds: [1, 2, 3]
"""


@pytest.fixture(scope='module')
def serial(tmp_path_factory):
    """The serial runs of the sweep's cells with the offline tool: (controller, seed) -> dir."""
    root = tmp_path_factory.mktemp('serial')
    scenario = short_paper_sim(root)
    runs = {}
    for controller in CONTROLLERS:
        for seed in SEEDS:
            out = root / f'{controller}-{seed}'
            assert offline.main([str(scenario), '--controller', controller, '--seed',
                                 str(seed), '--out', str(out)]) == 0
            runs[controller, seed] = out
    return runs


def marked_processes(marker):
    """{pid: command line} of processes (not this one) whose environment has the marker.

    This process's own multiprocessing resource tracker (started with the first spawned
    worker, it lives as long as this process) is not counted.
    """
    needle = f'{MARKER}={marker}'.encode()
    found = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes()
            command = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode()
            parent = int((entry / 'stat').read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if needle in environ.split(b'\0') and not (
                parent == os.getpid() and 'multiprocessing.resource_tracker' in command):
            found[int(entry.name)] = command
    return found


def wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout} s waiting for {what()}')
        time.sleep(0.1)


def assert_none_left(marker, timeout=60.0):
    wait_for(lambda: not marked_processes(marker), timeout,
             lambda: f'the started processes to end: {marked_processes(marker)}')


def results(out):
    with open(Path(out) / 'results.csv', newline='') as stream:
        return list(csv.DictReader(stream))


def assert_equal_to_serial(out, serial_runs):
    rows = results(out)
    assert sorted((r['controller'], int(r['seed'])) for r in rows) == sorted(serial_runs)
    pids = set()
    for row in rows:
        assert row['status'] == 'ok', row
        cell = Path(out) / 'cells' / row['cell']
        reference = serial_runs[row['controller'], int(row['seed'])]
        assert (cell / 'metrics.json').read_bytes() == (reference / 'metrics.json').read_bytes()
        with np.load(cell / 'trace.npz') as a, np.load(reference / 'trace.npz') as b:
            assert sorted(a.files) == sorted(b.files)
            for key in a.files:
                assert np.array_equal(a[key], b[key]), key
        record = json.loads((cell / 'cell.json').read_text())
        assert record['rclpy_loaded'] is False
        pids.add(record['pid'])
    return pids


@pytest.mark.slow
def test_local_cluster_equals_serial(tmp_path, serial, monkeypatch, capsys):
    marker = uuid.uuid4().hex
    monkeypatch.setenv(MARKER, marker)   # inherited by the cluster's worker processes
    short_paper_sim(tmp_path)
    spec = write_spec(tmp_path, SPEC)
    out = tmp_path / 'out'
    assert sweep.main([str(spec), '--out', str(out), '--workers', '2']) == 0
    pids = assert_equal_to_serial(out, serial)
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    summary = [r for r in csv.DictReader(open(out / 'summary.csv', newline=''))
               if r['metric'] == 'per_joint.joint_1.rms_error']
    assert sorted(r['controller'] for r in summary) == sorted(CONTROLLERS)
    assert all(r['n'] == '3' for r in summary)
    assert_none_left(marker)
    assert 'sweep: 6 cells, 0 already done' in capsys.readouterr().err


def _free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def _dask_command():
    found = Path(sys.executable).parent / 'dask'
    return [str(found)] if found.exists() else [shutil.which('dask')]


@pytest.mark.slow
def test_remote_scheduler_equals_serial(tmp_path, serial):
    from dask.distributed import Client
    marker = uuid.uuid4().hex
    env = dict(os.environ, **{MARKER: marker})
    port = _free_port()
    address = f'tcp://127.0.0.1:{port}'
    dask = _dask_command()
    logs = open(tmp_path / 'dask.log', 'wb')
    started = [subprocess.Popen(dask + ['scheduler', '--host', '127.0.0.1', '--port',
                                        str(port), '--no-dashboard'],
                                env=env, stdout=logs, stderr=subprocess.STDOUT)]
    try:
        for name in ('w1', 'w2'):
            started.append(subprocess.Popen(
                dask + ['worker', address, '--name', name, '--nworkers', '1', '--nthreads',
                        '1', '--host', '127.0.0.1', '--no-dashboard'],
                env=env, stdout=logs, stderr=subprocess.STDOUT, cwd=tmp_path))
        with Client(address, timeout=120) as client:
            client.wait_for_workers(2, timeout=120)
        short_paper_sim(tmp_path)
        spec = write_spec(tmp_path, SPEC)
        out = tmp_path / 'out'
        assert sweep.main([str(spec), '--out', str(out), '--scheduler', address]) == 0
        pids = assert_equal_to_serial(out, serial)
        workers = set(marked_processes(marker)) - {p.pid for p in started}
        assert pids <= workers and len(pids) >= 1
    finally:
        for process in reversed(started):
            process.send_signal(signal.SIGTERM)
        for process in reversed(started):
            try:
                process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        logs.close()
    assert_none_left(marker)


@pytest.mark.slow
def test_interrupt_then_resume_runs_only_missing_cells(tmp_path):
    marker = uuid.uuid4().hex
    env = dict(os.environ, **{MARKER: marker})
    short_paper_sim(tmp_path)
    spec = write_spec(tmp_path, 'scenario: paper_sim.yaml\ncontrollers: [absmc]\nseeds: 8\n')
    out = tmp_path / 'out'
    command = [sys.executable, '-m', 'absmc_bringup.sweep', str(spec), '--out', str(out),
               '--workers', '1']
    # its own session: the Ctrl-C goes to the whole group, as a terminal's does
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, start_new_session=True)

    def done():
        # pathlib's '*' matches hidden names too: a cell being written (cells/.<hash>-*,
        # renamed when complete) is not done; seeing it, the test once interrupted a write
        if not (out / 'cells').is_dir():
            return []
        return sorted(path for path in (out / 'cells').glob('*/cell.json')
                      if not path.parent.name.startswith('.'))

    wait_for(lambda: done() or process.poll() is not None, 300, lambda: 'a first cell')
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err.decode()
    assert b'sweep: interrupted' in err and b'Traceback' not in err, err.decode()
    assert_none_left(marker)
    kept = {path.parent.name: path.stat().st_mtime_ns for path in done()}
    assert 1 <= len(kept) < 8
    assert not list((out / 'cells').glob('.*'))     # no half-written cell
    rows = results(out)
    assert sum(r['status'] == 'ok' for r in rows) == len(kept)

    rerun = subprocess.run(command[:-1] + ['0'], env=env, capture_output=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr.decode()
    assert (f'8 cells, {len(kept)} already done in {out}, {8 - len(kept)} to run'
            in rerun.stderr.decode())
    for name, mtime in kept.items():
        assert (out / 'cells' / name / 'cell.json').stat().st_mtime_ns == mtime
    assert [r['status'] for r in results(out)] == ['ok'] * 8


@pytest.mark.parametrize('body, reason', [
    ('grid:\n  arm_sim.durration: [2.0]\n', "arm_sim: unknown parameter 'durration'"),
    ('grid:\n  absmc_controller.absmc.k3: [150.0, -1.0]\n', 'cell 1 ('),
    ('controllers: [absmc, pd]\n', "unknown controller 'pd'"),
    # refused by the controller's builder, not by the parameter list
    ('grid:\n  absmc_controller.absmc.k1: [[50.0], [1.0, 2.0]]\n',
     'cell 1 (paper_sim, controller=absmc, seed=0, absmc_controller.absmc.k1=[1.0, 2.0]): '),
    ('seed_key: realism.seeds\n', "unknown key 'seeds'"),
])
def test_bad_spec_fails_before_any_cell_runs(tmp_path, capsys, body, reason):
    short_paper_sim(tmp_path)
    spec = write_spec(tmp_path, 'scenario: paper_sim.yaml\nseeds: 1\n' + body)
    out = tmp_path / 'out'
    assert sweep.main([str(spec), '--out', str(out), '--workers', '0']) == 2
    err = capsys.readouterr().err
    assert reason in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


@pytest.mark.slow
def test_failing_cell_is_recorded_and_the_others_finish(tmp_path, capsys):
    short_paper_sim(tmp_path)
    spec = write_spec(tmp_path, """scenario: paper_sim.yaml
controllers: [absmc]
seeds: [1, 2]
cases:
  - {}
  - {absmc_controller.absmc.k1: 1.0e+308, absmc_controller.absmc.k2: 1.0e+308}
""")
    out = tmp_path / 'out'
    assert sweep.main([str(spec), '--out', str(out), '--workers', '2']) == 1
    rows = results(out)
    assert [r['status'] for r in rows] == ['ok', 'ok', 'failed', 'failed']
    for row in rows[2:]:
        assert 'non-finite command' in row['error']
        record = json.loads((out / 'cells' / row['cell'] / 'cell.json').read_text())
        assert record['status'] == 'failed' and not (out / 'cells' / row['cell']
                                                     / 'metrics.json').exists()
    for row in rows[:2]:
        assert (out / 'cells' / row['cell'] / 'metrics.json').is_file()
    assert '2 of 4 cells not ok' in capsys.readouterr().err


def test_compare_on_a_sweep_directory(tmp_path):
    spec = write_spec(tmp_path, 'scenario: paper_sim_realistic\ncontrollers: [absmc, pid_rc]\n'
                      'seeds: [4, 5]\nset: {arm_sim.duration: 2.0, '
                      'experiment.evaluation_start: 0.5}\n')
    out, report = tmp_path / 'sweep', tmp_path / 'comparison'
    assert sweep.main([str(spec), '--out', str(out), '--workers', '0']) == 0
    assert compare.main([str(out), '--out', str(report)]) == 0
    metric = 'per_joint.joint_1.rms_error'
    value = {(r['controller'], r['seed']): float(r[metric]) for r in results(out)}
    logs = [np.log(value['pid_rc', s] / value['absmc', s]) for s in ('4', '5')]
    half = 12.7062047362 * np.std(logs, ddof=1) / np.sqrt(2)
    assert logs[0] != logs[1]   # the seeds differ: a real interval
    with open(report / 'paired.csv', newline='') as stream:
        paired = {r['metric']: r for r in csv.DictReader(stream)}
    row = paired[metric]
    assert (row['controller'], row['baseline'], row['pairs']) == ('pid_rc', 'absmc', '2')
    assert float(row['ratio']) == pytest.approx(np.exp(np.mean(logs)), rel=1e-12)
    assert float(row['low']) == pytest.approx(np.exp(np.mean(logs) - half), rel=1e-9)
    assert float(row['high']) == pytest.approx(np.exp(np.mean(logs) + half), rel=1e-9)
    box = report / 'box_per_joint_joint_1_rms_error.png'
    assert box.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    text = (report / 'sweep_comparison.md').read_text()
    assert 'Paired comparison against ABSMC + NDO' in text and box.name in text


SEARCH = """scenario: paper_sim.yaml
controllers: [pid_rc]
set: {arm_sim.duration: 1.0}
search:
  box:
    absmc_controller.pid_rc.kp: [1.0, 20.0]
    absmc_controller.pid_rc.ki: {low: 10.0, high: 2000.0, log: true}
  cost: {rms_error: 1.0, tv_u_per_s: 1.0e-4}
  budget: 3
  batch: 2
  seed: 0
"""


def test_search_costs_its_trials_and_resumes_without_rerunning(tmp_path, capsys):
    short_paper_sim(tmp_path)
    spec = write_spec(tmp_path, SEARCH)
    out = tmp_path / 'out'
    assert sweep.main([str(spec), '--out', str(out), '--workers', '0', '--search']) == 0
    with open(out / 'search.csv', newline='') as stream:
        trials = list(csv.DictReader(stream))
    assert [t['state'] for t in trials] == ['complete'] * 3
    for trial in trials:
        metrics = json.loads((out / 'cells' / trial['cells'] / 'metrics.json').read_text())
        joint = metrics['per_joint']['joint_1']
        assert float(trial['cost']) == joint['rms_error'] + 1.0e-4 * joint['tv_u_per_s']
        cell = json.loads((out / 'cells' / trial['cells'] / 'cell.json').read_text())
        kp = cell['parameters']['absmc_controller']['pid_rc.kp']
        assert kp == [float(trial['absmc_controller.pid_rc.kp'])] and 1.0 <= kp[0] <= 20.0
    best = min(trials, key=lambda t: float(t['cost']))
    assert f'best trial {best["trial"]}: ' in capsys.readouterr().out
    first = (out / 'search.csv').read_bytes()
    stamps = {p: p.stat().st_mtime_ns for p in (out / 'cells').glob('*/cell.json')}
    # the seeded sampler asks the same trials; their cells are in the store already
    assert sweep.main([str(spec), '--out', str(out), '--workers', '0', '--search']) == 0
    assert (out / 'search.csv').read_bytes() == first
    assert {p: p.stat().st_mtime_ns for p in (out / 'cells').glob('*/cell.json')} == stamps


@pytest.mark.parametrize('edit, reason', [
    (('pid_rc.kp: [1.0, 20.0]', 'pid_rc.kpp: [1.0, 20.0]'), "unknown parameter 'pid_rc.kpp'"),
    (('pid_rc.kp: [1.0, 20.0]', 'pid_rc.kp: [20.0, 1.0]'), 'expected [low, high]'),
    (('tv_u_per_s: 1.0e-4', 'tv_u: 1.0e-4'), "unknown metric 'tv_u'"),
    (('[pid_rc]', '[pid_rc, absmc]'), 'exactly one controller'),
])
def test_bad_search_fails_before_any_cell_runs(tmp_path, capsys, edit, reason):
    short_paper_sim(tmp_path)
    assert SEARCH.count(edit[0]) == 1
    spec = write_spec(tmp_path, SEARCH.replace(*edit))
    out = tmp_path / 'out'
    assert sweep.main([str(spec), '--out', str(out), '--workers', '0', '--search']) == 2
    err = capsys.readouterr().err
    assert reason in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_hash_covers_resolved_values_not_spelling(tmp_path):
    short_paper_sim(tmp_path)
    one = write_spec(tmp_path, 'scenario: paper_sim.yaml\nset: {absmc_controller.absmc.k3: '
                     '150, arm_sim.substeps: 4}\n', 'one.yaml')
    two = write_spec(tmp_path, 'scenario: paper_sim.yaml\nset: {absmc_controller.absmc.k3: '
                     '[150.0]}\n', 'two.yaml')
    three = write_spec(tmp_path, 'scenario: paper_sim.yaml\nset: {absmc_controller.absmc.k3: '
                       '[151.0]}\n', 'three.yaml')
    hashes = [expand(read_spec(p), p)[0][0].hash for p in (one, two, three)]
    # k3 = 150 and substeps = 4 are the scenario's own values: the same cell as no override
    base = expand({'scenario': str(tmp_path / 'paper_sim.yaml')}, tmp_path / 'x.yaml')[0]
    assert hashes[0] == hashes[1] == base[0].hash != hashes[2]


def test_t_quantile_matches_tables():
    for df, expected in ((1, 12.7062047362), (4, 2.7764451052), (10, 2.2281388520),
                         (100, 1.9839715185)):
        assert sweep_stats.t_quantile(0.975, df) == pytest.approx(expected, abs=1e-9)
    stats = sweep_stats.interval([1.0, 2.0, 3.0, 4.0])
    assert stats['mean'] == 2.5
    # t(0.975, 3) * s / sqrt(n)
    assert stats['high'] - stats['mean'] == pytest.approx(
        3.1824463053 * np.std([1, 2, 3, 4], ddof=1) / 2, rel=1e-9)
