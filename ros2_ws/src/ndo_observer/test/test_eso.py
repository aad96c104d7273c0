"""The ESO observer plugin against its predicted step responses (ROS-free)."""

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
from ndo_observer.errors import NdoError
from ndo_observer.eso import ExtendedStateObserverPair
from ndo_observer.observer import build_observer, PARAMETERS

TS = 1e-5


def test_d3_follows_a_constant_disturbance_as_two_poles_at_minus_w3():
    """i' = -(R/L)*i + D3 with dq = 0, u = 0 (exact i(t)): D3_hat = D3*(1 - e^-m (1 + m)),
    m = w3*t."""
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
    w3, d3 = 100.0, 4000.0
    observer = ExtendedStateObserverPair(model, 0.0, w3, TS)
    rate = model.r_over_l[0]
    current = lambda t: np.array([d3 / rate * (1.0 - np.exp(-rate * t))])  # noqa: E731
    zero = np.zeros(1)
    observer.reset(zero, zero, current(0.0))
    checks = {int(round(m / w3 / TS)): m for m in (0.5, 1.0, 2.0, 4.0, 8.0)}
    for k in range(1, max(checks) + 1):
        estimate = observer.update(zero, zero, current(k * TS), zero)
        if k in checks:
            m = checks[k]
            assert estimate[1, 0] == pytest.approx(d3 * (1.0 - np.exp(-m) * (1.0 + m)),
                                                   abs=0.01 * d3), m
            assert estimate[0, 0] == 0.0        # channel 2 off


def test_d2_follows_a_constant_disturbance_as_three_poles_at_minus_w2():
    """No friction, no gravity, i = 0: q'' = D2, so q = D2*t^2/2 and D2_hat is the step
    response of w2^3/(s + w2)^3."""
    physical = dict(TABLE_I, B=0.0, N=0.0)
    model = MotorJointModel.from_physical(**physical, joint_count=1)
    w2, d2 = 50.0, 3.0
    observer = ExtendedStateObserverPair(model, w2, 0.0, TS)
    zero = np.zeros(1)
    observer.reset(zero, zero, zero)
    checks = {int(round(m / w2 / TS)): m for m in (1.0, 2.0, 4.0, 8.0)}
    for k in range(1, max(checks) + 1):
        t = k * TS
        estimate = observer.update(np.array([0.5 * d2 * t * t]), np.array([d2 * t]), zero,
                                   zero)
        if k in checks:
            m = checks[k]
            expected = d2 * (1.0 - np.exp(-m) * (1.0 + m + 0.5 * m * m))
            assert estimate[0, 0] == pytest.approx(expected, abs=0.01 * d2), m


def test_eso_is_a_registered_observer_type_with_prefixed_parameters():
    values = validate(COMMON_PARAMETERS + PARAMETERS,
                      {'observer_type': 'eso', 'eso.bandwidth_d3': [300.0]})
    observer = build_observer(values, 2)
    assert isinstance(observer, ExtendedStateObserverPair)
    np.testing.assert_array_equal(observer.bandwidths, [[0.0, 0.0], [300.0, 300.0]])


def test_eso_refuses_a_bandwidth_euler_cannot_hold():
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
    with pytest.raises(NdoError, match='ESO bandwidths must be in'):
        ExtendedStateObserverPair(model, 0.0, 2500.0, 1e-3)
