"""Every package declares what it imports, and the project's packages depend one way only.

Each Python file of a package under ``ros2_ws/src`` or ``examples`` (its modules and its
``test/`` files, not ``setup.py``) is parsed; every absolute import, at module level or
inside a function, names a top-level module. The standard library
(``sys.stdlib_module_names``), the package itself and a file beside the importing one (a
test helper) need nothing; a project package is its own dependency key; any other module
must be in :data:`MODULE_KEYS`. A module's import must be an ``<exec_depend>`` or
``<depend>`` of the package, a test file's may also be a ``<test_depend>``. The dependencies
among the project's packages (any kind) must form no cycle: colcon orders the build by them,
and a cycle hidden behind local imports is one all the same.
"""

import ast
from pathlib import Path
import sys

from catkin_pkg.package import parse_package
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
EXAMPLES = ROOT / 'examples'

# Top-level module -> dependency key: ROS packages by their own name, Debian-packaged Python
# libraries by their rosdep key, PyPI-only ones by rosdep's pip convention (python3-<PyPI
# name>-pip). The set-up installs all of them from requirements.txt, not through rosdep.
MODULE_KEYS = {
    'ament_index_python': 'ament_index_python',
    'builtin_interfaces': 'builtin_interfaces',
    'geometry_msgs': 'geometry_msgs',
    'rcl_interfaces': 'rcl_interfaces',
    'rclpy': 'rclpy',
    'rosgraph_msgs': 'rosgraph_msgs',
    'sensor_msgs': 'sensor_msgs',
    'std_msgs': 'std_msgs',
    'matplotlib': 'python3-matplotlib',
    'numpy': 'python3-numpy',
    'pytest': 'python3-pytest',
    'yaml': 'python3-yaml',
    'dask': 'python3-dask-pip',
    'foxglove': 'python3-foxglove-sdk-pip',
    'mcap': 'python3-mcap-pip',
    'mcap_ros2': 'python3-mcap-ros2-support-pip',
    'optuna': 'python3-optuna-pip',
    'pybullet': 'python3-pybullet-pip',
    'rosbags': 'python3-rosbags-pip',
}

# (package, module) imported by a test from a file that the test itself writes.
GENERATED_MODULES = {('absmc_controller', 'demo_plugins')}


def packages(src):
    """``{name: folder}`` of the packages under ``src`` (each with a package.xml)."""
    return {parse_package(str(path)).name: path.parent
            for path in sorted(src.glob('*/package.xml'))}


def imports(path):
    """``[(line, dotted name)]`` of every absolute import in the file, nested ones too."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            found.append((node.lineno, node.module))
    return sorted(found)


def sources(folder):
    """``(path, is_test)`` of the package's Python files but setup.py, sorted."""
    for path in sorted(folder.rglob('*.py')):
        relative = path.relative_to(folder)
        if relative.as_posix() == 'setup.py' or '__pycache__' in relative.parts:
            continue
        yield path, relative.parts[0] == 'test'


def required_key(module, importer, own, project):
    """The dependency key an import of top-level ``module`` needs, or None if it needs none.

    Raises
    ------
    KeyError
        For a third-party module that :data:`MODULE_KEYS` does not map.
    """
    if module in sys.stdlib_module_names or module == own:
        return None
    if (importer.parent / f'{module}.py').is_file() or (importer.parent / module).is_dir():
        return None
    if (own, module) in GENERATED_MODULES:
        return None
    if module in project:
        return module
    return MODULE_KEYS[module]


def missing_dependencies(src, only=None, others=()):
    """One line per import that its package.xml does not declare, naming what to add.

    ``only``: the name of the one package to check (default: all); ``others``: names of
    packages elsewhere (the workspace's, for an example built on top of it).
    """
    project = packages(src)
    missing = []
    known = set(project) | set(others)
    for name, folder in project.items():
        if only not in (None, name):
            continue
        package = parse_package(str(folder / 'package.xml'))
        run = {d.name for d in package.exec_depends}
        test = run | {d.name for d in package.test_depends}
        for path, is_test in sources(folder):
            where = path.relative_to(src).as_posix()
            for line, dotted in imports(path):
                module = dotted.split('.')[0]
                try:
                    key = required_key(module, path, name, known)
                except KeyError:
                    missing.append(f'{where}:{line}: import {dotted}: {module!r} is not in '
                                   'MODULE_KEYS of tests/test_package_deps.py (map it to '
                                   'its rosdep key)')
                    continue
                if key is not None and key not in (test if is_test else run):
                    tag = 'test_depend' if is_test else 'exec_depend'
                    missing.append(f'{where}:{line}: import {dotted} needs '
                                   f'<{tag}>{key}</{tag}> in {name}/package.xml')
    return missing


def project_graph(src):
    """``{package: sorted project packages it declares}``, any kind of dependency."""
    project = packages(src)
    graph = {}
    for name, folder in project.items():
        package = parse_package(str(folder / 'package.xml'))
        declared = (package.build_depends + package.buildtool_depends + package.exec_depends
                    + package.build_export_depends + package.test_depends)
        graph[name] = sorted({d.name for d in declared if d.name in project} - {name})
    return graph


def find_cycle(graph):
    """A dependency cycle ``[a, b, ..., a]`` of ``graph``, or None when there is none."""
    state = {}
    stack = []

    def visit(node):
        state[node] = 'open'
        stack.append(node)
        for target in graph.get(node, ()):
            if state.get(target) == 'open':
                return stack[stack.index(target):] + [target]
            if target not in state:
                cycle = visit(target)
                if cycle:
                    return cycle
        state[node] = 'done'
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


@pytest.mark.parametrize('name', sorted(packages(SRC)))
def test_every_import_is_declared(name):
    missing = missing_dependencies(SRC, name)
    assert missing == [], 'undeclared dependencies:\n' + '\n'.join(missing)


@pytest.mark.parametrize('name', sorted(packages(EXAMPLES)))
def test_every_import_of_an_example_is_declared(name):
    missing = missing_dependencies(EXAMPLES, name, others=packages(SRC))
    assert missing == [], 'undeclared dependencies:\n' + '\n'.join(missing)


def test_the_project_packages_form_no_cycle():
    cycle = find_cycle(project_graph(SRC))
    assert cycle is None, 'package.xml dependency cycle: ' + ' -> '.join(cycle)


def test_the_mapping_names_only_modules_that_are_not_the_standard_library():
    assert not set(MODULE_KEYS) & set(sys.stdlib_module_names)
    assert not set(MODULE_KEYS) & set(packages(SRC))


def _package(root, name, depends, files):
    folder = root / name
    (folder / name).mkdir(parents=True)
    tags = ''.join(f'  <{tag}>{key}</{tag}>\n' for tag, key in depends)
    (folder / 'package.xml').write_text(
        f'<?xml version="1.0"?>\n<package format="3">\n  <name>{name}</name>\n'
        '  <version>0.1.0</version>\n  <description>x</description>\n'
        '  <maintainer email="x@example.com">x</maintainer>\n  <license>Apache-2.0</license>\n'
        f'{tags}</package>\n')
    for relative, text in files.items():
        (folder / relative).parent.mkdir(parents=True, exist_ok=True)
        (folder / relative).write_text(text)


def test_the_checks_find_a_planted_undeclared_import_and_a_cycle(tmp_path):
    _package(tmp_path, 'pkg_a', [('exec_depend', 'pkg_b'), ('test_depend', 'python3-pytest')], {
        'setup.py': 'import setuptools\n',
        'pkg_a/core.py': ('import json\nimport pkg_a.other\nimport pkg_b\n\n\ndef f():\n'
                          '    from numpy import pi\n    return pi\n'),
        'test/helper.py': '',
        'test/test_core.py': 'import helper\nimport pytest\nimport yaml\n'})
    _package(tmp_path, 'pkg_b', [('depend', 'python3-numpy')], {
        'pkg_b/core.py': 'import numpy\nimport pkg_a\nimport unknown_lib.sub\n'})
    assert missing_dependencies(tmp_path) == [
        'pkg_a/pkg_a/core.py:7: import numpy needs '
        '<exec_depend>python3-numpy</exec_depend> in pkg_a/package.xml',
        'pkg_a/test/test_core.py:3: import yaml needs '
        '<test_depend>python3-yaml</test_depend> in pkg_a/package.xml',
        'pkg_b/pkg_b/core.py:2: import pkg_a needs '
        '<exec_depend>pkg_a</exec_depend> in pkg_b/package.xml',
        "pkg_b/pkg_b/core.py:3: import unknown_lib.sub: 'unknown_lib' is not in MODULE_KEYS "
        'of tests/test_package_deps.py (map it to its rosdep key)']
    assert find_cycle(project_graph(tmp_path)) is None
    (tmp_path / 'pkg_b' / 'package.xml').write_text(
        (tmp_path / 'pkg_b' / 'package.xml').read_text().replace(
            '</package>', '  <test_depend>pkg_a</test_depend>\n</package>'))
    assert find_cycle(project_graph(tmp_path)) == ['pkg_a', 'pkg_b', 'pkg_a']


@pytest.mark.parametrize('graph, cycle', [
    ({'a': ['b'], 'b': ['c'], 'c': []}, None),
    ({'a': ['b', 'c'], 'b': ['c'], 'c': []}, None),
    ({'a': ['b'], 'b': ['c'], 'c': ['b']}, ['b', 'c', 'b']),
    ({'a': ['a']}, ['a', 'a']),
])
def test_find_cycle(graph, cycle):
    assert find_cycle(graph) == cycle
