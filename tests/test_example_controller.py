"""The example controller package end to end, as a user would use it (issue 14).

examples/example_controller is built with colcon in a temporary workspace overlaid on the
project's; its own tests pass there, and its controller runs offline and through the
lockstep graph, with the same result, without any edit to the project's packages.
"""

import json
from pathlib import Path
import shutil
import subprocess

import numpy as np
import pytest

from graph_helpers import subprocess_environment

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / 'examples' / 'example_controller'
RUN = ROOT / 'scripts' / 'run_experiment.sh'


def _short_paper_sim(path):
    """paper_sim for 3 s with the window from 1 s (the whole run is the test's, not a figure)."""
    text = (ROOT / 'ros2_ws/src/absmc_bringup/scenarios/paper_sim.yaml').read_text()
    text = text.replace('duration: 20.0', 'duration: 3.0')
    text = text.replace('evaluation_start: 5.0', 'evaluation_start: 1.0')
    path.write_text(text)
    return path


def test_the_example_package_adds_a_controller_in_an_overlay(tmp_path):
    workspace = tmp_path / 'ws'
    shutil.copytree(EXAMPLE, workspace / 'src' / 'example_controller')
    environment = subprocess_environment()
    build = subprocess.run(
        ['colcon', '--log-base', 'log', 'build', '--base-paths', 'src'], cwd=workspace,
        capture_output=True, text=True, timeout=300, env=environment)
    assert build.returncode == 0, build.stdout + build.stderr
    scenario = _short_paper_sim(tmp_path / 'short_paper_sim.yaml')
    script = (
        'set -e; source install/setup.bash; '
        'python -m pytest -q -p no:cacheprovider src/example_controller/test; '
        f'ros2 run absmc_bringup offline --scenario {scenario} --controller example_p '
        f'--out {tmp_path / "offline"}; '
        f'bash {RUN} {scenario} --controller example_p --out {tmp_path / "graph"}')
    result = subprocess.run(['bash', '-c', script], cwd=workspace, capture_output=True,
                            text=True, timeout=600, env=environment)
    assert result.returncode == 0, result.stdout + result.stderr
    assert '2 passed' in result.stdout
    offline = json.loads((tmp_path / 'offline' / 'metrics.json').read_text())
    graph = json.loads((tmp_path / 'graph' / 'metrics.json').read_text())
    assert offline['controller'] == graph['controller'] == 'example_p'
    for key in ('max_error', 'rms_error', 'tv_u_per_s', 'max_abs_u'):
        np.testing.assert_allclose(graph['per_joint']['joint_1'][key],
                                   offline['per_joint']['joint_1'][key], rtol=1e-9)
