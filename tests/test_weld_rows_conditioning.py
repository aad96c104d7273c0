"""scripts/weld_rows_conditioning.py on hand-made logs: the bands against the cut-off, the
summary per cell and in all, and the one-line refusal of a directory without logs."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / 'scripts' / 'weld_rows_conditioning.py'


def load_script():
    spec = importlib.util.spec_from_file_location('weld_rows_conditioning', SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_bands_split_exact_near_and_kept():
    script = load_script()
    # held, wrench, ratio: two exact, one near (cut at 1e-9), two kept
    log = np.array([[8, 10.0, 1e-15], [9, 12.0, 5e-14], [6, 4343.6, 1.7e-10],
                    [7, 16.1, 5.3e-8], [0, 13.0, 0.2]])
    assert script.bands(log, 1e-9) == {
        'solves': 5, 'exact': 2, 'cut_near': 1, 'smallest_cut_near': 1.7e-10,
        'smallest_kept': 5.3e-8, 'largest_wrench': 4343.6}
    # at the old cut-off the near one was kept
    old = script.bands(log, 1e-11)
    assert old['cut_near'] == 0 and old['smallest_kept'] == 1.7e-10


def test_the_summary_reads_every_logged_cell(tmp_path):
    script = load_script()
    for name, controller, ratios in (('aaaa', 'absmc', [1e-14, 3e-7]),
                                     ('bbbb', 'pid_rc', [2e-10, 6e-9])):
        (tmp_path / 'cells' / name).mkdir(parents=True)
        (tmp_path / 'cells' / name / 'cell.json').write_text(
            json.dumps({'controller': controller, 'seed': 3}))
        (tmp_path / 'weld_rows').mkdir(exist_ok=True)
        np.save(tmp_path / 'weld_rows' / f'{name}.npy',
                np.array([[0, 20.0, r] for r in ratios]))
    lines = script.summary(tmp_path, 1e-9)
    assert '| bbbb | pid_rc | 3 | 2 | 0 | 1 (2e-10) | 6e-09 | 20.0 |' in lines
    assert lines[-1] == ('2 cells, 4 solves: 1 exactly dependent, 1 nearly dependent and '
                         'cut, the smallest kept 6e-09')


def test_a_directory_without_logs_is_one_line(tmp_path):
    with pytest.raises(SystemExit, match='no weld_rows/.*expected a directory this script'):
        load_script().summary(tmp_path, 1e-9)
