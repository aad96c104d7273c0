"""The realtime loop's supervisor: command freshness, the watchdog, loop figures (ROS-free).

In realtime mode the plant advances on a wall-clock timer whether or not a command came.
Each tick applies the newest valid command if it is younger than ``command_timeout``, else
0 V (the watchdog holds). The node feeds the supervisor the times it sees (commands
received, samples published, ticks) from a monotonic clock, and logs the events it
returns; the supervisor decides and counts, so it is tested with made-up times, without
sleeping.
"""

import numpy as np

from arm_sim.loop_statistics import LatencyHistogram

# Events of :meth:`RealtimeSupervisor.tick`, for the node's log.
RELEASED = 'released'                   # commands are back after the watchdog held
ENGAGED = 'engaged'                     # no valid command for longer than the timeout
ENGAGED_FROM_START = 'engaged_from_start'   # no command after the one for sample 0


class RealtimeSupervisor:
    """Which command each realtime tick applies, and the loop's figures.

    Parameters
    ----------
    period_ns : int
        Sample period in ns (> 0).
    command_timeout_ns : int
        Age in ns beyond which the newest command is not applied (the watchdog holds 0 V).
    joint_count : int
        Length of the commands.

    Attributes
    ----------
    watchdog_active : bool
        The last tick applied 0 V for want of a fresh command.
    watchdog_samples : int
        Ticks that applied 0 V so.
    watchdog_from_start : bool
        The watchdog engaged with no command after the one for sample 0, and has not been
        released since (a controller that never answered).
    started : bool
        The command for sample 0 came (the realtime loop runs from then on).
    """

    def __init__(self, period_ns, command_timeout_ns, joint_count):
        if period_ns <= 0 or command_timeout_ns < 0 or joint_count <= 0:
            raise ValueError(f'period_ns {period_ns}, command_timeout_ns {command_timeout_ns},'
                             f' joint_count {joint_count}: expected > 0, >= 0, > 0')
        self.period_ns = int(period_ns)
        self.command_timeout_ns = int(command_timeout_ns)
        self.joint_count = int(joint_count)
        self.watchdog_active = False
        self.watchdog_samples = 0
        self.watchdog_from_start = False
        self.started = False
        self._latest = None
        self._latest_ns = 0
        self._published_ns = 0
        self._answered = False
        self._commands_since_start = 0
        # Constant time and memory per sample, quantiles to 1 us (statistics).
        self._latencies = LatencyHistogram(resolution_ns=1000)
        self._in_time = 0
        self._periods_missed = 0
        self._last_tick_ns = None
        self._age_max_ns = 0

    @property
    def age_at_last_tick_ns(self):
        """Age of the newest command at the last tick, ns (None before both)."""
        if self._last_tick_ns is None or self._latest is None:
            return None
        return self._last_tick_ns - self._latest_ns

    def published(self, now_ns):
        """Sample k's state went out at ``now_ns``: its command's latency counts from here."""
        self._published_ns = int(now_ns)

    def command(self, sample, step_index, command, now_ns):
        """A valid command (stamped for ``sample`` <= ``step_index``) received at ``now_ns``.

        Parameters
        ----------
        sample : int
            The sample the command answers.
        step_index : int
            The plant's current sample k.
        command : ndarray, shape (n,)
            Voltages, V.
        now_ns : int
            Receipt time, ns (monotonic).

        Returns
        -------
        bool
            True when this command answers sample k first: its latency was recorded (the
            node then publishes the sample's evaluation topics).
        """
        self._latest = command
        self._latest_ns = int(now_ns)
        if not self.started:
            if sample != 0:
                return False
            self.started = True
        else:
            self._commands_since_start += 1
            if sample != step_index or self._answered:
                return False
        self._answered = True
        self._latencies.add(int(now_ns) - self._published_ns)
        return True

    def tick(self, now_ns):
        """The command this tick applies, and what changed.

        Parameters
        ----------
        now_ns : int
            The tick's time, ns (monotonic).

        Returns
        -------
        command : ndarray, shape (n,)
            The newest command if it is fresh, else zeros (V).
        event : str or None
            :data:`RELEASED`, :data:`ENGAGED`, :data:`ENGAGED_FROM_START` or None.
        """
        now_ns = int(now_ns)
        if self._last_tick_ns is not None:
            late = (now_ns - self._last_tick_ns) / self.period_ns
            if late >= 1.5:
                self._periods_missed += int(round(late)) - 1
        self._last_tick_ns = now_ns
        event = None
        if self._latest is not None and now_ns - self._latest_ns <= self.command_timeout_ns:
            if self.watchdog_active:
                self.watchdog_active = False
                # commands came after all (a late second command under load): the held
                # samples still count in watchdog_samples, but it did not hold for good
                self.watchdog_from_start = False
                event = RELEASED
            command = self._latest
            self._in_time += self._answered
            self._age_max_ns = max(self._age_max_ns, now_ns - self._latest_ns)
        else:
            if not self.watchdog_active:
                self.watchdog_from_start = self._commands_since_start == 0
                event = ENGAGED_FROM_START if self.watchdog_from_start else ENGAGED
            self.watchdog_active = True
            self.watchdog_samples += 1
            command = np.zeros(self.joint_count)
        self._answered = False
        return command, event

    def statistics(self, samples, wall_s, rejected_commands):
        """The loop's figures since the start (keys: arm_sim_node.LOOP_STATISTICS_LABELS).

        Parameters
        ----------
        samples : int
            Samples advanced.
        wall_s : float
            Wall time since the loop started, s.
        rejected_commands : int
            Commands the plant refused.

        Returns
        -------
        dict of str to float
        """
        latencies = self._latencies
        return {
            'samples': float(samples),
            'mean_rate_hz': samples / wall_s if wall_s > 0 else 0.0,
            'periods_missed': float(self._periods_missed),
            'command_in_time_ratio': self._in_time / samples if samples else 0.0,
            'latency_p50_s': latencies.quantile(0.5) * 1e-9,
            'latency_p99_s': latencies.quantile(0.99) * 1e-9,
            'latency_max_s': (latencies.max_ns * 1e-9 if latencies.count
                              else float('nan')),
            'command_age_max_s': self._age_max_ns * 1e-9,
            'watchdog_samples': float(self.watchdog_samples),
            'rejected_commands': float(rejected_commands),
        }
