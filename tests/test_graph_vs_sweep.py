"""scripts/graph_vs_sweep.py: its comparison and its refusals (the graph runs: docs)."""

import importlib.util
import json
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / 'scripts' / 'graph_vs_sweep.py'
_spec = importlib.util.spec_from_file_location('graph_vs_sweep', SCRIPT)
graph_vs_sweep = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(graph_vs_sweep)


def test_seed_lists():
    assert graph_vs_sweep.parse_seeds('0-3') == [0, 1, 2, 3]
    assert graph_vs_sweep.parse_seeds('0,3,5-6') == [0, 3, 5, 6]
    with pytest.raises(SystemExit, match="--seeds 'x'"):
        graph_vs_sweep.parse_seeds('x')


def test_the_difference_is_relative_and_names_its_metric():
    offline = {'per_joint': {'j': {'rms_error': 2.0, 'max_error': 4.0, 'nan': float('nan')}},
               'samples': 5, 'per_arm': None}
    graph = {'per_joint': {'j': {'rms_error': 2.0, 'max_error': 4.4, 'nan': float('nan'),
                                 'new': 1.0}}}
    worst, where, unmatched = graph_vs_sweep.difference(offline, graph)
    assert worst == pytest.approx(0.4 / 4.4) and where == 'per_joint.j.max_error'
    assert unmatched == ['per_joint.j.new']
    assert graph_vs_sweep.difference(offline, offline)[:2] == (0.0, '')


def test_a_directory_that_is_not_a_sweep_is_refused(tmp_path):
    result = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path), '--controllers',
                             'absmc', '--out', str(tmp_path / 'o')], capture_output=True,
                            text=True)
    assert result.returncode == 2 and 'has no cells/' in result.stderr, result.stderr
    cell = tmp_path / 'cells' / 'abc'
    cell.mkdir(parents=True)
    (cell / 'cell.json').write_text(json.dumps({'status': 'ok', 'overrides': {'x': 1},
                                                'controller': 'absmc', 'seed': 0}))
    result = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path), '--controllers',
                             'absmc', '--out', str(tmp_path / 'o')], capture_output=True,
                            text=True)
    assert result.returncode == 2 and 'no ok cell without overrides' in result.stderr


def test_a_cell_with_overrides_runs_on_its_scenario_with_them_written_in(tmp_path):
    from absmc_bringup.sweep_spec import nested_overrides
    from absmc_experiment.scenario import find_scenario, Scenario
    source = Path(find_scenario('exp2_disturbance_realistic'))
    overrides = {'experiment.recovery_tolerance': 0.0005, 'arm_sim.disturbances': [],
                 'absmc_controller.absmc.k1': 7.0}
    target = graph_vs_sweep.scenario_with(source, overrides, tmp_path / 's' / source.name)
    written, original = Scenario.load(str(target)), Scenario.load(str(source))
    assert written.name == original.name and target.name == source.name
    # what the sweep's cell ran: the original with the overrides, nothing else changed
    expected = original.with_overrides(nested_overrides(overrides, ''))
    assert written.experiment == expected.experiment
    assert written.experiment['recovery_tolerance'] == 0.0005
    assert written.nodes == expected.nodes
    assert written.nodes['arm_sim']['disturbances'] == []
    assert written.nodes['absmc_controller']['absmc.k1'] == [7.0]
    assert written.nodes != original.nodes
    # --overrides takes the cell that the default leaves out
    cell = tmp_path / 'sweep' / 'cells' / 'abc'
    cell.mkdir(parents=True)
    (cell / 'cell.json').write_text(json.dumps({'status': 'ok', 'overrides': {'x': 1},
                                                'controller': 'absmc', 'seed': 0}))
    assert graph_vs_sweep.cells(tmp_path / 'sweep', {'absmc'}, {0}) == []
    assert len(graph_vs_sweep.cells(tmp_path / 'sweep', {'absmc'}, {0}, True)) == 1


def test_the_box_section_and_lists_are_compared_and_none_differs_from_a_number():
    offline = {'box': {'wrist_force_z_mean_n': [-15.0, -16.0], 'weld_drift_max_m': 1e-5},
               'per_arm': {'left': {'recovery_time_s': [0.1, None], 'ee_rms_error_m': 1.0}}}
    assert graph_vs_sweep.difference(offline, offline)[:2] == (0.0, '')
    graph = {'box': {'wrist_force_z_mean_n': [-15.0, -16.8], 'weld_drift_max_m': 1e-5},
             'per_arm': offline['per_arm']}
    worst, where, _ = graph_vs_sweep.difference(offline, graph)
    assert worst == pytest.approx(0.8 / 16.8) and where == 'box.wrist_force_z_mean_n[1]'
    graph = {'box': offline['box'],
             'per_arm': {'left': {'recovery_time_s': [0.1, 0.2], 'ee_rms_error_m': 1.0}}}
    worst, where, _ = graph_vs_sweep.difference(offline, graph)
    assert worst == float('inf') and where == 'per_arm.left.recovery_time_s[1]'
    # a graph document without the box section: its keys listed, not compared
    worst, _, unmatched = graph_vs_sweep.difference(offline, {'per_arm': offline['per_arm']})
    assert worst == 0.0
    assert unmatched == ['box.weld_drift_max_m', 'box.wrist_force_z_mean_n[0]',
                         'box.wrist_force_z_mean_n[1]']
