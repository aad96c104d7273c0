"""Signals of a run on a realistic plant: measured against true, spectra, reversals (ROS-free).

The pure parts of the realism figures (:mod:`absmc_analysis.plots_realism`):

- :func:`measured_pairs`: the (true, measured) pairs a trace holds (its sensors' values
  beside the true state, present only when the sensors are not ideal);
- :func:`amplitude_spectrum` and :func:`band_share`: the one-sided amplitude spectrum of
  the control effort (Hann window) and the share of its power in a band, the chattering
  measure (power above :data:`CHATTER_BAND_HZ`);
- :func:`reversals` and :func:`reversal_stats`: the velocity reversals of the reference
  (zero crossings of yd_dot), around which a joint with stiction sticks (the paper's Fig. 5).
"""

import numpy as np

from absmc_experiment.errors import ExperimentError

# The chattering band: command power above this frequency in Hz (a 1 kHz loop's upper half
# decade; the shipped tasks move below 1 Hz).
CHATTER_BAND_HZ = 50.0
# The per-joint metric a realistic run's metrics document adds (:func:`realism_metrics`),
# with its unit (a share of the power: none).
REALISM_METRIC_UNITS = {'u_power_share_above_50hz': ''}
# Spectral peaks are looked for above this frequency in Hz (the tasks' own harmonics lie
# below it): a limit cycle or chattering line.
PEAK_SEARCH_HZ = 2.0
# A joint whose true velocity is within this of zero (rad/s) is at rest (stiction holds it
# at exactly 0).
REST_VELOCITY = 1e-9

# (Trace attribute of the truth, of the measurement, label, unit).
MEASURED_SIGNALS = (
    ('position', 'measured_position', 'position q', 'rad'),
    ('velocity', 'measured_velocity', 'velocity dq', 'rad/s'),
    ('current', 'measured_current', 'current i', 'A'),
)


def measured_pairs(trace):
    """The signals of which the trace holds both the truth and the measurement.

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace

    Returns
    -------
    list of tuple
        ``(label, unit, true, measured)`` per signal in MEASURED_SIGNALS order, arrays of
        shape (K, n); empty for a run with ideal sensors (no ``measured_*``).
    """
    pairs = []
    for true_key, measured_key, label, unit in MEASURED_SIGNALS:
        true = getattr(trace, true_key, None)
        measured = getattr(trace, measured_key, None)
        if true is None or measured is None:
            continue
        true, measured = np.asarray(true, float), np.asarray(measured, float)
        if measured.shape != true.shape:
            raise ExperimentError(f'{measured_key} has shape {measured.shape}, expected '
                                  f'{true.shape} as {true_key}')
        pairs.append((label, unit, true, measured))
    return pairs


def has_measurements(trace):
    """Whether the trace holds a measurement beside the truth (a realistic plant's sensors)."""
    return any(getattr(trace, key, None) is not None for _, key, _, _ in MEASURED_SIGNALS)


def window_mask(time, start=None, end=None):
    """Samples with start <= t <= end (either bound optional), as a bool array."""
    t = np.asarray(time, float)
    mask = np.ones(t.shape, bool)
    if start is not None:
        mask &= t >= start - 1e-12
    if end is not None:
        mask &= t <= end + 1e-12
    return mask


def hann(count):
    """The periodic Hann window of count samples (exact coherent gain count / 2)."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(count) / count)


def amplitude_spectrum(values, sample_period):
    """One-sided amplitude spectrum of a signal's fluctuation about its mean.

    The mean is removed, a periodic Hann window applied and the FFT scaled by the window's
    coherent gain, so that a sinusoid A cos(2 pi f t) whose frequency falls on a bin shows
    amplitude A there.

    Parameters
    ----------
    values : ndarray, shape (K,)
        Samples (any unit, for example u in V), uniform in time.
    sample_period : float
        Ts in s.

    Returns
    -------
    frequency : ndarray, shape (K // 2 + 1,)
        Bin frequencies in Hz, k / (K Ts).
    amplitude : ndarray, shape (K // 2 + 1,)
        Amplitude per bin, the unit of values.
    power : ndarray, shape (K // 2 + 1,)
        Power per bin, |X_k|^2 of the windowed signal doubled for the one-sided bins (the
        unit of values squared, up to a constant factor: for shares).

    Raises
    ------
    ExperimentError
        For fewer than 4 samples, a non-positive sample period or non-finite samples.
    """
    x = np.asarray(values, float)
    if x.ndim != 1 or x.size < 4:
        raise ExperimentError(f'a spectrum needs at least 4 samples of one signal, got shape '
                              f'{x.shape}')
    if not sample_period > 0.0:
        raise ExperimentError(f'sample period {sample_period!r} s: expected a positive value')
    if not np.all(np.isfinite(x)):
        raise ExperimentError('a spectrum needs finite samples (the signal has NaN or inf)')
    window = hann(x.size)
    spectrum = np.fft.rfft((x - x.mean()) * window)
    frequency = np.fft.rfftfreq(x.size, sample_period)
    amplitude = np.abs(spectrum) / window.sum()
    power = np.abs(spectrum) ** 2
    # one-sided: every bin but DC (and Nyquist, for an even count) holds its mirror's half
    one_sided = slice(1, None if x.size % 2 else -1)
    amplitude[one_sided] *= 2.0
    power[one_sided] *= 2.0
    return frequency, amplitude, power


def band_share(frequency, power, low, high=np.inf):
    """Share of the power (DC left out) in low < f <= high.

    Parameters
    ----------
    frequency, power : ndarray, shape (M,)
        From :func:`amplitude_spectrum`.
    low, high : float
        Band edges in Hz.

    Returns
    -------
    float
        In [0, 1]; NaN when the signal has no power outside DC (a constant).
    """
    frequency = np.asarray(frequency, float)
    power = np.asarray(power, float)
    total = float(np.sum(power[frequency > 0.0]))
    if not total > 0.0:
        return float('nan')
    return float(np.sum(power[(frequency > low) & (frequency <= high)]) / total)


def spectral_peak(frequency, amplitude, low=0.0):
    """The largest local maximum of the amplitude above low Hz.

    Local maxima only, so the falling skirt of a line below low (the task's, leaking
    through the window) is not taken for a peak at low.

    Returns
    -------
    tuple of float
        (frequency Hz, amplitude), NaNs when there is no local maximum above low.
    """
    frequency = np.asarray(frequency, float)
    amplitude = np.asarray(amplitude, float)
    inner = np.arange(1, amplitude.size - 1)
    peaks = inner[(amplitude[inner] > amplitude[inner - 1])
                  & (amplitude[inner] >= amplitude[inner + 1]) & (frequency[inner] > low)]
    if peaks.size == 0:
        return float('nan'), float('nan')
    k = peaks[np.argmax(amplitude[peaks])]
    return float(frequency[k]), float(amplitude[k])


def effort_spectrum(trace, joint, window_start=None, window_end=None):
    """The command's spectrum of one joint over the evaluation window.

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
    joint : int
        Joint index.
    window_start, window_end : float, optional
        In s.

    Returns
    -------
    tuple
        (frequency Hz, amplitude V, power, chattering share above CHATTER_BAND_HZ).
    """
    mask = window_mask(trace.time, window_start, window_end)
    u = np.asarray(trace.command, float)[mask, joint]
    period = float(np.median(np.diff(np.asarray(trace.time, float)[mask])))
    frequency, amplitude, power = amplitude_spectrum(u, period)
    return frequency, amplitude, power, band_share(frequency, power, CHATTER_BAND_HZ)


def realism_metrics(trace, window):
    """The per-joint metrics of a run on a realistic plant (REALISM_METRIC_UNITS).

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
    window : sequence of float
        [start, end] of the evaluation window in s.

    Returns
    -------
    dict
        ``{joint name: {'u_power_share_above_50hz': share or None}}``: the share of the
        power of u about its mean above CHATTER_BAND_HZ over the window
        (:func:`effort_spectrum`); None for a constant command.
    """
    result = {}
    for j, name in enumerate(trace.joint_names):
        share = effort_spectrum(trace, j, window[0], window[1])[3]
        result[name] = {'u_power_share_above_50hz': None if np.isnan(share) else share}
    return result


def reversals(time, velocity, start=None, end=None, margin=0.0):
    """Times at which a velocity changes sign (linear interpolation between samples).

    A stretch of exact zeros between samples of opposite sign is one reversal, at its
    middle; a stretch between samples of the same sign (a hold) is none.

    Parameters
    ----------
    time : ndarray, shape (K,)
        t_k in s, increasing.
    velocity : ndarray, shape (K,)
        For example the reference velocity yd_dot in rad/s.
    start, end : float, optional
        Keep reversals with start + margin <= t_r <= end - margin (s).
    margin : float
        In s: the room a figure needs around each reversal.

    Returns
    -------
    ndarray, shape (R,)
        Reversal times in s, increasing.
    """
    t = np.asarray(time, float)
    v = np.asarray(velocity, float)
    moving = np.flatnonzero(v != 0.0)
    if moving.size < 2:
        return np.empty(0)
    before, after = moving[:-1], moving[1:]
    flips = np.sign(v[before]) != np.sign(v[after])
    before, after = before[flips], after[flips]
    adjacent = after == before + 1
    t0, t1, v0, v1 = t[before], t[after], v[before], v[after]
    crossing = np.where(adjacent, t0 - v0 * (t1 - t0) / np.where(adjacent, v1 - v0, 1.0),
                        0.5 * (t[np.minimum(before + 1, t.size - 1)]
                               + t[np.maximum(after - 1, 0)]))
    keep = np.ones(crossing.shape, bool)
    if start is not None:
        keep &= crossing >= start + margin - 1e-12
    if end is not None:
        keep &= crossing <= end - margin + 1e-12
    return crossing[keep]


def reversal_half_width(reversal_times, longest=0.25):
    """Half width in s of the span drawn around each reversal: at most longest, and under
    half the shortest spacing of the reversals so spans do not overlap."""
    gaps = np.diff(np.asarray(reversal_times, float))
    if gaps.size:
        return float(min(longest, 0.45 * gaps.min()))
    return float(longest)


def reference_reversals(trace, joint, window_start=None, half_width=None, count=None):
    """The reference velocity's reversals of a joint inside the evaluation window.

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
    joint : int
    window_start : float, optional
        Evaluation start in s.
    half_width : float, optional
        Span in s needed on each side (default :func:`reversal_half_width` of them all).
    count : int, optional
        At most this many, the first ones.

    Returns
    -------
    tuple
        (reversal times in s, shape (R,), half width in s).
    """
    t = np.asarray(trace.time, float)
    reference_velocity = np.asarray(trace.reference, float)[:, 1, joint]
    every = reversals(t, reference_velocity, window_start, t[-1])
    if half_width is None:
        half_width = reversal_half_width(every)
    found = reversals(t, reference_velocity, window_start, t[-1], half_width)
    return (found if count is None else found[:count]), half_width


def reversal_stats(trace, joint, reversal_time, half_width):
    """What the joint did around one reference reversal.

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
    joint : int
    reversal_time, half_width : float
        The span [t_r - half_width, t_r + half_width] in s.

    Returns
    -------
    dict
        ``rest_s``: time the true velocity stayed at rest (|dq| <= REST_VELOCITY), s;
        ``velocity_reversals``: sign changes of the true velocity (1 for a clean reversal,
        more when the joint sticks and slips back and forth); ``max_abs_error``: the
        largest |e| in rad.
    """
    t = np.asarray(trace.time, float)
    mask = window_mask(t, reversal_time - half_width, reversal_time + half_width)
    velocity = np.asarray(trace.velocity, float)[mask, joint]
    error = (np.asarray(trace.position, float)[mask, joint]
             - np.asarray(trace.reference, float)[mask, 0, joint])
    period = float(np.median(np.diff(t[mask]))) if np.count_nonzero(mask) > 1 else 0.0
    rest = np.abs(velocity) <= REST_VELOCITY
    moving = velocity.copy()
    moving[rest] = 0.0
    return {'rest_s': float(np.count_nonzero(rest) * period),
            'velocity_reversals': int(reversals(t[mask], moving).size),
            'max_abs_error': float(np.max(np.abs(error))) if error.size else float('nan')}


def measurement_error_rms(trace, window_start=None):
    """RMS of measured - true per signal and joint over the window.

    Returns
    -------
    dict
        ``{label: (unit, ndarray shape (n,))}`` for the signals of :func:`measured_pairs`.
    """
    mask = window_mask(trace.time, window_start)
    result = {}
    for label, unit, true, measured in measured_pairs(trace):
        difference = measured[mask] - true[mask]
        result[label] = (unit, np.sqrt(np.nanmean(np.square(difference), axis=0)))
    return result


def zoom_span(trace, window_start=None, width=0.2):
    """A readable span for the measured-against-true figures, [start, end] in s.

    Centred on the first reference reversal of the first joint that has one in the window
    (near rest the encoder's steps and the velocity estimate's noise are plain to see), else
    starting at the window start; clipped to the run.
    """
    t = np.asarray(trace.time, float)
    first = t[0] if window_start is None else max(float(window_start), t[0])
    width = min(float(width), float(t[-1] - t[0]))
    for joint in range(len(trace.joint_names)):
        found = reversals(t, np.asarray(trace.reference, float)[:, 1, joint], first, t[-1],
                          0.5 * width)
        if found.size:
            return float(found[0] - 0.5 * width), float(found[0] + 0.5 * width)
    start = min(first, float(t[-1]) - width)
    return float(start), float(start + width)
