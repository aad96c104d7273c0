"""The ROS-free packages work without rclpy.

absmc_common (the ROS-free core; its ROS side is absmc_ros), dual_arm_description (the
robot), absmc_experiment (scenarios, realism) and absmc_analysis (metrics, bags, reports) are
used on machines without a ROS client library: every module of each is imported, and a
scenario is loaded and its cores built, in a fresh interpreter where a ``sys.meta_path``
finder makes ``rclpy`` unimportable. absmc_experiment imports rclpy nowhere, not even inside
a function.
"""

import ast
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'

# Run in the child: block rclpy, check the block holds, import the modules named in argv,
# then use the vocabulary once.
NO_RCLPY = """
import importlib
import importlib.abc
import sys


class NoRclpy(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] == 'rclpy':
            raise ImportError(f'{name} is unimportable here (a ROS-free import was expected)')
        return None


sys.meta_path.insert(0, NoRclpy())
try:
    import rclpy  # noqa: F401
except ImportError:
    pass
else:
    raise SystemExit('the finder let rclpy through')
"""
CHILD = NO_RCLPY + """
for name in sys.argv[1:]:
    importlib.import_module(name)
from absmc_experiment.scenario import Scenario
Scenario.load('paper_sim').check_cores()
assert 'rclpy' not in sys.modules
print('imported', len(sys.argv) - 1)
"""


def modules(package):
    """Dotted names of every module of a package (``__init__`` as the package itself)."""
    folder = SRC / package / package
    return sorted(package if path.stem == '__init__' else f'{package}.{path.stem}'
                  for path in folder.glob('*.py'))


# The run evaluation, once: a one-joint trace with a constant error of 0.1 rad, a 250 Hz
# command and a realism document, through the one metrics-document builder.
EVALUATE = NO_RCLPY + """
import numpy as np
from absmc_experiment.document import metrics_document
from absmc_experiment.metrics import Trace
k = 400
trace = Trace(time=np.arange(k) * 1e-3, joint_names=['joint_1'], position=np.full((k, 1), 0.1),
              velocity=np.zeros((k, 1)), current=np.zeros((k, 1)),
              reference=np.zeros((k, 4, 1)),
              command=np.cos(0.5 * np.pi * np.arange(k)).reshape(k, 1),
              true_disturbance=np.zeros((k, 2, 1)), scenario='s', controller='absmc')
document = metrics_document(trace, 0.1, 1e-3, 's', 'offline', realism={'profile': 'p'})
joint = document['per_joint']['joint_1']
assert abs(joint['rms_error'] - 0.1) < 1e-12, joint
assert joint['u_power_share_above_50hz'] > 0.99, joint
assert document['realism'] == {'profile': 'p'}, document['realism']
assert 'rclpy' not in sys.modules
print('not loaded', [name for name in sys.argv[1:] if name not in sys.modules])
"""
# Modules that evaluate a run, loaded by that evaluation (issue 10: moved from absmc_analysis
# below it).
VOCABULARY = ['absmc_experiment.box_forces', 'absmc_experiment.document',
              'absmc_experiment.errors', 'absmc_experiment.metrics',
              'absmc_experiment.realism_signals']


def import_without_rclpy(names, code=CHILD):
    return subprocess.run([sys.executable, '-c', code, *names], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


@pytest.mark.parametrize('package', ['absmc_common', 'dual_arm_description', 'absmc_experiment',
                                     'absmc_analysis'])
def test_every_module_imports_without_rclpy(package):
    names = modules(package)
    assert len(names) > 2
    result = import_without_rclpy(names)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == f'imported {len(names)}'


def test_the_trace_metrics_and_document_evaluate_a_run_without_rclpy():
    result = import_without_rclpy(VOCABULARY, EVALUATE)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == 'not loaded []'


def test_the_check_fails_on_a_module_that_needs_rclpy():
    result = import_without_rclpy(['absmc_ros.ros_node'])
    assert result.returncode != 0
    assert 'rclpy is unimportable here' in result.stderr


def test_absmc_experiment_never_imports_rclpy():
    found = []
    for path in sorted((SRC / 'absmc_experiment').rglob('*.py')):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            found += [f'{path.relative_to(ROOT)}:{node.lineno}: {name}' for name in names
                      if name.split('.')[0] == 'rclpy']
    assert found == []
