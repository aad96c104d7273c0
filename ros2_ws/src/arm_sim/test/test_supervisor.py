"""The realtime supervisor with made-up times: no sleeping, no ROS."""

import numpy as np
import pytest

from arm_sim.supervisor import ENGAGED, ENGAGED_FROM_START, RealtimeSupervisor, RELEASED

MS = 1_000_000


def started(timeout_ms=50):
    """A supervisor whose loop started at t = 0 with a command of 1 V for sample 0."""
    supervisor = RealtimeSupervisor(MS, timeout_ms * MS, 1)
    supervisor.published(0)
    assert not supervisor.started
    assert supervisor.command(0, 0, np.array([1.0]), 200_000)   # 0.2 ms: sample 0 answered
    assert supervisor.started
    return supervisor


def test_commands_before_sample_0_do_not_start_the_loop():
    supervisor = RealtimeSupervisor(MS, 50 * MS, 1)
    assert not supervisor.command(3, 0, np.array([1.0]), 0)
    assert not supervisor.started


def test_a_fresh_command_is_applied_and_counted_in_time():
    supervisor = started()
    command, event = supervisor.tick(1 * MS)
    np.testing.assert_array_equal(command, [1.0])
    assert event is None and not supervisor.watchdog_active
    stats = supervisor.statistics(1, 0.001, 0)
    assert stats['command_in_time_ratio'] == 1.0
    assert stats['latency_p50_s'] == pytest.approx(200e-6, abs=1e-6)
    assert stats['command_age_max_s'] == pytest.approx(0.8e-3)


def test_the_watchdog_engages_after_the_timeout_and_releases():
    supervisor = started()
    supervisor.command(1, 1, np.array([2.0]), 1 * MS)
    for t in range(2, 52):                      # the command is 50 ms old at t = 51 ms
        command, event = supervisor.tick(t * MS)
        assert event is None and command[0] == 2.0, t
    command, event = supervisor.tick(52 * MS)   # 51 ms old: beyond the timeout
    np.testing.assert_array_equal(command, [0.0])
    assert event == ENGAGED and supervisor.watchdog_active
    assert supervisor.age_at_last_tick_ns == 51 * MS
    assert supervisor.tick(53 * MS)[1] is None and supervisor.watchdog_samples == 2
    supervisor.command(53, 53, np.array([-0.5]), int(53.5 * MS))
    command, event = supervisor.tick(54 * MS)
    assert event == RELEASED and command[0] == -0.5 and not supervisor.watchdog_active
    assert supervisor.watchdog_samples == 2 and not supervisor.watchdog_from_start


def test_a_controller_silent_after_sample_0_is_held_from_the_start_until_it_answers():
    supervisor = started(timeout_ms=5)
    events = [supervisor.tick(t * MS)[1] for t in range(1, 8)]
    assert events[:5] == [None] * 5 and events[5] == ENGAGED_FROM_START and events[6] is None
    assert supervisor.watchdog_from_start and supervisor.watchdog_samples == 2
    # a late second command (a loaded machine): the run did not hold for good
    supervisor.command(7, 7, np.array([1.0]), 7 * MS)
    assert supervisor.tick(8 * MS)[1] == RELEASED and not supervisor.watchdog_from_start


def test_missed_periods_and_the_in_time_ratio():
    supervisor = started()
    supervisor.tick(1 * MS)
    supervisor.tick(4 * MS)                     # two periods missed
    supervisor.command(2, 2, np.array([1.0]), int(4.2 * MS))
    supervisor.tick(5 * MS)
    stats = supervisor.statistics(3, 0.005, 7)
    assert stats['periods_missed'] == 2.0
    assert stats['command_in_time_ratio'] == pytest.approx(2 / 3)
    assert stats['rejected_commands'] == 7.0 and stats['mean_rate_hz'] == pytest.approx(600.0)


def test_a_command_answers_its_sample_once():
    supervisor = started()
    supervisor.tick(1 * MS)                     # the plant advances to sample 1
    supervisor.published(1 * MS)
    assert supervisor.command(1, 1, np.array([1.0]), int(1.3 * MS))
    assert not supervisor.command(1, 1, np.array([1.0]), int(1.4 * MS))   # a duplicate
    assert not supervisor.command(0, 1, np.array([1.0]), int(1.5 * MS))   # late, for sample 0


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match='period_ns 0'):
        RealtimeSupervisor(0, MS, 1)
