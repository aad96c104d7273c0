"""Ctrl-C at random moments: does scripts/run_experiment.sh always stop the whole graph?

Starts paper_sim through the graph again and again (layout picked at random), sends the
script SIGINT after a random delay (start-up included), and prints per run the delay, how
long the script took to exit, its exit code and how many of the run's processes were still
running after it exited. A run is marked BAD (and its stderr printed) when the exit code
is not 130, a node had to be killed, or a process was left behind::

    source scripts/env.sh && python scripts/stress_stop.py --runs 16 --seed 11

Each run's logs stay in OUT/<n>/logs (default OUT: a new temporary folder). Exit code 1
if any run was BAD.
"""

import argparse
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'


def left_behind(out):
    """Command lines of processes still running with this run's parameter file."""
    found = subprocess.run(['pgrep', '-af', str(out / 'params.yaml')], capture_output=True,
                           text=True)
    return found.stdout.splitlines()


def one_run(out, layout, delay, environment):
    process = subprocess.Popen(['bash', str(RUN), 'paper_sim', '--layout', layout, '--out',
                                str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=environment)
    time.sleep(delay)
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    return process.returncode, time.monotonic() - sent, left_behind(out), err


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--runs', type=int, default=16)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--max-delay', type=float, default=8.0,
                        help='longest wait before SIGINT, s (default 8)')
    parser.add_argument('--out', type=Path, default=None)
    options = parser.parse_args(argv)
    if options.runs < 1 or not options.max_delay > 0.5:
        parser.error(f'expected --runs >= 1 and --max-delay > 0.5 s, got {options.runs} '
                     f'and {options.max_delay}')
    out = options.out or Path(tempfile.mkdtemp(prefix='stress_stop_'))
    random.seed(options.seed)
    # a domain of its own, as the tests' subprocess graphs have
    environment = {**os.environ, 'ROS_DOMAIN_ID': str(200 + os.getpid() % 30)}
    bad = 0
    for index in range(options.runs):
        layout = random.choice(['processes', 'container'])
        delay = random.uniform(0.5, options.max_delay)
        code, took, left, err = one_run(out / str(index), layout, delay, environment)
        failed = code != 130 or 'did not stop' in err or left
        bad += bool(failed)
        print(f'{index:3d} {layout:9s} SIGINT after {delay:4.1f} s: exit {code} in '
              f'{took:4.1f} s, {len(left)} left' + (' BAD\n' + err if failed else ''),
              flush=True)
    print(f'{options.runs - bad} of {options.runs} runs stopped cleanly; logs in {out}')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
