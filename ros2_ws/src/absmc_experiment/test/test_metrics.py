"""compute_metrics on synthetic traces with known answers; Trace files."""

import math

import numpy as np
import pytest

from absmc_experiment.errors import ExperimentError
from absmc_experiment.metrics import compute_metrics, METRIC_UNITS, Trace


def make_trace(time, error, command=None, truth=None, estimate=None, reference=None):
    """One-joint trace with position = reference + error (reference 0 unless given)."""
    time = np.asarray(time, float)
    k = time.size
    ref = np.zeros((k, 4, 1)) if reference is None else reference
    return Trace(
        time=time, joint_names=['joint_1'],
        position=(ref[:, 0, 0] + np.asarray(error, float)).reshape(k, 1),
        velocity=np.zeros((k, 1)), current=np.zeros((k, 1)), reference=ref,
        command=(np.zeros(k) if command is None else np.asarray(command, float)).reshape(k, 1),
        true_disturbance=np.zeros((k, 2, 1)) if truth is None else truth,
        estimated_disturbance=estimate, scenario='synthetic', controller='none')


def joint(result):
    return result['per_joint']['joint_1']


def test_rms_and_max_of_a_sine_over_whole_periods():
    samples_per_period, amplitude = 1000, 0.3
    dt = 2.0 * math.pi / samples_per_period
    time = np.arange(3 * samples_per_period) * dt
    reference = np.zeros((time.size, 4, 1))
    reference[:, 0, 0] = np.cos(time)                       # the error is position - yd
    trace = make_trace(time, amplitude * np.sin(time), reference=reference)
    # Exactly two periods: samples 0 .. 2N-1.
    result = compute_metrics(trace, window_start=0.0, window_end=time[2 * samples_per_period - 1])
    assert joint(result)['rms_error'] == pytest.approx(amplitude / math.sqrt(2.0), rel=1e-12)
    assert joint(result)['max_error'] == pytest.approx(amplitude, rel=1e-12)
    assert result['window'] == [0.0, pytest.approx(time[2 * samples_per_period - 1])]


def test_error_sign_is_position_minus_reference():
    time = np.arange(100) * 0.01
    trace = make_trace(time, np.full(100, -0.2))
    assert joint(compute_metrics(trace, 0.0))['max_error'] == pytest.approx(0.2)


def test_itae_of_a_constant_error():
    dt, error = 1e-3, 0.02
    time = np.arange(10001) * dt                            # 0 .. 10 s
    trace = make_trace(time, np.full(time.size, -error))
    t0, t1 = 5.0, 10.0
    expected = error * (t1 ** 2 - t0 ** 2) / 2.0              # integral of t*|e| dt
    itae = joint(compute_metrics(trace, t0))['itae']
    assert itae == pytest.approx(expected, rel=2.0 * dt / (t1 - t0))


def test_total_variation_of_a_square_wave():
    dt, half_period, level = 1e-3, 50, 2.0
    k = 1001                                                # 1 s window
    time = np.arange(k) * dt
    square = level * np.where((np.arange(k) // half_period) % 2 == 0, 1.0, -1.0)
    trace = make_trace(time, np.zeros(k), command=square)
    metrics = joint(compute_metrics(trace, 0.0))
    jumps = np.count_nonzero(np.diff(square))
    assert jumps == 20
    assert metrics['tv_u_per_s'] == pytest.approx(jumps * 2.0 * level / 1.0, rel=1e-12)
    assert metrics['rms_du_dt'] == pytest.approx(
        2.0 * level / dt * math.sqrt(jumps / (k - 1)), rel=1e-12)
    assert metrics['max_abs_u'] == level
    assert metrics['rms_u'] == pytest.approx(level)


def test_total_variation_only_counts_the_window():
    time = np.arange(2001) * 1e-3
    command = np.where(time < 1.0, np.sin(500.0 * time), 1.0)   # chatter before t = 1 s only
    metrics = joint(compute_metrics(make_trace(time, np.zeros(time.size), command), 1.0))
    assert metrics['tv_u_per_s'] == 0.0 and metrics['rms_du_dt'] == 0.0


def test_observer_relative_error():
    time = np.arange(2000) * 1e-3
    truth = np.zeros((time.size, 2, 1))
    truth[:, 1, 0] = 4000.0 * np.sin(time)
    estimate = truth * 0.9
    metrics = joint(compute_metrics(make_trace(time, np.zeros(time.size), truth=truth,
                                               estimate=estimate), 0.0))
    assert metrics['ndo_rel_rms_d3'] == pytest.approx(0.1, rel=1e-12)
    assert metrics['ndo_rms_error_d3'] == pytest.approx(
        0.1 * np.sqrt(np.mean(truth[:, 1, 0] ** 2)), rel=1e-12)
    assert metrics['ndo_rel_rms_d2'] is None                # zero truth: no relative error
    assert metrics['ndo_rms_error_d2'] == 0.0


def test_observer_metrics_are_none_without_observer():
    time = np.arange(10) * 0.1
    metrics = joint(compute_metrics(make_trace(time, np.zeros(10)), 0.0))
    for key in ('ndo_rms_error_d2', 'ndo_rms_error_d3', 'ndo_rel_rms_d2', 'ndo_rel_rms_d3'):
        assert metrics[key] is None
    assert set(metrics) == set(METRIC_UNITS)


@pytest.mark.parametrize('start, end', [(5.0, None), (0.95, None), (0.2, 0.1), (0.45, 0.45)])
def test_window_too_short(start, end):
    time = np.arange(10) * 0.1                              # 0 .. 0.9 s
    with pytest.raises(ExperimentError, match='fewer than two samples'):
        compute_metrics(make_trace(time, np.zeros(10)), start, end)


def test_window_of_two_samples_is_enough():
    time = np.arange(10) * 0.1
    result = compute_metrics(make_trace(time, np.zeros(10), command=np.arange(10.0)), 0.8)
    assert result['window'] == [pytest.approx(0.8), pytest.approx(0.9)]
    assert joint(result)['tv_u_per_s'] == pytest.approx(1.0 / 0.1)


def test_trace_round_trip(tmp_path):
    time = np.arange(5) * 0.001
    truth = np.random.default_rng(1).normal(size=(5, 2, 1))
    trace = make_trace(time, np.linspace(0, 1, 5), command=np.arange(5.0), truth=truth,
                       estimate=truth + 1.0)
    trace.diagnostics = np.ones((5, 2, 1))
    trace.diagnostic_labels = ['s1', 's2']
    trace.save(tmp_path / 'trace.npz')
    loaded = Trace.load(tmp_path / 'trace.npz')
    for key in ('time', 'position', 'velocity', 'current', 'reference', 'command',
                'true_disturbance', 'estimated_disturbance', 'diagnostics'):
        np.testing.assert_array_equal(getattr(loaded, key), getattr(trace, key))
    assert loaded.joint_names == ['joint_1'] and loaded.diagnostic_labels == ['s1', 's2']
    assert (loaded.scenario, loaded.controller) == ('synthetic', 'none')


def test_trace_without_optional_arrays_round_trips(tmp_path):
    trace = make_trace(np.arange(3) * 0.1, np.zeros(3))
    trace.save(tmp_path / 'bare.npz')
    loaded = Trace.load(tmp_path / 'bare.npz')
    assert loaded.estimated_disturbance is None and loaded.diagnostics is None
    assert loaded.diagnostic_labels == []


@pytest.mark.parametrize('content', [None, b'not an npz file'])
def test_unreadable_trace_is_an_analysis_error(tmp_path, content):
    path = tmp_path / 'trace.npz'
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ExperimentError, match='cannot read trace'):
        Trace.load(path)


def test_trace_missing_an_array_is_an_analysis_error(tmp_path):
    trace = make_trace(np.arange(3) * 0.1, np.zeros(3))
    trace.save(tmp_path / 'full.npz')
    with np.load(tmp_path / 'full.npz') as data:
        arrays = {key: data[key] for key in data.files if key != 'command'}
    np.savez(tmp_path / 'partial.npz', **arrays)
    with pytest.raises(ExperimentError,
                       match="cannot read trace .*partial.npz': no array command"):
        Trace.load(tmp_path / 'partial.npz')


def test_plain_npy_is_not_a_trace(tmp_path):
    path = tmp_path / 'array.npy'
    np.save(path, np.zeros(3))
    with pytest.raises(ExperimentError, match='not an .npz archive'):
        Trace.load(path)


def test_box_wrist_forces_sum_deviation_and_share():
    # left wrist -12 N, right -18 N, a +-1.5 N swing on the left after t = 0.5 s
    time = np.arange(11) * 0.1
    trace = make_trace(time, np.zeros(11))
    wrench = np.zeros((11, 2, 6))
    wrench[:, 0, 2], wrench[:, 1, 2] = -12.0, -18.0
    wrench[6:, 0, 2] += [1.5, -1.5, 1.5, -1.5, 0.0]
    trace.wrist_wrench = wrench
    trace.box_pose = np.zeros((11, 7))
    box = compute_metrics(trace, window_start=0.0)['box']
    assert box['wrist_force_z_sum_mean_n'] == pytest.approx(-30.0)
    assert box['wrist_force_z_sum_deviation_max_n'] == pytest.approx(1.5)
    assert box['wrist_force_z_share_max'] == pytest.approx(0.6)            # the right arm
    # the window's samples only: t >= 0.55 s holds the swing, its mean -30 N again
    late = compute_metrics(trace, window_start=0.55)['box']
    assert late['wrist_force_z_sum_deviation_max_n'] == pytest.approx(1.5)
    assert late['wrist_force_z_mean_n'] == [pytest.approx(-12.0), pytest.approx(-18.0)]
