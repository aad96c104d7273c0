"""The graph across two hosts: arm_sim in one network namespace, the control stack in another.

scripts/run_experiment.sh --hosts starts each node in its host's namespace (tests/netns_hosts:
two namespaces joined by a veth pair, DDS over UDPv4 with discovery range SUBNET, so every
message between the hosts crosses a network stack). Lockstep equals the offline runner; the
recorder on either host gets every message; in realtime mode, losing the control host or the
link leaves the plant to its watchdog, and the run says so.
"""

import json
from pathlib import Path
import re
import subprocess
import time

import numpy as np
import pytest
import yaml

from absmc_analysis.bag_reader import read_bag, read_trace
from absmc_bringup import offline
from absmc_common import graph
from absmc_experiment.scenario import Scenario
from graph_helpers import subprocess_environment
from netns_hosts import leftovers, TwoHosts, unavailable

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
PER_SAMPLE_TOPICS = ('/clock', '/joint_states', '/motor_states', '/disturbances/true',
                     '/disturbances/estimate', '/reference',
                     '/motor_voltage_controller/commands',
                     '/motor_voltage_controller/diagnostics')
ENVIRONMENT = subprocess_environment()
# What run_experiment.sh --hosts sets for its nodes, for the tests' own probes.
PROBE_ENVIRONMENT = {**ENVIRONMENT, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
                     'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
# A ROS log line's wall time (s) and text.
LOG_LINE = re.compile(r'^\[\w+\] \[(\d+\.\d+)\] \[arm_sim\]: (.*)$')
ENGAGED = 'no valid command for longer than command_timeout'
RELEASED = 'watchdog released'
REALTIME_SAMPLES = 4000  # a 4 s realtime run: faults at sample 1000 or later

_REASON = unavailable()
_SKIP = pytest.mark.skipif(_REASON is not None, reason=f'no network namespaces: {_REASON}')
pytestmark = [pytest.mark.slow, _SKIP]


@pytest.fixture
def hosts():
    """Two fresh hosts; afterwards no namespace, veth or process of theirs is left."""
    with TwoHosts() as made:
        yield made
    assert leftovers() == []


def _scenario(tmp_path, duration):
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'paper_sim.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = duration
    document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    path = tmp_path / 'paper_sim_short.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


def _arguments(hosts, scenario, out, recorder, *options):
    spec = (f'plant={hosts.namespace["plant"]},control={hosts.namespace["control"]},'
            f'recorder={hosts.namespace[recorder]}')
    return ['bash', str(RUN), str(scenario), '--out', str(out), '--hosts', spec, *options]


def _graph_processes(out):
    result = subprocess.run(['pgrep', '-af', str(out / 'params.yaml')], capture_output=True,
                            text=True)
    return result.stdout.splitlines()


def _logs(out):
    return '\n'.join(f'--- {path.name}\n{path.read_text()[-3000:]}'
                     for path in sorted((out / 'logs').glob('*.log')))


def _counts(bag):
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {entry['topic_metadata']['name']: entry['message_count']
            for entry in info['topics_with_message_count']}


def _plant_log(out):
    """(wall time s, text) of each arm_sim log line."""
    lines = []
    for line in (out / 'logs' / 'arm_sim.log').read_text().splitlines():
        match = LOG_LINE.match(line.strip())
        if match:
            lines.append((float(match.group(1)), match.group(2)))
    return lines


def _completed(out):
    """Whether the plant ran the realtime run to its end."""
    log = (out / 'logs' / 'arm_sim.log').read_text()
    return f'run complete: {REALTIME_SAMPLES} samples' in log


def _watchdog_samples(out):
    """The plant's own count of samples stepped at 0 V, from its final loop statistics."""
    found = re.findall(r'watchdog_samples (\d+)', (out / 'logs' / 'arm_sim.log').read_text())
    assert found, _logs(out)
    return int(found[-1])


@pytest.mark.parametrize('recorder', ['plant', 'control'])
def test_lockstep_across_two_hosts_equals_offline(tmp_path, hosts, recorder):
    scenario = _scenario(tmp_path, 2.0)
    out = tmp_path / f'recorder_on_{recorder}'
    before = hosts.bytes_received('control')
    result = subprocess.run(_arguments(hosts, scenario, out, recorder), capture_output=True,
                            text=True, timeout=600, env=ENVIRONMENT)
    assert result.returncode == 0, result.stdout + result.stderr + _logs(out)
    assert _graph_processes(out) == []
    # The states crossed the link: 2000 JointState messages alone are over 100 kB.
    assert hosts.bytes_received('control') - before > 100_000
    counts = _counts(out / 'bag')
    for topic in PER_SAMPLE_TOPICS:
        assert counts.get(topic) == 2000, (topic, counts)
    trace = read_trace(out / 'bag')
    reference = offline.run(Scenario.load(str(scenario)))
    assert trace.time.size == 2000
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.estimated_disturbance, reference.estimated_disturbance,
                               rtol=0, atol=1e-9)
    freshness = json.loads((out / 'metrics.json').read_text())['command_freshness']
    assert freshness['fresh'] == freshness['samples'] == 1999, freshness


def test_a_discovery_server_connects_the_hosts(tmp_path, hosts):
    # The README's recipe for networks without multicast. This kernel has neither netfilter
    # nor tc actions to block multicast on the link (and turning the interfaces' multicast
    # flag off does not stop it: a run without the server still connected), so this shows
    # that discovery through the server works, not that multicast was absent.
    address = hosts.address['plant']
    server = hosts.popen('plant', ['fastdds', 'discovery', '--server-id', '0',
                                   '--udp-address', address, '--udp-port', '11811'],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         env=ENVIRONMENT)
    try:
        scenario = _scenario(tmp_path, 1.0)
        out = tmp_path / 'discovery_server'
        # Super clients: arm_sim counts the graph's subscribers before sample 0, which a
        # plain client of the server does not all see.
        environment = {**ENVIRONMENT, 'ROS_DISCOVERY_SERVER': f'{address}:11811',
                       'ROS_SUPER_CLIENT': 'TRUE'}
        result = subprocess.run(_arguments(hosts, scenario, out, 'control'),
                                capture_output=True, text=True, timeout=600,
                                env=environment)
        assert result.returncode == 0, result.stdout + result.stderr + _logs(out)
    finally:
        server.terminate()
    trace = read_trace(out / 'bag')
    reference = offline.run(Scenario.load(str(scenario)))
    assert trace.time.size == 1000
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)


def _realtime_run(tmp_path, hosts, name, disturb, recorder='plant'):
    """Start a 3 s realtime run across the hosts, call ``disturb()`` once the plant is at
    sample 1000 (seen from the plant's host), and return (exit code, stderr, out)."""
    scenario = _scenario(tmp_path, REALTIME_SAMPLES / 1000)
    out = tmp_path / name
    probe = hosts.clock_probe('plant', 1000, PROBE_ENVIRONMENT)
    process = subprocess.Popen(_arguments(hosts, scenario, out, recorder, '--mode',
                                          'realtime'),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=ENVIRONMENT)
    try:
        assert probe.stdout.readline().strip() == 'reached', 'no sample 1000'
        assert 'run complete' not in (out / 'logs' / 'arm_sim.log').read_text(), \
            'the run was over before the fault could be injected'
        disturb()
        _, err = process.communicate(timeout=300)
    finally:
        for started in (probe, process):
            if started.poll() is None:
                started.kill()
                started.communicate()
    assert _graph_processes(out) == []
    return process.returncode, err, out


def test_killing_the_control_host_leaves_the_plant_to_its_watchdog(tmp_path, hosts):
    def kill_control_host():
        assert hosts.pids('control'), 'no process on the control host'
        assert hosts.kill_all('control')

    code, err, out = _realtime_run(tmp_path, hosts, 'control_killed', kill_control_host)
    # The plant ran to its end at 0 V and the run is reported as not valid.
    assert code == 3, err + _logs(out)
    for node in ('ndo_observer', 'trajectory_gen', 'absmc_controller'):
        assert f'warning: {node} on host {hosts.namespace["control"]} exited early' in err
    assert 'the watchdog held 0 V' in err, err
    assert _completed(out), _logs(out)
    watchdog = [text for _, text in _plant_log(out) if ENGAGED in text or RELEASED in text
                or 'watchdog holds 0 V' in text]
    assert watchdog and RELEASED not in watchdog[-1], watchdog
    # From the last command on (plus the 50 ms timeout, at most 50 ticks, and slack) every
    # applied voltage is 0, over most of the run: the kill came at sample 1000 or later.
    data = read_bag(out / 'bag', [graph.TOPIC_COMMANDS, graph.TOPIC_MOTOR_STATES])
    last_command_ns = data[graph.TOPIC_COMMANDS].log_time_ns[-1]
    motor = data[graph.TOPIC_MOTOR_STATES]
    after = motor.log_time_ns > last_command_ns + 100_000_000
    assert after.sum() > 1000, after.sum()
    assert np.all(motor.fields['data'][after, 1] == 0.0)
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['validity']['ok'] is False
    assert metrics['plant_status']['watchdog_samples'] >= after.sum()


@pytest.mark.parametrize('recorder', ['plant', 'control'])
def test_a_half_second_partition_engages_and_releases_the_watchdog(tmp_path, hosts,
                                                                   recorder):
    window = {}

    def partition():
        window['down'] = time.time()
        hosts.set_link(False)
        time.sleep(0.5)  # the partition's length, the experiment itself
        hosts.set_link(True)
        window['up'] = time.time()
        assert hosts.link_is_up()

    code, err, out = _realtime_run(tmp_path, hosts, f'partition_{recorder}', partition,
                                   recorder)
    log = _plant_log(out)
    assert _completed(out), _logs(out)
    # Engaged during the partition (or already when it began: under load the watchdog also
    # holds now and then without a fault), released after the link came back. Not at a
    # fixed time into it: a loaded plant works off the commands already received first
    # (0.38 s of them in one run).
    changes = [(stamp, ENGAGED in text) for stamp, text in log
               if ENGAGED in text or RELEASED in text]
    before = [engaged for stamp, engaged in changes if stamp < window['down']]
    assert (before and before[-1]) or any(
        engaged for stamp, engaged in changes
        if window['down'] <= stamp <= window['up']), (window, log)
    assert any(not engaged for stamp, engaged in changes if stamp >= window['up']), \
        (window, log)
    assert _watchdog_samples(out) > 0
    # The bag is a complete rosbag2 file whichever host recorded it.
    data = read_bag(out / 'bag', [graph.TOPIC_JOINT_STATES])
    assert data.complete, data.warnings
    stamps = data[graph.TOPIC_JOINT_STATES].fields['stamp_ns']
    assert stamps[-1] == (REALTIME_SAMPLES - 1) * 1_000_000
    lost = REALTIME_SAMPLES - np.unique(stamps).size
    if lost:
        # Recorded across the link (or outrun by the load): the samples that the plant's
        # history (100 deep) could not resend after the partition are missing, and the run
        # says how many.
        assert f'the recording lost {lost} samples mid-run' in err, err
        assert code != 0, err
        return
    # The run reports it: not valid for the watchdog, metrics written from the bag.
    assert code == 3, err + _logs(out)
    # 'from the start' when, under load, the controller's second command came after
    # command_timeout (arm_sim's watchdog_from_start, even though commands followed).
    assert re.search(rf'the watchdog held 0 V (in \d+ of {REALTIME_SAMPLES} samples|from the '
                     'start)', err), err
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['validity']['ok'] is False
    assert metrics['plant_status']['watchdog_samples'] == _watchdog_samples(out)
    trace = read_trace(out / 'bag')
    assert trace.time.size + metrics.get('samples_lost', 0) == REALTIME_SAMPLES
    assert np.all(np.isfinite(trace.position))
