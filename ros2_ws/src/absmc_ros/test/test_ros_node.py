"""The process-level helpers every node's main() uses."""

import os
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
