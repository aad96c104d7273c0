"""How every node's main() runs: parameters, executor, and the Jazzy shutdown idiom."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from absmc_common.errors import AbsmcError


def make_executor():
    """The executor for one node process: rclpy's EventsExecutor, much lighter per message."""
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def run_node(node_class, args=None):
    """Create node_class(), spin it until shutdown or until it reports itself finished.

    A configuration error (AbsmcError) at start-up is printed on one line and gives exit
    code 2; Ctrl-C and an external shutdown end the node cleanly with 0.

    Returns
    -------
    int
        The process exit code.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = node_class()
        executor = make_executor()
        executor.add_node(node)
        finished = getattr(node, 'finished', None)
        if finished is not None:
            executor.spin_until_future_complete(finished)
            code = finished.result() or 0
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except AbsmcError as error:
        print(f'{node_class.__name__}: error: {error}', file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
