"""Nodes started with `ros2 run` refuse bad parameters at start-up, naming them."""

import os
import subprocess

import pytest

from graph_helpers import isolate_ros_domain

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

isolate_ros_domain()

CASES = [
    ('absmc_controller', 'controller_node', ['-p', 'absmc.k1:=[-1.0]'],
     'absmc.k1 = [-1.0] is out of range'),
    ('absmc_controller', 'controller_node', ['-p', 'controller_type:=lqr'],
     "unknown value 'lqr'"),
    ('ndo_observer', 'ndo_node', ['-p', 'no_such_gain:=1.0'],
     "unknown parameter 'no_such_gain'"),
    ('arm_sim', 'arm_sim_node', ['-p', 'sample_period:=-0.001'],
     'sample_period = -0.001 is out of range'),
    ('arm_sim', 'arm_sim_node', ['-p', "disturbances:=['joint_9 d3 sine amplitude=1 omega=1']"],
     "unknown joint 'joint_9'"),
    ('trajectory_gen', 'trajectory_node', ['-p', 'sine.omega:=[-1.0]'],
     'sine.omega = [-1.0] is out of range'),
]


@pytest.mark.parametrize('package,executable,arguments,message', CASES)
def test_bad_parameter_is_refused_at_start_up(package, executable, arguments, message):
    result = subprocess.run(
        ['ros2', 'run', package, executable, '--ros-args', *arguments],
        capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert 'Traceback' not in result.stderr
