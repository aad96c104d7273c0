"""absmc_common.cli: a Ctrl-C during a tool's imports is one line and exit code 130."""

import os
from pathlib import Path
import signal
import subprocess
import time

from absmc_common.cli import EXIT_INTERRUPTED, run_tool


def test_an_interrupt_while_importing_the_tool_is_one_line(tmp_path, monkeypatch, capsys):
    (tmp_path / 'slow_tool.py').write_text('raise KeyboardInterrupt\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert run_tool('slow', 'slow_tool:main', []) == EXIT_INTERRUPTED
    assert capsys.readouterr().err == 'slow: interrupted\n'


def test_the_tool_gets_its_arguments_and_gives_its_exit_code(tmp_path, monkeypatch):
    (tmp_path / 'echo_tool.py').write_text('def main(argv):\n    return len(argv)\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert run_tool('echo', 'echo_tool:main', ['a', 'b', 'c']) == 3


def test_ctrl_c_while_report_imports_numpy_gives_no_traceback(tmp_path):
    # As found: a Ctrl-C in the metrics step while the tool was still importing.
    process = subprocess.Popen(['ros2', 'run', 'absmc_analysis', 'report', str(tmp_path)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    child = None
    deadline = time.monotonic() + 60.0
    try:
        while time.monotonic() < deadline and process.poll() is None:
            # the tool's Python process (ros2 run's child) has numpy's core mapped: importing
            for pid in Path('/proc').iterdir():
                try:
                    if pid.name.isdigit() and 'lib/absmc_analysis/report' in \
                            (pid / 'cmdline').read_bytes().replace(b'\0', b' ').decode() \
                            and '_multiarray_umath' in (pid / 'maps').read_text():
                        child = pid.name
                except OSError:
                    continue
            if child:
                break
            time.sleep(0.002)
        assert child, 'the report never started importing'
        os.killpg(process.pid, signal.SIGINT)       # a terminal's Ctrl-C
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
    assert 'Traceback' not in err, err
    assert process.returncode == EXIT_INTERRUPTED, err
    assert err.strip().splitlines()[-1] == 'report: interrupted', err


SECOND_SIGINT = """
import os
import signal
import sys
import threading
import time

from absmc_common.cli import interrupted, run_tool


def _second_ctrl_c():
    # ros2 run forwards the terminal's SIGINT: it lands while the interpreter joins threads
    time.sleep(0.3)
    os.kill(os.getpid(), signal.SIGINT)


def main(argv):
    try:
        threading.Thread(target=_second_ctrl_c).start()
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        return interrupted(argv[0])


sys.exit(run_tool('twice', '__main__:main', [sys.argv[1]]))
"""


def test_a_second_ctrl_c_while_the_tool_exits_adds_no_traceback(tmp_path):
    # As found in CI: 'Exception ignored in threading._shutdown ... KeyboardInterrupt'
    script = tmp_path / 'twice.py'
    script.write_text(SECOND_SIGINT)
    result = subprocess.run(['python', str(script), 'twice'], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == EXIT_INTERRUPTED, result.stderr
    assert result.stderr == 'twice: interrupted\n', result.stderr
