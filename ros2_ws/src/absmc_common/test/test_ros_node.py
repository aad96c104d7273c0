"""The process-level helpers every node's main() uses."""

import signal
import subprocess
import sys
import time

# The stack of a process that sits in a C call (time.sleep here, an executor's wait in a
# node): what scripts/run_experiment.sh leaves in the log of a node it has to kill.
HANGING = """
import sys, time
from absmc_common.ros_node import enable_stack_dumps
enable_stack_dumps()
print('ready', flush=True)
def wait_in_c():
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
