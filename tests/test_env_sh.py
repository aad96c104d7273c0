"""scripts/env.sh, sourced by bash the way developers and scripts/test.sh use it."""

import os
from pathlib import Path
import subprocess

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV_SH = ROOT / 'scripts' / 'env.sh'
FALLBACK_DIR = ROOT / 'scripts' / 'ros2cli_fallback'
BUILT = (ROOT / 'ros2_ws' / 'install' / 'setup.bash').exists()
needs_build = pytest.mark.skipif(not BUILT, reason='workspace not built (bash scripts/setup.sh)')


def bash(script, **env):
    full_env = {k: v for k, v in os.environ.items()
                if k not in ('ROS_DOMAIN_ID', 'RMW_IMPLEMENTATION',
                             'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    full_env.update(env)
    return subprocess.run(['bash', '-c', script], cwd=ROOT, env=full_env, capture_output=True,
                          text=True, timeout=60)


def test_error_returns_without_leaving_the_shell():
    result = bash('set -u; source scripts/env.sh; echo "rc=$?"; echo alive',
                  ABSMC_VENV='/nonexistent-venv')
    assert result.stdout.split() == ['rc=1', 'alive'], result.stderr
    assert 'setup.sh' in result.stderr


def test_refuses_to_run_unsourced():
    result = subprocess.run(['bash', str(ENV_SH)], capture_output=True, text=True, timeout=60)
    assert result.returncode != 0 and 'sourced' in result.stderr


@needs_build
def test_defaults_and_fallback_ros2():
    result = bash('set -euo pipefail; source scripts/env.sh; source scripts/env.sh; '
                  'echo "$ROS_DOMAIN_ID $RMW_IMPLEMENTATION $ROS_AUTOMATIC_DISCOVERY_RANGE"; '
                  'type -P ros2; echo "$PATH"; python -c "import rclpy"')
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == '42 rmw_fastrtps_cpp LOCALHOST'
    assert lines[1] == str(FALLBACK_DIR / 'ros2')
    assert lines[2].split(':').count(str(FALLBACK_DIR)) == 1


@needs_build
def test_user_values_and_real_ros2_win(tmp_path):
    real = tmp_path / 'ros2'
    real.write_text('#!/bin/sh\necho real\n')
    real.chmod(0o755)
    result = bash('source scripts/env.sh; echo "$ROS_DOMAIN_ID $RMW_IMPLEMENTATION"; '
                  'type -P ros2; echo "$PATH"',
                  PATH='{}:{}:{}'.format(tmp_path, FALLBACK_DIR, os.environ['PATH']),
                  ROS_DOMAIN_ID='7', RMW_IMPLEMENTATION='rmw_cyclonedds_cpp')
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == '7 rmw_cyclonedds_cpp'
    assert lines[1] == str(real)
    assert str(FALLBACK_DIR) not in lines[2].split(':')
