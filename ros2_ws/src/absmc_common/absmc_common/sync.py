"""Align the per-sample inputs of a node that arrive on several topics (ROS-free).

Every input stream of a node carries exactly one message per sample, in order (reliable,
transient-local topics; arm_sim starts only once its subscribers are there), so the i-th
message of each stream belongs to sample i, whatever the order in which the topics arrive.
That is the only pairing a node can rely on: the graph's Float64MultiArray messages (the
reference, the estimate) carry no stamp.

``exact`` (lockstep, and the observer in realtime mode, whose recursion needs every
sample) releases every sample in order. ``newest`` (the controller in realtime mode)
lets a controller that fell behind catch up: a sample that completes while the state
stream already holds two newer ones is dropped, but never two samples in a row. A command
must never mix the state of one sample with the reference or estimate of another. A sample
only one state behind is released (its command is one sample late): when an input (the
observer's estimate, say) lags the state by a period on a loaded machine, every sample
completes after the next state, and dropping those (as this policy once did) left the
controller silent for the whole run, with the plant's watchdog holding 0 V.
"""

from collections import deque


class SampleAligner:
    """Collect messages from named streams and release complete samples.

    Parameters
    ----------
    streams : sequence of str
        Names of the input streams.
    policy : {'exact', 'newest'}
        ``exact``: first-in first-out per stream, every sample released in order.
        ``newest``: a sample that completes while the ``lead`` stream already holds
        ``STALE_AFTER`` newer ones is dropped instead of released, unless the sample before
        it was dropped too (at least every other sample is released).
    lead : str, optional
        With ``newest``: the stream whose newer messages make a sample stale (default: the
        first, the state).
    max_pending : int
        A stream holding more unmatched messages than this means the streams are out of
        step; :meth:`push` then raises RuntimeError.

    Attributes
    ----------
    released, dropped : int
        Samples released, and (``newest``) samples dropped as stale.
    """

    STALE_AFTER = 2   # newer states in the lead stream that make a complete sample stale

    def __init__(self, streams, policy='exact', lead=None, max_pending=1000):
        if policy not in ('exact', 'newest'):
            raise ValueError(f'policy: expected exact or newest, got {policy!r}')
        self.streams = tuple(streams)
        self.policy = policy
        self.lead = lead or self.streams[0]
        if self.lead not in self.streams:
            raise ValueError(f'lead: {self.lead!r} is not among the streams {self.streams}')
        self.max_pending = max_pending
        self._queues = {name: deque() for name in self.streams}
        self.released = 0
        self.dropped = 0
        self._dropped_last = False

    def push(self, stream, message):
        """Add a message; return the completed sample as a dict, or None."""
        queue = self._queues[stream]
        queue.append(message)
        if len(queue) > self.max_pending:
            raise RuntimeError(
                f'input stream {stream!r} is {len(queue)} messages ahead of the others')
        if not all(self._queues.values()):
            return None
        if self.policy == 'newest':
            stale = len(self._queues[self.lead]) > self.STALE_AFTER
            if stale and not self._dropped_last:
                for q in self._queues.values():
                    q.popleft()
                self.dropped += 1
                self._dropped_last = True
                return None
            self._dropped_last = False
        self.released += 1
        return {name: q.popleft() for name, q in self._queues.items()}

    def pending(self):
        """Number of unmatched messages per stream."""
        return {name: len(q) for name, q in self._queues.items()}
