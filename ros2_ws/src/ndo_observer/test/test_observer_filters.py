"""NDO input and estimate filters (issue 12): off is today's observer bit for bit.

data/filters_off_reference.npz: a noisy input sequence (2 joints, 400 samples) and the
NDO's estimates as committed before the filters existed (commit cc0cda8), default gains.
"""

import pathlib

import numpy as np
import pytest

from absmc_common.estimators import LowPass
from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from ndo_observer.errors import NdoError
from ndo_observer.observer import build_observer, NonlinearDisturbanceObserver, PARAMETERS

TS = 1e-3
RECORDED = np.load(pathlib.Path(__file__).parent / 'data' / 'filters_off_reference.npz')
KEYS = ('velocity_filter_hz', 'current_filter_hz', 'estimate_filter_hz')


def observer_for(**overrides):
    values = validate(COMMON_PARAMETERS + PARAMETERS, {'sample_period': TS, **overrides})
    return build_observer(values, 2)


def replay(observer, dq=None, i=None):
    dq = RECORDED['dq'] if dq is None else dq
    i = RECORDED['i'] if i is None else i
    q, applied = RECORDED['q'], RECORDED['applied']
    observer.reset(q[0], dq[0], i[0])
    estimates = [observer.estimate(dq[0], i[0])]
    for k in range(1, q.shape[0]):
        estimates.append(observer.update(q[k], dq[k], i[k], applied[k]))
    return np.array(estimates)


def test_filters_off_is_the_recorded_estimate_bit_for_bit():
    for overrides in ({}, {key: [0.0, 0.0] for key in KEYS}):
        np.testing.assert_array_equal(replay(observer_for(**overrides)),
                                      RECORDED['ndo_estimate'])


def test_settings_recorded_before_the_filters_still_build():
    values = validate(COMMON_PARAMETERS + PARAMETERS, {'sample_period': TS})
    for key in KEYS + ('filter_order',):
        del values[key]
    np.testing.assert_array_equal(replay(build_observer(values, 2)), RECORDED['ndo_estimate'])


@pytest.mark.parametrize('order', [1, 2])
def test_input_filters_feed_the_recursion_filtered_inputs(order):
    # The filtered observer on raw inputs is the unfiltered one on low-passed inputs.
    estimates = replay(observer_for(velocity_filter_hz=[60.0, 0.0],
                                    current_filter_hz=[100.0, 30.0], filter_order=order))
    dq_filter = LowPass([60.0, 0.0], TS, (2,), order)
    i_filter = LowPass([100.0, 30.0], TS, (2,), order)
    dq = np.array([dq_filter.update(x) for x in RECORDED['dq']])
    i = np.array([i_filter.update(x) for x in RECORDED['i']])
    np.testing.assert_array_equal(estimates, replay(observer_for(), dq=dq, i=i))
    assert np.abs(estimates - RECORDED['ndo_estimate']).max() > 1.0


def test_estimate_filter_low_passes_d_hat_from_zero():
    estimates = replay(observer_for(estimate_filter_hz=[20.0]))
    low_pass = LowPass(20.0, TS, (2, 2))
    low_pass.reset(np.zeros((2, 2)))
    expected = [np.zeros((2, 2))] + [low_pass.update(x) for x in RECORDED['ndo_estimate'][1:]]
    np.testing.assert_array_equal(estimates, np.array(expected))


def test_current_filter_attenuates_noise_on_d3_hat():
    """Constant d3 on a joint held at rest by its current, current measured with 0.05 A of
    white noise: D3_hat = z + l3*i passes the noise times l3 = 500 1/s; a 50 Hz input filter
    cuts its standard deviation by 3x or more, and the mean still converges to D3."""
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
    i0 = -model.c[0] * np.sin(0.5) / model.a[0]
    d3 = 0.2
    u = TABLE_I['R'] * i0 + d3
    results = {}
    for corner in (0.0, 50.0):
        plant = AnalyticJointPlant(model, DisturbanceSet(['j'], [f'j d3 constant value={d3}']),
                                   [[0.5], [0.0], [i0]], 1_000_000, substeps=2)
        observer = NonlinearDisturbanceObserver(model, [200.0], [500.0], TS,
                                                current_filter_hz=corner)
        rng = np.random.default_rng(7)
        q, dq, i = plant.state
        observer.reset(q, dq, i + rng.normal(0.0, 0.05, 1))
        d3_hat = []
        for _ in range(3000):
            plant.step([u])
            q, dq, i = plant.state
            d3_hat.append(observer.update(q, dq, i + rng.normal(0.0, 0.05, 1), [u])[1, 0])
        results[corner] = np.array(d3_hat[500:])
    truth = -d3 / TABLE_I['L']
    assert results[50.0].std() < results[0.0].std() / 3.0
    for corner, values in results.items():
        assert abs(values.mean() - truth) < 0.05 * abs(truth), corner


def test_bad_filter_corner_is_refused_in_one_line():
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
    with pytest.raises(NdoError, match='observer filters: .*>= 0 Hz'):
        NonlinearDisturbanceObserver(model, [200.0], [500.0], TS, velocity_filter_hz=-1.0)
