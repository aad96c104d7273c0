"""Which runs get the realistic plant's figures (their signals: absmc_experiment's
test_realism_signals.py; the report and compare of offline runs: tests/test_realism_report.py)."""

import numpy as np

from absmc_analysis import plots_realism
from absmc_experiment.metrics import Trace


def one_joint_trace(count=10):
    zeros = np.zeros((count, 1))
    return Trace(time=np.arange(count) * 1e-3, joint_names=['joint_1'], position=zeros,
                 velocity=zeros, current=zeros, reference=np.zeros((count, 4, 1)),
                 command=zeros, true_disturbance=np.zeros((count, 2, 1)))


def test_a_run_is_realistic_by_its_measurements_or_its_document():
    ideal = one_joint_trace()
    assert not plots_realism.is_realistic(ideal)
    assert not plots_realism.is_realistic(ideal, {'realism': None})
    assert plots_realism.is_realistic(ideal, {'realism': {'profile': 'realistic'}})
    measured = one_joint_trace()
    measured.measured_position = measured.position + 1e-4
    assert plots_realism.is_realistic(measured)
    assert plots_realism.is_realistic(measured, {'realism': None})
