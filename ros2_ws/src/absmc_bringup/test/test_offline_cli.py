"""The offline runner's command line: one-line errors, exit 2, results of a short run."""

import contextlib
import io
import json
import math

import numpy as np
import pytest
import yaml

from absmc_bringup import offline
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment.metrics import compute_metrics, Trace
from absmc_experiment.scenario import find_scenario, Scenario

PER_JOINT_METRICS = ('rms_error', 'max_error', 'itae', 'tv_u_per_s', 'rms_du_dt', 'max_abs_u',
                     'ndo_rel_rms_d2', 'ndo_rel_rms_d3')


def write_scenario(tmp_path, edit=None, name='short'):
    """paper_sim shortened to 1 s (metrics over t >= 0.5 s), then ``edit(document)``."""
    with open(find_scenario('paper_sim'), encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    document['arm_sim']['ros__parameters']['duration'] = 1.0
    document['experiment']['ros__parameters']['evaluation_start'] = 0.5
    if edit is not None:
        edit(document)
    path = tmp_path / f'{name}.yaml'
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream)
    return path


def run_cli(capsys, *argv):
    code = offline.main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_one_line_error(code, out, err, *words):
    assert code == 2
    assert out == ''
    assert 'Traceback' not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('offline: error: ')
    for word in words:
        assert word in lines[0]


def test_unknown_scenario(capsys, tmp_path):
    code, out, err = run_cli(capsys, '--scenario', 'no_such_case', '--out', str(tmp_path))
    assert_one_line_error(code, out, err, "unknown scenario 'no_such_case'", 'paper_sim')


def test_missing_file(capsys, tmp_path):
    path = tmp_path / 'missing.yaml'
    code, out, err = run_cli(capsys, '--scenario', str(path), '--out', str(tmp_path / 'o'))
    assert_one_line_error(code, out, err, str(path), 'does not exist')
    assert not (tmp_path / 'o').exists()


def test_unknown_key(capsys, tmp_path):
    def edit(document):
        document['ndo_observer']['ros__parameters']['gain_d4'] = [1.0]
    path = write_scenario(tmp_path, edit)
    code, out, err = run_cli(capsys, '--scenario', str(path), '--out', str(tmp_path / 'o'))
    assert_one_line_error(code, out, err, "ndo_observer: unknown parameter 'gain_d4'")
    assert not (tmp_path / 'o').exists()


@pytest.mark.parametrize('node, key, value', [
    ('/**', 'sample_period', -0.001),
    ('absmc_controller', 'pid_rc.period', -6.28),
    ('arm_sim', 'duration', -1.0),
])
def test_negative_period(capsys, tmp_path, node, key, value):
    def edit(document):
        values = document[node]['ros__parameters']
        if '.' in key:
            group, name = key.split('.')
            values[group][name] = value
        else:
            values[key] = value
    path = write_scenario(tmp_path, edit)
    code, out, err = run_cli(capsys, '--scenario', str(path), '--out', str(tmp_path / 'o'))
    assert_one_line_error(code, out, err, f'{key} = {value!r} is out of range')


@pytest.mark.parametrize('value', [math.inf, math.nan])
def test_non_finite_integer(capsys, tmp_path, value):
    def edit(document):
        document['absmc_controller']['ros__parameters']['pid_rc']['phase_lead'] = value
    path = write_scenario(tmp_path, edit)
    code, out, err = run_cli(capsys, '--scenario', str(path), '--out', str(tmp_path / 'o'))
    assert_one_line_error(code, out, err, 'pid_rc.phase_lead: expected an integer')


def test_unknown_controller_exits_2_listing_the_choices(capsys, tmp_path):
    with pytest.raises(SystemExit) as caught:
        offline.main(['--scenario', 'paper_sim', '--controller', 'lqr', '--out',
                      str(tmp_path)])
    assert caught.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'lqr'" in err
    for name in CONTROLLER_TYPES:
        assert name in err


@pytest.fixture(scope='module')
def short_run(tmp_path_factory):
    """One 1 s run through the CLI; its scenario path, output directory, stdout and code."""
    tmp_path = tmp_path_factory.mktemp('short_run')
    path = write_scenario(tmp_path)
    out_dir = tmp_path / 'results'
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = offline.main(['--scenario', str(path), '--out', str(out_dir)])
    return path, out_dir, stdout.getvalue(), code


def test_short_run_succeeds_and_reports(short_run):
    _, out_dir, stdout, code = short_run
    assert code == 0
    assert 'short absmc joint_1: max|e|' in stdout
    assert str(out_dir / 'metrics.json') in stdout


def test_short_run_metrics_json_schema(short_run):
    path, out_dir, _, _ = short_run
    with open(out_dir / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert document['scenario'] == 'short'
    assert document['controller'] == 'absmc'
    start, end = document['window']
    assert start == pytest.approx(0.5) and end == pytest.approx(0.999)
    assert list(document['per_joint']) == ['joint_1']
    metrics = document['per_joint']['joint_1']
    for key in PER_JOINT_METRICS:
        assert key in metrics
    for key in PER_JOINT_METRICS[:6]:
        assert isinstance(metrics[key], float) and math.isfinite(metrics[key])
        assert metrics[key] >= 0.0
        assert key in document['units']
    # d2 = 0 in paper_sim: no relative error for it; d3 is observed well.
    assert metrics['ndo_rel_rms_d2'] is None
    assert 0.0 < metrics['ndo_rel_rms_d3'] < 0.05
    assert metrics['max_error'] < 0.01          # ABSMC + NDO tracks after 0.5 s


def test_short_run_trace_reads_back_identically(short_run):
    path, out_dir, _, _ = short_run
    loaded = Trace.load(out_dir / 'trace.npz')
    scenario = Scenario.load(str(path))
    fresh = offline.run(scenario)          # the runner is deterministic
    for key in ('time', 'position', 'velocity', 'current', 'reference', 'command',
                'true_disturbance', 'estimated_disturbance', 'diagnostics'):
        np.testing.assert_array_equal(getattr(loaded, key), getattr(fresh, key), err_msg=key)
    assert loaded.joint_names == fresh.joint_names == ['joint_1']
    assert loaded.diagnostic_labels == fresh.diagnostic_labels
    assert (loaded.scenario, loaded.controller) == ('short', 'absmc')
    assert loaded.time.shape == (1000,)
    assert loaded.reference.shape == (1000, 4, 1)
    with open(out_dir / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert compute_metrics(loaded, 0.5)['per_joint'] == document['per_joint']


def test_controller_override_without_observer(capsys, tmp_path):
    path = write_scenario(tmp_path)
    code, _, _ = run_cli(capsys, '--scenario', str(path), '--controller', 'absmc_no_ndo',
                         '--out', str(tmp_path / 'no_ndo'))
    assert code == 0
    with open(tmp_path / 'no_ndo' / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert document['controller'] == 'absmc_no_ndo'
    metrics = document['per_joint']['joint_1']
    assert metrics['ndo_rel_rms_d2'] is None and metrics['ndo_rel_rms_d3'] is None
    assert Trace.load(tmp_path / 'no_ndo' / 'trace.npz').estimated_disturbance is None


def test_a_run_out_of_its_physical_range_writes_its_metrics_and_exits_3(capsys, tmp_path):
    # A current bound of 0.1 A, which the paper's motor passes at once: the run is not one of
    # a physical drive, and the exit code says so (metrics.json written, validity false).
    def tight(document):
        document['arm_sim']['ros__parameters']['current_limit'] = [0.1]
    out_dir = tmp_path / 'results'
    code, out, err = run_cli(capsys, '--scenario', str(write_scenario(tmp_path, tight)),
                             '--out', str(out_dir))
    assert code == 3, err
    assert 'offline: error: the run is not valid: ' in err and 'Traceback' not in err
    with open(out_dir / 'metrics.json', encoding='utf-8') as stream:
        document = json.load(stream)
    assert document['physical_range']['ok'] is False
    assert document['validity']['ok'] is False


def test_a_metrics_file_that_cannot_be_written_is_one_line(capsys, tmp_path):
    out_dir = tmp_path / 'results'
    out_dir.mkdir()
    (out_dir / 'metrics.json').mkdir()       # a directory where the file must go
    code, out, err = run_cli(capsys, '--scenario', str(write_scenario(tmp_path)),
                             '--out', str(out_dir))
    assert_one_line_error(code, out, err, 'cannot write into')
