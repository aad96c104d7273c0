"""When the player publishes each recorded message: the playback schedule (ROS-free).

A message of log time ``log_ns`` is due ``(log_ns - base_log) / rate`` after the wall time
at which its timeline started. The first message starts a timeline; a jump in the log
times (more than ``backward_ns`` before the previous message's, or more than ``max_gap_ns``
after it) starts a new one at that message instead of being waited for, and a later
message that fits the timeline before the jump goes back to it, so an isolated outlier
(a message logged at its receive time, decades after the sim-time stamps) costs nothing.
Used by :class:`absmc_bringup.player_node.PlayerNode`, which passes its wall clock.
"""

from absmc_bringup.errors import BringupError

REBASE_BACKWARD_NS = 1_000_000_000  # a log time this far before the previous restarts timing


class PlaybackSchedule:
    """The wall time at which each message of one pass over a bag is due.

    Parameters
    ----------
    rate : float or None
        Playback speed factor (> 0); None: every message is due at once.
    max_gap_ns : int
        Longest wait between two messages, in ns of log time (> 0).
    backward_ns : int
        A log time this far before the previous message's starts a new timeline (ns).

    Attributes
    ----------
    rebased : int
        How many new timelines jumps in the log times started (the first one not counted).
    """

    def __init__(self, rate, max_gap_ns, backward_ns=REBASE_BACKWARD_NS):
        if rate is not None and not rate > 0.0:
            raise BringupError(f'rate must be > 0, got {rate!r}')
        if not max_gap_ns > 0:
            raise BringupError(f'max_gap must be > 0 ns, got {max_gap_ns!r}')
        self._scale = None if rate is None else 1e-9 / rate
        self._max_gap_ns = int(max_gap_ns)
        self._backward_ns = int(backward_ns)
        # A timeline: [wall time of its base (s), log time of its base (ns), last log time].
        self._current = None
        self._saved = None
        self.rebased = 0

    def _fits(self, timeline, log_ns):
        last = timeline[2]
        return last - self._backward_ns <= log_ns <= last + self._max_gap_ns

    def due(self, log_ns, now):
        """The wall time (s, the clock of ``now``) at which the next message is due.

        Parameters
        ----------
        log_ns : int
            The message's log time in ns.
        now : float
            The wall clock now, in s (a message that starts a timeline is due at once).

        Returns
        -------
        float
            Due time in s; ``now`` or earlier means at once.
        """
        if self._scale is None:
            return now
        current = self._current
        if current is None:
            current = [now, log_ns, log_ns]
        elif not self._fits(current, log_ns):
            if self._saved is not None and self._fits(self._saved, log_ns):
                current, self._saved = self._saved, current
            else:
                self._saved, current = current, [now, log_ns, log_ns]
                self.rebased += 1
        current[2] = log_ns
        self._current = current
        return current[0] + (log_ns - current[1]) * self._scale
