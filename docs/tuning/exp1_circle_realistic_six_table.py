"""The six controllers' exp1_circle_realistic table, read from a sweep's cells.

Usage (after ``source scripts/env.sh``)::

    python docs/tuning/exp1_circle_realistic_six_table.py results/realistic/exp1_circle_six

Reads every ``cells/*/cell.json`` and its metrics.json (not results.csv, which lists only
the cells of one spec's hashes: a cell run under an earlier hash of the same controller,
scenario and seed counts too, and must equal a rerun's metrics bit for bit, else this
refuses). Prints one markdown row per controller: the seeds, mean [95 % interval] of the
per-arm EE RMS and max errors (mm), of the worst joint's TV(u)/s (V/s), and the paired
ratios of the EE RMS errors to ABSMC + NDO's (geometric mean of the per-seed ratio), the
figures of docs/experiments.md, "exp1_circle_realistic: the six on the fixed plant".
"""

import json
from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'scripts'))
import realistic_tables  # noqa: E402,I100 - a script beside the package imports

CONTROLLERS = ('absmc', 'absmc_no_ndo', 'smc_sign', 'pid_rc', 'super_twisting', 'adrc')
METRICS = tuple(f'per_arm.{arm}.ee_{kind}_error_m' for kind in ('rms', 'max')
                for arm in ('left', 'right'))


def read_cells(directory):
    """{(controller, seed): row} of the ok cells; a duplicate must equal its first."""
    cells = {}
    for path in sorted(Path(directory).glob('cells/*/cell.json')):
        cell = json.loads(path.read_text())
        if cell['status'] != 'ok':
            continue
        metrics = json.loads((path.parent / 'metrics.json').read_text())
        row = {f'per_arm.{arm}.{key}': value for arm, values in metrics['per_arm'].items()
               for key, value in values.items()}
        row.update(seed=cell['seed'], status=cell['status'],
                   tv=max(joint['tv_u_per_s'] for joint in metrics['per_joint'].values()))
        key = (cell['controller'], cell['seed'])
        if cells.setdefault(key, row) != row:
            raise SystemExit(f'exp1_circle_realistic_six_table: {path.parent}: '
                             f'{key[0]} seed {key[1]} differs from an earlier cell of it')
    return cells


def main(argv):
    if len(argv) != 1:
        print('usage: exp1_circle_realistic_six_table.py SWEEP_DIR', file=sys.stderr)
        return 2
    cells = read_cells(argv[0])
    if not cells:
        print(f'exp1_circle_realistic_six_table: no ok cells in {argv[0]!r}', file=sys.stderr)
        return 2

    def rows(controller):
        return [row for (name, _), row in sorted(cells.items()) if name == controller]

    for controller in CONTROLLERS:
        mine = rows(controller)
        if not mine:
            continue
        seeds = ','.join(str(row['seed']) for row in mine)
        errors = [realistic_tables.metric_cell([row[m] for row in mine], 1e3)
                  for m in METRICS]
        ratios = [realistic_tables.ratio(mine, rows('absmc'), m) for m in METRICS[:2]]
        print(f'| {controller} | {seeds} | ' + ' | '.join(errors) + ' | '
              + realistic_tables.metric_cell([row['tv'] for row in mine]) + ' | '
              + ' | '.join(ratios) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
