"""absmc_experiment.box_forces: Newton's law for the carried box, on hand-computed cases."""

import math

import numpy as np
import pytest

from absmc_experiment import box_forces
from absmc_experiment.metrics import compute_metrics, Trace


def carried_box_trace(period=0.02, samples=11, acceleration=0.5, mass=2.0, gravity=10.0):
    """A load of ``mass`` rising at constant ``acceleration``; the hands' reference held
    from sample 6 on; the wrists' vertical force -m*(g + a), split 1:2, but -18 N at
    sample 7 (2 N short of the weight, 3 N short of Newton's law)."""
    time = np.arange(samples) * period
    n = 1
    trace = Trace(time=time, joint_names=['j'], position=np.zeros((samples, n)),
                  velocity=np.zeros((samples, n)), current=np.zeros((samples, n)),
                  reference=np.zeros((samples, 4, n)), command=np.zeros((samples, n)),
                  true_disturbance=np.zeros((samples, 2, n)))
    total = np.full(samples, -mass * (gravity + acceleration))
    total[7] = -18.0
    wrench = np.zeros((samples, 2, 6))
    wrench[:, 0, 2], wrench[:, 1, 2] = total / 3.0, 2.0 * total / 3.0
    trace.wrist_wrench = wrench
    trace.box_pose = np.zeros((samples, 7))
    trace.box_pose[:, 2] = 0.1 + 0.5 * acceleration * time ** 2
    trace.box_pose[:, 6] = 1.0
    reference = np.zeros((samples, 2, 3))
    reference[:6, 0, 0] = np.arange(6) * 1e-3         # moving, then still from sample 5 on
    reference[6:, 0, 0] = reference[5, 0, 0]
    trace.ee_position = reference.copy()
    trace.ee_reference = reference
    return trace


def test_acceleration_is_the_mean_of_the_second_differences_at_k_minus_1_and_k():
    # z = 0, 0, 0, 1, 2, 3 (T = 1 s): the second differences 0, 1, 0, 0 centred at 1..4
    a = box_forces.vertical_acceleration(np.arange(6.0), [0.0, 0.0, 0.0, 1.0, 2.0, 3.0])
    assert np.isnan(a[[0, 1, 5]]).all()
    assert a[2:5].tolist() == [0.5, 0.5, 0.0]
    # a parabola's constant acceleration, at another period
    time = np.arange(8) * 1e-3
    a = box_forces.vertical_acceleration(time, 0.1 - 1.5 * time ** 2)
    assert a[2:-1] == pytest.approx(np.full(5, -3.0), rel=1e-6)
    assert np.isnan(box_forces.vertical_acceleration(np.arange(3.0), np.zeros(3))).all()


def test_newton_residual_and_hold_deviation_by_hand():
    trace = carried_box_trace()
    window = np.ones(11, bool)
    result = box_forces.load_force_metrics(trace, window, load_mass=2.0, gravity=10.0)
    # samples 2..9 have an acceleration (0.5 m/s²): residual 0 but 3 N at sample 7
    assert result['wrist_force_z_newton_residual_max_n'] == pytest.approx(3.0)
    assert result['wrist_force_z_newton_residual_rms_n'] == pytest.approx(math.sqrt(9 / 8))
    # hold: reference still from sample 5 (t = 0.10 s) to 10; |F + m*g| = 1 N, 2 N at 7
    assert result['wrist_force_z_hold_weight_deviation_max_n'] == pytest.approx(2.0)
    # the fit: F = -m*(g + a) with g + a = 10.5 at all 8 samples: m = 165/84 kg
    assert result['load_mass_fit_kg'] == pytest.approx((7 * 21.0 + 18.0) / (8 * 10.5))
    fitted = box_forces.load_force_metrics(trace, window, gravity=10.0)
    assert fitted['load_mass_fit_kg'] == result['load_mass_fit_kg']
    assert fitted['wrist_force_z_newton_residual_max_n'] == pytest.approx(
        abs(-18.0 + 165 / 84 * 10.5))


def test_the_window_and_the_holds_bound_the_samples():
    trace = carried_box_trace()
    # samples 8..10 only: sample 7's spike is outside, Newton's law holds exactly
    late = np.arange(11) >= 8
    result = box_forces.load_force_metrics(trace, late, load_mass=2.0, gravity=10.0)
    assert result['wrist_force_z_newton_residual_max_n'] == pytest.approx(0.0, abs=1e-9)
    assert result['wrist_force_z_hold_weight_deviation_max_n'] == pytest.approx(1.0)
    # no reference: no holds; a window of one sample with an acceleration: nothing
    trace.ee_reference = None
    result = box_forces.load_force_metrics(trace, late, load_mass=2.0, gravity=10.0)
    assert result['wrist_force_z_hold_weight_deviation_max_n'] is None
    assert result['wrist_force_z_newton_residual_max_n'] is not None
    short = np.arange(11) >= 9
    assert box_forces.load_force_metrics(trace, short) == dict.fromkeys(box_forces.UNITS)


def test_the_box_metrics_carry_them_and_keep_their_own():
    trace = carried_box_trace(gravity=box_forces.GRAVITY)
    box = compute_metrics(trace, window_start=0.0)['box']
    expected = box_forces.load_force_metrics(trace, np.ones(11, bool))
    assert {key: box[key] for key in box_forces.UNITS} == expected
    assert box['load_mass_fit_kg'] == pytest.approx(2.0, rel=0.1)
    assert box['wrist_force_z_sum_mean_n'] == pytest.approx(
        (10 * -2.0 * (box_forces.GRAVITY + 0.5) - 18.0) / 11)
