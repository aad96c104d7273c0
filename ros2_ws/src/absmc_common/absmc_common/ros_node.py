"""How every node's main() runs: parameters, executor, and the Jazzy shutdown idiom."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.task import Future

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
        finished = getattr(node, 'finished', None) or Future()
        # Short spins: the EventsExecutor does not wake up on shutdown by itself, so a
        # SIGINT or SIGTERM (which shut the context down) is noticed within 0.2 s.
        while rclpy.ok() and not finished.done():
            executor.spin_until_future_complete(finished, timeout_sec=0.2)
        if finished.done():
            code = finished.result() or 0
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
