"""The fallback `ros2` (scripts/ros2cli_fallback/ros2) against a throw-away ament prefix."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

ROOT = Path(__file__).resolve().parents[1]
FALLBACK = ROOT / 'scripts' / 'ros2cli_fallback' / 'ros2'
PKG = 'demo_pkg'
TIMEOUT = 30


def _script(path, body):
    path.write_text('#!/bin/sh\n' + body)
    path.chmod(0o755)


@pytest.fixture
def prefix(tmp_path):
    """Ament prefix holding one package with a few lib/<pkg> executables."""
    root = tmp_path / 'prefix'
    marker = root / 'share' / 'ament_index' / 'resource_index' / 'packages' / PKG
    marker.parent.mkdir(parents=True)
    marker.touch()
    lib = root / 'lib' / PKG
    lib.mkdir(parents=True)
    _script(lib / 'echo_args', 'for a in "$@"; do echo "ARG:$a"; done\nexit 3\n')
    _script(lib / 'echo_env', 'echo "ENV:$ABSMC_PREFIX_TEST"\n')
    _script(lib / 'self_kill', 'kill -KILL $$\n')
    # Writes $1 when SIGTERM arrives, after announcing itself in $2.
    _script(lib / 'trap_term', 'trap \'echo term > "$1"; exit 0\' TERM\n'
                               'echo ready > "$2"\n'
                               'while :; do sleep 0.05; done\n')
    _script(lib / 'sleeper', 'exec sleep 30\n')
    (lib / 'not_executable').write_text('#!/bin/sh\n')
    return root


def _env(prefix):
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = str(prefix)
    return env


def ros2(prefix, *args):
    return subprocess.run([sys.executable, str(FALLBACK), *args], env=_env(prefix),
                          capture_output=True, text=True, timeout=TIMEOUT)


def test_unknown_package(prefix):
    result = ros2(prefix, 'run', 'no_such_pkg', 'echo_args')
    assert result.returncode == 1
    assert result.stderr.strip() == "Package 'no_such_pkg' not found"


def test_unknown_package_without_ament_prefix_path(prefix):
    env = _env(prefix)
    del env['AMENT_PREFIX_PATH']
    result = subprocess.run([sys.executable, str(FALLBACK), 'run', PKG, 'echo_args'], env=env,
                            capture_output=True, text=True, timeout=TIMEOUT)
    assert result.returncode == 1
    assert result.stderr.strip() == "Package '{}' not found".format(PKG)


@pytest.mark.parametrize('executable', ['no_such_exe', 'not_executable'])
def test_unknown_executable(prefix, executable):
    result = ros2(prefix, 'run', PKG, executable)
    assert result.returncode == 1
    assert result.stderr.strip() == 'No executable found'


def test_arguments_pass_through_and_exit_code(prefix):
    args = ['--ros-args', '-p', 'rate:=2.0', '-r', '__node:=x', 'two words', '-h', '--prefix']
    result = ros2(prefix, 'run', PKG, 'echo_args', *args)
    assert result.returncode == 3
    lines = result.stdout.splitlines()
    assert lines[:-1] == ['ARG:' + a for a in args]
    assert lines[-1] == '[ros2run]: Process exited with failure 3'


def test_prefix_option(prefix):
    result = ros2(prefix, 'run', '--prefix', 'env ABSMC_PREFIX_TEST=prefixed', PKG, 'echo_env')
    assert result.returncode == 0, result.stderr
    assert result.stdout == 'ENV:prefixed\n'


def test_child_killed_by_signal(prefix):
    result = ros2(prefix, 'run', PKG, 'self_kill')
    # ros2run returns -9 and ros2 passes it to sys.exit: status 256 - 9.
    assert result.returncode == 256 - signal.SIGKILL
    assert result.stdout.splitlines()[-1] == '[ros2run]: ' + signal.strsignal(signal.SIGKILL)


def test_sigterm_is_forwarded(prefix, tmp_path):
    term_file, ready_file = tmp_path / 'term', tmp_path / 'ready'
    proc = subprocess.Popen(
        [sys.executable, str(FALLBACK), 'run', PKG, 'trap_term', str(term_file),
         str(ready_file)],
        env=_env(prefix), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + TIMEOUT
        while not ready_file.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, 'child never started'
            time.sleep(0.02)
        # Only the fallback gets the signal; the child can see it only if it is forwarded.
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=TIMEOUT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert term_file.read_text() == 'term\n'
    assert proc.returncode == 0, err
    assert '[ros2run]: Received signal:  Terminated' in out


# The fallback with Popen patched to deliver SIGTERM to the fallback itself just before the
# child starts: the narrowest window, which a real signal can hit only by chance.
SIGNAL_BEFORE_CHILD = """
import importlib.machinery, os, signal, subprocess, sys
fallback = importlib.machinery.SourceFileLoader('fallback', sys.argv[1]).load_module()
real_popen = subprocess.Popen
def popen(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGTERM)
    return real_popen(*args, **kwargs)
fallback.subprocess.Popen = popen
sys.exit(fallback.main(['run', sys.argv[2], 'sleeper']))
"""


def test_a_signal_before_the_child_starts_reaches_the_child(prefix):
    result = subprocess.run([sys.executable, '-c', SIGNAL_BEFORE_CHILD, str(FALLBACK), PKG],
                            env=_env(prefix), capture_output=True, text=True,
                            timeout=TIMEOUT)
    # the child (sleep 30) was terminated at once instead of outliving the request
    assert result.returncode == 256 - signal.SIGTERM, result
    assert '[ros2run]: Received signal:  Terminated' in result.stdout


def test_pkg_verbs(prefix):
    listed = ros2(prefix, 'pkg', 'list')
    assert listed.returncode == 0 and listed.stdout.split() == [PKG]
    exes = ros2(prefix, 'pkg', 'executables', PKG)
    assert exes.returncode == 0
    names = ('echo_args', 'echo_env', 'self_kill', 'sleeper', 'trap_term')
    assert exes.stdout.splitlines() == ['{} {}'.format(PKG, e) for e in names]
    found = ros2(prefix, 'pkg', 'prefix', PKG)
    assert found.returncode == 0 and found.stdout.strip() == str(prefix)
    missing = ros2(prefix, 'pkg', 'executables', 'no_such_pkg')
    assert missing.returncode == 1
    assert missing.stderr.strip() == "Package 'no_such_pkg' not found"


def test_help_and_unsupported_verb(prefix):
    assert ros2(prefix, '--help').returncode == 0
    run_help = ros2(prefix, 'run', '--help')
    assert run_help.returncode == 0 and 'usage: ros2 run' in run_help.stdout
    unsupported = ros2(prefix, 'launch', 'demo_pkg', 'x.launch.py')
    assert unsupported.returncode == 2
    assert len(unsupported.stderr.splitlines()) == 1
    assert 'run' in unsupported.stderr and 'docker/Dockerfile' in unsupported.stderr
    # a verb it has, with a sub-verb it has not: one line naming the sub-verbs it has
    sub_verb = ros2(prefix, 'topic', 'pub', '/x', 'std_msgs/msg/String')
    assert sub_verb.returncode == 2
    assert sub_verb.stderr.splitlines() == [
        "ros2: 'topic pub' is not provided by this project's fallback ros2, which implements "
        'only: list, info, echo, hz. For the full ROS 2 CLI use the Docker image '
        '(docker/Dockerfile), or install ros2cli and source it before scripts/env.sh.']
