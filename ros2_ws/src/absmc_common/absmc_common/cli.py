"""Console-script entry points that keep a Ctrl-C during a tool's imports to one line (ROS-free).

A tool's module imports numpy, rosbags or matplotlib first (up to a second on a slow
machine); a Ctrl-C in that time would end in a KeyboardInterrupt traceback before the tool's
``main`` could catch it. The packages' ``entry_points`` modules import nothing heavy and
call :func:`run_tool`, which imports the tool's module and runs it under one handler.

A terminal's Ctrl-C reaches every process of the foreground group, and ``ros2 run`` forwards
it once more to its child: a tool sees two SIGINTs. Once it is stopping, a second one would
land in the interpreter's shutdown ('Exception ignored ... KeyboardInterrupt'), so
:func:`interrupted` and :func:`run_tool` ignore SIGINT from then on.
"""

import importlib
import signal
import sys

# The exit code of a tool stopped by Ctrl-C (128 + SIGINT), as a shell reports it.
EXIT_INTERRUPTED = 130


def run_tool(tool, target, argv=None):
    """Import ``target`` ('package.module:function') and call it with ``argv``.

    Parameters
    ----------
    tool : str
        The name the tool prints its messages under.
    target : str
        The ``main(argv)`` function of the tool, as 'package.module:function'.
    argv : list of str, optional
        Arguments (default: the command line's).

    Returns
    -------
    int
        The tool's exit code; EXIT_INTERRUPTED after one line on stderr for a Ctrl-C,
        during the imports or after them.
    """
    module, _, function = target.partition(':')
    try:
        main = getattr(importlib.import_module(module), function)
        return main(argv)
    except KeyboardInterrupt:
        return interrupted(tool)
    finally:
        # the work is done or abandoned: a Ctrl-C during the exit changes nothing
        _ignore_sigint()


def interrupted(tool):
    """Report a Ctrl-C in one line and ignore further ones; return EXIT_INTERRUPTED.

    Parameters
    ----------
    tool : str
        The name the tool prints its messages under.

    Returns
    -------
    int
        EXIT_INTERRUPTED (130).
    """
    _ignore_sigint()
    try:
        print(f'{tool}: interrupted', file=sys.stderr)
    except OSError:
        pass
    return EXIT_INTERRUPTED


def _ignore_sigint():
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave the handler as it is
        pass
