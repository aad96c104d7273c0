"""flake8 with the ament_flake8 rules (config: .flake8) over the repo's Python sources."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / '.flake8'


def _flake8(*targets, cwd=ROOT):
    return subprocess.run([sys.executable, '-m', 'flake8', '--config', str(CONFIG), *targets],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


def _python_scripts():
    """Executable Python files without a .py suffix, which flake8 would not find itself."""
    for path in sorted((ROOT / 'scripts').rglob('*')):
        if path.is_file() and path.suffix != '.py':
            with open(path, 'rb') as f:
                first = f.readline()
            if first.startswith(b'#!') and b'python' in first:
                yield str(path.relative_to(ROOT))


def test_flake8():
    result = _flake8('ros2_ws/src', 'tests', 'scripts', *_python_scripts())
    assert result.returncode == 0, 'flake8 found problems:\n' + result.stdout + result.stderr


def test_fallback_ros2_is_linted():
    assert 'scripts/ros2cli_fallback/ros2' in list(_python_scripts())


def test_config_enforces_ament_rules(tmp_path):
    bad = tmp_path / 'bad.py'
    bad.write_text(
        'import sys\n'
        'import os\n'
        '\n'
        'A = "double"\n'
        'B = ' + repr('x' * 94) + '\n'  # 100 columns
        'C = ' + repr('x' * 93) + '\n'  # 99 columns: allowed
        'print(A, B, C, os, sys)\n')
    result = _flake8(str(bad), cwd=tmp_path)
    found = set()
    for line in result.stdout.splitlines():
        if line.startswith(str(bad) + ':'):
            _, row, _, message = line.split(':', 3)
            found.add((int(row), message.split()[0]))
    codes = {code for _, code in found}
    assert {'Q000', 'E501', 'I100'} <= codes, result.stdout + result.stderr
    assert not [f for f in found if f[0] == 6], result.stdout
