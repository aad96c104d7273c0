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


def test_newest_drops_a_sample_that_completes_after_a_newer_state():
    aligner = SampleAligner(('joints', 'estimate'), policy='newest')
    aligner.push('joints', 'j0')
    aligner.push('joints', 'j1')                      # the estimate of 0 is late
    assert aligner.push('estimate', 'e0') is None     # 0 is stale: dropped, never mixed
    assert aligner.push('estimate', 'e1') == {'joints': 'j1', 'estimate': 'e1'}
    assert (aligner.released, aligner.dropped) == (1, 1)
    # several stale samples at once: only the newest complete one is released
    for k in (2, 3, 4):
        aligner.push('joints', f'j{k}')
    aligner.push('estimate', 'e2')
    aligner.push('estimate', 'e3')
    assert aligner.pending() == {'joints': 1, 'estimate': 0}
    assert aligner.push('estimate', 'e4') == {'joints': 'j4', 'estimate': 'e4'}
    assert aligner.dropped == 3


def test_bad_arguments_name_the_value():
    with pytest.raises(ValueError, match="policy: expected exact or newest, got 'latest'"):
        SampleAligner(('a',), policy='latest')
    with pytest.raises(ValueError, match=r"lead: 'c' is not among the streams"):
        SampleAligner(('a', 'b'), policy='newest', lead='c')
