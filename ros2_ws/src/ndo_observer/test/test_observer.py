"""The NDO against an exact plant: decay rate, sine bound, initialization, bad input.

The plant is arm_sim's analytic plant with fine RK4 substeps, i.e. the exact solution of
eq. (1) for the purposes of these tests; the observer uses the same (true) model.
"""

import math

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from ndo_observer.errors import NdoError
from ndo_observer.observer import build_observer, NonlinearDisturbanceObserver, PARAMETERS

TS = 1e-3
PERIOD_NS = 1_000_000
MODEL = MotorJointModel.from_physical(**TABLE_I, joint_count=1)


def quasi_static_start(d2, d3, q0=0.5, dq0=0.5):
    """Initial state and constant input with dq' = 0 and di/dt = 0 at t = 0.

    The plant still moves (q' = dq0, and gravity changes with q), but slowly: the observer's
    own discretization error, about (l*Ts/2)*|x'|, stays small next to the decaying error.
    """
    i0 = -(d2 + MODEL.c[0] * math.sin(q0) - MODEL.b[0] * dq0) / MODEL.a[0]
    u = TABLE_I['R'] * i0 + TABLE_I['Kb'] * dq0 + d3
    return [[q0], [dq0], [i0]], u


def run_constant(channel, value, gain, time_constants=5.0):
    """Errors D - D_hat (samples x 2) for a constant disturbance on one channel."""
    d2 = value if channel == 'd2' else 0.0
    d3 = value if channel == 'd3' else 0.0
    state, u = quasi_static_start(d2, d3)
    plant = AnalyticJointPlant(MODEL, DisturbanceSet(['j'], [f'j {channel} constant '
                                                             f'value={value}']),
                               state, PERIOD_NS, substeps=64)
    observer = NonlinearDisturbanceObserver(MODEL, [gain], [gain], TS)
    observer.reset(*plant.state)
    errors = [plant.true_disturbance()[:, 0] - observer.estimate(*plant.state[1:])[:, 0]]
    for _ in range(int(time_constants / (gain * TS)) + 1):
        plant.step([u])
        estimate = observer.update(*plant.state, [u])
        errors.append(plant.true_disturbance()[:, 0] - estimate[:, 0])
    return np.array(errors)


@pytest.mark.parametrize('channel, value, row', [('d3', 2.0, 1), ('d2', 30.0, 0)])
@pytest.mark.parametrize('gain', [200.0, 500.0])
def test_constant_disturbance_error_decays_at_rate_l(channel, value, row, gain):
    errors = run_constant(channel, value, gain)
    error = errors[:, row]
    truth = value if channel == 'd2' else -value / TABLE_I['L']
    assert error[0] == truth                      # D_hat(0) = 0
    t = np.arange(error.size) * TS
    window = (t >= 0.5 / gain) & (t <= 4.0 / gain)
    assert np.count_nonzero(window) >= 7
    slope = np.polyfit(t[window], np.log(np.abs(error[window])), 1)[0]
    # Exact discretization: exp(-l*Ts) per sample. Forward Euler would give a rate of
    # -ln(1 - l*Ts)/Ts, 12 % (l = 200) or 39 % (l = 500) too fast.
    assert slope == pytest.approx(-gain, rel=0.03)
    assert np.all(np.sign(error[window]) == np.sign(truth))


def run_sine(amplitude, omega, gain, substeps=4):
    """Steady max|D3 - D3_hat|, the bound sup|D3'|/l and the discretization allowance.

    See test_sine_disturbance_steady_error_below_bound for the derivation.
    """
    plant = AnalyticJointPlant(
        MODEL, DisturbanceSet(['j'], [f'j d3 sine amplitude={amplitude} omega={omega}']),
        [[math.pi], [0.0], [0.0]], PERIOD_NS, substeps=substeps)
    observer = NonlinearDisturbanceObserver(MODEL, [0.0], [gain], TS)
    observer.reset(*plant.state)
    steps = int((2.0 * math.pi / omega + 10.0 / gain) / TS) + 1
    errors, x_dot, phi_dot = [], [], []
    u = np.zeros(1)
    for k in range(steps):
        q, dq, i = plant.state
        estimate = observer.estimate(dq, i) if k == 0 else observer.update(q, dq, i, u)
        truth = plant.true_disturbance()
        errors.append(abs(truth[1, 0] - estimate[1, 0]))
        u = np.array([amplitude * math.sin(omega * (k + 0.5) * TS)])
        i_dot = MODEL.phi3(dq, i, u) + truth[1]
        dq_dot = MODEL.phi2(q, dq, i) + truth[0]
        x_dot.append(abs(i_dot[0]))
        phi_dot.append(abs((-MODEL.r_over_l * i_dot - MODEL.kb_over_l * dq_dot)[0]))
        plant.step(u)
    steady = np.arange(steps) * TS >= 10.0 / gain         # initial error decayed by e^-10
    errors, x_dot, phi_dot = (np.array(v)[steady] for v in (errors, x_dot, phi_dot))
    bound = amplitude * omega / TABLE_I['L'] / gain       # sup|D3'|/l, D3 = -d3/L
    delta = math.exp(-gain * TS)
    allowance = 1.2 * ((gain * TS - 1.0 + delta) * x_dot.max()
                       + gain * TS ** 2 / 2.0 * phi_dot.max()) / (1.0 - delta)
    return errors.max(), bound, allowance


def test_sine_disturbance_steady_error_below_bound():
    """Steady |D3 - D3_hat| <= sup|D3'|/l plus a discretization allowance.

    Continuous time: e' = -l*e + D' gives |e| <= sup|D'|/l. The observer holds x and u over
    the sample; from its recursion, with delta = exp(-l*Ts) and x' = phi + D the true
    channel derivative, the error obeys exactly

        e_k = delta*e_{k-1} + int_0^Ts D'(s)*(1 - l*(Ts - s)) ds
              - (l*Ts - 1 + delta)*x'_{k-1} - l*int_0^Ts (phi(s) - phi_{k-1}) ds.

    The first forcing term sums to at most Ts*(1 - l*Ts/2)*sup|D'|/(1 - delta) <=
    sup|D'|/l (since 1 - exp(-y) >= y - y**2/2). The other two add at most

        allowance = ((l*Ts - 1 + delta)*sup|x'| + l*Ts**2/2*sup|phi'|)/(1 - delta),

    phi' = f'(x) = -(R/L)*i' - (Kb/L)*dq' (u is held within the sample). The sups are read
    off the simulated samples, plus 20 % for peaks between samples. The input
    u_k = d3(t_k + Ts/2) keeps the plant near rest (q = pi, stable), so the allowance is a
    small fraction of the bound.
    """
    error, bound, allowance = run_sine(amplitude=4.0, omega=10.0, gain=200.0)
    assert allowance < 0.05 * bound                       # the allowance is small
    assert error <= bound + allowance
    # Not vacuous: for omega << l the error amplitude is close to the bound.
    assert error > 0.9 * bound


def test_estimate_is_zero_after_reset():
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=2)
    observer = NonlinearDisturbanceObserver(model, [200.0, 300.0], [500.0, 50.0], TS)
    observer.reset([0.3, -1.0], [2.0, -0.7], [1.5, -4.0])
    np.testing.assert_array_equal(observer.estimate([2.0, -0.7], [1.5, -4.0]),
                                  np.zeros((2, 2)))


def test_zero_gain_gives_a_zero_estimate():
    plant = AnalyticJointPlant(
        MODEL, DisturbanceSet(['j'], ['j d2 constant value=5',
                                      'j d3 sine amplitude=4 omega=1']),
        [[0.5], [0.0], [0.0]], PERIOD_NS, substeps=2)
    observer = NonlinearDisturbanceObserver(MODEL, [0.0], [500.0], TS)
    observer.reset(*plant.state)
    for k in range(50):
        u = [math.sin(0.2 * k)]
        plant.step(u)
        estimate = observer.update(*plant.state, u)
        assert estimate[0, 0] == 0.0                     # channel 2 switched off
    assert abs(estimate[1, 0]) > 100.0                   # channel 3 still estimates


def test_build_observer_from_parameters():
    values = validate(COMMON_PARAMETERS + PARAMETERS,
                      {'gain_d2': [100.0], 'gain_d3': [400.0, 300.0]})
    observer = build_observer(values, 2)
    np.testing.assert_array_equal(observer.gains, [[100.0, 100.0], [400.0, 300.0]])


@pytest.fixture
def observer():
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=2)
    return NonlinearDisturbanceObserver(model, 200.0, 500.0, TS)


def test_update_before_reset_is_refused(observer):
    with pytest.raises(NdoError, match='before reset'):
        observer.update([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])


@pytest.mark.parametrize('bad', ['q', 'dq', 'i', 'applied_command'])
@pytest.mark.parametrize('value', [[0.0], [0.0, 0.0, 0.0], [0.0, math.nan], [math.inf, 0.0]])
def test_bad_input_is_refused_and_state_kept(observer, bad, value):
    observer.reset([0.1, 0.2], [0.0, 0.0], [0.0, 0.0])
    z = observer.z.copy()
    args = {'q': [0.1, 0.2], 'dq': [0.0, 0.0], 'i': [0.0, 0.0], 'applied_command': [1.0, 1.0]}
    args[bad] = value
    with pytest.raises(NdoError, match=f'{bad}: expected 2 finite values'):
        observer.update(**args)
    np.testing.assert_array_equal(observer.z, z)


@pytest.mark.parametrize('gains, period, match', [
    ((-1.0, 500.0), TS, 'gains'),
    ((200.0, math.nan), TS, 'gains'),
    ((200.0, 500.0), 0.0, 'sample_period'),
])
def test_bad_configuration_is_refused(gains, period, match):
    with pytest.raises(NdoError, match=match):
        NonlinearDisturbanceObserver(MODEL, *gains, period)
