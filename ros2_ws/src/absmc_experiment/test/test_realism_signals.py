"""The realistic plant's signals, the pure parts of its figures, on hand-made signals: the
spectrum, the reversal finder, the measured-vs-true selection, the stick-slip counts, the
chattering share in the metrics document (the report and compare of offline runs:
tests/test_realism_report.py)."""

import numpy as np
import pytest

from absmc_experiment import realism_signals as signals
from absmc_experiment.document import metrics_document
from absmc_experiment.errors import ExperimentError
from absmc_experiment.metrics import METRIC_UNITS, Trace


# --- spectrum ------------------------------------------------------------------------------
def test_spectrum_of_a_sinusoid_on_a_bin_has_its_amplitude_there():
    period, count, frequency, amplitude = 1e-3, 2000, 62.5, 0.7   # bin 125
    t = np.arange(count) * period
    u = 3.0 + amplitude * np.cos(2 * np.pi * frequency * t + 0.4)
    f, a, power = signals.amplitude_spectrum(u, period)
    assert f.shape == a.shape == power.shape == (count // 2 + 1,)
    assert f[1] == pytest.approx(1.0 / (count * period))
    peak = int(np.argmax(a))
    assert f[peak] == pytest.approx(frequency)
    assert a[peak] == pytest.approx(amplitude, rel=1e-12)
    # the periodic Hann window spreads an on-bin tone over three bins: A/2 on either side
    assert a[peak - 1] == pytest.approx(amplitude / 2, rel=1e-9)
    assert a[peak + 1] == pytest.approx(amplitude / 2, rel=1e-9)
    assert a[0] == pytest.approx(0.0, abs=1e-12)             # the mean is removed
    assert np.max(np.delete(a, [peak - 1, peak, peak + 1])) < 1e-9


def test_band_share_of_two_tones_is_their_power_ratio():
    period, count = 1e-3, 4000
    t = np.arange(count) * period
    low, high = 2.0, 0.5          # V, at 10 Hz and 120 Hz (both on bins)
    u = low * np.sin(2 * np.pi * 10.0 * t) + high * np.sin(2 * np.pi * 120.0 * t)
    f, _, power = signals.amplitude_spectrum(u, period)
    expected = high ** 2 / (low ** 2 + high ** 2)
    assert signals.band_share(f, power, signals.CHATTER_BAND_HZ) == pytest.approx(expected)
    assert signals.band_share(f, power, 0.0, signals.CHATTER_BAND_HZ) == \
        pytest.approx(1.0 - expected)
    assert signals.spectral_peak(f, _, 20.0) == pytest.approx((120.0, high))
    # just above the 10 Hz line, its skirt falls: no peak there, the 120 Hz line is it
    assert signals.spectral_peak(f, _, 10.3) == pytest.approx((120.0, high))
    assert signals.spectral_peak(f, _, 5.0) == pytest.approx((10.0, low))
    assert signals.spectral_peak(f, _, 121.0)[1] < 1e-9            # rounding noise only
    assert np.isnan(signals.spectral_peak(f, 1.0 / (1.0 + f), 0.0)[0])   # no local maximum


def test_spectrum_of_a_constant_has_no_share_and_bad_input_is_refused():
    f, a, power = signals.amplitude_spectrum(np.full(100, 2.5), 1e-3)
    assert np.all(a == 0.0)
    assert np.isnan(signals.band_share(f, power, 50.0))
    with pytest.raises(ExperimentError, match='at least 4 samples'):
        signals.amplitude_spectrum(np.zeros(3), 1e-3)
    with pytest.raises(ExperimentError, match='sample period 0.0'):
        signals.amplitude_spectrum(np.zeros(10), 0.0)
    with pytest.raises(ExperimentError, match='finite'):
        signals.amplitude_spectrum(np.r_[np.zeros(9), np.nan], 1e-3)


# --- reversals -----------------------------------------------------------------------------
def test_reversals_of_a_sine_reference_are_its_velocity_zeros():
    t = np.arange(20001) * 1e-3                      # 0 .. 20 s
    velocity = np.cos(t)                             # yd = sin t
    expected = np.pi / 2 + np.pi * np.arange(6)      # 1.571, 4.712, ..., 17.279
    found = signals.reversals(t, velocity)
    np.testing.assert_allclose(found, expected, atol=1e-9)
    # inside [5, 20] s with 0.25 s of room on each side
    np.testing.assert_allclose(signals.reversals(t, velocity, 5.0, 20.0, 0.25), expected[2:],
                               atol=1e-9)
    np.testing.assert_allclose(signals.reversals(t, velocity, 5.0, 17.1), expected[2:5],
                               atol=1e-9)


def test_a_hold_is_no_reversal_and_a_rest_between_opposite_signs_is_one_at_its_middle():
    t = np.arange(10) * 0.1
    hold = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    assert signals.reversals(t, hold).size == 0
    rest = np.array([1.0, 1.0, 0.0, 0.0, 0.0, -1.0, -1.0, -1.0, -1.0, -1.0])
    np.testing.assert_allclose(signals.reversals(t, rest), [0.3])
    assert signals.reversals(t, np.zeros(10)).size == 0
    assert signals.reversal_half_width([1.0, 2.0, 3.0], longest=0.25) == 0.25
    assert signals.reversal_half_width([1.0, 1.2], longest=0.25) == pytest.approx(0.09)


def synthetic_trace(measured=True, rest_samples=30):
    """One joint, yd = sin t over 0 .. 3 s at 1 ms; the joint follows it but rests for
    rest_samples samples after the reversal at pi/2 (as stiction holds it)."""
    t = np.arange(3001) * 1e-3
    count = t.size
    reference = np.zeros((count, 4, 1))
    reference[:, 0, 0], reference[:, 1, 0] = np.sin(t), np.cos(t)
    velocity = np.cos(t)
    k = int(np.searchsorted(t, np.pi / 2))
    velocity[k:k + rest_samples] = 0.0
    position = np.sin(t)[:, None]
    trace = Trace(time=t, joint_names=['joint_1'], position=position,
                  velocity=velocity[:, None], current=np.zeros((count, 1)),
                  reference=reference, command=np.sin(t)[:, None],
                  true_disturbance=np.zeros((count, 2, 1)))
    if measured:
        trace.measured_position = position + 1e-4
        trace.measured_current = np.full((count, 1), 0.02)
    return trace


def test_reversal_stats_count_the_rest_and_the_sign_changes():
    trace = synthetic_trace(rest_samples=30)
    found, half = signals.reference_reversals(trace, 0, 0.5)
    np.testing.assert_allclose(found, [np.pi / 2], atol=1e-9)
    assert half == 0.25
    stats = signals.reversal_stats(trace, 0, found[0], half)
    assert stats['rest_s'] == pytest.approx(0.030)
    assert stats['velocity_reversals'] == 1
    assert stats['max_abs_error'] == 0.0
    # a joint that slips back and forth: three sign changes of its velocity
    trace.velocity[int(np.searchsorted(trace.time, np.pi / 2 + 0.1)), 0] = 0.5
    assert signals.reversal_stats(trace, 0, found[0], half)['velocity_reversals'] == 3


# --- measured against true -----------------------------------------------------------------
def test_measured_pairs_are_the_signals_the_trace_measured():
    trace = synthetic_trace()
    pairs = signals.measured_pairs(trace)
    assert [label for label, *_ in pairs] == ['position q', 'current i']
    label, unit, true, measured = pairs[0]
    assert unit == 'rad' and true is not measured
    np.testing.assert_allclose(measured - true, 1e-4)
    rms = signals.measurement_error_rms(trace, 1.0)
    assert list(rms) == ['position q', 'current i']
    np.testing.assert_allclose(rms['current i'][1], [0.02])
    assert signals.has_measurements(trace)
    ideal = synthetic_trace(measured=False)
    assert signals.measured_pairs(ideal) == [] and not signals.has_measurements(ideal)
    trace.measured_velocity = np.zeros((5, 1))
    with pytest.raises(ExperimentError, match=r'measured_velocity has shape \(5, 1\)'):
        signals.measured_pairs(trace)


def test_zoom_is_centred_on_the_first_reversal_in_the_window():
    trace = synthetic_trace()
    start, end = signals.zoom_span(trace, 0.5, 0.2)
    assert (start + end) / 2 == pytest.approx(np.pi / 2)
    assert end - start == pytest.approx(0.2)
    start, end = signals.zoom_span(trace, 2.0, 0.2)    # no reversal after 2 s
    assert (start, end) == pytest.approx((2.0, 2.2))


def test_only_a_realistic_document_holds_the_chattering_share():
    trace = synthetic_trace()
    t = trace.time
    trace.command = 2.0 + 0.1 * np.sin(2 * np.pi * 100.0 * t)[:, None]     # all above 50 Hz
    ideal = metrics_document(trace, 0.5, 1e-3, 'synthetic', 'trace')
    assert ideal['units'] == METRIC_UNITS
    assert 'u_power_share_above_50hz' not in ideal['per_joint']['joint_1']
    realistic = metrics_document(trace, 0.5, 1e-3, 'synthetic', 'trace',
                                 realism={'profile': 'realistic'})
    share = realistic['per_joint']['joint_1'].pop('u_power_share_above_50hz')
    assert share == signals.effort_spectrum(trace, 0, 0.5)[3]
    assert share > 0.999
    assert realistic['per_joint'] == ideal['per_joint']
    assert realistic['units'] == dict(METRIC_UNITS, u_power_share_above_50hz='')
    trace.command = 2.0 + 0.1 * np.sin(2 * np.pi * 10.0 * t)[:, None]      # all below
    below = metrics_document(trace, 0.5, 1e-3, 'synthetic', 'trace',
                             realism={'profile': 'realistic'})
    assert below['per_joint']['joint_1']['u_power_share_above_50hz'] < 1e-3
    trace.command = np.ones_like(trace.command)
    constant = metrics_document(trace, 0.5, 1e-3, 'synthetic', 'trace',
                                realism={'profile': 'realistic'})
    assert constant['per_joint']['joint_1']['u_power_share_above_50hz'] is None
