"""Exact command freshness from a bag: which state each applied command came from."""

import numpy as np
import pytest

from absmc_analysis.bag_reader import read_bag
from absmc_analysis.errors import AnalysisError
from absmc_analysis.freshness import command_freshness
from synthetic_bags import synthetic_run, TOPICS, write_bag


def consistent_run(k, late=(), watchdog=()):
    """A run whose command k was computed from sample k (s1 = q - y_d), applied over
    [t_k, t_k+1] (row 1 of /motor_states at k+1), except: for k in ``late`` the plant
    applied command k-1 again, for k in ``watchdog`` it applied 0 V."""
    run = synthetic_run(k)
    run['diagnostics'][:, 0, :] = run['position'] - run['reference'][:, 0, :]
    applied = run['command'].copy()
    for index in late:
        applied[index] = run['command'][index - 1]
    for index in watchdog:
        applied[index] = 0.0
    run['motor'][1:, 1, :] = applied[:-1]
    return run


def test_every_command_fresh(tmp_path):
    data = read_bag(write_bag(tmp_path / 'bag', consistent_run(40)))
    assert command_freshness(data) == {'samples': 39, 'fresh': 39, 'fresh_ratio': 1.0,
                                       'unmatched': 0}


def test_late_and_watchdog_samples_are_not_fresh(tmp_path):
    run = consistent_run(40, late=(5, 6, 20), watchdog=(30,))
    result = command_freshness(read_bag(write_bag(tmp_path / 'bag', run)))
    assert (result['samples'], result['fresh'], result['unmatched']) == (39, 35, 1)
    assert result['fresh_ratio'] == pytest.approx(35 / 39)


def test_pid_rc_error_has_the_other_sign(tmp_path):
    run = consistent_run(30, late=(3,))
    run['diagnostics'][:, 0, :] *= -1.0
    path = write_bag(tmp_path / 'bag', run)
    data = read_bag(path)
    data['/motor_voltage_controller/diagnostics'].dims[0] = ('error,repetitive_signal,x,y', 4)
    assert command_freshness(data)['fresh'] == 28
    data['/motor_voltage_controller/diagnostics'].dims[0] = ('s1,s2,s3,delta3', 4)
    assert command_freshness(data)['fresh'] == 0      # the sign matters: no false matches


def test_missing_topic_and_unknown_signal_are_errors(tmp_path):
    run = consistent_run(10)
    topics = {t: m for t, m in TOPICS.items() if t != '/motor_voltage_controller/diagnostics'}
    data = read_bag(write_bag(tmp_path / 'bag', run, topics=topics))
    with pytest.raises(AnalysisError, match='needs /motor_voltage_controller/diagnostics'):
        command_freshness(data)
    data = read_bag(write_bag(tmp_path / 'other', run))
    data['/motor_voltage_controller/diagnostics'].dims[0] = ('z', 4)
    with pytest.raises(AnalysisError, match="first signal 'z', expected one of"):
        command_freshness(data)
    assert np.isfinite(command_freshness(read_bag(tmp_path / 'other'))['fresh_ratio'])
