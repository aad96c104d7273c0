"""The validity of a run from its plant status (document.run_validity), ROS-free."""

import pytest

from absmc_common.graph import PLANT_STATUS_LABELS
from absmc_experiment.document import invalid_run_code, MAX_WATCHDOG_SHARE
from absmc_experiment.document import plant_status_document


def _status(**values):
    status = dict.fromkeys(PLANT_STATUS_LABELS, 0.0)
    status.update(samples=4000.0, complete=1.0)
    status.update(values)
    return status


def test_a_clean_run_is_valid_and_exits_0():
    document = plant_status_document(_status(limited_commands=2.0, stray_commands=1.0))
    assert document['validity'] == {'ok': True, 'reasons': []}
    assert invalid_run_code(document, 'test') == 0


@pytest.mark.parametrize('values, words', [
    ({'out_of_range_samples': 3.0}, '3 samples out of the physical range'),
    ({'watchdog_from_start': 1.0, 'watchdog_samples': 4000.0}, 'from the start'),
    ({'watchdog_samples': 41.0}, 'in 41 of 4000 samples'),
    ({'complete': 0.0}, 'the run was cut'),
])
def test_each_reason_makes_the_run_not_valid(values, words, capsys):
    document = plant_status_document(_status(**values))
    assert document['validity']['ok'] is False
    assert len(document['validity']['reasons']) == 1
    assert words in document['validity']['reasons'][0]
    assert invalid_run_code(document, 'test') == 3
    err = capsys.readouterr().err
    assert err.startswith('test: error: the run is not valid: ') and err.count('\n') == 1


def test_a_watchdog_within_its_share_is_valid():
    held = MAX_WATCHDOG_SHARE * 4000.0
    assert plant_status_document(_status(watchdog_samples=held))['validity']['ok'] is True
    assert plant_status_document(_status(watchdog_samples=held + 1))['validity']['ok'] is False


def test_an_unknown_status_has_unknown_validity():
    document = plant_status_document(None)
    assert document['validity'] is None
    assert invalid_run_code(document, 'test') == 0
