"""scripts/realistic_tables.py on a hand-made results table: scaled columns, empty values,
the worst seed, paired ratios."""

import importlib.util
from pathlib import Path

import pytest

from absmc_analysis import sweep_stats

SCRIPT = Path(__file__).resolve().parents[1] / 'scripts' / 'realistic_tables.py'
COLUMN = 'per_arm.left.recovery_time_max_s'


def load_script():
    spec = importlib.util.spec_from_file_location('realistic_tables', SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def table(tmp_path):
    columns = list(sweep_stats.BASE_COLUMNS) + [COLUMN, 'per_arm.left.ee_rms_error_m']
    rows = [{'cell': f'c{k}', 'status': 'ok', 'scenario': 's', 'controller': controller,
             'seed': seed, COLUMN: value, 'per_arm.left.ee_rms_error_m': rms}
            for k, (controller, seed, value, rms) in enumerate([
                ('absmc', 0, 0.1, 1e-4), ('absmc', 1, 0.3, 2e-4), ('absmc', 2, None, 4e-4),
                ('pid_rc', 0, 0.2, 2e-4), ('pid_rc', 1, 0.2, 4e-4),
                ('pid_rc', 2, 0.2, 8e-4)])]
    path = tmp_path / 'results.csv'
    sweep_stats.write_rows(path, rows, columns)
    return path


def test_scaled_column_counts_empty_values_and_gives_the_worst(table, capsys):
    assert load_script().main([str(table), '--metric', COLUMN + '@1e3', '--worst']) == 0
    lines = capsys.readouterr().out.splitlines()
    assert f'| configuration | n (not ok) | {COLUMN} (x 1e3) |' in lines
    # absmc: mean of 100 and 300 ms, its t interval (n = 2: 200 +- 12.706 x 100)
    absmc = next(line for line in lines if line.startswith('| absmc |'))
    assert absmc == '| absmc | 3 (0) | 200 [-1.07e+03, 1.47e+03]; max 300 (1 of 3 empty) |'
    pid_rc = next(line for line in lines if line.startswith('| pid_rc |'))
    assert pid_rc == '| pid_rc | 3 (0) | 200 [200, 200]; max 200 |'     # no spread


def test_paired_ratio_over_common_seeds(table, capsys):
    metric = 'per_arm.left.ee_rms_error_m'
    assert load_script().main([str(table), '--metric', metric,
                               '--ratio', 'pid_rc', 'absmc', metric]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == \
        f'pid_rc / absmc, {metric}: 2 [2, 2] (3 seeds)'


def test_an_unknown_column_is_refused_on_one_line(table, capsys):
    assert load_script().main([str(table), '--metric', 'per_arm.left.nothing']) == 2
    assert capsys.readouterr().err == \
        f"realistic_tables: {table}: no column 'per_arm.left.nothing'\n"


def test_cell_rows_flattens_the_ok_cells(tmp_path):
    import json
    for name, status, seed in (('a', 'ok', 0), ('b', 'failed', 1)):
        cell = tmp_path / 'cells' / name
        cell.mkdir(parents=True)
        (cell / 'cell.json').write_text(json.dumps(
            {'status': status, 'controller': 'absmc', 'seed': seed, 'overrides': {'x': 1}}))
        (cell / 'metrics.json').write_text(json.dumps(
            {'per_arm': {'left': {'ee_rms_error_m': 1e-4}}, 'box': {'share_max': 0.6},
             'validity': {'ok': True},
             'per_joint': {'j1': {'tv_u_per_s': 3.0}, 'j2': {'tv_u_per_s': 7.0}}}))
    rows = load_script().cell_rows(tmp_path)
    assert rows == [{'per_arm.left.ee_rms_error_m': 1e-4, 'box.share_max': 0.6,
                     'controller': 'absmc', 'seed': 0, 'overrides': {'x': 1}, 'status': 'ok',
                     'valid': True, 'tv': 7.0, 'directory': tmp_path / 'cells' / 'a'}]


def test_trace_paths_and_rms(tmp_path, capsys):
    tables = load_script()
    for cell in ('b', 'a'):
        (tmp_path / 'sweep' / 'cells' / cell).mkdir(parents=True)
        (tmp_path / 'sweep' / 'cells' / cell / 'trace.npz').write_bytes(b'')
    single = tmp_path / 'one.npz'
    single.write_bytes(b'')
    assert tables.trace_paths([tmp_path / 'sweep', single], 'p') == [
        tmp_path / 'sweep' / 'cells' / 'a' / 'trace.npz',
        tmp_path / 'sweep' / 'cells' / 'b' / 'trace.npz', single]
    for names, message in (([tmp_path / 'missing'], 'no such file or directory'),
                           ([tmp_path / 'sweep' / 'cells'], 'no trace.npz given or found')):
        with pytest.raises(SystemExit) as stop:
            tables.trace_paths(names, 'p')
        assert stop.value.code == 2
        error = capsys.readouterr().err
        assert error.startswith('p: ') and message in error and error.count('\n') == 1
    assert tables.rms([3.0, -4.0, 0.0, 0.0]) == 2.5
