"""ros2 param set of gains on a running realtime graph, recorded in its bag.

scripts/run_experiment.sh runs paper_sim in realtime (shortened, container layout) with its
recorder in a DDS domain of its own; mid-run the test sets a controller gain and an observer
gain with the fallback `ros2 param set`, as a user types it, and one value out of range.
The bag's metrics (bag_metrics, run by the script) then list the two changes, at the sample
the nodes logged, inside the run, with their old values; the refused value is nowhere. In
lockstep, the controller's recorded diagnostics show that the recorded sample is the first
one computed with the new gain.
"""

import json
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
import yaml

from absmc_common.cdr import ClockDecoder
from absmc_ros.ros_messages import GRAPH_QOS
from graph_helpers import subprocess_environment

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
FALLBACK = ROOT / 'scripts' / 'ros2cli_fallback' / 'ros2'
ENVIRONMENT = subprocess_environment()
PERIOD_NS = 1_000_000
# s of the realtime run: it must outlast the three `ros2 param set` calls, each a new
# process that discovers the graph (several seconds apiece on a loaded machine: with 8 s the
# run had ended before the third, 'Node not found', 2026-12-17)
DURATION = 25.0


def ros2(*args, timeout=60):
    return subprocess.run([sys.executable, str(FALLBACK), *args], env=ENVIRONMENT,
                          capture_output=True, text=True, timeout=timeout)


class SampleWatch:
    """The newest plant sample this process has received on /clock."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(ENVIRONMENT['ROS_DOMAIN_ID']))
        self.node = rclpy.create_node('_test_live_gains_clock', context=self.context)
        decoder = ClockDecoder()
        self.latest = -1

        def on_clock(raw):
            self.latest = decoder.decode(raw) // PERIOD_NS
        self.node.create_subscription(Clock, '/clock', on_clock, GRAPH_QOS, raw=True)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        self._stop.set()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def logged_sample(logs, text):
    """The sample of the log line ``<text> from sample K on`` (the container's log)."""
    lines = [line for log in sorted(logs.glob('*.log'))
             for line in log.read_text().splitlines() if text in line]
    assert len(lines) == 1, lines
    return int(lines[0].split(text + ' from sample ')[1].split()[0])


def test_gain_changes_mid_run_in_realtime_are_in_the_bag_and_its_metrics(tmp_path):
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'paper_sim.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = DURATION
    scenario = tmp_path / 'paper_sim_short.yaml'
    scenario.write_text(yaml.safe_dump(document))
    out = tmp_path / 'run'
    # the container layout: one process for the loop's nodes and the recorder, the one that
    # keeps a realtime loop at its rate on a loaded machine (docs/benchmarks.md)
    process = subprocess.Popen(['bash', str(RUN), str(scenario), '--mode', 'realtime',
                                '--layout', 'container', '--out', str(out)], env=ENVIRONMENT,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    watch = SampleWatch()
    try:
        deadline = time.monotonic() + 120
        while watch.latest < 1000:
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, 'the graph did not reach sample 1000'
            time.sleep(0.05)
        refused = ros2('param', 'set', '/absmc_controller', 'absmc.k2', '[-5.0]')
        assert refused.stderr == ('Setting parameter failed: absmc_controller: absmc.k2 = '
                                  '[-5.0] is out of range [0.0, inf] 1/s\n'), refused.stderr
        set_at = watch.latest
        accepted = ros2('param', 'set', '/absmc_controller', 'absmc.k2', '[40.0]')
        assert accepted.stdout == 'Set parameter successful\n', accepted.stderr
        observer = ros2('param', 'set', '/ndo_observer', 'gain_d3', '[400.0]')
        assert observer.stdout == 'Set parameter successful\n', observer.stderr
        stdout, stderr = process.communicate(timeout=180)
    finally:
        watch.close()
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            process.communicate(timeout=60)
    # 3: a realtime run on a loaded machine may be 'not valid' (watchdog); metrics written
    assert process.returncode in (0, 3), stderr
    controller_sample = logged_sample(out / 'logs', '[absmc_controller]: absmc.k2 = [40.0]')
    observer_sample = logged_sample(out / 'logs', '[ndo_observer]: gain_d3 = [400.0]')
    metrics = json.loads((out / 'metrics.json').read_text())
    changes = metrics['parameter_changes']
    assert [(c['node'], c['name'], c['old'], c['new']) for c in changes] == [
        ('/absmc_controller', 'absmc.k2', [50.0], [40.0]),
        ('/ndo_observer', 'gain_d3', [500.0], [400.0])]
    # the record names the sample each node first computed with the new value
    assert [c['sample'] for c in changes] == [controller_sample, observer_sample]
    assert [c['time'] for c in changes] == [c['sample'] * PERIOD_NS / 1e9 for c in changes]
    # after the sets were sent (the nodes may lag this process's clock by a few samples), in
    # the order they were sent, within the run
    assert set_at - 100 < controller_sample < observer_sample < DURATION * 1000
    assert f't = {controller_sample / 1000:.6g} s (sample {controller_sample}) ' \
        '/absmc_controller absmc.k2: [50] -> [40]' in stdout


def test_in_lockstep_the_recorded_sample_is_the_first_computed_with_the_new_gain(tmp_path):
    # s2 = dq - (-k1*s1 + yd') in the controller's diagnostics tells, bit for bit, which k1
    # computed each recorded sample
    from absmc_analysis.bag_reader import read_bag
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'paper_sim.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = 6.0
    scenario = tmp_path / 'paper_sim_short.yaml'
    scenario.write_text(yaml.safe_dump(document))
    out = tmp_path / 'run'
    process = subprocess.Popen(['bash', str(RUN), str(scenario), '--layout', 'container',
                                '--out', str(out)], env=ENVIRONMENT,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    watch = SampleWatch()
    try:
        deadline = time.monotonic() + 120
        while watch.latest < 500:
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, 'the graph did not reach sample 500'
            time.sleep(0.05)
        accepted = ros2('param', 'set', '/absmc_controller', 'absmc.k1', '[45.0]')
        assert accepted.stdout == 'Set parameter successful\n', accepted.stderr
        stdout, stderr = process.communicate(timeout=300)
    finally:
        watch.close()
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            process.communicate(timeout=60)
    assert process.returncode == 0, stderr
    changes = json.loads((out / 'metrics.json').read_text())['parameter_changes']
    assert [(c['name'], c['old'], c['new']) for c in changes] == [
        ('absmc.k1', [50.0], [45.0])]
    first = changes[0]['sample']
    data = read_bag(out / 'bag', ['/joint_states', '/reference',
                                  '/motor_voltage_controller/diagnostics'])
    joints = data['/joint_states']
    samples = joints.fields['stamp_ns'] // PERIOD_NS
    s1 = joints.fields['position'][:, 0] - data['/reference'].fields['data'][:, 0, 0]
    yd1 = data['/reference'].fields['data'][:, 1, 0]
    s2 = data['/motor_voltage_controller/diagnostics'].fields['data'][:, 1, 0]
    dq = joints.fields['velocity'][:, 0]
    assert 500 < first < samples[-1]
    for index in range(first - samples[0] - 3, first - samples[0] + 3):
        k1 = 50.0 if samples[index] < first else 45.0
        assert s2[index] == dq[index] - (-k1 * s1[index] + yd1[index]), samples[index]
