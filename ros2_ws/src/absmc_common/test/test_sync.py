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


def test_latest_waits_for_every_trigger_stream_whatever_the_order():
    aligner = SampleAligner(('joints', 'motors', 'reference'), policy='latest',
                            trigger=('joints', 'motors'))
    assert aligner.push('joints', 'j0') is None
    assert aligner.push('motors', 'm0') is None            # no reference yet
    # The first sample is out once every stream has delivered.
    assert aligner.push('reference', 'r0') == {'joints': 'j0', 'motors': 'm0', 'reference': 'r0'}
    assert aligner.push('reference', 'r1') is None         # not a trigger
    assert aligner.push('joints', 'j1') is None            # motors of 1 still missing
    assert aligner.push('motors', 'm1') == {'joints': 'j1', 'motors': 'm1', 'reference': 'r1'}
    # The next sample's halves arrive in the other order; the newest of each is used.
    assert aligner.push('motors', 'm2') is None
    assert aligner.push('reference', 'r2') is None
    assert aligner.push('joints', 'j2') == {'joints': 'j2', 'motors': 'm2', 'reference': 'r2'}
    assert aligner.released == 3


def test_latest_with_every_stream_as_trigger_drops_stale_messages():
    streams = ('joints', 'estimate')
    aligner = SampleAligner(streams, policy='latest', trigger=streams)
    aligner.push('joints', 'j0')
    assert aligner.push('estimate', 'e0') == {'joints': 'j0', 'estimate': 'e0'}
    aligner.push('joints', 'j1')
    aligner.push('joints', 'j2')                           # the estimate of 1 is late
    assert aligner.push('estimate', 'e2') == {'joints': 'j2', 'estimate': 'e2'}


def test_bad_arguments_name_the_value():
    with pytest.raises(ValueError, match="policy: expected exact or latest, got 'newest'"):
        SampleAligner(('a',), policy='newest')
    with pytest.raises(ValueError, match=r"trigger: \['c'\] are not among the streams"):
        SampleAligner(('a', 'b'), policy='latest', trigger=('a', 'c'))
