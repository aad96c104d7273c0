"""Fault injection for scripts/fault_suite.py: the faults, the marking of a run's processes,
the probe that waits for a sample (and publishes a stray command), the shortened scenario.

ROS-free: the probe runs rclpy in a child process. Imported by fault_suite.py (beside it).
"""

import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
SCENARIO = ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios' / 'paper_sim.yaml'
MARKER = 'ABSMC_FAULT_RUN'  # environment variable that every process of a run inherits

FAULTS = {  # fault: relative weight
    'none': 2, 'stray_empty': 1, 'stray_nan': 1, 'stray_huge': 1, 'stray_extra': 1.5,
    'kill9': 1.5, 'sigterm': 1.5, 'ctrl_c': 1, 'ctrl_c_metrics': 1, 'malformed': 1.5,
    'disk_full': 1, 'damaged_bag': 1,
}
STRAY = {'stray_empty': [], 'stray_nan': [math.nan], 'stray_huge': [1e12], 'stray_extra': [0.5]}
NODES = {'plant': 'lib/arm_sim/arm_sim_node', 'controller': 'lib/absmc_controller/',
         'observer': 'lib/ndo_observer/ndo_node', 'recorder': 'lib/absmc_bringup/recorder'}
# (section, key, value) or (section, None, None): the section removed
MALFORMED = [
    ('/**', 'joint_names', []),
    ('arm_sim', 'duration', 1.0e9),
    ('arm_sim', 'duration', 0.0),
    ('arm_sim', 'duration', -1.0),
    ('absmc_controller', None, None),
    ('arm_sim', 'disturbances', ['joint_1 d9 sine amplitude=4.0 omega=1.0']),
    ('arm_sim', 'disturbances', ['joint_7 d3 sine amplitude=4.0 omega=1.0']),
    ('arm_sim', 'disturbances', ['joint_1 d3 sine amplitude=abc omega=1.0']),
    ('arm_sim', 'initial_position', [0.5, 0.1]),
    ('ndo_observer', 'gain_d3', [500.0, 1.0]),
]


# --- processes ---------------------------------------------------------------------------
def marked_processes(marker):
    """Live (not zombie) processes whose environment holds ``MARKER=marker``.

    Returns
    -------
    list of (int, str)
        PID and command line of each.
    """
    needle = f'{MARKER}={marker}'.encode()
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z':
                continue
            if needle not in (entry / 'environ').read_bytes().split(b'\0'):
                continue
            command = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode(
                errors='replace').strip()
        except (OSError, IndexError):  # gone meanwhile, or not ours to read
            continue
        found.append((int(entry.name), command))
    return found


def kill_marked(marker):
    """SIGKILL every process of the run (the suite's own clean-up, after the verdict)."""
    for pid, _ in marked_processes(marker):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def signal_group(process, signum):
    try:
        os.killpg(process.pid, signum)
    except OSError:
        pass


# --- probes (run as child processes, so that the suite itself stays ROS-free) -----------
PROBE = """
import json, sys, time
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from absmc_common import graph
from absmc_common.cdr import ClockDecoder
from absmc_ros.ros_messages import GRAPH_QOS

sample, data = int(sys.argv[1]), json.loads(sys.argv[2])
rclpy.init()
node = rclpy.create_node('fault_probe')
decoder, latest = ClockDecoder(), [-1]
def on_clock(raw):
    latest[0] = max(latest[0], decoder.decode(raw))
node.create_subscription(Clock, graph.TOPIC_CLOCK, on_clock, GRAPH_QOS, raw=True)
publisher = None
if data is not None:
    publisher = node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)
executor = EventsExecutor()
executor.add_node(node)
deadline = time.monotonic() + float(sys.argv[3])
while latest[0] < sample * 1_000_000 or (
        publisher is not None and publisher.get_subscription_count() == 0):
    if time.monotonic() > deadline:
        sys.exit(1)
    executor.spin_once(timeout_sec=0.005)
if publisher is not None:
    publisher.publish(Float64MultiArray(data=data))
    print(f'probe: published {data} at sample {latest[0] // 1_000_000}', flush=True)
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
else:
    print(f'probe: sample {latest[0] // 1_000_000} reached', flush=True)
"""


def probe(environment, sample, data, timeout):
    """Wait (in the run's domain) until ``sample``, then publish ``data`` (None: nothing).

    Returns whether the sample was reached (and the message published).
    """
    try:
        result = subprocess.run([sys.executable, '-c', PROBE, str(sample), json.dumps(data),
                                 str(timeout)], env=environment, capture_output=True,
                                text=True, timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        return False
    return result.returncode == 0


# --- scenarios ----------------------------------------------------------------------------
def short_scenario(path, duration, malformed=None):
    """A copy of paper_sim simulating ``duration`` s (evaluation from its middle)."""
    import yaml
    document = yaml.safe_load(SCENARIO.read_text())
    document['arm_sim']['ros__parameters']['duration'] = duration
    document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    if malformed is not None:
        section, key, value = malformed
        if key is None:
            del document[section]
        else:
            document[section]['ros__parameters'][key] = value
    path.write_text(yaml.safe_dump(document))
    return path
