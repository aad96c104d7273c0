"""ABSMC core: closed-loop Lyapunov decrease, smooth switching, adaptive gain."""

import functools

import numpy as np
import pytest

from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_controller.backstepping import AdaptiveGain, BacksteppingSlidingMode
from absmc_controller.backstepping import smooth_sign, smooth_sign_slope
from absmc_controller.errors import ControllerError
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from trajectory_gen.trajectories import SineTrajectory

TS = 1e-3
PERIOD_NS = 1_000_000
MODEL = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
GAINS = (50.0, 50.0, 150.0)


def closed_loop(controller, specs, duration, initial=((0.5,), (0.0,), (0.0,)), substeps=4):
    """Single link, y_d = sin t, the true D2, D3 at t_k fed as the estimate.

    Returns the controller diagnostics (samples x m) of joint 0.
    """
    plant = AnalyticJointPlant(MODEL, DisturbanceSet(['joint_1'], specs), initial, PERIOD_NS,
                               substeps=substeps, inertia=[TABLE_I['Mt']])
    trajectory = SineTrajectory([1.0], [1.0], [0.0], [0.0])
    rows = []
    for k in range(int(round(duration / TS))):
        q, dq, i = plant.state
        u = controller.step(q, dq, i, trajectory.sample(k * TS), plant.true_disturbance())
        rows.append(controller.diagnostics[:, 0].copy())
        plant.step(u)
    return np.array(rows)


LYAPUNOV_CASES = {
    # The paper's case: d3 = 4 sin t, mu2 = 0.
    'paper': (0.0, 0.5, 6.0, 0.05, ('joint_1 d3 sine amplitude=4 omega=1',)),
    # A mismatched d2 too: alpha2_dot takes D2_hat' = 0, mu2*sat(s2) covers D2'.
    'mismatched': (2.0, 0.5, 6.0, 0.05, ('joint_1 d3 sine amplitude=4 omega=1',
                                         'joint_1 d2 sine amplitude=2 omega=3')),
}


@functools.lru_cache(maxsize=None)
def lyapunov_run(case):
    mu2, xi2, delta3, xi3, specs = LYAPUNOV_CASES[case]
    controller = BacksteppingSlidingMode(MODEL, *GAINS, mu2, xi2, delta3, xi3)
    s = closed_loop(controller, specs, duration=0.6)[:, :3]
    v = 0.5 * np.sum(s * s, axis=1)
    v_res = (mu2 * xi2 + delta3 * xi3) / (2.0 * min(GAINS))
    return v, v_res


@pytest.mark.parametrize('case', sorted(LYAPUNOV_CASES))
def test_v_decreases_outside_the_residual_set(case):
    """V' <= -2*k_min*V + mu2*xi2 + Delta3*xi3, so V falls wherever V > V_res.

    The margin (V > 2*V_res) leaves room for the sampling: D held over the sample, ZOH.
    """
    v, v_res = lyapunov_run(case)
    assert v[0] > 1e5 * v_res                       # starts far outside
    outside = v[:-1] > 2.0 * v_res
    assert np.count_nonzero(outside) > 50
    assert np.all(v[1:][outside] < v[:-1][outside])
    # Far from the set the decrease is at least the guaranteed exponential rate, less 10 %.
    far = v[:-1] > 100.0 * v_res
    rate = np.log(v[1:][far] / v[:-1][far]) / TS
    assert np.all(rate < -0.9 * 2.0 * min(GAINS))


@pytest.mark.parametrize('case', sorted(LYAPUNOV_CASES))
def test_sliding_variables_converge_to_the_residual_set(case):
    v, v_res = lyapunov_run(case)
    t = np.arange(v.size) * TS
    entered = np.argmax(v <= v_res)
    assert 0 < t[entered] < 0.3
    assert np.all(v[entered:] <= v_res)             # and it stays there


@pytest.mark.parametrize('gains', [GAINS, (10.0, 10.0, 10.0)])
def test_closed_loop_is_the_documented_error_system(gains):
    """With exact D, mu2 = Delta3 = 0: s' = A*s, A = [[-k1, 1, 0], [-1, -k2, a], [0, -a, -k3]].

    docs/control_law.md section 3. The s1-s2 and s2-s3 cross terms cancel in V' only with
    this A (correction 4: u needs -a*s2), which the decrease of V alone does not reveal at
    these gains. s' is taken by central differences at Ts = 0.1 ms, where ZOH and differencing
    cost about 1 %.
    """
    ts = 1e-4
    k1, k2, k3 = gains
    a = MODEL.a[0]
    matrix = np.array([[-k1, 1.0, 0.0], [-1.0, -k2, a], [0.0, -a, -k3]])
    controller = BacksteppingSlidingMode(MODEL, *gains, 0.0, 0.5, 0.0, 0.05)
    plant = AnalyticJointPlant(MODEL, DisturbanceSet(['joint_1'], [
        'joint_1 d3 sine amplitude=4 omega=1']), [[0.5], [0.0], [0.0]], 100_000, substeps=2)
    trajectory = SineTrajectory([1.0], [1.0], [0.0], [0.0])
    s = []
    for k in range(500):
        q, dq, i = plant.state
        u = controller.step(q, dq, i, trajectory.sample(k * ts), plant.true_disturbance())
        s.append(controller.diagnostics[:3, 0].copy())
        plant.step(u)
    s = np.array(s)
    measured = (s[2:] - s[:-2]) / (2.0 * ts)
    predicted = s[1:-1] @ matrix.T
    relative = np.linalg.norm(measured - predicted, axis=1) / np.linalg.norm(predicted, axis=1)
    assert np.max(relative) < 0.03


def test_sliding_variables_obey_the_error_system_exactly():
    """ds/dt along the true dynamics, by finite differences, at random states and times.

    With constant D2, D3 known exactly and u the controller's output at (x, t), the control
    law's section 3 gives s1' = -k1*s1 + s2, s2' = -s1 - k2*s2 + a*s3 - mu2*sat(s2),
    s3' = -a*s2 - k3*s3 - Delta3*sat(s3), exactly (alpha2_dot is then exact). This checks
    every term of alpha1, alpha2, their derivatives and u, on three different joints.
    """
    rng = np.random.default_rng(7)
    n = 3
    model = MotorJointModel.from_physical(
        Kt=[1.0, 0.8, 1.2], Mt=[0.0513, 0.2, 0.03], B=[0.015, 0.05, 0.0], N=[0.3528, 2.0, 0.1],
        R=[0.075, 0.5, 1.0], Kb=[0.085, 0.1, 0.05], L=[0.001, 0.002, 0.0005],
        gear_ratio=[1.0, 10.0, 3.0])
    k1, k2, k3 = np.array([50.0, 8.0, 20.0]), np.array([50.0, 12.0, 30.0]), np.array(
        [150.0, 25.0, 40.0])
    mu2, xi2 = np.array([3.0, 0.5, 1.0]), np.array([0.5, 0.2, 1.0])
    delta3, xi3 = np.array([6.0, 20.0, 2.0]), np.array([0.05, 0.3, 0.1])
    controller = BacksteppingSlidingMode(model, k1, k2, k3, mu2, xi2, delta3, xi3)
    trajectory = SineTrajectory([1.0, 0.5, 2.0], [1.0, 5.0, 2.0], [0.0, 1.0, -0.5],
                                [0.0, 0.2, -1.0])
    disturbance = np.array([[0.7, -3.0, 1.5], [-400.0, 100.0, 50.0]])   # D2, D3

    def sliding(x, t):
        u = controller.step(*x, trajectory.sample(t), disturbance)
        return controller.diagnostics[:3].copy(), u

    def dynamics(x, u):
        q, dq, i = x
        return np.vstack((dq, model.phi2(q, dq, i) + disturbance[0],
                          model.phi3(dq, i, u) + disturbance[1]))

    h = 1e-6
    for _ in range(20):
        t = rng.uniform(0.0, 10.0)
        x = np.vstack((rng.uniform(-2.0, 2.0, n), rng.uniform(-3.0, 3.0, n),
                       rng.uniform(-5.0, 5.0, n)))
        s, u = sliding(x, t)
        x_dot = dynamics(x, u)
        forward, _ = sliding(x + h * x_dot, t + h)
        backward, _ = sliding(x - h * x_dot, t - h)
        measured = (forward - backward) / (2.0 * h)
        s1, s2, s3 = s
        a = model.a
        predicted = np.vstack((
            -k1 * s1 + s2,
            -s1 - k2 * s2 + a * s3 - mu2 * smooth_sign(s2, xi2),
            -a * s2 - k3 * s3 - delta3 * smooth_sign(s3, xi3)))
        np.testing.assert_allclose(measured, predicted, rtol=1e-5,
                                   atol=1e-6 * np.max(np.abs(predicted)))


def test_smooth_sign_values():
    xi = 0.05
    s = np.array([-1e3, -xi, 0.0, xi, 1e3])
    np.testing.assert_allclose(smooth_sign(s, xi),
                               [-1.0, -2 ** -0.5, 0.0, 2 ** -0.5, 1.0], atol=1e-8)
    grid = np.linspace(-1.0, 1.0, 2001)
    values = smooth_sign(grid, xi)
    assert np.all(np.abs(values) < 1.0)
    assert np.all(np.diff(values) > 0.0)            # strictly increasing
    np.testing.assert_allclose(values, -smooth_sign(-grid, xi), atol=0.0)


@pytest.mark.parametrize('xi', [0.01, 0.5, 3.0])
def test_smooth_sign_slope_matches_finite_differences(xi):
    s = np.linspace(-5.0 * xi, 5.0 * xi, 41)
    h = 1e-6 * xi
    numeric = (smooth_sign(s + h, xi) - smooth_sign(s - h, xi)) / (2.0 * h)
    np.testing.assert_allclose(smooth_sign_slope(s, xi), numeric, rtol=1e-6)
    assert smooth_sign_slope(0.0, xi) == pytest.approx(1.0 / xi)


def make_gain(initial=10.0, gamma=100.0, sigma=0.0, eps=0.1, low=1.0, high=50.0):
    return AdaptiveGain([initial], [gamma], [sigma], [eps], [low], [high], TS)


def test_adaptive_gain_constant_inside_dead_zone():
    gain = make_gain()
    for s in (0.0, 0.05, -0.1, 0.1):
        assert gain.update(np.array([s]))[0] == 10.0


def test_adaptive_gain_grows_outside_dead_zone():
    gain = make_gain(gamma=100.0, eps=0.1)
    value = gain.update(np.array([-0.6]))[0]
    assert value == pytest.approx(10.0 + TS * 100.0 * 0.5)
    for _ in range(100):
        previous = value
        value = gain.update(np.array([0.6]))[0]
        assert value > previous


def test_adaptive_gain_decays_by_leakage():
    gain = make_gain(initial=40.0, sigma=2.0, eps=0.1, low=1.0)
    values = [gain.update(np.array([0.05]))[0] for _ in range(200)]
    expected = 40.0 * (1.0 - 2.0 * TS) ** np.arange(1, 201)
    np.testing.assert_allclose(values, expected, rtol=1e-12)


def test_adaptive_gain_stays_within_bounds():
    gain = make_gain(initial=10.0, gamma=1e6, sigma=0.0, low=2.0, high=20.0)
    for _ in range(10):
        assert 2.0 <= gain.update(np.array([1e3]))[0] <= 20.0
    assert gain.value[0] == 20.0
    leaky = make_gain(initial=10.0, sigma=1e4, low=2.0, high=20.0)
    for _ in range(10):
        assert 2.0 <= leaky.update(np.array([0.0]))[0] <= 20.0
    assert leaky.value[0] == 2.0
    # An initial value outside the bounds is projected, and reset() goes back there.
    outside = make_gain(initial=100.0, low=2.0, high=20.0)
    assert outside.value[0] == 20.0
    outside.update(np.array([0.0]))
    outside.reset()
    assert outside.value[0] == 20.0


def test_adaptive_gain_refuses_inverted_bounds():
    with pytest.raises(ControllerError, match='low'):
        make_gain(low=10.0, high=5.0)


def adaptive_run(switching, dead_zone):
    """Delta3 over 1 s of the paper case, adapted without leakage."""
    xi = 0.05 if switching == 'sat' else 0.0
    gain = AdaptiveGain([10.0], [2000.0], [0.0], [dead_zone], [0.0], [1e9], TS)
    controller = BacksteppingSlidingMode(MODEL, *GAINS, 0.0, 10 * xi, 10.0, xi,
                                         switching=switching, adaptive_delta3=gain)
    diagnostics = closed_loop(controller, ('joint_1 d3 sine amplitude=4 omega=1',), 1.0,
                              initial=((0.0,), (1.0,), (0.0,)), substeps=2)
    return diagnostics[:, 3]


def test_sign_switching_winds_the_gain_up_without_dead_zone():
    """With sgn the sampling ripple of s3 grows with Delta3: the gain feeds itself."""
    delta3 = adaptive_run('sign', dead_zone=0.0)
    half = delta3.size // 2
    assert delta3[-1] > 2.0 * delta3[0]
    assert delta3[-1] - delta3[half] > 1.3 * (delta3[half] - delta3[0])   # accelerating


def test_dead_zone_above_the_ripple_keeps_the_gain():
    delta3 = adaptive_run('sat', dead_zone=0.05)
    np.testing.assert_array_equal(delta3, 10.0)


def test_negative_or_bad_gains_are_refused():
    for index, name in enumerate(('k1', 'k2', 'k3', 'mu2', 'xi2', 'delta3', 'xi3')):
        args = [1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.5]
        args[index] = -1.0
        with pytest.raises(ControllerError, match=f'^{name} must be finite and >= 0'):
            BacksteppingSlidingMode(MODEL, *args)
    with pytest.raises(ControllerError, match='k1'):
        BacksteppingSlidingMode(MODEL, np.nan, 1.0, 1.0, 0.0, 0.5, 1.0, 0.5)
    with pytest.raises(ControllerError, match='xi2 and xi3 must be > 0'):
        BacksteppingSlidingMode(MODEL, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.5)
    with pytest.raises(ControllerError, match='switching'):
        BacksteppingSlidingMode(MODEL, 1.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.5, switching='tanh')
