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
    for row in realistic_tables.cell_rows(directory):
        key = (row['controller'], row['seed'])
        # the metrics; a cell under an earlier hash has other overrides and directory
        compared = {k: v for k, v in row.items() if k not in ('directory', 'overrides')}
        first = cells.setdefault(key, compared)
        if first != compared:
            raise SystemExit(f'exp1_circle_realistic_six_table: {row["directory"]}: '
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
