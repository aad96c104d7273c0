"""The integer-ns sample clock."""

import pytest

from absmc_common.timing import ns_to_s, period_to_ns, sample_time_ns


@pytest.mark.parametrize('period, expected', [(0.001, 1_000_000), (1e-9, 1), (0.0005, 500_000),
                                              (0.01, 10_000_000), (1.0, 1_000_000_000),
                                              (1e-4, 100_000)])
def test_period_to_ns_whole_periods(period, expected):
    result = period_to_ns(period)
    assert result == expected and isinstance(result, int)


@pytest.mark.parametrize('period', [0.0, -0.001, 1e-10, 1.5e-9, 0.0010000001, 2.5e-6 + 3e-10])
def test_period_to_ns_refuses_zero_negative_and_fractional_ns(period):
    with pytest.raises(ValueError, match='sample_period .* is not a positive whole number of ns'):
        period_to_ns(period)


def test_sample_time_is_exact_integer_arithmetic():
    assert sample_time_ns(0, 1_000_000) == 0
    assert sample_time_ns(3, 1_000_000) == 3_000_000
    # 10**10 samples of 1 ms: no float rounding in the stamp.
    assert sample_time_ns(10 ** 10, 1_000_000) == 10 ** 16


def test_ns_to_s_is_the_single_conversion():
    assert ns_to_s(1_500_000) == 1_500_000 * 1e-9
    assert ns_to_s(0) == 0.0
    assert ns_to_s(sample_time_ns(5000, period_to_ns(0.001))) == pytest.approx(5.0, abs=1e-15)
