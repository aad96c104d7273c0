"""PID + series plug-in repetitive control on the single link (cores only, no ROS).

The closed loop: AnalyticJointPlant (Table I) + PidRepetitive + SineTrajectory, with a
voltage disturbance d3 of the reference's period. The reference period pi s is 3141.59
samples: the delay lines are read at a fractional delay.
"""

import math

import numpy as np
import pytest

from absmc_common.motor_model import MotorJointModel
from absmc_controller.errors import ControllerError
from absmc_controller.pid_repetitive import FractionalDelayLine, PidRepetitive
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from trajectory_gen.trajectories import SineTrajectory

TS = 0.001  # s
OMEGA = 2.0  # rad/s
PERIOD = 2.0 * math.pi / OMEGA  # s
PERIODS = 5
# control_law.md sec. 6 PID gains; kr, m and the 41-tap Q meet sup |Q*(1 - kr*z^m*Tv)| = 0.85 < 1
# on the linearized loop (scripts/tune_pid_rc.py, rc_factor).
GAINS = {'kp': 10.0, 'ki': 20.0, 'kd': 0.2}
RC = {'period': PERIOD, 'learning_gain': 1.0, 'phase_lead': 26, 'filter_half_width': 20,
      'learning_start': 0.5, 'learning_ramp': 0.5}


def run_loop(controller, periods=PERIODS):
    """Closed-loop error e = yd - q (rad) per sample and the repetitive signal v (rad)."""
    model = MotorJointModel.from_physical(Kt=1.0, Mt=0.0513, B=0.015, N=0.3528, R=0.075,
                                          Kb=0.085, L=0.001)
    disturbances = DisturbanceSet(['joint_1'],
                                  [f'joint_1 d3 sine amplitude=1.5 omega={OMEGA} phase=0.5'])
    plant = AnalyticJointPlant(model, disturbances, [[0.1], [0.0], [0.0]],
                               int(round(TS * 1e9)), substeps=1)
    trajectory = SineTrajectory([0.3], [OMEGA], [0.0], [0.0])
    steps = int(round(periods * PERIOD / TS))
    errors = np.empty(steps)
    learned = np.empty(steps)
    for k in range(steps):
        q, dq, i = plant.state
        reference = trajectory.sample(k * TS)
        u = controller.step(q, dq, i, reference, None)
        errors[k] = reference[0, 0] - q[0]
        learned[k] = controller.diagnostics[1, 0]
        plant.step(u)
    return errors, learned


def period_rms(errors):
    """RMS error (rad) of every whole reference period."""
    t = np.arange(errors.size) * TS
    count = int(errors.size * TS / PERIOD + 1e-6)
    return np.array([np.sqrt(np.mean(errors[(t >= j * PERIOD) & (t < (j + 1) * PERIOD)] ** 2))
                     for j in range(count)])


@pytest.fixture(scope='module')
def repetitive_run():
    return run_loop(PidRepetitive(**GAINS, sample_period=TS, **RC))


@pytest.fixture(scope='module')
def plain_run():
    return run_loop(PidRepetitive(**GAINS, sample_period=TS, period=PERIOD,
                                  learning_gain=0.0))


def test_error_decreases_period_to_period_once_learning_starts(repetitive_run):
    rms = period_rms(repetitive_run[0])
    assert rms.size == PERIODS
    # Period 0 holds the start transient and learns from t_l on; from period 1 on the
    # repetitive signal acts, and every period (4 of them) is clearly better than the last.
    for before, after in zip(rms[1:-1], rms[2:]):
        assert after < 0.5 * before, rms
    assert rms[-1] < 1e-3 * rms[0], rms


def test_plain_pid_does_not_improve_period_to_period(plain_run, repetitive_run):
    errors, learned = plain_run
    rms = period_rms(errors)
    assert np.all(learned == 0.0)
    # After the transient the periodic error stays: no period improves on the one before.
    for before, after in zip(rms[1:-1], rms[2:]):
        assert after == pytest.approx(before, rel=0.02), rms
    assert period_rms(repetitive_run[0])[-1] < 0.01 * rms[-1]


def test_first_period_is_plain_pid_and_transient_is_not_learned(plain_run, repetitive_run):
    rc_errors, learned = repetitive_run
    # v[k] reads e[k - N + m + tap] for |tap| <= w: nothing is learned before
    # N + t_l/Ts - m - w samples.
    first = int(PERIOD / TS + RC['learning_start'] / TS) - RC['phase_lead'] \
        - RC['filter_half_width']
    assert np.all(learned[:first] == 0.0)
    assert np.any(learned[first + 5:first + 100] != 0.0)
    np.testing.assert_array_equal(rc_errors[:first], plain_run[0][:first])


def test_learning_weight_is_a_raised_cosine_fade_in():
    controller = PidRepetitive(**GAINS, sample_period=TS, **RC)
    start = int(RC['learning_start'] / TS)
    ramp = int(RC['learning_ramp'] / TS)
    weights = [controller.learning_weight(k) for k in (0, start - 1, start, start + ramp // 2,
                                                       start + ramp, start + 10 * ramp)]
    assert weights == pytest.approx([0.0, 0.0, 0.0, 0.5, 1.0, 1.0])
    stepped = PidRepetitive(**GAINS, sample_period=TS, period=PERIOD, learning_gain=1.0,
                            learning_start=0.5)
    assert [stepped.learning_weight(k) for k in (start - 1, start)] == [0.0, 1.0]


def test_fractional_delay_line_reproduces_a_delayed_sine():
    omega = 8.0  # rad/s
    delay = 2.0 * math.pi / omega / TS  # 785.398... samples
    line = FractionalDelayLine(int(math.ceil(delay)) + 20)
    steps = 3000
    for k in range(steps):
        line.push([math.sin(omega * k * TS)])
    # The value `delay` samples before sample `steps` (the one not yet pushed).
    delays = delay + np.array([0.0, 0.25, 0.5, 17.3])
    exact = np.sin(omega * (steps - delays) * TS)
    read = line.read(delays)[:, 0]
    # Linear interpolation: error <= (omega*Ts)^2/8 of the amplitude.
    np.testing.assert_allclose(read, exact, rtol=0.0, atol=(omega * TS) ** 2 / 8.0 + 1e-12)
    rounded = line.read(np.round(delays))[:, 0]
    assert np.max(np.abs(rounded - exact)) > 100.0 * np.max(np.abs(read - exact))
    # Whole delays read the stored samples exactly; before the first sample it reads 0.
    assert line.read([1.0])[0, 0] == math.sin(omega * (steps - 1) * TS)
    fresh = FractionalDelayLine(10)
    fresh.push([2.0])
    assert fresh.read([1.0, 1.5, 3.0])[:, 0].tolist() == [2.0, 1.0, 0.0]


def test_fractional_period_in_the_loop_matches_the_interpolated_recursion():
    # Q = 1, m = 0, kr = 1, no PID: v[k] = v[k - N] + e[k - N] with N fractional; for a
    # periodic e the memory after p periods is p times e one period back.
    controller = PidRepetitive(0.0, 0.0, 0.0, TS, period=PERIOD, learning_gain=1.0,
                               phase_lead=0, filter_half_width=0)
    steps = int(3.5 * PERIOD / TS)
    v = np.empty(steps)
    for k in range(steps):
        reference = np.array([[math.sin(OMEGA * k * TS)], [0.0], [0.0], [0.0]])
        controller.step(np.zeros(1), np.zeros(1), np.zeros(1), reference, None)
        v[k] = controller.diagnostics[1, 0]
    t = np.arange(steps) * TS
    third = t >= 3.0 * PERIOD + TS
    np.testing.assert_allclose(v[third], 3.0 * np.sin(OMEGA * t[third]), atol=3e-5)


@pytest.mark.parametrize('changes', [
    {'kp': -1.0},
    {'ki': float('nan')},
    {'kd': [0.1, 0.2, 0.3]},
    {'sample_period': 0.0},
    {'period': -1.0},
    {'learning_gain': 2.0},
    {'learning_gain': -0.1},
    {'phase_lead': -1},
    {'filter_half_width': 2.5},
    {'learning_start': -0.1},
    {'learning_ramp': float('inf')},
    {'joint_count': 0},
    {'period': 0.03},  # 30 samples: shorter than Q's taps plus the phase lead
])
def test_bad_parameters_raise_controller_error(changes):
    arguments = dict(GAINS, sample_period=TS, joint_count=2, **RC)
    arguments.update(changes)
    with pytest.raises(ControllerError):
        PidRepetitive(**arguments)


def test_delay_line_refuses_delays_it_does_not_hold():
    line = FractionalDelayLine(10)
    for delay in (0.5, 10.5):
        with pytest.raises(ControllerError):
            line.read([delay])
    with pytest.raises(ControllerError):
        FractionalDelayLine(0)


def test_integral_limit_clamps_the_integral_term_and_off_changes_nothing():
    # A constant 1 rad error for 1 s: the integral would reach 1 rad*s (ki * 1 = 50 V);
    # clamped at 2 V it holds at 2 / ki, and recovers from there as soon as the error turns.
    kwargs = dict(kp=0.0, ki=50.0, kd=0.0, sample_period=1e-3)
    clamped = PidRepetitive(**kwargs, integral_limit=2.0)
    free = PidRepetitive(**kwargs)
    off = PidRepetitive(**kwargs, integral_limit=0.0)
    reference = np.array([[1.0], [0.0], [0.0], [0.0]])
    zeros = np.zeros(1)
    for _ in range(1000):
        u_clamped = clamped.step(zeros, zeros, zeros, reference, None)
        u_free = free.step(zeros, zeros, zeros, reference, None)
        u_off = off.step(zeros, zeros, zeros, reference, None)
        assert u_off.tolist() == u_free.tolist()
    assert u_clamped[0] == pytest.approx(2.0, rel=1e-12)
    assert u_free[0] == pytest.approx(50.0, rel=1e-9)
    # the error reverses: the clamped integral leaves its bound at once
    u = clamped.step(np.array([2.0]), zeros, zeros, reference, None)
    assert u[0] == pytest.approx(2.0 - 50.0 * 1e-3, rel=1e-9)
    with pytest.raises(ControllerError, match='integral_limit'):
        PidRepetitive(**kwargs, integral_limit=-1.0)
