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
CHILD = """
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


def import_without_rclpy(names):
    return subprocess.run([sys.executable, '-c', CHILD, *names], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


@pytest.mark.parametrize('package', ['absmc_common', 'dual_arm_description', 'absmc_experiment',
                                     'absmc_analysis'])
def test_every_module_imports_without_rclpy(package):
    names = modules(package)
    assert len(names) > 2
    result = import_without_rclpy(names)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == f'imported {len(names)}'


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
