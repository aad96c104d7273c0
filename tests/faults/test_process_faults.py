"""Issue 13, defects 10 and 11 (script side), and the randomised fault suite, run small.

Each fault is reproduced the way it was found: a real full tmpfs as --out, a real SIGKILL,
a real Ctrl-C (SIGINT to the script's process group, as a terminal sends it). Every process
of a run carries a unique marker in its environment; none may be alive once the script has
exited.
"""

import importlib.util
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import uuid

import pytest

from graph_helpers import subprocess_environment

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
FALLBACK = ROOT / 'scripts' / 'ros2cli_fallback' / 'ros2'
_spec = importlib.util.spec_from_file_location('fault_suite', ROOT / 'scripts' / 'fault_suite.py')
fault_suite = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fault_suite)
TIMEOUT = 300


def _start(out, scenario='paper_sim', **environment):
    """run_experiment.sh in a session of its own, its processes marked; returns (Popen, marker)."""
    marker = uuid.uuid4().hex
    env = {**subprocess_environment(), fault_suite.MARKER: marker, **environment}
    process = subprocess.Popen(['bash', str(RUN), str(scenario), '--out', str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=env, start_new_session=True)
    return process, marker


def _finish(process, marker):
    """Wait for the script; returns (exit code, stderr, processes of the run still alive)."""
    try:
        _, err = process.communicate(timeout=TIMEOUT)
        left = fault_suite.marked_processes(marker)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
        fault_suite.kill_marked(marker)
    return process.returncode, err, left


def _wait_for(condition, what, timeout=TIMEOUT):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.02)


@pytest.fixture
def full_disk(tmp_path):
    """A 3 MiB tmpfs, unmounted afterwards."""
    mount = tmp_path / 'tmpfs'
    mount.mkdir()
    result = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=3m', 'tmpfs', str(mount)],
                            capture_output=True, text=True)
    if result.returncode != 0:
        pytest.skip(f'mounting a tmpfs is not permitted here: {result.stderr.strip()}')
    try:
        yield mount
    finally:
        subprocess.run(['umount', '-l', str(mount)], capture_output=True)


@pytest.mark.parametrize('ros_log_too', [False, True], ids=['out', 'out_and_ros_log'])
def test_a_full_disk_stops_the_run_with_its_reason_and_leaves_no_process(full_disk,
                                                                         ros_log_too):
    out = full_disk / 'run'
    extra = {'ROS_LOG_DIR': str(full_disk / 'ros_log')} if ros_log_too else {}
    code, err, left = _finish(*_start(out, **extra))
    assert code == 1, err
    assert 'No space left on device' in err and 'recorder exited early' in err, err
    # before the fix: the observer and the trajectory node, orphaned (parent PID 1)
    assert left == [], (left, err)


def test_a_killed_ros2_run_does_not_leave_its_node_running(tmp_path):
    out = tmp_path / 'run'
    process, marker = _start(out)

    def wrapper():
        return [pid for pid, command in fault_suite.marked_processes(marker)
                if 'ros2 run ndo_observer' in command]
    # the node has logged its start (it is running under its ros2 run)
    _wait_for(lambda: wrapper() and (out / 'logs' / 'arm_sim.log').exists()
              and 'graph connected' in (out / 'logs' / 'arm_sim.log').read_text(),
              'the graph to start')
    os.kill(wrapper()[0], signal.SIGKILL)
    code, err, left = _finish(process, marker)
    assert code == 1 and 'ndo_observer exited early' in err, err
    assert left == [], (left, err)


def test_ctrl_c_during_the_metrics_step_is_an_interruption_without_traceback(tmp_path):
    scenario = fault_suite.short_scenario(tmp_path / 'paper_sim_4s.yaml', 4.0)
    out = tmp_path / 'run'
    process, marker = _start(out, scenario)

    def reading_the_bag():
        # bag_metrics is in its main, past its imports: it has the bag open
        for pid, command in fault_suite.marked_processes(marker):
            if 'lib/absmc_analysis/bag_metrics' in command:
                try:
                    return any(os.readlink(fd).startswith(str(out / 'bag'))
                               for fd in Path(f'/proc/{pid}/fd').iterdir())
                except OSError:
                    pass
        return process.poll() is not None
    _wait_for(reading_the_bag, 'the metrics step', TIMEOUT)
    assert process.poll() is None, 'the run ended before its metrics step'
    os.killpg(process.pid, signal.SIGINT)  # a terminal's Ctrl-C
    code, err, left = _finish(process, marker)
    assert code == 130, err
    assert 'run_experiment: interrupted' in err and 'Traceback' not in err, err
    assert left == [], (left, err)


FORWARDER = 'trap \'sleep 0.5; echo int > "$1"; exit 5\' INT\necho ready > "$2"\n' \
            'while :; do sleep 0.05; done\n'


def test_the_fallback_forwards_sigint_and_waits_when_its_output_is_full(tmp_path):
    prefix = tmp_path / 'prefix'
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / 'demo_pkg').touch()
    (prefix / 'lib' / 'demo_pkg').mkdir(parents=True)
    child = prefix / 'lib' / 'demo_pkg' / 'trap_int'
    child.write_text('#!/bin/sh\n' + FORWARDER)
    child.chmod(0o755)
    got, ready = tmp_path / 'got', tmp_path / 'ready'
    marker = uuid.uuid4().hex
    with open('/dev/full', 'w') as full:  # every write fails with ENOSPC
        process = subprocess.Popen(
            [sys.executable, str(FALLBACK), 'run', 'demo_pkg', 'trap_int', str(got),
             str(ready)], stdout=full, stderr=full,
            env={**os.environ, 'AMENT_PREFIX_PATH': str(prefix), fault_suite.MARKER: marker})
    try:
        _wait_for(ready.exists, 'the child to start', 30)
        process.send_signal(signal.SIGINT)
        code = process.wait(timeout=30)
        left = fault_suite.marked_processes(marker)
    finally:
        if process.poll() is None:
            process.kill()
        fault_suite.kill_marked(marker)  # before the fix: the child, never signalled
    # forwarded (the child's trap ran), and waited for (its exit code passed through)
    assert got.read_text() == 'int\n'
    assert code == 5 and left == []


def test_the_fault_suite_runs_and_judges(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'fault_suite.py'),
                             '--runs', '3', '--seed', '3', '--out', str(tmp_path)],
                            capture_output=True, text=True, timeout=1200,
                            env=subprocess_environment())
    assert 'faults injected' in result.stdout and 'orphans (target 0)' in result.stdout, \
        result.stdout + result.stderr
    # seed 3: two stray NaN commands and a kill -9 of the recorder, all detected
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'detected                              3' in result.stdout, result.stdout


def _run_with_a_process_stopped(tmp_path, executable, seconds, mode='realtime'):
    """A 4 s paper_sim run with one node frozen (SIGSTOP) for ``seconds`` once its loop
    runs; returns (exit code, stderr, the run's directory)."""
    scenario = fault_suite.short_scenario(tmp_path / 'paper_sim_4s.yaml', 4.0)
    out = tmp_path / 'run'
    marker = uuid.uuid4().hex
    env = {**subprocess_environment(), fault_suite.MARKER: marker}
    process = subprocess.Popen(['bash', str(RUN), str(scenario), '--out', str(out),
                                '--mode', mode],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=env, start_new_session=True)

    def node():
        return [pid for pid, command in fault_suite.marked_processes(marker)
                if executable in command]
    log = out / 'logs' / 'arm_sim.log'
    # the realtime loop starts at the controller's first command: frozen before it, the
    # plant would only wait, and the run would be a clean one that started late
    started = 'realtime loop started' if mode == 'realtime' else 'graph connected'
    _wait_for(lambda: node() and log.exists() and started in log.read_text(),
              'the loop to start')
    os.kill(node()[0], signal.SIGSTOP)
    time.sleep(seconds)
    os.kill(node()[0], signal.SIGCONT)
    code, err, left = _finish(process, marker)
    assert left == [], (left, err)
    return code, err, out


def test_a_realtime_run_held_by_the_watchdog_is_not_valid(tmp_path):
    """The fault suite's silent wrong result: commands stop (here the controller is frozen
    for 1.5 s of a 4 s realtime run), the watchdog holds 0 V for a third of the samples,
    and the run used to exit 0 with metrics that looked like the controller's."""
    import json

    code, err, out = _run_with_a_process_stopped(
        tmp_path, 'lib/absmc_controller/controller_node', 1.5)
    assert code == 3, err
    assert 'the run is not valid' in err and 'watchdog held 0 V' in err, err
    validity = json.loads((out / 'metrics.json').read_text())['validity']
    assert validity['ok'] is False and 'watchdog' in validity['reasons'][0], validity


def test_a_recorder_frozen_for_a_second_is_no_silent_result(tmp_path):
    """A recorder descheduled (here frozen for 1 s) for longer than the publishers' history
    (100 samples) in a realtime run loses samples of every topic: the run may not end as a
    clean one. Either the analysis refuses the bag (exit 1, the reason given) or it takes
    the recorded samples and marks the run not valid (exit 3, samples_lost)."""
    import json

    code, err, out = _run_with_a_process_stopped(
        tmp_path, 'lib/absmc_bringup/recorder', 1.0)
    assert code in (1, 3), err
    if code == 1:
        assert 'metrics from the bag failed' in err and 'lost' in err, err
    else:
        metrics = json.loads((out / 'metrics.json').read_text())
        assert metrics['samples_lost'] > 0 and metrics['validity']['ok'] is False, metrics


def test_a_lockstep_recorder_frozen_for_a_second_loses_no_sample(tmp_path):
    """Lockstep, the recorder stopped for 1 s: the plant waits for its acknowledgements
    (arm_sim_node.ACK_EVERY) instead of running more than its writers' 100-sample history
    ahead of it, so the bag holds every sample (before: the fault suite's fault-free
    baseline lost 20 samples of every topic on a loaded machine)."""
    import json

    code, err, out = _run_with_a_process_stopped(
        tmp_path, 'lib/absmc_bringup/recorder', 1.0, mode='lockstep')
    assert code == 0, err
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['samples_lost'] == 0 and metrics['samples'] == 4000, metrics['samples']
    assert metrics['validity']['ok'] is True, metrics['validity']
    # waited it out: no wait timed out (which would have stopped the waiting)
    assert 'did not acknowledge' not in (out / 'logs' / 'arm_sim.log').read_text()
