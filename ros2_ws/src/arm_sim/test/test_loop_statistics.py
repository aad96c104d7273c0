"""The realtime loop's latency histogram against numpy's quantiles."""

import numpy as np
import pytest

from arm_sim.loop_statistics import LatencyHistogram


def test_quantiles_match_the_sorted_samples_to_the_bin_width():
    rng = np.random.default_rng(3)
    samples = rng.gamma(4.0, 100_000.0, size=20_000).astype(np.int64)      # ~0.4 ms
    histogram = LatencyHistogram(resolution_ns=1000)
    for value in samples:
        histogram.add(value)
    assert histogram.count == samples.size
    for p in (0.0, 0.5, 0.9, 0.99, 1.0):
        expected = np.quantile(samples, p, method='inverted_cdf')
        assert expected <= histogram.quantile(p) <= expected + 1000, p
    assert histogram.max_ns == samples.max() == histogram.quantile(1.0)


def test_overflow_keeps_count_and_exact_maximum():
    histogram = LatencyHistogram(resolution_ns=1000, range_ns=10_000)
    for value in (500, 1500, 2_000_000, 3_000_000):
        histogram.add(value)
    assert histogram.quantile(0.5) == 2000.0
    assert histogram.quantile(0.99) == 3_000_000.0          # the overflow bin: the maximum


def test_empty_and_bad_arguments():
    histogram = LatencyHistogram()
    assert np.isnan(histogram.quantile(0.5)) and histogram.max_ns is None
    with pytest.raises(ValueError, match='p: expected 0 <= p <= 1, got 1.5'):
        histogram.quantile(1.5)
    with pytest.raises(ValueError, match='resolution_ns 0 and range_ns 10'):
        LatencyHistogram(resolution_ns=0, range_ns=10)
