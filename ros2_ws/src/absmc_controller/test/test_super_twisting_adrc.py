"""Super-twisting SMC and ADRC against hand-checked cases (ROS-free)."""

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
from absmc_controller.adrc import Adrc, ExtendedStateObserver
from absmc_controller.controllers import build_controller, PARAMETERS
from absmc_controller.errors import ControllerError
from absmc_controller.super_twisting import SuperTwistingLaw, SuperTwistingSmc
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from trajectory_gen.trajectories import SineTrajectory

MODEL = MotorJointModel.from_physical(**TABLE_I, joint_count=1)


def double_integrator(k1, k2, ts=1e-4, duration=6.0, lam=1.0):
    """x'' = u + d, d = 0.5 sin 2t (|d'| <= L = 1), s = x' + lam*x, u = -lam*x' + STA(s).

    Then s' = v + d. Returns t, s, w, d, x (K,) each; x(0) = 1, x'(0) = 0, so s(0) = 1.
    """
    law = SuperTwistingLaw(k1, k2, ts, 1)
    x, dx = 1.0, 0.0
    rows = []
    for k in range(int(round(duration / ts))):
        t = k * ts
        s = dx + lam * x
        v = law.update(np.array([s]))[0]
        rows.append((t, s, law.w[0], 0.5 * np.sin(2.0 * t), x))
        a = -lam * dx + v + 0.5 * np.sin(2.0 * (t + 0.5 * ts))  # d at mid-sample
        x, dx = x + ts * dx + 0.5 * ts * ts * a, dx + ts * a
    return np.array(rows).T


def test_super_twisting_converges_in_finite_time_on_a_double_integrator():
    """L = 1: k2 = 2L, k1 = 3.5*sqrt(L) satisfy Levant's k2 > L, k1^2 >= 4L(k2 + L)/(k2 - L)
    = 12. Then s reaches 0 in finite time (the discrete STA: |s| = O(k2*Ts^2) = 2e-8) and
    stays there under the disturbance; w = -d on the sliding set; x then decays as
    exp(-lam*t). 2026-12-17: reached at 0.65 s, late |s| 4e-8, |w + d| 4e-4."""
    t, s, w, d, x = double_integrator(3.5, 2.0)
    outside = np.nonzero(np.abs(s) > 1e-6)[0]
    reached = t[outside[-1]]
    assert reached < 1.5
    late = t > 3.0
    assert np.abs(s[late]).max() < 1e-6
    # w after the update is one sample ahead of d: |w + d| <= |d'|*Ts + the O(Ts) ripple.
    assert np.abs(w[late] + d[late]).max() < 2e-3
    # s = 0: x' = -x, so x(5)/x(3) = exp(-2).
    ratio = x[np.searchsorted(t, 5.0)] / x[np.searchsorted(t, 3.0)]
    assert ratio == pytest.approx(np.exp(-2.0), rel=1e-3)


def test_super_twisting_below_the_gain_condition_does_not_slide():
    """k2 = 0.5 < L = 1: w cannot follow -d, s leaves 0 (contrast to the case above)."""
    t, s, _, _, _ = double_integrator(3.5, 0.5)
    assert np.abs(s[t > 3.0]).max() > 1e-3


def test_super_twisting_law_refuses_negative_gains():
    with pytest.raises(ControllerError, match='super-twisting k2 must be finite and >= 0'):
        SuperTwistingLaw(1.0, -1.0, 1e-3, 1)


def test_eso_follows_a_constant_disturbance_with_the_predicted_time_constant():
    """y'' = F0 from rest, v = 0: z3 = F0*(1 - exp(-wo*t)*(1 + wo*t + (wo*t)^2/2)), the step
    response of wo^3/(s + wo)^3 (three error poles at -wo, time constant 1/wo)."""
    wo, ts, f0 = 50.0, 1e-4, 3.0
    eso = ExtendedStateObserver(wo, 1.0, ts, 1)
    eso.reset(np.zeros(1), np.zeros(1))
    checks = {int(round(m / wo / ts)): m for m in (1.0, 2.0, 4.0, 8.0, 16.0)}
    for k in range(max(checks) + 1):
        t = k * ts
        z = eso.update(np.array([0.5 * f0 * t * t]), np.zeros(1))
        if k in checks:
            m = checks[k]
            expected = f0 * (1.0 - np.exp(-m) * (1.0 + m + 0.5 * m * m))
            # Euler at wo*Ts = 0.005: the response lags by about one sample.
            assert z[2, 0] == pytest.approx(expected, abs=0.01 * f0), m
    assert z[2, 0] == pytest.approx(f0, rel=1e-3)
    assert z[1, 0] == pytest.approx(f0 * t, rel=1e-3)


def test_eso_refuses_a_bandwidth_euler_cannot_hold():
    with pytest.raises(ControllerError, match='ESO bandwidth must be in'):
        ExtendedStateObserver(2500.0, 1.0, 1e-3, 1)


def closed_loop(controller, duration=8.0, ts=1e-3):
    """paper_sim's case: Table I joint, sin t from q = 0.5, d3 = 4 sin t V; max|e| t >= 5 s."""
    disturbance = ['joint_1 d3 sine amplitude=4.0 omega=1.0']
    plant = AnalyticJointPlant(MODEL, DisturbanceSet(['joint_1'], disturbance),
                               ((0.5,), (0.0,), (0.0,)), 1_000_000, substeps=4,
                               inertia=[TABLE_I['Mt']])
    trajectory = SineTrajectory([1.0], [1.0], [0.0], [0.0])
    errors = []
    for k in range(int(round(duration / ts))):
        q, dq, i = plant.state
        reference = trajectory.sample(k * ts)
        u = controller.step(q, dq, i, reference, None)
        errors.append(q[0] - reference[0, 0])
        plant.step(u)
    return np.abs(np.array(errors)[int(round(5.0 / ts)):]).max()


def defaults(name):
    values = validate(COMMON_PARAMETERS + PARAMETERS, {})
    return build_controller(values, 1, 1e-3, name)


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_adrc_tracks_paper_sims_reference_on_the_analytic_plant():
    """Defaults wc = 50, wo = 300 rad/s, wi = 500 1/s. The residual e ~ 3*F'/(wo*wc^2) with F
    the total disturbance: halving wc quadruples it, halving wo doubles it (2026-12-17:
    4.3e-5 rad; wc = 25: 1.4e-4; wo = 150: 9.9e-5)."""
    controller = defaults('adrc')
    assert isinstance(controller, Adrc) and controller.uses_observer is False
    error = closed_loop(controller)
    assert error < 1e-4
    assert closed_loop(Adrc(MODEL, 25.0, 300.0, 500.0, 0.0, 1e-3)) > 2.5 * error
    assert closed_loop(Adrc(MODEL, 50.0, 150.0, 500.0, 0.0, 1e-3)) > 1.6 * error


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_super_twisting_tracks_paper_sims_reference_on_the_analytic_plant():
    """2026-12-17: 4.0e-5 rad (t >= 5 s), below ABSMC + NDO's 3.1e-4 rad."""
    controller = defaults('super_twisting')
    assert isinstance(controller, SuperTwistingSmc) and controller.uses_observer is False
    assert closed_loop(controller) < 1e-4
    # Without the super-twisting term (the back-stepping part alone) D3 is not rejected.
    linear = SuperTwistingSmc(MODEL, 50.0, 50.0, 150.0, 0.0, 0.0, 1e-3)
    assert closed_loop(linear) > 1e-3


def test_reset_restarts_both():
    for name in ('adrc', 'super_twisting'):
        controller = defaults(name)
        args = (np.array([0.5]), np.zeros(1), np.zeros(1),
                np.array([[0.0], [1.0], [0.0], [-1.0]]), None)
        first = controller.step(*args)
        controller.step(*args)
        controller.reset()
        np.testing.assert_array_equal(controller.step(*args), first)


def test_adrc_feeds_the_eso_the_bounded_current_reference():
    """Without it z3 winds up against a drive that cannot deliver i_ref (paper_sim on the
    realistic plant diverged so, 2026-12-17). From rest, e = 0: z2 <- Ts*b0*i_ref."""
    controller = Adrc(MODEL, 50.0, 300.0, 500.0, 0.0, 1e-3, current_limit=2.0)
    reference = np.array([[0.0], [0.0], [0.0], [0.0]])
    controller.step(np.array([0.5]), np.zeros(1), np.zeros(1), reference, None)
    assert controller.diagnostics[4, 0] == -2.0
    assert controller.eso.z[1, 0] == pytest.approx(1e-3 * MODEL.a[0] * -2.0, rel=1e-12)
    unbounded = Adrc(MODEL, 50.0, 300.0, 500.0, 0.0, 1e-3)
    unbounded.step(np.array([0.5]), np.zeros(1), np.zeros(1), reference, None)
    assert unbounded.diagnostics[4, 0] < -50.0
