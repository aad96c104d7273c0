"""Aligning a node's per-sample inputs."""

import pytest

from absmc_common.sync import SampleAligner


def test_exact_releases_the_ith_message_of_every_stream_together():
    aligner = SampleAligner(('joints', 'motors'))
    assert aligner.push('joints', 'j0') is None
    assert aligner.push('joints', 'j1') is None
    assert aligner.push('motors', 'm0') == {'joints': 'j0', 'motors': 'm0'}
    assert aligner.push('motors', 'm1') == {'joints': 'j1', 'motors': 'm1'}
    assert aligner.released == 2 and aligner.pending() == {'joints': 0, 'motors': 0}


def test_exact_refuses_streams_that_drift_apart():
    aligner = SampleAligner(('a', 'b'), max_pending=2)
    aligner.push('a', 0)
    aligner.push('a', 1)
    with pytest.raises(RuntimeError, match="input stream 'a' is 3 messages ahead"):
        aligner.push('a', 2)


def test_newest_pairs_by_order_whatever_the_arrival_order():
    aligner = SampleAligner(('joints', 'reference', 'estimate'), policy='newest')
    assert aligner.push('reference', 'r0') is None
    assert aligner.push('joints', 'j0') is None
    assert aligner.push('estimate', 'e0') == {'joints': 'j0', 'reference': 'r0',
                                              'estimate': 'e0'}
    # the reference of 1 arrives before the state of 1: still paired with sample 1
    assert aligner.push('reference', 'r1') is None
    assert aligner.push('estimate', 'e1') is None
    assert aligner.push('joints', 'j1') == {'joints': 'j1', 'reference': 'r1',
                                            'estimate': 'e1'}
    assert (aligner.released, aligner.dropped) == (2, 0)


def test_newest_releases_a_sample_one_state_late():
    aligner = SampleAligner(('joints', 'estimate'), policy='newest')
    aligner.push('joints', 'j0')
    aligner.push('joints', 'j1')                      # the estimate of 0 is late
    # one newer state only: 0 is released (its command one sample late, not none)
    assert aligner.push('estimate', 'e0') == {'joints': 'j0', 'estimate': 'e0'}
    assert aligner.push('estimate', 'e1') == {'joints': 'j1', 'estimate': 'e1'}
    assert (aligner.released, aligner.dropped) == (2, 0)


def test_newest_catches_up_dropping_every_other_stale_sample():
    aligner = SampleAligner(('joints', 'estimate'), policy='newest')
    for k in range(6):                                 # the controller fell behind
        aligner.push('joints', f'j{k}')
    released = [aligner.push('estimate', f'e{k}') for k in range(6)]
    # 0, 2 stale (two newer states or more) and dropped; 1, 3 released as every other one;
    # 4 and 5 are within one state of the newest: released
    assert [s and s['joints'] for s in released] == [None, 'j1', None, 'j3', 'j4', 'j5']
    assert (aligner.released, aligner.dropped) == (4, 2)


def test_newest_never_starves_an_input_that_lags_the_state():
    # As found in realtime runs on a loaded machine: the estimate of sample k arrives after
    # the state of k + 1 (or k + 2), every sample; the controller must still answer.
    for lag in (1, 2, 3):
        aligner = SampleAligner(('joints', 'estimate'), policy='newest')
        for k in range(lag):
            aligner.push('joints', f'j{k}')
        released = 0
        for k in range(lag, 100 + lag):
            aligner.push('joints', f'j{k}')
            released += aligner.push('estimate', f'e{k - lag}') is not None
        assert released >= 50, (lag, released)


def test_bad_arguments_name_the_value():
    with pytest.raises(ValueError, match="policy: expected exact or newest, got 'latest'"):
        SampleAligner(('a',), policy='latest')
    with pytest.raises(ValueError, match=r"lead: 'c' is not among the streams"):
        SampleAligner(('a', 'b'), policy='newest', lead='c')
