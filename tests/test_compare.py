"""compare: the metrics of every run side by side (CSV, Markdown) and the Fig. 3 overlays,
on short paper_sim runs of two controllers from the offline runner (absmc_bringup, hence
here and not in absmc_analysis's test/)."""

import csv
import importlib.util
import json
from pathlib import Path
import struct

import pytest

from absmc_analysis import compare
from absmc_bringup import offline
from absmc_experiment.metrics import Trace
from absmc_experiment.scenario import Scenario

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def _report_tests():
    """The report tests' helpers (short scenario, bag of a trace), loaded from their file."""
    spec = importlib.util.spec_from_file_location(
        'absmc_report_test_helpers', Path(__file__).with_name('test_report.py'))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


HELPERS = _report_tests()


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp('compare_runs')
    scenario = Scenario.load(HELPERS.short_scenario(base))
    result = {'scenario': scenario.path}
    for controller in ('pid_rc', 'absmc'):
        trace = offline.run(scenario, controller)
        offline.write_results(trace, scenario, base / controller)
        result[controller] = base / controller
    return result


def read_csv(path):
    with open(path, encoding='utf-8', newline='') as stream:
        return list(csv.DictReader(stream))


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 8000, path
    width, height = struct.unpack('>II', data[16:24])
    assert width >= 400 and height >= 250


def test_table_holds_every_metric_of_both_controllers(runs, tmp_path, capsys):
    out = tmp_path / 'cmp'
    code = compare.main([str(runs['pid_rc']), str(runs['absmc']), '--out', str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    rows = read_csv(out / 'comparison.csv')
    for controller in ('pid_rc', 'absmc'):
        with open(runs[controller] / 'metrics.json', encoding='utf-8') as stream:
            document = json.load(stream)
        mine = {(r['name'], r['metric']): r for r in rows if r['controller'] == controller}
        expected = {(joint, metric): value for joint, metrics in document['per_joint'].items()
                    for metric, value in metrics.items()}
        assert set(mine) == set(expected)
        for key, value in expected.items():
            cell = mine[key]['value']
            if value is None:
                assert cell == ''
            else:
                assert float(cell) == value, key
            assert mine[key]['unit'] == document['units'][key[1]]
        assert {r['window_start'] for r in mine.values()} == {repr(document['window'][0])}
    markdown = (out / 'comparison.md').read_text(encoding='utf-8')
    assert '| metric | PID + RC | ABSMC + NDO |' in markdown
    assert 'max abs e (rad)' in markdown
    for name in ('fig3_joint_1.png', 'overlay_error.png', 'overlay_command.png',
                 'overlay_d3_estimate_error.png'):
        assert_png(out / name)
        assert f']({name})' in markdown


def test_bag_named_by_controllers_option(runs, tmp_path):
    bag = HELPERS.write_run_bag(Trace.load(runs['absmc'] / 'trace.npz'), tmp_path / 'bag')
    compared, out, figures = compare.compare([bag, runs['pid_rc']], tmp_path / 'cmp',
                                             scenario=str(runs['scenario']),
                                             controllers=['absmc', '-'])
    assert [c.controller for c in compared] == ['absmc', 'pid_rc']
    assert [c.run.kind for c in compared] == ['bag', 'trace']
    assert ('Fig. 3 layout, joint_1', 'fig3_joint_1.png') in figures
    with open(runs['absmc'] / 'metrics.json', encoding='utf-8') as stream:
        recorded = json.load(stream)
    got = compared[0].document['per_joint']['joint_1']
    for key, value in recorded['per_joint']['joint_1'].items():
        assert got[key] == (None if value is None else pytest.approx(value, rel=1e-12)), key


def test_runs_of_one_controller_get_general_overlays(runs, tmp_path):
    compared, out, figures = compare.compare([runs['absmc'], runs['absmc'] / 'trace.npz'],
                                             tmp_path / 'same')
    labels = [c.label for c in compared]
    assert len(set(labels)) == 2 and all(label.startswith('ABSMC + NDO') for label in labels)
    names = [name for _, name in figures]
    assert not any(name.startswith('fig3_') for name in names)
    assert 'overlay_error.png' in names


def assert_one_line_error(code, err, *words):
    assert code == 2
    assert 'Traceback' not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('compare: error: ')
    for word in words:
        assert word in lines[0], lines[0]


def test_errors_are_one_line(runs, tmp_path, capsys):
    code = compare.main([str(runs['absmc']), str(tmp_path / 'missing'), '--out',
                         str(tmp_path / 'o')])
    assert_one_line_error(code, capsys.readouterr().err, 'missing', 'does not exist')
    code = compare.main([str(runs['absmc']), '--controllers', 'absmc', 'pid_rc', '--out',
                         str(tmp_path / 'o')])
    assert_one_line_error(code, capsys.readouterr().err, '2 controller names for 1 runs')
    code = compare.main([str(runs['absmc']), '--joints', 'elbow', '--out',
                         str(tmp_path / 'o')])
    assert_one_line_error(code, capsys.readouterr().err, "'elbow'")
