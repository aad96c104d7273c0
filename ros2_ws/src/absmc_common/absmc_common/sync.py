"""Align the per-sample inputs of a node that arrive on several topics (ROS-free).

In lockstep every input stream carries exactly one message per sample, in order (reliable,
transient-local topics), so the i-th message of each stream belongs to sample i: a sample is
complete when every stream has delivered its next message. In realtime mode the newest
message of each stream is used instead, and older ones are dropped: a sample is released once
every trigger stream (the state of the new sample, whatever order its topics arrive in) has
delivered anew, with the newest message of the other streams.
"""

from collections import deque


class SampleAligner:
    """Collect messages from named streams and release complete samples.

    Parameters
    ----------
    streams : sequence of str
        Names of the input streams.
    policy : {'exact', 'latest'}
        ``exact``: first-in first-out per stream, one message of each per sample.
        ``latest``: a sample is released when every trigger stream has delivered since the
        last release, with the newest message of every stream (once each has delivered).
    trigger : str or sequence of str, optional
        With ``latest``: the streams that release a sample (default: the first).
    max_pending : int
        With ``exact``: a stream holding more unmatched messages than this means the
        streams are out of step; :meth:`push` then raises RuntimeError.
    """

    def __init__(self, streams, policy='exact', trigger=None, max_pending=1000):
        if policy not in ('exact', 'latest'):
            raise ValueError(f'policy: expected exact or latest, got {policy!r}')
        self.streams = tuple(streams)
        self.policy = policy
        trigger = trigger or self.streams[0]
        self.trigger = (trigger,) if isinstance(trigger, str) else tuple(trigger)
        unknown = [name for name in self.trigger if name not in self.streams]
        if unknown:
            raise ValueError(f'trigger: {unknown} are not among the streams {self.streams}')
        self.max_pending = max_pending
        self._queues = {name: deque() for name in self.streams}
        self._latest = {}
        self._waiting = set(self.trigger)
        self.released = 0

    def push(self, stream, message):
        """Add a message; return the completed sample as a dict, or None."""
        if self.policy == 'latest':
            self._latest[stream] = message
            self._waiting.discard(stream)
            if self._waiting or len(self._latest) < len(self.streams):
                return None
            self._waiting.update(self.trigger)
            self.released += 1
            return dict(self._latest)
        queue = self._queues[stream]
        queue.append(message)
        if len(queue) > self.max_pending:
            raise RuntimeError(
                f'input stream {stream!r} is {len(queue)} messages ahead of the others')
        if not all(self._queues.values()):
            return None
        self.released += 1
        return {name: q.popleft() for name, q in self._queues.items()}

    def pending(self):
        """Number of unmatched messages per stream."""
        return {name: len(q) for name, q in self._queues.items()}
