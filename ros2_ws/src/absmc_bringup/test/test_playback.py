"""The player's schedule (absmc_bringup.playback), with made-up times: nothing sleeps."""

import pytest

from absmc_bringup.errors import BringupError
from absmc_bringup.playback import PlaybackSchedule

S = 1_000_000_000
MAX_GAP = 60 * S


def test_messages_are_due_at_their_log_time_offsets_scaled_by_the_rate():
    schedule = PlaybackSchedule(2.0, MAX_GAP)
    assert schedule.due(10 * S, now=100.0) == 100.0     # the first starts the timeline
    # later calls' `now` does not move the base: the offsets are of the log times
    assert schedule.due(11 * S, now=100.3) == 100.5
    assert schedule.due(14 * S, now=100.9) == 102.0
    assert schedule.rebased == 0


def test_as_fast_as_possible_is_always_due_now():
    schedule = PlaybackSchedule(None, MAX_GAP)
    due = [schedule.due(t * S, now=5.0 + t) for t in (3, 1, 400)]
    assert due == [8.0, 6.0, 405.0]
    assert schedule.rebased == 0


def test_a_jump_starts_a_new_timeline_and_an_outlier_costs_nothing():
    schedule = PlaybackSchedule(1.0, MAX_GAP)
    assert schedule.due(0, now=10.0) == 10.0
    assert schedule.due(1 * S, now=10.0) == 11.0
    # decades ahead (a receive-time log): due at once, a new timeline
    outlier = 1_800_000_000 * S
    assert schedule.due(outlier, now=11.0) == 11.0
    assert schedule.rebased == 1
    # the next sample fits the timeline before the jump: back to it, on its old base
    assert schedule.due(2 * S, now=11.0) == 12.0
    assert schedule.rebased == 1
    # 0.5 s back is within the timeline; then 1.5 s back (more than 1 s) restarts
    assert schedule.due(1_500_000_000, now=12.0) == 11.5
    assert schedule.due(0, now=12.5) == 12.5
    assert schedule.rebased == 2


def test_a_gap_longer_than_max_gap_is_not_waited_for():
    schedule = PlaybackSchedule(1.0, 5 * S)
    schedule.due(0, now=0.0)
    assert schedule.due(5 * S, now=0.0) == 5.0          # at the limit: waited for
    assert schedule.due(11 * S, now=5.0) == 5.0         # 6 s later: a new timeline
    assert schedule.rebased == 1


@pytest.mark.parametrize('rate, gap, expected', [
    (0.0, MAX_GAP, 'rate must be > 0, got 0.0'),
    (float('nan'), MAX_GAP, 'rate must be > 0, got nan'),
    (1.0, 0, 'max_gap must be > 0 ns, got 0')])
def test_bad_arguments_are_one_line_errors(rate, gap, expected):
    with pytest.raises(BringupError, match=expected):
        PlaybackSchedule(rate, gap)
