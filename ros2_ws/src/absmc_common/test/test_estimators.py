"""Low-pass and derivative estimates against hand-computed discrete formulas."""

import math

import numpy as np
import pytest

from absmc_common.errors import AbsmcError
from absmc_common.estimators import FilteredDerivative, LowPass

TS = 1e-3


def test_first_order_step_response_is_the_discrete_formula():
    # y_k = 1 - a^(k+1) for a unit step from rest at 0, a = exp(-2*pi*fc*Ts).
    corner = np.array([5.0, 50.0])
    low_pass = LowPass(corner, TS, (2,))
    low_pass.reset(np.zeros(2))
    outputs = np.array([low_pass.update(np.ones(2)) for _ in range(400)])
    a = np.exp(-2.0 * math.pi * corner * TS)
    expected = 1.0 - a[None, :] ** np.arange(1, 401)[:, None]
    np.testing.assert_allclose(outputs, expected, rtol=0.0, atol=1e-13)


def test_second_order_step_response_is_critically_damped():
    # Two sections in series: y_k = 1 - a^(k+1) - (k+1)*(1 - a)*a^(k+1), never above 1.
    low_pass = LowPass(20.0, TS, (1,), order=2)
    low_pass.reset([0.0])
    outputs = np.array([low_pass.update([1.0])[0] for _ in range(500)])
    a = math.exp(-2.0 * math.pi * 20.0 * TS)
    k = np.arange(1, 501)
    expected = 1.0 - a ** k - k * (1.0 - a) * a ** k
    np.testing.assert_allclose(outputs, expected, rtol=0.0, atol=1e-13)
    assert np.all(np.diff(outputs) >= 0.0) and outputs.max() <= 1.0   # no overshoot


def test_zero_corner_passes_the_input_bit_for_bit():
    rng = np.random.default_rng(3)
    low_pass = LowPass([0.0, 10.0], TS, (2,), order=2)
    for x in rng.normal(size=(50, 2)) * 1e3:
        y = low_pass.update(x)
        assert y[0] == x[0]
    assert y[1] != x[1]


def test_first_sample_starts_in_steady_state():
    low_pass = LowPass(10.0, TS, (1,))
    assert low_pass.update([2.5])[0] == 2.5
    assert low_pass.update([2.5])[0] == 2.5
    derivative = FilteredDerivative(10.0, TS, (1,))
    assert derivative.update([2.5])[0] == 0.0


@pytest.mark.parametrize('order', [1, 2])
def test_white_noise_attenuation_matches_theory(order):
    # std(out)/std(in) for white noise, seeded, against the Parseval formula.
    rng = np.random.default_rng(12)
    noise = rng.normal(0.0, 1.0, size=(100_000, 1))
    low_pass = LowPass(10.0, TS, (1,), order=order)
    outputs = np.array([low_pass.update(x) for x in noise])[1000:]
    a = math.exp(-2.0 * math.pi * 10.0 * TS)
    if order == 1:
        theory = math.sqrt((1.0 - a) / (1.0 + a))
    else:
        theory = math.sqrt((1.0 - a) ** 4 * (1.0 + a * a) / (1.0 - a * a) ** 3)
    assert low_pass.noise_gain()[0] == pytest.approx(theory, rel=1e-12)
    ratio = outputs.std() / noise[1000:].std()
    assert ratio == pytest.approx(theory, rel=0.05)
    assert ratio < 0.2   # 10 Hz at 1 kHz: about 0.18 (order 1), 0.09 (order 2)


def test_derivative_noise_gain_matches_theory():
    # Impulse response h0 = (1 - a)/Ts, h_k = -(1 - a)^2*a^(k-1)/Ts: sum h^2 =
    # 2*(1 - a)^2/((1 + a)*Ts^2).
    rng = np.random.default_rng(5)
    noise = rng.normal(0.0, 1e-3, size=(100_000, 1))
    derivative = FilteredDerivative(20.0, TS, (1,))
    outputs = np.array([derivative.update(x) for x in noise])[1000:]
    a = math.exp(-2.0 * math.pi * 20.0 * TS)
    theory = math.sqrt(2.0 * (1.0 - a) ** 2 / (1.0 + a)) / TS
    assert outputs.std() / noise[1000:].std() == pytest.approx(theory, rel=0.05)


@pytest.mark.parametrize('order', [1, 2])
def test_ramp_derivative_is_exact_after_the_transient(order):
    derivative = FilteredDerivative(15.0, TS, (2,), order=order)
    rates = np.array([0.7, -3.0])
    derivative.reset(np.zeros(2))
    for k in range(1, 1001):
        estimate = derivative.update(rates * k * TS)
    np.testing.assert_allclose(estimate, rates, rtol=1e-9)


@pytest.mark.parametrize('order, phase_bound_deg', [(1, 2.0), (2, 3.0)])
def test_sine_derivative_within_stated_phase_and_amplitude(order, phase_bound_deg):
    # x = sin(2*pi*f*t), f = 1 Hz, corner 50 Hz at 1 kHz: the estimate of
    # 2*pi*f*cos(2*pi*f*t) lags by less than phase_bound_deg (theory: atan(f/fc) per section
    # plus half a sample), amplitude within 0.1 %, and equals the discrete response exactly.
    f = 1.0
    derivative = FilteredDerivative(50.0, TS, (1,), order=order)
    t = np.arange(0, 4000) * TS
    estimate = np.array([derivative.update([math.sin(2 * math.pi * f * tk)])[0]
                         for tk in t])
    window = t >= 1.0
    omega = 2.0 * math.pi * f
    # Least-squares fit of A*cos(omega*t - phi) over the last three periods.
    basis = np.column_stack((np.cos(omega * t[window]), np.sin(omega * t[window])))
    (c, s), *_ = np.linalg.lstsq(basis, estimate[window], rcond=None)
    amplitude, lag = math.hypot(c, s), math.atan2(s, c)
    response = derivative.frequency_response(f)[0]
    assert amplitude == pytest.approx(abs(response), rel=1e-6)
    assert lag == pytest.approx(math.pi / 2 - np.angle(response), abs=1e-6)
    assert amplitude == pytest.approx(omega, rel=1e-3)
    assert 0.0 < math.degrees(lag) < phase_bound_deg


def test_bad_settings_are_refused_in_one_line():
    with pytest.raises(AbsmcError, match='>= 0 Hz'):
        LowPass([-1.0], TS, (1,))
    with pytest.raises(AbsmcError, match='order must be 1 or 2'):
        LowPass(1.0, TS, (1,), order=3)
    with pytest.raises(AbsmcError, match='sample period'):
        FilteredDerivative(1.0, 0.0, (1,))
    with pytest.raises(AbsmcError, match='shape'):
        LowPass([1.0, 2.0, 3.0], TS, (2,))
