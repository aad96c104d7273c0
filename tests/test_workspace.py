"""The colcon workspace skeleton: ament_python packages, their entry points and data files."""

import ast
import configparser
import os
from pathlib import Path

from catkin_pkg.package import parse_package
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
INSTALL = ROOT / 'ros2_ws' / 'install'

ENTRY_POINTS = {
    'absmc_common': {},
    'arm_sim': {'arm_sim_node': 'arm_sim.arm_sim_node:main'},
    'ndo_observer': {'ndo_node': 'ndo_observer.ndo_node:main'},
    'trajectory_gen': {'trajectory_node': 'trajectory_gen.trajectory_node:main'},
    'absmc_controller': {'controller_node': 'absmc_controller.controller_node:main'},
    'absmc_bringup': {'offline': 'absmc_bringup.entry_points:offline',
                      'recorder': 'absmc_bringup.recorder_node:main'},
    'absmc_analysis': {},
    'absmc_experiment': {},
    'dual_arm_description': {},
    'absmc_ros': {},
}


def _console_scripts(setup_py):
    """console_scripts of a setup.py, read from its literal entry_points argument."""
    for node in ast.walk(ast.parse(setup_py.read_text())):
        if isinstance(node, ast.keyword) and node.arg == 'entry_points':
            scripts = ast.literal_eval(node.value).get('console_scripts', [])
            return dict(tuple(part.strip() for part in s.split('=')) for s in scripts)
    return {}


def test_package_set():
    assert sorted(p.name for p in SRC.iterdir() if (p / 'package.xml').exists()) == sorted(
        ENTRY_POINTS)


@pytest.mark.parametrize('name', sorted(ENTRY_POINTS))
def test_package_skeleton(name):
    root = SRC / name
    package = parse_package(str(root / 'package.xml'))
    assert package.name == name and package.package_format == 3
    assert package.get_build_type() == 'ament_python'
    assert package.licenses == ['Apache-2.0']
    exec_depends = {d.name for d in package.exec_depends}
    if name != 'absmc_common':
        assert 'absmc_common' in exec_depends
    if name == 'absmc_bringup':
        assert set(ENTRY_POINTS) - {name} <= exec_depends
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(root / 'setup.cfg')
    assert cfg['develop']['script_dir'] == '$base/lib/' + name
    assert cfg['install']['install_scripts'] == '$base/lib/' + name
    assert (root / 'resource' / name).is_file()
    assert (root / name / '__init__.py').is_file()
    scripts = _console_scripts(root / 'setup.py')
    # The graph's executables are fixed; others may be added, each pointing at a main().
    assert ENTRY_POINTS[name].items() <= scripts.items()
    for target in scripts.values():
        module, function = target.split(':')
        source = root / (module.replace('.', '/') + '.py')
        assert source.is_file(), f'{target}: no {source}'
        assert f'def {function}(' in source.read_text(), f'{target}: no {function}()'


@pytest.mark.skipif(not (INSTALL / 'setup.bash').exists(),
                    reason='workspace not built (bash scripts/setup.sh)')
def test_installed_layout():
    for name, scripts in ENTRY_POINTS.items():
        marker = INSTALL / name / 'share' / 'ament_index' / 'resource_index' / 'packages' / name
        assert marker.exists(), marker
        for script in scripts:
            path = INSTALL / name / 'lib' / name / script
            assert os.access(path, os.X_OK), path
    installed = INSTALL / 'absmc_bringup' / 'share' / 'absmc_bringup' / 'scenarios'
    sources = sorted(p.name for p in (SRC / 'absmc_bringup' / 'scenarios').glob('*.yaml'))
    assert sorted(p.name for p in installed.glob('*.yaml')) == sources
