"""How every node's main() runs: parameters, executor, and the Jazzy shutdown idiom.

Every executable of the graph (the loop's nodes, the recorder, the player, the Foxglove
bridge, graph_container) runs its nodes through :func:`run_nodes`, which owns the start and
the stop: rclpy.init without rclpy's signal handlers, SIGINT and SIGTERM as a
:class:`StopRequest`, :func:`stop_with_parent`, one EventsExecutor spun in short slices,
the drain, the acknowledgement wait, the one-line configuration error (exit code 2), and
the teardown. A node takes part in it through these optional members, which
:class:`Lifecycle` alone looks up (a node without one gets the default):

``finished`` : rclpy.task.Future
    Read on the last node only: its completion ends the run, its result (None: 0) is the
    exit code. Default: the run lasts until a stop request or an external shutdown.
``draining(stop) -> bool``
    After a stop request (not an external shutdown), the nodes that offer it, and only
    they, are spun on while one says it is still draining (messages queued for it; asked
    every DRAIN_SLICE); a second signal ends the drain at once. ``stop`` is the
    :class:`StopRequest`. Default: no drain.
``finish(code) -> int``
    Called once, in creation order, after the run ends whichever way (before any node is
    destroyed), with the exit code so far; returns the exit code: where a node prints its
    account, closes its files and turns a failure into a code. Default: the code unchanged.
"""

import faulthandler
import gc
import os
import signal
import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from absmc_common.errors import AbsmcError
from absmc_ros.sim_time import share_sim_time


DRAIN_TIME = 0.2  # s spun after the last node finishes, for messages still queued
SPIN_SLICE = 0.2  # s per executor call: how soon a stop request is noticed
DRAIN_SLICE = 0.02  # s between two checks whether a node still drains after a stop request
ACK_TIMEOUT = 2.0  # s a finished node waits for its reliable messages to be acknowledged


def enable_stack_dumps():
    """SIGUSR1 prints every thread's Python stack to stderr, even while one blocks in C.

    scripts/run_experiment.sh sends it to a node that has not stopped in time after SIGINT,
    just before killing it, so that the node's log says where it hung.
    """
    try:
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    except (OSError, ValueError, AttributeError):
        # sys.stderr is no file (a test captures a main() run in its process): the
        # process's own stderr then.
        faulthandler.register(signal.SIGUSR1, file=sys.__stderr__, all_threads=True)


# The parent as first seen (at import, early in the node's start-up): a later change means it
# died before stop_with_parent armed the kernel's signal.
_FIRST_PARENT = os.getppid()


def stop_with_parent(signum=signal.SIGTERM):
    """Have the kernel send ``signum`` to this process when its parent dies (Linux only).

    The parent is the `ros2 run` that supervises the node: if it dies without forwarding a
    stop (killed, or failing on a full disk), the node stops instead of running on as an
    orphan. Call it after :meth:`StopRequest.install`, so that the signal is a stop request;
    ``signum`` 0 disarms it.

    Returns
    -------
    bool
        Whether the request is armed (or disarmed).
    """
    if not sys.platform.startswith('linux'):
        return False
    import ctypes
    pr_set_pdeathsig = 1
    if ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signum), 0, 0, 0) != 0:
        return False
    if signum and os.getppid() != _FIRST_PARENT:
        os.kill(os.getpid(), signum)
    return True


class StopRequest:
    """SIGINT and SIGTERM as a request to stop, acted on between callbacks.

    Installed instead of rclpy's handlers (``rclpy.init(signal_handler_options=NO)``), which
    shut the context down at once, from the signal: a callback running at that moment fails
    on its next publish ("publisher's context is invalid") and the node exits with a
    traceback. The first signal asks to stop; a second one sets ``immediate``.
    """

    def __init__(self):
        self.signal = None
        self.immediate = False
        self.time = None
        self._previous = {}

    def install(self, signals=(signal.SIGINT, signal.SIGTERM)):
        """Handle ``signals`` (numbers) from now on; returns self."""
        for signum in signals:
            self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def restore(self):
        """Give the signals back to the handlers they had before :meth:`install`."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def _handle(self, signum, frame):
        if self.signal is not None:
            self.immediate = True
        self.signal = signum
        self.time = time.monotonic()

    @property
    def requested(self):
        """Whether a signal arrived."""
        return self.signal is not None


class Lifecycle:
    """The lifecycle members one node offers (module docstring): the one place that asks.

    Parameters
    ----------
    node : rclpy.node.Node

    Attributes
    ----------
    finished : rclpy.task.Future or None
        The node's ``finished``, or None.
    """

    __slots__ = ('node', 'finished', '_draining', '_finish')

    def __init__(self, node):
        self.node = node
        self.finished = getattr(node, 'finished', None)
        self._draining = getattr(node, 'draining', None)
        self._finish = getattr(node, 'finish', None)

    @property
    def drains(self):
        """Whether the node offers ``draining``."""
        return self._draining is not None

    def draining(self, stop):
        """The node's ``draining(stop)``; False without one."""
        return self._draining is not None and bool(self._draining(stop))

    def finish(self, code):
        """The node's ``finish(code)``; ``code`` without one (or when it returns None)."""
        result = None if self._finish is None else self._finish(code)
        return code if result is None else int(result)


def make_executor():
    """The executor for one node process: rclpy's EventsExecutor, much lighter per message."""
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def run_nodes(factories, args=None, label=None):
    """Create the nodes in order and spin them together until shutdown.

    The nodes on sim time share one raw /clock subscription
    (:func:`absmc_ros.sim_time.share_sim_time`). The run ends on SIGINT, SIGTERM (between
    two callbacks, see :class:`StopRequest`; then the nodes that offer ``draining`` drain)
    or external shutdown (exit code 0), or when the last node has a ``finished`` future and
    it completes (its result is the exit code). A configuration error (AbsmcError) at
    start-up is printed on one line: exit code 2. Each node's ``finish(code)`` then has the
    last word on the code (module docstring).

    Parameters
    ----------
    factories : sequence of callables
        Node classes (or functions) returning rclpy nodes, created in this order.
    args : list of str, optional
        Command-line arguments for rclpy.init.
    label : str, optional
        Name used in error messages (default: the first factory's name).

    Returns
    -------
    int
        The process exit code.
    """
    label = label or factories[0].__name__
    enable_stack_dumps()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest().install()
    with_parent = stop_with_parent()
    nodes = []
    code = 0
    try:
        for factory in factories:
            nodes.append(factory())
        share_sim_time(nodes)
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        finished = Lifecycle(nodes[-1]).finished or Future()
        # A signal only sets a flag. The spin returns when `wake` completes, on a timeout,
        # or not at all while callbacks are always due (a loop slower than its timer): a
        # steady-clock timer among them completes `wake` once a stop is requested.
        wake = Future()
        finished.add_done_callback(lambda _: wake.done() or wake.set_result(None))

        def check_stop():
            if stop.requested and not wake.done():
                wake.set_result(None)
        nodes[0].create_timer(SPIN_SLICE, check_stop,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        # Everything built so far lives for the whole run: keep it out of the collector's
        # scans, which would otherwise stall the 1 kHz loop now and then.
        gc.freeze()
        while rclpy.ok() and not stop.requested and not finished.done():
            executor.spin_until_future_complete(wake, timeout_sec=SPIN_SLICE)
        drainers = [hooks for hooks in map(Lifecycle, nodes) if hooks.drains]
        if stop.requested and drainers:
            drain(executor, nodes, drainers, stop)
        # From here a second Ctrl-C interrupts the teardown, as it does in any program.
        stop.restore()
        if finished.done():
            code = finished.result() or 0
            # What the last sample sent is still queued for the other nodes here (a
            # recorder in the same process): deliver it before they are destroyed.
            if len(nodes) > 1 and rclpy.ok():
                executor.spin_until_future_complete(Future(), timeout_sec=DRAIN_TIME)
            # Over UDP (another host, or FASTDDS_BUILTIN_TRANSPORTS=UDPv4) the last samples
            # can still be unacknowledged: destroying the publishers would drop them.
            wait_for_acknowledgements(nodes, ACK_TIMEOUT)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except AbsmcError as error:
        print(f'{label}: error: {error}', file=sys.stderr)
        code = 2
    finally:
        # Also after a start-up error: a caller in this process (a test) gets its signal
        # handlers back, and no parent-death signal.
        stop.restore()
        try:
            for node in nodes:
                code = Lifecycle(node).finish(code)
        finally:
            for node in nodes:
                node.destroy_node()
            rclpy.try_shutdown()
            if with_parent:
                stop_with_parent(0)
    return code


def drain(executor, nodes, drainers, stop):
    """Spin the draining nodes alone until none drains any more or a second signal.

    The other nodes leave the executor first: a container's loop would otherwise go on
    and keep the drainers' topics busy. A steady-clock timer ends the spin (as in
    :func:`run_nodes`, a spin need not return while callbacks are always due).

    Parameters
    ----------
    executor : rclpy executor holding ``nodes``
    nodes : sequence of rclpy.node.Node
    drainers : sequence of Lifecycle
        The nodes that offer ``draining``.
    stop : StopRequest
    """
    draining = {id(hooks.node) for hooks in drainers}
    for node in nodes:
        if id(node) not in draining:
            executor.remove_node(node)
    drained = Future()

    def check():
        if not drained.done() and (
                stop.immediate or not any([hooks.draining(stop) for hooks in drainers])):
            drained.set_result(None)
    timer = drainers[0].node.create_timer(DRAIN_SLICE, check,
                                          clock=Clock(clock_type=ClockType.STEADY_TIME))
    check()
    while rclpy.ok() and not drained.done():
        executor.spin_until_future_complete(drained, timeout_sec=SPIN_SLICE)
    drainers[0].node.destroy_timer(timer)


def wait_for_acknowledgements(nodes, timeout):
    """Wait until every reliable subscriber has acknowledged the nodes' messages.

    Bounded by ``timeout`` (s) in all: a subscriber that is gone (its host lost) costs the
    rest of it, once.
    """
    from rclpy.duration import Duration
    deadline = time.monotonic() + timeout
    for node in nodes:
        for publisher in node.publishers:
            left = deadline - time.monotonic()
            if left <= 0:
                return
            publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))


def run_node(node_class, args=None):
    """Run one node class as a process (see :func:`run_nodes`)."""
    return run_nodes([node_class], args)
