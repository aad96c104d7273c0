"""Disturbance terms of arm_sim.disturbances: values as documented, sums, parse errors."""

import math

import numpy as np
import pytest

from arm_sim.disturbances import DisturbanceSet, parse_term
from arm_sim.errors import ArmSimError

JOINTS = ['joint_1', 'joint_2']


def term(text):
    """The DisturbanceTerm of one spec string on the two-joint arm."""
    return parse_term(text, JOINTS)[2]


def test_parse_returns_joint_index_and_channel():
    index, channel, _ = parse_term('joint_2 torque constant value=1.5', JOINTS)
    assert (index, channel) == (1, 'torque')


@pytest.mark.parametrize('t', [0.0, 0.3, 7.0, 1e4])
def test_constant(t):
    assert term('joint_1 d2 constant value=-2.5')(t) == -2.5


def test_sine_with_phase_and_offset():
    sine = term('joint_1 d3 sine amplitude=4 omega=3 phase=0.5 offset=-1.25')
    for t in np.linspace(0.0, 5.0, 23):
        assert sine(t) == pytest.approx(-1.25 + 4.0 * math.sin(3.0 * t + 0.5), abs=1e-12)
    assert sine(0.0) == pytest.approx(-1.25 + 4.0 * math.sin(0.5), abs=1e-12)


def test_sine_phase_and_offset_default_to_zero():
    sine = term('joint_1 d3 sine amplitude=2 omega=1')
    assert sine(0.0) == 0.0
    assert sine(math.pi / 2) == pytest.approx(2.0, abs=1e-12)


def test_step_is_on_over_half_open_interval():
    step = term('joint_1 d2 step value=3 start=1 end=2')
    assert step(0.999) == 0.0
    assert step(1.0) == 3.0        # on at start
    assert step(1.999) == 3.0
    assert step(2.0) == 0.0        # off at end
    assert step(50.0) == 0.0


def test_step_defaults_to_on_forever_from_zero():
    step = term('joint_1 d2 step value=-1')
    assert step(-1e-9) == 0.0
    assert step(0.0) == -1.0
    assert step(1e6) == -1.0


def test_ramp_rises_then_holds_its_end_value():
    ramp = term('joint_1 torque ramp slope=2 start=1 end=3')
    assert ramp(0.5) == 0.0
    assert ramp(1.0) == 0.0
    assert ramp(2.0) == pytest.approx(2.0)
    assert ramp(3.0) == pytest.approx(4.0)
    assert ramp(3.5) == pytest.approx(4.0)     # held, not back to zero
    assert ramp(100.0) == pytest.approx(4.0)


def test_ramp_without_end_keeps_rising():
    ramp = term('joint_1 torque ramp slope=-0.5 start=2')
    assert ramp(12.0) == pytest.approx(-5.0)


def test_chirp_value_and_support():
    a, w0, w1, d, t0 = 1.5, 2.0, 12.0, 4.0, 1.0
    chirp = term(f'joint_1 d3 chirp amplitude={a} omega_start={w0} omega_end={w1} '
                 f'duration={d} start={t0}')
    for t in np.linspace(t0, t0 + d, 17):
        tau = t - t0
        expected = a * math.sin(w0 * tau + (w1 - w0) * tau * tau / (2.0 * d))
        assert chirp(t) == pytest.approx(expected, abs=1e-12)
    assert chirp(t0 - 1e-6) == 0.0
    assert chirp(t0 + d + 1e-6) == 0.0


def _zero_crossings(f, t_start, t_end, samples):
    """Roots of f on [t_start, t_end], bracketed on a grid and refined by bisection."""
    grid = np.linspace(t_start, t_end, samples)
    values = [f(t) for t in grid]
    roots = []
    for lo, hi, f_lo, f_hi in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        if f_lo == 0.0 or f_lo * f_hi > 0.0:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if f(mid) * f_lo > 0.0:
                lo = mid
            else:
                hi = mid
        roots.append(0.5 * (lo + hi))
    return np.array(roots)


def test_chirp_instantaneous_frequency_sweeps_linearly():
    """Between consecutive zeros the phase advances by pi.

    With a linear frequency w(tau) = w0 + (w1 - w0)*tau/D the phase advance over
    [tau_a, tau_b] is exactly w((tau_a + tau_b)/2)*(tau_b - tau_a), so pi/(tau_b - tau_a) is
    the instantaneous frequency at the midpoint, with no approximation.
    """
    w0, w1, d, t0 = 3.0, 30.0, 5.0, 2.0
    chirp = term(f'joint_1 d3 chirp amplitude=1 omega_start={w0} omega_end={w1} '
                 f'duration={d} start={t0}')
    roots = _zero_crossings(chirp, t0 + 1e-3, t0 + d - 1e-3, 20001)
    assert len(roots) > 20
    midpoints = 0.5 * (roots[1:] + roots[:-1]) - t0
    measured = math.pi / np.diff(roots)
    expected = w0 + (w1 - w0) * midpoints / d
    np.testing.assert_allclose(measured, expected, rtol=1e-6)
    # The fitted line starts at omega_start and ends at omega_end.
    slope, intercept = np.polyfit(midpoints, measured, 1)
    assert intercept == pytest.approx(w0, rel=1e-6)
    assert intercept + slope * d == pytest.approx(w1, rel=1e-6)


def test_terms_on_the_same_joint_and_channel_add_up():
    disturbances = DisturbanceSet(JOINTS, [
        'joint_1 d3 constant value=1',
        'joint_1 d3 sine amplitude=2 omega=1',
        'joint_1 d3 step value=0.5 start=1',
        'joint_2 d3 ramp slope=3',
        'joint_2 d2 constant value=7',
        '   ',                                   # blank entries are skipped
    ])
    for t in (0.0, 0.5, 1.0, 2.5):
        expected_1 = 1.0 + 2.0 * math.sin(t) + (0.5 if t >= 1.0 else 0.0)
        np.testing.assert_allclose(disturbances.evaluate('d3', t), [expected_1, 3.0 * t],
                                   atol=1e-12)
        np.testing.assert_array_equal(disturbances.evaluate('d2', t), [0.0, 7.0])
        np.testing.assert_array_equal(disturbances.evaluate('torque', t), [0.0, 0.0])
    assert disturbances.active_channels() == ['d2', 'd3']
    assert disturbances.has('d3') and not disturbances.has('torque')


@pytest.mark.parametrize('text, words', [
    ('joint_9 d3 constant value=1', ["unknown joint 'joint_9'", 'joint_1, joint_2']),
    ('joint_1 d4 constant value=1', ["unknown channel 'd4'", 'd2, d3, torque']),
    ('joint_1 d3 square value=1', ["unknown term 'square'", 'constant', 'chirp']),
    ('joint_1 d3 sine amplitude=1 freq=2', ["unexpected 'freq=2'", 'omega']),
    ('joint_1 d3 sine amplitude=1 omega', ["unexpected 'omega'"]),
    ('joint_1 d3 sine amplitude=nan omega=1', ['amplitude is NaN']),
    ('joint_1 d3 sine amplitude=abc omega=1', ["amplitude='abc' is not a number"]),
    ('joint_1 d3 sine amplitude=1', ['missing omega', 'sine']),
    ('joint_1 d3 chirp amplitude=1 omega_start=1', ['missing omega_end, duration']),
    ('joint_1 d3 chirp amplitude=1 omega_start=1 omega_end=2 duration=0', ['duration']),
    ('joint_1 d2 step value=1 start=2 end=1', ['end 1.0 s is before start 2.0 s']),
    ('joint_1 d3', ['<joint> <channel> <term>']),
])
def test_parse_errors_name_the_bad_word(text, words):
    with pytest.raises(ArmSimError) as caught:
        DisturbanceSet(JOINTS, [text])
    message = str(caught.value)
    assert repr(text) in message          # the whole offending entry is quoted
    for word in words:
        assert word in message
