"""The process-level helpers every node's main() uses."""

import ctypes
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from absmc_ros.ros_node import StopRequest

# The stack of a process that sits in a C call (time.sleep here, an executor's wait in a
# node): what scripts/run_experiment.sh leaves in the log of a node it has to kill.
HANGING = """
import sys, time
from absmc_ros.ros_node import enable_stack_dumps
enable_stack_dumps()
def wait_in_c():
    print('ready', flush=True)
    time.sleep(60)
wait_in_c()
"""


def test_sigusr1_prints_the_stack_and_the_process_goes_on():
    process = subprocess.Popen([sys.executable, '-c', HANGING], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline() == 'ready\n'
        process.send_signal(signal.SIGUSR1)
        time.sleep(0.5)
        assert process.poll() is None, 'SIGUSR1 ended the process'
        process.send_signal(signal.SIGKILL)
        _, err = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    assert 'Current thread' in err and 'in wait_in_c' in err, err


# A node that is inside a callback, about to publish, nearly all the time.
BUSY_PUBLISHER = """
import sys, time
from std_msgs.msg import Float64MultiArray
from rclpy.node import Node
from absmc_ros.ros_node import run_nodes

class Busy(Node):
    def __init__(self):
        super().__init__('busy_publisher')
        self.publisher = self.create_publisher(Float64MultiArray, 'busy', 10)
        self.create_timer(0.001, self.tick)
        print('ready', flush=True)

    def tick(self):
        begin = time.perf_counter()
        while time.perf_counter() - begin < 0.002:
            pass
        self.publisher.publish(Float64MultiArray(data=[1.0]))

sys.exit(run_nodes([Busy], ['--ros-args', '-r', '__node:=busy_publisher']))
"""


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_nodes_between_callbacks(signum):
    for _ in range(3):
        process = subprocess.Popen([sys.executable, '-c', BUSY_PUBLISHER],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   env={**os.environ, 'ROS_DOMAIN_ID': '97'})
        try:
            assert process.stdout.readline() == 'ready\n'
            time.sleep(0.3)
            process.send_signal(signum)
            _, err = process.communicate(timeout=20)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 0, err
        assert 'Traceback' not in err and 'Exception' not in err, err


def test_stop_request_records_signals_and_gives_them_back():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    stop = StopRequest().install()
    try:
        assert not stop.requested
        signal.raise_signal(signal.SIGTERM)
        assert stop.requested and stop.signal == signal.SIGTERM and not stop.immediate
        signal.raise_signal(signal.SIGINT)
        assert stop.immediate and stop.signal == signal.SIGINT
    finally:
        stop.restore()
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


# A busy loop node (a container's plant: its callbacks are always due) and a node that
# drains for 0.3 s after a stop request, then reports in finish(); exit code from finish.
DRAINING = BUSY_PUBLISHER.replace('sys.exit(', '# ') + """
class Drainer(Node):
    def __init__(self):
        super().__init__('drainer')
        self.drained_at = None
        self.ticks_at_stop = None

    def draining(self, stop):
        if self.ticks_at_stop is None:
            self.ticks_at_stop = busy.ticks
        if time.monotonic() < stop.time + 0.3:
            return True
        self.drained_at = self.drained_at or time.monotonic() - stop.time
        return False

    def finish(self, code):
        print(f'drained {self.drained_at:.2f} s; loop ticks while draining '
              f'{busy.ticks - self.ticks_at_stop}; code {code}', flush=True)
        return 7

class CountingBusy(Busy):
    def tick(self):
        self.ticks = getattr(self, 'ticks', 0) + 1
        super().tick()

def make_busy():
    global busy
    busy = CountingBusy()
    return busy

sys.exit(run_nodes([make_busy, Drainer], [], label='draining'))
"""


def test_after_a_stop_only_the_draining_nodes_spin_then_finish_gives_the_code():
    process = subprocess.Popen([sys.executable, '-c', DRAINING], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True,
                               env={**os.environ, 'ROS_DOMAIN_ID': '97'})
    try:
        assert process.stdout.readline() == 'ready\n'
        time.sleep(0.3)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=20)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 7, out + err
    match = re.search(r'drained (\S+) s; loop ticks while draining (\d+); code (\d+)', out)
    assert match, out
    drained, ticks, code = float(match[1]), int(match[2]), int(match[3])
    assert 0.3 <= drained < 5.0 and code == 0, out
    # The check that starts the drain may run one last tick of the loop, no more.
    assert ticks <= 1, out


def _parent_death_signal():
    value = ctypes.c_int(-1)
    assert ctypes.CDLL(None, use_errno=True).prctl(2, ctypes.byref(value), 0, 0, 0) == 0
    return value.value  # PR_GET_PDEATHSIG


def test_a_start_up_error_is_one_line_and_leaves_the_caller_as_it_was(capsys):
    from absmc_common.errors import AbsmcError
    from absmc_ros.ros_node import run_nodes

    def refused():
        raise AbsmcError('bad value 3: expected 1 or 2')
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert _parent_death_signal() == 0
    code = run_nodes([refused], [], label='refused')
    assert code == 2
    assert capsys.readouterr().err == 'refused: error: bad value 3: expected 1 or 2\n'
    # A main() called in a test's process gives back the signal handlers and the parent
    # death signal it set.
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert _parent_death_signal() == 0
